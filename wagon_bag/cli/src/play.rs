//! `wagon_bag play`: the player node (`wagon_bag_transport::play`) and its summary.

use wagon_bag_transport::play::PlayArgs;
use wagon_ros::RosArgs;

pub fn run(args: &PlayArgs, ros_args: &RosArgs) -> crate::Result {
    let s = wagon_bag_transport::play::run(args, ros_args)?;
    println!(
        "played {} messages on {} topics in {:.3} s ({} pass{}){}",
        s.message_count(),
        s.published.len(),
        s.elapsed.as_secs_f64(),
        s.passes,
        if s.passes == 1 { "" } else { "es" },
        if s.interrupted { ", interrupted" } else { "" }
    );
    Ok(())
}

//! `wagon_bag record`: the recorder node (`wagon_bag_transport::record`) and its summary.

use wagon_bag_transport::record::{RecordArgs, StopReason};
use wagon_ros::RosArgs;

pub fn run(args: &RecordArgs, ros_args: &RosArgs) -> crate::Result {
    let s = wagon_bag_transport::record::run(args, ros_args)?;
    let m = &s.metadata;
    println!(
        "recorded {} messages on {} topics ({:.3} s) into {}{}",
        m.message_count,
        m.topics.len(),
        m.duration_ns as f64 / 1e9,
        s.dir.display(),
        match s.stopped_by {
            StopReason::Signal => "",
            StopReason::MaxDuration => " (--max-duration reached)",
        }
    );
    for (topic, n) in &s.lost {
        println!("lost {n} messages on {topic}: published, never received");
    }
    Ok(())
}

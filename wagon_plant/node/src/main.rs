//! The `wagon_plant` executable: the node of [`wagon_plant_node`] on DDS.

use std::process::ExitCode;

use wagon_msgs::topics;
use wagon_plant_node::params::{declarations, settings};

fn run() -> Result<(), String> {
    // Bad parameters, and a set the plant refuses as a whole, stop the node before it opens DDS.
    let started = wagon_ros::node::start(&topics::WAGON_PLANT_INTERFACE, &declarations(), |v| {
        settings(|n| v.get(n).cloned()).map(|_| ())
    })
    .map_err(|e| e.to_string())?;
    wagon_plant_node::run::run(started)
}

fn main() -> ExitCode {
    wagon_ros::node::main("wagon_plant", || run().inspect_err(|e| log::error!("{e}")))
}

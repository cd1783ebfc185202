//! The `track_input` executable: the node of [`track_input_node`] on DDS.

use std::error::Error;
use std::process::ExitCode;

use smol::future::FutureExt;
use track_input_node::answer::{answer_clock, Current};
use track_input_node::params::{build, declarations, track_config};
use wagon_msgs::topics;

fn run() -> Result<(), Box<dyn Error>> {
    let decls = declarations()?;
    let started = wagon_ros::node::start(&topics::TRACK_INPUT_INTERFACE, &decls, |_| Ok(()))?;
    let mut node = started.node;
    // `ros2 param set` is refused, with the reason, for a set that makes no track.
    node.params().set_validator(|candidate| {
        build(&track_config(|name| candidate.get(name).cloned())?).map(|_| ())
    })?;
    let params = node.params().clone();
    let current = Current::new(params.version(), |name| params.get(name))?;
    let clock = node.subscription(&topics::CLOCK)?;
    let irregularity = node.publisher(&topics::TRACK_IRREGULARITY)?;
    let name = node.fully_qualified_name();
    log::info!("{name}: {:?}; waiting for /clock", current.config());
    let answering = answer_clock(clock, irregularity, params, current, started.faults.clone());
    let serve = node.serve_parameters()?;
    let body = answering.or(started.shutdown);
    wagon_ros::node::spin(serve, &started.faults, started.diagnostics, body);
    log::info!("{name}: shutting down");
    wagon_ros::node::log_peak_memory();
    Ok(())
}

fn main() -> ExitCode {
    wagon_ros::node::main("track_input", run)
}

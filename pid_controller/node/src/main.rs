//! The `pid_controller` executable: the node of [`pid_controller_node`] on DDS.

use std::error::Error;
use std::process::ExitCode;

use pid_controller_node::control::control;
use pid_controller_node::params::{declarations, Settings};
use pid_controller_node::stepper::Stepper;
use smol::future::FutureExt;
use wagon_msgs::topics;

fn run() -> Result<(), Box<dyn Error>> {
    let decls = declarations();
    let started = wagon_ros::node::start(&topics::PID_CONTROLLER_INTERFACE, &decls, |_| Ok(()))?;
    let mut node = started.node;
    let settings = Settings::from_params(|name| node.param(name))?;
    // `ros2 param set` is refused, with the reason, for a set that makes no controller.
    node.params().set_validator(|candidate| {
        Settings::from_params(|name| candidate.get(name).cloned())?
            .controller()
            .map(|_| ())
    })?;
    let stepper =
        Stepper::new(settings).map_err(|e| format!("cannot build the controller: {e}"))?;
    let accelerometer = node.subscription(&topics::COACH_ACCELEROMETER)?;
    let state = node.subscription(&topics::WAGON_STATE)?;
    let command = node.publisher(&topics::ACTUATOR_FORCE_COMMAND)?;
    let name = node.fully_qualified_name();
    log::info!(
        "{name}: {:?}, actuator gain {} N per unit; waiting for {}",
        settings.controller,
        stepper.actuator_gain(),
        topics::COACH_ACCELEROMETER.name
    );
    let params = node.params().clone();
    let faults = started.faults.clone();
    let controlling = control(accelerometer, state, command, params, stepper, faults);
    let serve = node.serve_parameters()?;
    let body = controlling.or(started.shutdown);
    wagon_ros::node::spin(serve, &started.faults, started.diagnostics, body);
    log::info!("{name}: shutting down");
    wagon_ros::node::log_peak_memory();
    Ok(())
}

fn main() -> ExitCode {
    wagon_ros::node::main("pid_controller", run)
}

//! The DDS side of the controller: receives the coach accelerometer and `/wagon/state`, hands
//! them to the [`Stepper`] and publishes what it answers.

use futures::StreamExt;
use pid_controller::Feedback;
use wagon_msgs::faults::{Faults, Reason, Throttle};
use wagon_msgs::msg::{Imu, JointState, Time, WrenchStamped};
use wagon_msgs::{topics, wire};
use wagon_ros::ros2_client::{Publisher, Subscription};
use wagon_ros::ParamServer;

use crate::params::Settings;
use crate::stepper::{Action, Stepper};

enum Input {
    Acceleration(Imu),
    State(JointState),
    ReceiveError(&'static str, String),
}

/// Answers the coach accelerometer (and `/wagon/state`) with force commands.
pub async fn control(
    accelerometer: Subscription<Imu>,
    state: Subscription<JointState>,
    command: Publisher<WrenchStamped>,
    params: ParamServer,
    mut stepper: Stepper,
    faults: Faults,
) {
    let mut samples = std::pin::pin!(accelerometer.async_stream());
    let mut states = std::pin::pin!(state.async_stream());
    let mut version = params.version();
    let mut throttle = Throttle::default();
    let mut first = true;
    loop {
        // The accelerometer first: the plant waits for its answer, and the state of the same
        // step, which comes right behind it, only matters with feedback = displacement.
        let input = futures::select_biased! {
            m = samples.select_next_some() => match m {
                Ok((imu, _)) => Input::Acceleration(imu),
                Err(e) => Input::ReceiveError(topics::COACH_ACCELEROMETER.name, format!("{e:?}")),
            },
            m = states.select_next_some() => match m {
                Ok((js, _)) => Input::State(js),
                Err(e) => Input::ReceiveError(topics::WAGON_STATE.name, format!("{e:?}")),
            },
            complete => break,
        };
        if params.version() != version {
            version = params.version();
            match Settings::from_params(|name| params.get(name)) {
                Ok(settings) => stepper.apply(settings),
                Err(e) => log::error!("settings not applied, the previous ones stay: {e}"),
            }
        }
        let action = match input {
            Input::Acceleration(imu) => {
                match wire::parse_accelerometer(topics::COACH_ACCELEROMETER.name, &imu) {
                    Ok((stamp, a)) => {
                        if first {
                            log::info!(
                                "first coach accelerometer sample at {} s",
                                wagon_plant::seconds(stamp)
                            );
                            first = false;
                        }
                        stepper.on_acceleration(stamp, a)
                    }
                    Err(e) => {
                        faults.wire(topics::COACH_ACCELEROMETER.name, &e);
                        continue;
                    }
                }
            }
            Input::State(js) => match wire::parse_wagon_state(&js) {
                Ok((stamp, x, _v)) => {
                    match stepper.on_displacement(stamp, x[wagon_plant::COACH]) {
                        // The state is only followed with feedback = displacement; otherwise a
                        // state of an earlier step may come after the next sample, legitimately.
                        Action::Stale { stamp, last }
                            if stepper.feedback() != Feedback::Displacement =>
                        {
                            log::debug!(
                                "ignored {} of {stamp} ns: older than {last} ns",
                                topics::WAGON_STATE.name
                            );
                            continue;
                        }
                        Action::Stale { stamp, last } => {
                            faults.refuse(
                                topics::WAGON_STATE.name,
                                Reason::OutOfOrder,
                                format_args!(
                                    "stamp {} s is older than {} s, answered already",
                                    wagon_plant::seconds(stamp),
                                    wagon_plant::seconds(last)
                                ),
                            );
                            continue;
                        }
                        action => action,
                    }
                }
                Err(e) => {
                    faults.wire(topics::WAGON_STATE.name, &e);
                    continue;
                }
            },
            Input::ReceiveError(topic, e) => {
                faults.refuse(topic, Reason::ReceiveError, e);
                continue;
            }
        };
        match action {
            Action::Publish {
                stamp,
                force,
                repeat,
            } => {
                if repeat {
                    log::debug!("repeat of {stamp} ns: the same command {force} N again");
                } else {
                    log::debug!("{stamp} ns: command {force} N");
                }
                let message = wire::force_message(Time::from_nanos(stamp), force);
                if let Err(e) = command.async_publish(message).await {
                    throttle.log(
                        log::Level::Warn,
                        "publish",
                        format_args!(
                            "/actuator/force_command at {stamp} ns: publish failed: {e:?}"
                        ),
                    );
                }
            }
            Action::Wait => {}
            Action::MissingState { stamp } => {
                throttle.log(
                    log::Level::Warn,
                    "missing state",
                    format_args!(
                        "feedback = displacement: the coach accelerometer sample of {} s came \
                     again, and still no {} of that stamp",
                        wagon_plant::seconds(stamp),
                        topics::WAGON_STATE.name
                    ),
                );
            }
            Action::Stale { stamp, last } => faults.refuse(
                topics::COACH_ACCELEROMETER.name,
                Reason::OutOfOrder,
                format_args!(
                    "stamp {} s is older than {} s, answered already",
                    wagon_plant::seconds(stamp),
                    wagon_plant::seconds(last)
                ),
            ),
            Action::Failed { stamp, reason } => {
                throttle.log(
                    log::Level::Error,
                    "controller",
                    format_args!("no force command for {stamp} ns: {reason}"),
                );
            }
        }
    }
    log::error!("the subscriptions ended");
}

//! One controller update per stamp, without ROS: the [`Stepper`] turns the coach accelerometer
//! samples (and, with `feedback: displacement`, the coach displacements of `/wagon/state`) into
//! force commands, one [`Action`] per message.
//!
//! The plant re-publishes a step whose answer it did not get: a sample of the stamp already
//! answered gets the same command again without touching the controller; an older stamp is
//! ignored ([`Action::Stale`]). dt is the time between the stamps (the `control_period`
//! parameter for the first sample).

use std::collections::BTreeMap;

use pid_controller::{Feedback, SuspensionController};

use crate::params::Settings;

/// Samples waiting for their other half (feedback = displacement) at most.
pub const MAX_PENDING: usize = 256;

/// What arrived for one stamp.
#[derive(Debug, Default, Clone, Copy)]
struct Pending {
    acceleration: Option<f64>,
    displacement: Option<f64>,
}

/// What to do after a message.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Publish this command (a repeat: the same as before, the controller untouched).
    Publish {
        stamp: u64,
        force: f64,
        repeat: bool,
    },
    /// Nothing yet (waiting for the other half of the stamp).
    Wait,
    /// The accelerometer sample of this stamp came again, and still no `/wagon/state` of it
    /// (feedback = displacement).
    MissingState { stamp: u64 },
    /// An old stamp, ignored.
    Stale { stamp: u64, last: u64 },
    /// The controller refused the step (or a repeat of such a step): no command.
    Failed { stamp: u64, reason: String },
}

/// The lockstep logic of the node, without ROS: one controller update per stamp.
pub struct Stepper {
    settings: Settings,
    controller: SuspensionController,
    pending: BTreeMap<u64, Pending>,
    /// The last stamp answered, with its command (`Err`: the reason there is none).
    last: Option<(u64, Result<f64, String>)>,
}

impl Stepper {
    pub fn new(settings: Settings) -> Result<Stepper, String> {
        Ok(Stepper {
            controller: settings.controller()?,
            settings,
            pending: BTreeMap::new(),
            last: None,
        })
    }

    /// Where the coach displacement comes from.
    pub fn feedback(&self) -> Feedback {
        self.settings.controller.feedback
    }

    /// Force per unit of PID output of the controller in use, N.
    pub fn actuator_gain(&self) -> f64 {
        self.controller.actuator_gain()
    }

    /// Applies new settings between steps: the PID's with the state kept, the others with a
    /// new controller. Settings that the controller refuses are reported and not applied.
    pub fn apply(&mut self, new: Settings) {
        if new == self.settings {
            return;
        }
        let rebuilt = new.non_pid_changes(&self.settings);
        if rebuilt.is_empty() {
            if new.controller.pid != self.settings.controller.pid {
                if let Err(e) = self.controller.set_pid(new.controller.pid) {
                    log::error!("PID settings not applied, the previous ones stay: {e}");
                    return;
                }
                log::info!("PID settings now {:?}", new.controller.pid);
            }
            self.settings = new;
            return;
        }
        match new.controller() {
            Ok(controller) => {
                log::warn!(
                    "new controller for the change of {}: the estimator and the PID start \
                     again from rest",
                    rebuilt.join(", ")
                );
                self.controller = controller;
                self.settings = new;
            }
            Err(e) => log::error!(
                "controller not rebuilt for the change of {}, the previous one stays: {e}",
                rebuilt.join(", ")
            ),
        }
    }

    /// A stamp at or before the last one answered.
    fn answered(&self, stamp: u64) -> Option<Action> {
        let (last, command) = self.last.as_ref()?;
        if stamp > *last {
            return None;
        }
        if stamp < *last {
            return Some(Action::Stale { stamp, last: *last });
        }
        Some(match command {
            Ok(force) => Action::Publish {
                stamp,
                force: *force,
                repeat: true,
            },
            Err(reason) => Action::Failed {
                stamp,
                reason: reason.clone(),
            },
        })
    }

    /// A coach accelerometer sample.
    pub fn on_acceleration(&mut self, stamp: u64, acceleration: f64) -> Action {
        if let Some(action) = self.answered(stamp) {
            return action;
        }
        let entry = self.pending.entry(stamp).or_default();
        let again = entry.acceleration.replace(acceleration).is_some();
        match self.step(stamp) {
            Action::Wait if again => Action::MissingState { stamp },
            action => action,
        }
    }

    /// A coach displacement of `/wagon/state`. A repeat of an answered stamp does nothing (the
    /// accelerometer's repeat brings the command again).
    pub fn on_displacement(&mut self, stamp: u64, displacement: f64) -> Action {
        match self.answered(stamp) {
            Some(Action::Stale { stamp, last }) => return Action::Stale { stamp, last },
            Some(_) => return Action::Wait,
            None => {}
        }
        self.pending.entry(stamp).or_default().displacement = Some(displacement);
        self.step(stamp)
    }

    /// Steps the controller if `stamp` has all it needs.
    fn step(&mut self, stamp: u64) -> Action {
        let Some(&Pending {
            acceleration: Some(acceleration),
            displacement,
        }) = self.pending.get(&stamp)
        else {
            return self.bounded();
        };
        if self.settings.controller.feedback == Feedback::Displacement && displacement.is_none() {
            return self.bounded();
        }
        let dt = match self.last {
            Some((previous, _)) => wagon_plant::seconds(stamp - previous),
            None => self.settings.first_dt,
        };
        self.pending = self.pending.split_off(&(stamp + 1));
        let command = match self.controller.update(acceleration, displacement, dt) {
            Ok(force) if force.is_finite() => Ok(force),
            Ok(force) => Err(format!("the force command is not finite ({force} N)")),
            Err(e) => Err(e.to_string()),
        };
        self.last = Some((stamp, command.clone()));
        match command {
            Ok(force) => Action::Publish {
                stamp,
                force,
                repeat: false,
            },
            Err(reason) => Action::Failed { stamp, reason },
        }
    }

    /// Keeps the waiting samples within [`MAX_PENDING`].
    fn bounded(&mut self) -> Action {
        while self.pending.len() > MAX_PENDING {
            self.pending.pop_first();
        }
        Action::Wait
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{declarations, Settings};
    use pid_controller::{PidConfig, SuspensionControllerConfig};
    use wagon_ros::node::resolve_params;
    use wagon_ros::RosArgs;

    fn settings(cmdline: &str) -> Result<Settings, String> {
        let args = RosArgs::parse(cmdline.split_whitespace()).map_err(|e| e.to_string())?;
        let (v, _) =
            resolve_params(&declarations(), &args, "/pid_controller").map_err(|e| e.to_string())?;
        Settings::from_params(|name| v.get(name).cloned())
    }

    fn paper() -> SuspensionControllerConfig {
        SuspensionControllerConfig {
            pid: PidConfig {
                gains: pid_controller::PAPER_GAINS,
                ..PidConfig::default()
            },
            ..SuspensionControllerConfig::default()
        }
    }

    const DT_NS: u64 = 1_000_000;

    fn acceleration(k: u64) -> f64 {
        (k as f64 * 0.05).sin() * 3.0 + 0.1
    }

    #[test]
    fn one_update_per_stamp_as_the_library_does() {
        let mut reference = SuspensionController::new(paper(), 60e3).unwrap();
        let mut stepper = Stepper::new(settings("p").unwrap()).unwrap();
        for k in 0..50 {
            let want = reference.update(acceleration(k), None, 0.001).unwrap();
            let a = stepper.on_acceleration(k * DT_NS, acceleration(k));
            let expect = Action::Publish {
                stamp: k * DT_NS,
                force: want,
                repeat: false,
            };
            assert_eq!(a, expect);
            // The plant repeats the step: the same answer, nothing advanced.
            let again = stepper.on_acceleration(k * DT_NS, acceleration(k));
            assert_eq!(
                again,
                Action::Publish {
                    stamp: k * DT_NS,
                    force: want,
                    repeat: true
                }
            );
            assert!(matches!(
                stepper.on_displacement(k * DT_NS, 0.0),
                Action::Wait
            ));
            if k > 0 {
                assert!(matches!(
                    stepper.on_acceleration((k - 1) * DT_NS, 9.0),
                    Action::Stale { .. }
                ));
            }
        }
    }

    #[test]
    fn displacement_feedback_waits_for_both_halves_in_any_order() {
        let s = settings("p --ros-args -p feedback:=displacement").unwrap();
        let mut reference = s.controller().unwrap();
        let mut stepper = Stepper::new(s).unwrap();
        for k in 0..20 {
            let x = 0.01 * k as f64;
            let want = reference.update(acceleration(k), Some(x), 0.001).unwrap();
            let stamp = k * DT_NS;
            let got = if k % 2 == 0 {
                assert_eq!(
                    stepper.on_acceleration(stamp, acceleration(k)),
                    Action::Wait
                );
                assert_eq!(
                    stepper.on_acceleration(stamp, acceleration(k)),
                    Action::MissingState { stamp }
                );
                stepper.on_displacement(stamp, x)
            } else {
                assert_eq!(stepper.on_displacement(stamp, x), Action::Wait);
                stepper.on_acceleration(stamp, acceleration(k))
            };
            assert_eq!(
                got,
                Action::Publish {
                    stamp,
                    force: want,
                    repeat: false
                }
            );
        }
        assert!(stepper.pending.is_empty());
    }

    #[test]
    fn pid_changes_keep_the_state_others_restart_it() {
        let mut reference = SuspensionController::new(paper(), 60e3).unwrap();
        let mut stepper = Stepper::new(settings("p").unwrap()).unwrap();
        let mut k = 0;
        let mut step = |stepper: &mut Stepper, reference: &mut SuspensionController| {
            let want = reference.update(acceleration(k), None, 0.001).unwrap();
            let got = stepper.on_acceleration(k * DT_NS, acceleration(k));
            k += 1;
            assert_eq!(
                got,
                Action::Publish {
                    stamp: (k - 1) * DT_NS,
                    force: want,
                    repeat: false
                }
            );
        };
        for _ in 0..10 {
            step(&mut stepper, &mut reference);
        }
        let new = settings("p --ros-args -p kp:=100.0 -p output_limit:=0.5").unwrap();
        stepper.apply(new);
        reference.set_pid(new.controller.pid).unwrap();
        for _ in 0..10 {
            step(&mut stepper, &mut reference);
        }
        let new =
            settings("p --ros-args -p kp:=100.0 -p output_limit:=0.5 -p setpoint:=0.01").unwrap();
        stepper.apply(new);
        reference = new.controller().unwrap();
        // dt of a new controller still follows the stamps.
        for _ in 0..10 {
            step(&mut stepper, &mut reference);
        }
    }

    #[test]
    fn an_older_stamp_is_ignored_and_leaves_the_controller_untouched() {
        let mut reference = SuspensionController::new(paper(), 60e3).unwrap();
        let mut stepper = Stepper::new(settings("p").unwrap()).unwrap();
        for k in 0..5 {
            let want = reference.update(acceleration(k), None, 0.001).unwrap();
            assert!(matches!(
                stepper.on_acceleration(k * DT_NS, acceleration(k)),
                Action::Publish { repeat: false, force, .. } if force == want
            ));
        }
        // Samples of steps 1 and 3 again, with other values: stale, no command.
        for k in [1, 3] {
            assert_eq!(
                stepper.on_acceleration(k * DT_NS, 99.0),
                Action::Stale {
                    stamp: k * DT_NS,
                    last: 4 * DT_NS
                }
            );
            assert_eq!(
                stepper.on_displacement(k * DT_NS, 1.0),
                Action::Stale {
                    stamp: k * DT_NS,
                    last: 4 * DT_NS
                }
            );
        }
        // Step 5 goes on as if they had never come, bit for bit.
        let want = reference.update(acceleration(5), None, 0.001).unwrap();
        assert_eq!(
            stepper.on_acceleration(5 * DT_NS, acceleration(5)),
            Action::Publish {
                stamp: 5 * DT_NS,
                force: want,
                repeat: false
            }
        );
    }

    #[test]
    fn a_repeat_gets_the_same_command_even_with_another_value() {
        let mut stepper = Stepper::new(settings("p").unwrap()).unwrap();
        let Action::Publish { force, .. } = stepper.on_acceleration(0, 2.0) else {
            panic!()
        };
        for a in [2.0, -50.0, 0.0] {
            assert_eq!(
                stepper.on_acceleration(0, a),
                Action::Publish {
                    stamp: 0,
                    force,
                    repeat: true
                }
            );
        }
        // And the next step is the controller's second update, not its fifth.
        let mut reference = SuspensionController::new(paper(), 60e3).unwrap();
        reference.update(2.0, None, 0.001).unwrap();
        let want = reference.update(1.0, None, 0.001).unwrap();
        assert_eq!(
            stepper.on_acceleration(DT_NS, 1.0),
            Action::Publish {
                stamp: DT_NS,
                force: want,
                repeat: false
            }
        );
    }

    #[test]
    fn dt_comes_from_the_stamps_and_the_first_from_control_period() {
        let s = settings("p --ros-args -p control_period:=0.002").unwrap();
        let mut reference = s.controller().unwrap();
        let mut stepper = Stepper::new(s).unwrap();
        // First sample: dt = control_period; then a step skipped: dt = 3 ms.
        for (stamp, dt) in [(7 * DT_NS, 0.002), (10 * DT_NS, 0.003), (11 * DT_NS, 0.001)] {
            let want = reference.update(0.5, None, dt).unwrap();
            assert_eq!(
                stepper.on_acceleration(stamp, 0.5),
                Action::Publish {
                    stamp,
                    force: want,
                    repeat: false
                }
            );
        }
    }

    #[test]
    fn samples_waiting_for_their_state_are_bounded() {
        let mut stepper =
            Stepper::new(settings("p --ros-args -p feedback:=displacement").unwrap()).unwrap();
        for k in 0..(MAX_PENDING as u64 + 100) {
            assert_eq!(stepper.on_acceleration(k * DT_NS, 0.1), Action::Wait);
        }
        assert_eq!(stepper.pending.len(), MAX_PENDING);
        // The oldest went first: the newest still steps when its state comes.
        let last = (MAX_PENDING as u64 + 99) * DT_NS;
        assert!(matches!(
            stepper.on_displacement(last, 0.0),
            Action::Publish { stamp, repeat: false, .. } if stamp == last
        ));
        assert!(stepper.pending.is_empty());
        assert_eq!(stepper.feedback(), Feedback::Displacement);
    }
}

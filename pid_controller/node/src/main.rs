//! The `pid_controller` node: the coach accelerometer in, the actuator force command out.
//!
//! One command per control step: for the `/coach/accelerometer` sample of stamp t_k (and, with
//! `feedback` = displacement, the `/wagon/state` of the same stamp, whichever comes first) it
//! calls [`pid_controller::SuspensionController::update`] once, with
//! dt = `wagon_plant::seconds(t_k − t_previous)` (the `control_period` parameter for the first
//! sample), and publishes `/actuator/force_command` stamped t_k. The plant repeats a step whose
//! answer it did not get: a sample of the stamp already answered gets the same command again
//! without touching the controller; an older stamp is ignored.
//!
//! Parameters: `kp`, `ki`, `kd` (the paper's gains by default), `output_limit` (symmetric, 0 = no
//! limit), `anti_windup` (none | clamping | back_calculation), `tracking_time`,
//! `derivative_filter_time`, `derivative_on` (error | measurement), `setpoint`,
//! `actuator_gain` (0 = 2·`secondary_damping`), `secondary_damping`, `feedback`
//! (accelerometer | displacement), `leak_cutoff_hz` (0 = none), `control_period`. Changes of
//! the PID settings apply at the next step with the controller's state kept; a change of the
//! others builds a new controller, whose estimator and PID start again from rest.

use std::collections::BTreeMap;
use std::error::Error;
use std::process::ExitCode;

use futures::StreamExt;
use pid_controller::{
    AntiWindup, DerivativeOn, Feedback, PidConfig, PidGains, SuspensionController,
    SuspensionControllerConfig,
};
use smol::future::FutureExt;
use wagon_msgs::faults::{Faults, Reason, Throttle};
use wagon_msgs::msg::{Imu, JointState, Time, WrenchStamped};
use wagon_msgs::{topics, wire};
use wagon_plant::{StepClock, WagonParameters};
use wagon_ros::ros2_client::{Publisher, Subscription};
use wagon_ros::{
    context_from_env, Allowed, ParamDecl, ParamServer, ParamValue, RosArgs, WagonNode,
};

/// Kp, Ki, Kd of the paper (Ziegler–Nichols on its equations).
const PAPER_GAINS: [f64; 3] = [269.4, 4397.47, 4.1263];
const ANTI_WINDUP: [&str; 3] = ["none", "clamping", "back_calculation"];
const DERIVATIVE_ON: [&str; 2] = ["error", "measurement"];
const FEEDBACK: [&str; 2] = ["accelerometer", "displacement"];
/// Samples waiting for their other half (feedback = displacement) at most.
const MAX_PENDING: usize = 256;

fn period(v: &ParamValue) -> Result<(), String> {
    let x = v.as_f64().unwrap_or(f64::NAN);
    StepClock::new(x, x).map(|_| ()).map_err(|_| {
        format!("must be a positive time in seconds that is a whole number of nanoseconds (e.g. 0.001), not {v}")
    })
}

/// The node's parameters.
fn declarations() -> Vec<ParamDecl> {
    let c1 = WagonParameters::default().secondary_damping;
    let [kp, ki, kd] = PAPER_GAINS;
    vec![
        ParamDecl::new(
            "kp",
            kp,
            "proportional gain (per m of coach displacement error)",
        ),
        ParamDecl::new("ki", ki, "integral gain (per m·s)"),
        ParamDecl::new("kd", kd, "derivative gain (per m/s)"),
        ParamDecl::new(
            "output_limit",
            0.0,
            "PID output limited to ±output_limit (0: no limit)",
        )
        .allow(Allowed::non_negative()),
        ParamDecl::new(
            "anti_windup",
            "clamping",
            "while saturated: none | clamping | back_calculation",
        )
        .allow(Allowed::one_of(&ANTI_WINDUP)),
        ParamDecl::new(
            "tracking_time",
            0.01,
            "back_calculation: time constant of the integral tracking the limit (s, > 0)",
        )
        .allow(Allowed::positive()),
        ParamDecl::new(
            "derivative_filter_time",
            0.0,
            "time constant of the low-pass on the derivative (s, 0: none)",
        )
        .allow(Allowed::non_negative()),
        ParamDecl::new(
            "derivative_on",
            "error",
            "what the derivative differentiates: error | measurement",
        )
        .allow(Allowed::one_of(&DERIVATIVE_ON)),
        ParamDecl::new("setpoint", 0.0, "coach displacement held (m)"),
        ParamDecl::new(
            "actuator_gain",
            0.0,
            "force per unit of PID output (N; 0: 2·secondary_damping, the paper's actuator)",
        )
        .allow(Allowed::non_negative()),
        ParamDecl::new(
            "secondary_damping",
            c1,
            "secondary damping c1 of the wagon (N·s/m), for the default actuator gain",
        )
        .allow(Allowed::positive()),
        ParamDecl::new(
            "feedback",
            "accelerometer",
            "coach displacement from: accelerometer (integrated) | displacement (/wagon/state)",
        )
        .allow(Allowed::one_of(&FEEDBACK)),
        ParamDecl::new(
            "leak_cutoff_hz",
            0.0,
            "high-pass leak of the accelerometer integration (Hz, 0: none)",
        )
        .allow(Allowed::non_negative()),
        ParamDecl::new(
            "control_period",
            0.001,
            "time step of the first sample (s); later ones use the stamps",
        )
        .check(period)
        .constraint("a positive whole number of nanoseconds"),
    ]
}

/// Everything the parameters set.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Settings {
    controller: SuspensionControllerConfig,
    secondary_damping: f64,
    /// dt of the first sample, s.
    first_dt: f64,
}

impl Settings {
    /// The settings of the parameters `get` looks up by name.
    fn from_params(get: impl Fn(&str) -> Option<ParamValue>) -> Result<Settings, String> {
        let missing = |name: &str, ty: &str| format!("parameter '{name}' is not a set {ty}");
        let f = |name: &str| {
            get(name)
                .and_then(|v| v.as_f64())
                .ok_or_else(|| missing(name, "double"))
        };
        let s = |name: &str| {
            get(name)
                .and_then(|v| v.as_str().map(str::to_string))
                .ok_or_else(|| missing(name, "string"))
        };
        let limit = f("output_limit")?;
        let (output_min, output_max) = if limit == 0.0 {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (-limit, limit)
        };
        let anti_windup = match s("anti_windup")?.as_str() {
            "none" => AntiWindup::None,
            "clamping" => AntiWindup::Clamping,
            "back_calculation" => AntiWindup::BackCalculation {
                tracking_time: f("tracking_time")?,
            },
            other => return Err(format!("parameter 'anti_windup': unknown value {other}")),
        };
        let derivative_on = match s("derivative_on")?.as_str() {
            "error" => DerivativeOn::Error,
            "measurement" => DerivativeOn::Measurement,
            other => return Err(format!("parameter 'derivative_on': unknown value {other}")),
        };
        let feedback = Feedback::from_name(&s("feedback")?)
            .ok_or_else(|| "parameter 'feedback': unknown value".to_string())?;
        let zero_is_none = |x: f64| (x != 0.0).then_some(x);
        let period = f("control_period")?;
        let first_dt = StepClock::new(period, period)
            .map_err(|e| format!("parameter 'control_period': {e}"))?
            .period();
        Ok(Settings {
            controller: SuspensionControllerConfig {
                pid: PidConfig {
                    gains: PidGains::new(f("kp")?, f("ki")?, f("kd")?),
                    output_min,
                    output_max,
                    anti_windup,
                    derivative_filter_time: f("derivative_filter_time")?,
                    derivative_on,
                },
                setpoint: f("setpoint")?,
                actuator_gain: zero_is_none(f("actuator_gain")?),
                feedback,
                leak_cutoff_hz: zero_is_none(f("leak_cutoff_hz")?),
            },
            secondary_damping: f("secondary_damping")?,
            first_dt,
        })
    }

    fn controller(&self) -> Result<SuspensionController, String> {
        SuspensionController::new(self.controller, self.secondary_damping)
            .map_err(|e| e.to_string())
    }

    /// Names of the settings other than the PID's that differ from `other`'s.
    fn non_pid_changes(&self, other: &Settings) -> Vec<&'static str> {
        let (a, b) = (&self.controller, &other.controller);
        [
            ("setpoint", a.setpoint != b.setpoint),
            ("actuator_gain", a.actuator_gain != b.actuator_gain),
            (
                "secondary_damping",
                self.secondary_damping != other.secondary_damping,
            ),
            ("feedback", a.feedback != b.feedback),
            ("leak_cutoff_hz", a.leak_cutoff_hz != b.leak_cutoff_hz),
        ]
        .into_iter()
        .filter_map(|(name, changed)| changed.then_some(name))
        .collect()
    }
}

/// What arrived for one stamp.
#[derive(Debug, Default, Clone, Copy)]
struct Pending {
    acceleration: Option<f64>,
    displacement: Option<f64>,
}

/// What to do after a message.
#[derive(Debug, Clone, PartialEq)]
enum Action {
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
struct Stepper {
    settings: Settings,
    controller: SuspensionController,
    pending: BTreeMap<u64, Pending>,
    /// The last stamp answered, with its command (`Err`: the reason there is none).
    last: Option<(u64, Result<f64, String>)>,
}

impl Stepper {
    fn new(settings: Settings) -> Result<Stepper, String> {
        Ok(Stepper {
            controller: settings.controller()?,
            settings,
            pending: BTreeMap::new(),
            last: None,
        })
    }

    /// Applies new settings between steps: the PID's with the state kept, the others with a
    /// new controller. Settings that the controller refuses are reported and not applied.
    fn apply(&mut self, new: Settings) {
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
    fn on_acceleration(&mut self, stamp: u64, acceleration: f64) -> Action {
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
    fn on_displacement(&mut self, stamp: u64, displacement: f64) -> Action {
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

enum Input {
    Acceleration(Imu),
    State(JointState),
    ReceiveError(&'static str, String),
}

/// Answers the coach accelerometer (and `/wagon/state`) with force commands.
async fn control(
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
                            if stepper.settings.controller.feedback != Feedback::Displacement =>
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

fn run() -> Result<(), Box<dyn Error>> {
    let args = RosArgs::from_env()?;
    let shutdown = wagon_ros::shutdown::on_signal()?;
    let decls = declarations();
    wagon_ros::node::check_start(&args, topics::node_names::PID_CONTROLLER, &decls)?;
    let context = context_from_env()?;
    let mut node = WagonNode::new(&context, &args, topics::node_names::PID_CONTROLLER, &decls)?;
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
    let faults = Faults::new(node.fully_qualified_name());
    let diagnostics = std::sync::Arc::new(node.publisher(&topics::DIAGNOSTICS)?);
    log::info!(
        "{}: {:?}, actuator gain {} N per unit; waiting for {}",
        node.fully_qualified_name(),
        settings.controller,
        stepper.controller.actuator_gain(),
        topics::COACH_ACCELEROMETER.name
    );

    let executor = smol::Executor::new();
    executor.spawn(node.serve_parameters()?).detach();
    executor
        .spawn(wagon_ros::diagnostics::publish_every(&faults, diagnostics))
        .detach();
    let controlling = control(
        accelerometer,
        state,
        command,
        node.params().clone(),
        stepper,
        faults,
    );
    smol::block_on(executor.run(controlling.or(shutdown)));
    log::info!("{}: shutting down", node.fully_qualified_name());
    if let Some(kib) = wagon_ros::shutdown::peak_rss_kib() {
        log::info!("peak resident memory {:.1} MB", kib as f64 / 1024.0);
    }
    Ok(())
}

/// Default `RUST_LOG`.
const LOG_FILTER: &str = "info,rustdds=warn";

fn main() -> ExitCode {
    // RustDDS logs every discovery event at info level: only its warnings by default.
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(LOG_FILTER)).init();
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pid_controller: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wagon_ros::node::resolve_params;

    fn settings(cmdline: &str) -> Result<Settings, String> {
        let args = RosArgs::parse(cmdline.split_whitespace()).map_err(|e| e.to_string())?;
        let (v, _) =
            resolve_params(&declarations(), &args, "/pid_controller").map_err(|e| e.to_string())?;
        Settings::from_params(|name| v.get(name).cloned())
    }

    fn paper() -> SuspensionControllerConfig {
        SuspensionControllerConfig {
            pid: PidConfig {
                gains: PidGains::new(269.4, 4397.47, 4.1263),
                ..PidConfig::default()
            },
            ..SuspensionControllerConfig::default()
        }
    }

    #[test]
    fn defaults_are_the_papers_controller() {
        let s = settings("p").unwrap();
        assert_eq!(s.controller, paper());
        assert_eq!(s.secondary_damping, 60e3);
        assert_eq!(s.first_dt, StepClock::new(1e-3, 1e-4).unwrap().period());
        assert_eq!(s.controller().unwrap().actuator_gain(), 120e3);
    }

    #[test]
    fn body_names_agree_with_the_wire() {
        assert_eq!(wagon_plant::BODY_NAMES, topics::BODY_NAMES);
    }

    #[test]
    fn parameters_map_onto_the_library() {
        let s = settings(
            "p --ros-args -p output_limit:=2.5 -p anti_windup:=back_calculation \
             -p tracking_time:=0.2 -p derivative_on:=measurement -p actuator_gain:=1000.0 \
             -p leak_cutoff_hz:=0.1 -p feedback:=displacement -p derivative_filter_time:=0.01",
        )
        .unwrap();
        let c = s.controller;
        assert_eq!((c.pid.output_min, c.pid.output_max), (-2.5, 2.5));
        assert_eq!(
            c.pid.anti_windup,
            AntiWindup::BackCalculation { tracking_time: 0.2 }
        );
        assert_eq!(c.pid.derivative_on, DerivativeOn::Measurement);
        assert_eq!(c.pid.derivative_filter_time, 0.01);
        assert_eq!(c.actuator_gain, Some(1000.0));
        assert_eq!(c.leak_cutoff_hz, Some(0.1));
        assert_eq!(c.feedback, Feedback::Displacement);
    }

    #[test]
    fn bad_values_are_refused_naming_the_parameter() {
        for (cmd, needle) in [
            ("-p kp:=-abc", "'kp'"),
            ("-p ki:=.nan", "'ki'"),
            ("-p kd:=4", "4.0"),
            ("-p output_limit:=-1.0", ">= 0"),
            ("-p anti_windup:=magic", "none, clamping, back_calculation"),
            ("-p tracking_time:=0.0", "> 0"),
            ("-p derivative_on:=x", "error, measurement"),
            ("-p feedback:=gps", "accelerometer, displacement"),
            ("-p control_period:=1.5e-10", "nanoseconds"),
            ("-p secondary_damping:=0.0", "'secondary_damping'"),
        ] {
            let e = settings(&format!("p --ros-args {cmd}")).unwrap_err();
            assert!(e.contains(needle), "{cmd}: {e}");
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
}

//! The `pid_controller` node's parameters, declared in one place, and the [`Settings`] they
//! make.

use pid_controller::{
    AntiWindup, DerivativeOn, Feedback, PidConfig, PidGains, SuspensionController,
    SuspensionControllerConfig,
};
use wagon_plant::{StepClock, WagonParameters};
use wagon_ros::{Allowed, ParamDecl, ParamValue};

pub use pid_controller::PAPER_GAINS;
pub const ANTI_WINDUP: [&str; 3] = ["none", "clamping", "back_calculation"];
pub const DERIVATIVE_ON: [&str; 2] = ["error", "measurement"];
pub const FEEDBACK: [&str; 2] = ["accelerometer", "displacement"];

fn period(v: &ParamValue) -> Result<(), String> {
    let x = v.as_f64().unwrap_or(f64::NAN);
    StepClock::new(x, x).map(|_| ()).map_err(|_| {
        format!("must be a positive time in seconds that is a whole number of nanoseconds (e.g. 0.001), not {v}")
    })
}

/// The node's parameters.
pub fn declarations() -> Vec<ParamDecl> {
    let c1 = WagonParameters::default().secondary_damping;
    let PidGains { kp, ki, kd } = PAPER_GAINS;
    vec![
        ParamDecl::new(
            "kp",
            kp,
            "proportional gain, per m of coach displacement error (the paper's)",
        )
        .unit("1/m"),
        ParamDecl::new("ki", ki, "integral gain, per m·s (the paper's)").unit("1/(m·s)"),
        ParamDecl::new("kd", kd, "derivative gain, per m/s (the paper's)").unit("s/m"),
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
            "back_calculation: time constant of the integral tracking the limit",
        )
        .unit("s")
        .allow(Allowed::positive()),
        ParamDecl::new(
            "derivative_filter_time",
            0.0,
            "time constant of the low-pass on the derivative (0: none)",
        )
        .unit("s")
        .allow(Allowed::non_negative()),
        ParamDecl::new(
            "derivative_on",
            "error",
            "what the derivative differentiates: error | measurement",
        )
        .allow(Allowed::one_of(&DERIVATIVE_ON)),
        ParamDecl::new("setpoint", 0.0, "coach displacement held").unit("m"),
        ParamDecl::new(
            "actuator_gain",
            0.0,
            "force per unit of PID output (0: 2·secondary_damping, the paper's actuator)",
        )
        .unit("N")
        .allow(Allowed::non_negative()),
        ParamDecl::new(
            "secondary_damping",
            c1,
            "c1, the wagon's secondary damping, for the default actuator gain",
        )
        .unit("N·s/m")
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
            "high-pass leak of the accelerometer integration (0: none)",
        )
        .unit("Hz")
        .allow(Allowed::non_negative()),
        ParamDecl::new(
            "control_period",
            0.001,
            "time step of the first sample; later ones use the stamps",
        )
        .unit("s")
        .check(period)
        .constraint("a positive whole number of nanoseconds"),
    ]
}

/// Everything the parameters set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    pub controller: SuspensionControllerConfig,
    pub secondary_damping: f64,
    /// dt of the first sample, s.
    pub first_dt: f64,
}

impl Settings {
    /// The settings of the parameters `get` looks up by name.
    pub fn from_params(get: impl Fn(&str) -> Option<ParamValue>) -> Result<Settings, String> {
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

    /// The controller of these settings, from rest.
    pub fn controller(&self) -> Result<SuspensionController, String> {
        SuspensionController::new(self.controller, self.secondary_damping)
            .map_err(|e| e.to_string())
    }

    /// Names of the settings other than the PID's that differ from `other`'s.
    pub fn non_pid_changes(&self, other: &Settings) -> Vec<&'static str> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use wagon_msgs::topics;
    use wagon_ros::node::resolve_params;
    use wagon_ros::RosArgs;

    #[test]
    fn the_docs_table_is_the_declarations() {
        let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/DESIGN.md");
        wagon_ros::params::check_docs_table(
            &docs,
            topics::node_names::PID_CONTROLLER,
            &declarations(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
    }

    fn settings(cmdline: &str) -> Result<Settings, String> {
        let args = RosArgs::parse(cmdline.split_whitespace()).map_err(|e| e.to_string())?;
        let (v, _) =
            resolve_params(&declarations(), &args, "/pid_controller").map_err(|e| e.to_string())?;
        Settings::from_params(|name| v.get(name).cloned())
    }

    fn paper() -> SuspensionControllerConfig {
        SuspensionControllerConfig {
            pid: PidConfig {
                gains: PAPER_GAINS,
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
}

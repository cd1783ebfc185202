//! The standard ROS 2 message types the wagon nodes exchange, as serde structs.
//!
//! Field order is the order of the `.msg` files (CDR has no field names, so the order *is* the
//! wire format). Module paths mirror the ROS packages (`msg::sensor_msgs::Imu` is
//! `sensor_msgs/msg/Imu`); every type is also re-exported from this module.
//!
//! Each type implements [`RosMessage`], which gives its ROS type name and its `.msg` text, and
//! [`ros2msg_definition`] gives the complete definition (the type's text and its dependencies)
//! in the `ros2msg` layout rosbag2 writes into MCAP schemas.

use std::collections::BTreeSet;

use serde::{de::DeserializeOwned, Deserialize, Serialize};

pub use builtin_interfaces::Time;
pub use diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
pub use geometry_msgs::{Quaternion, Vector3, Wrench, WrenchStamped};
pub use rosgraph_msgs::Clock;
pub use sensor_msgs::{Imu, JointState};
pub use std_msgs::Header;

/// A ROS 2 message type: its name and its `.msg` definition.
pub trait RosMessage:
    Serialize + DeserializeOwned + Clone + Send + Sync + std::fmt::Debug + 'static
{
    /// Package, e.g. `"sensor_msgs"`.
    const PACKAGE: &'static str;
    /// Type name inside the package, e.g. `"Imu"`.
    const NAME: &'static str;
    /// Full type name as ROS 2 tools print it, e.g. `"sensor_msgs/msg/Imu"`.
    const TYPE_NAME: &'static str;
    /// The type's own `.msg` text, verbatim from the installed interface package.
    const MSG_TEXT: &'static str;

    /// The complete `ros2msg` definition with dependencies (what rosbag2 puts in an MCAP schema).
    fn full_definition() -> String {
        ros2msg_definition(Self::TYPE_NAME).expect("every RosMessage is in the definition table")
    }
}

macro_rules! ros_message {
    ($ty:ty, $pkg:literal, $name:literal) => {
        impl RosMessage for $ty {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
            const TYPE_NAME: &'static str = concat!($pkg, "/msg/", $name);
            const MSG_TEXT: &'static str =
                include_str!(concat!("../msg/", $pkg, "/msg/", $name, ".msg"));
        }
    };
}

/// `builtin_interfaces`
pub mod builtin_interfaces {
    use super::*;

    const NANOS_PER_SEC: u64 = 1_000_000_000;

    /// `builtin_interfaces/msg/Time`: seconds and nanoseconds (`0 <= nanosec < 1e9`).
    ///
    /// Simulation stamps are integer nanoseconds: step `k` of a run with step `step_ns` is
    /// [`Time::from_step(k, step_ns)`](Time::from_step), so every node computes the same stamp.
    #[derive(
        Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
    )]
    pub struct Time {
        pub sec: i32,
        pub nanosec: u32,
    }

    impl Time {
        pub const ZERO: Time = Time { sec: 0, nanosec: 0 };

        /// From non-negative nanoseconds. Seconds saturate at `i32::MAX` (year 2038 of the wire
        /// format; 68 years of sim time).
        pub const fn from_nanos(nanos: u64) -> Time {
            let sec = nanos / NANOS_PER_SEC;
            if sec > i32::MAX as u64 {
                return Time {
                    sec: i32::MAX,
                    nanosec: (NANOS_PER_SEC - 1) as u32,
                };
            }
            Time {
                sec: sec as i32,
                nanosec: (nanos % NANOS_PER_SEC) as u32,
            }
        }

        /// From signed nanoseconds (negative times have a negative `sec` and a positive
        /// `nanosec`, as in rclcpp). Saturates at the `i32` seconds range.
        pub const fn from_nanos_i64(nanos: i64) -> Time {
            let sec = nanos.div_euclid(NANOS_PER_SEC as i64);
            let nanosec = nanos.rem_euclid(NANOS_PER_SEC as i64) as u32;
            if sec > i32::MAX as i64 {
                Time {
                    sec: i32::MAX,
                    nanosec: (NANOS_PER_SEC - 1) as u32,
                }
            } else if sec < i32::MIN as i64 {
                Time {
                    sec: i32::MIN,
                    nanosec: 0,
                }
            } else {
                Time {
                    sec: sec as i32,
                    nanosec,
                }
            }
        }

        /// The stamp of simulation step `k`: exactly `k * step_ns` nanoseconds.
        pub const fn from_step(k: u64, step_ns: u64) -> Time {
            Time::from_nanos(k.saturating_mul(step_ns))
        }

        /// Total nanoseconds (exact).
        pub const fn to_nanos(&self) -> i64 {
            self.sec as i64 * NANOS_PER_SEC as i64 + self.nanosec as i64
        }

        /// Seconds as `f64` (rounded to the nearest nanosecond). Non-finite input gives an error.
        pub fn from_secs_f64(secs: f64) -> Result<Time, String> {
            if !secs.is_finite() {
                return Err(format!("time {secs} s is not finite"));
            }
            let nanos = (secs * 1e9).round();
            if nanos > i64::MAX as f64 || nanos < i64::MIN as f64 {
                return Err(format!("time {secs} s is out of range"));
            }
            Ok(Time::from_nanos_i64(nanos as i64))
        }

        /// Seconds as `f64`.
        pub fn to_secs_f64(&self) -> f64 {
            self.sec as f64 + self.nanosec as f64 * 1e-9
        }
    }

    impl std::fmt::Display for Time {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            let n = self.to_nanos();
            let sign = if n < 0 { "-" } else { "" };
            let a = n.unsigned_abs();
            write!(f, "{sign}{}.{:09} s", a / NANOS_PER_SEC, a % NANOS_PER_SEC)
        }
    }

    ros_message!(Time, "builtin_interfaces", "Time");
}

/// `rosgraph_msgs`
pub mod rosgraph_msgs {
    use super::*;

    /// `rosgraph_msgs/msg/Clock`: the simulation time on `/clock`.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
    pub struct Clock {
        pub clock: Time,
    }

    ros_message!(Clock, "rosgraph_msgs", "Clock");
}

/// `std_msgs`
pub mod std_msgs {
    use super::*;

    /// `std_msgs/msg/Header`.
    #[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
    pub struct Header {
        pub stamp: Time,
        pub frame_id: String,
    }

    impl Header {
        pub fn new(stamp: Time, frame_id: impl Into<String>) -> Header {
            Header {
                stamp,
                frame_id: frame_id.into(),
            }
        }
    }

    ros_message!(Header, "std_msgs", "Header");
}

/// `geometry_msgs`
pub mod geometry_msgs {
    use super::*;

    /// `geometry_msgs/msg/Vector3`.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Vector3 {
        pub x: f64,
        pub y: f64,
        pub z: f64,
    }

    /// `geometry_msgs/msg/Quaternion`. The `.msg` default is the identity (`w = 1`), and so is
    /// [`Default`].
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct Quaternion {
        pub x: f64,
        pub y: f64,
        pub z: f64,
        pub w: f64,
    }

    impl Default for Quaternion {
        fn default() -> Self {
            Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }
        }
    }

    /// `geometry_msgs/msg/Wrench`.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Wrench {
        pub force: Vector3,
        pub torque: Vector3,
    }

    /// `geometry_msgs/msg/WrenchStamped`.
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct WrenchStamped {
        pub header: Header,
        pub wrench: Wrench,
    }

    impl WrenchStamped {
        /// A purely vertical force `force.z` (N), everything else zero.
        pub fn force_z(header: Header, fz: f64) -> WrenchStamped {
            WrenchStamped {
                header,
                wrench: Wrench {
                    force: Vector3 {
                        z: fz,
                        ..Vector3::default()
                    },
                    torque: Vector3::default(),
                },
            }
        }
    }

    ros_message!(Vector3, "geometry_msgs", "Vector3");
    ros_message!(Quaternion, "geometry_msgs", "Quaternion");
    ros_message!(Wrench, "geometry_msgs", "Wrench");
    ros_message!(WrenchStamped, "geometry_msgs", "WrenchStamped");
}

/// `sensor_msgs`
pub mod sensor_msgs {
    use super::*;

    /// `sensor_msgs/msg/JointState`. Arrays are parallel to `name` (or empty).
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct JointState {
        pub header: Header,
        pub name: Vec<String>,
        pub position: Vec<f64>,
        pub velocity: Vec<f64>,
        pub effort: Vec<f64>,
    }

    impl JointState {
        /// Looks up a joint by name: `(position, velocity, effort)`, each `None` when its array
        /// is shorter than the name list (e.g. empty).
        pub fn get(&self, joint: &str) -> Option<(Option<f64>, Option<f64>, Option<f64>)> {
            let i = self.name.iter().position(|n| n == joint)?;
            Some((
                self.position.get(i).copied(),
                self.velocity.get(i).copied(),
                self.effort.get(i).copied(),
            ))
        }
    }

    /// `sensor_msgs/msg/Imu`.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    pub struct Imu {
        pub header: Header,
        pub orientation: Quaternion,
        pub orientation_covariance: [f64; 9],
        pub angular_velocity: Vector3,
        pub angular_velocity_covariance: [f64; 9],
        pub linear_acceleration: Vector3,
        pub linear_acceleration_covariance: [f64; 9],
    }

    impl Default for Imu {
        fn default() -> Self {
            Imu {
                header: Header::default(),
                orientation: Quaternion::default(),
                orientation_covariance: [0.0; 9],
                angular_velocity: Vector3::default(),
                angular_velocity_covariance: [0.0; 9],
                linear_acceleration: Vector3::default(),
                linear_acceleration_covariance: [0.0; 9],
            }
        }
    }

    impl Imu {
        /// A vertical accelerometer: `linear_acceleration.z = az` (m/s²). Orientation and angular
        /// velocity are not measured, so element 0 of their covariances is −1, as `Imu.msg`
        /// asks; the acceleration covariance is all zeros ("unknown").
        pub fn vertical_accelerometer(header: Header, az: f64) -> Imu {
            let mut unknown = [0.0; 9];
            unknown[0] = -1.0;
            Imu {
                header,
                orientation_covariance: unknown,
                angular_velocity_covariance: unknown,
                linear_acceleration: Vector3 {
                    z: az,
                    ..Vector3::default()
                },
                ..Imu::default()
            }
        }
    }

    ros_message!(JointState, "sensor_msgs", "JointState");
    ros_message!(Imu, "sensor_msgs", "Imu");
}

/// `diagnostic_msgs`
pub mod diagnostic_msgs {
    use super::*;

    /// `diagnostic_msgs/msg/KeyValue`.
    #[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
    pub struct KeyValue {
        pub key: String,
        pub value: String,
    }

    impl KeyValue {
        pub fn new(key: impl Into<String>, value: impl Into<String>) -> KeyValue {
            KeyValue {
                key: key.into(),
                value: value.into(),
            }
        }
    }

    /// `diagnostic_msgs/msg/DiagnosticStatus`.
    #[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
    pub struct DiagnosticStatus {
        /// One of [`Self::OK`], [`Self::WARN`], [`Self::ERROR`], [`Self::STALE`].
        pub level: u8,
        pub name: String,
        pub message: String,
        pub hardware_id: String,
        pub values: Vec<KeyValue>,
    }

    impl DiagnosticStatus {
        pub const OK: u8 = 0;
        pub const WARN: u8 = 1;
        pub const ERROR: u8 = 2;
        pub const STALE: u8 = 3;
    }

    /// `diagnostic_msgs/msg/DiagnosticArray`.
    #[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
    pub struct DiagnosticArray {
        pub header: Header,
        pub status: Vec<DiagnosticStatus>,
    }

    ros_message!(KeyValue, "diagnostic_msgs", "KeyValue");
    ros_message!(DiagnosticStatus, "diagnostic_msgs", "DiagnosticStatus");
    ros_message!(DiagnosticArray, "diagnostic_msgs", "DiagnosticArray");
}

// ---------------------------------------------------------------------------------------------
// Complete message definitions (`ros2msg`), as rosbag2 writes them into MCAP schemas.
// ---------------------------------------------------------------------------------------------

/// `(package/Name, .msg text)` for every message type this crate knows, dependencies included.
const MSG_TEXTS: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", Time::MSG_TEXT),
    ("rosgraph_msgs/Clock", Clock::MSG_TEXT),
    ("std_msgs/Header", Header::MSG_TEXT),
    ("geometry_msgs/Vector3", Vector3::MSG_TEXT),
    ("geometry_msgs/Quaternion", Quaternion::MSG_TEXT),
    ("geometry_msgs/Wrench", Wrench::MSG_TEXT),
    ("geometry_msgs/WrenchStamped", WrenchStamped::MSG_TEXT),
    ("sensor_msgs/JointState", JointState::MSG_TEXT),
    ("sensor_msgs/Imu", Imu::MSG_TEXT),
    ("diagnostic_msgs/KeyValue", KeyValue::MSG_TEXT),
    (
        "diagnostic_msgs/DiagnosticStatus",
        DiagnosticStatus::MSG_TEXT,
    ),
    ("diagnostic_msgs/DiagnosticArray", DiagnosticArray::MSG_TEXT),
];

/// The separator line rosbag2 puts before each dependency: exactly 80 `=`.
pub const ROS2MSG_SEPARATOR: &str =
    "================================================================================";

const PRIMITIVE_TYPES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string",
];

/// `"pkg/msg/Name"` or `"pkg/Name"` → `("pkg", "Name")`.
fn split_type_name(type_name: &str) -> Option<(&str, &str)> {
    let parts: Vec<&str> = type_name.split('/').collect();
    match parts.as_slice() {
        [pkg, name] => Some((pkg, name)),
        [pkg, "msg", name] => Some((pkg, name)),
        _ => None,
    }
}

/// The `.msg` text of a known type (`"sensor_msgs/msg/Imu"` or `"sensor_msgs/Imu"`).
pub fn msg_text(type_name: &str) -> Option<&'static str> {
    let (pkg, name) = split_type_name(type_name)?;
    MSG_TEXTS
        .iter()
        .find(|(n, _)| n.split_once('/') == Some((pkg, name)))
        .map(|(_, text)| *text)
}

/// The field types a `.msg` text depends on, as rosbag2 finds them: the first word of each line
/// (array suffix removed) that is not a primitive, qualified with `package` when it has no
/// package, sorted.
fn msg_dependencies(text: &str, package: &str) -> BTreeSet<String> {
    // rosbag2 matches (?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+ over the whole text.
    let mut deps = BTreeSet::new();
    for line in text.lines() {
        let rest = line.trim_start();
        let end = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '/'))
            .unwrap_or(rest.len());
        let (ty, mut after) = rest.split_at(end);
        if ty.is_empty() {
            continue;
        }
        if let Some(bracketed) = after.strip_prefix('[') {
            match bracketed.find(']') {
                Some(close) => after = &bracketed[close + 1..],
                None => continue,
            }
        }
        if !after.starts_with(|c: char| c.is_whitespace()) {
            continue;
        }
        if PRIMITIVE_TYPES.contains(&ty) {
            continue;
        }
        if ty.contains('/') {
            deps.insert(ty.to_string());
        } else {
            deps.insert(format!("{package}/{ty}"));
        }
    }
    deps
}

/// The complete `ros2msg` definition of a type, exactly as rosbag2 (kilted) writes it into an
/// MCAP schema: the type's own `.msg` text, then for each dependency (depth first, each once,
/// in sorted order at each level) a newline, a line of 80 `=`, a line `MSG: pkg/Name` and the
/// dependency's text. `None` for a type this crate does not know.
pub fn ros2msg_definition(type_name: &str) -> Option<String> {
    fn append(type_name: &str, seen: &mut BTreeSet<String>, depth: u32) -> Result<String, String> {
        if depth == 0 {
            return Err(format!("definition of {type_name} nests too deep"));
        }
        let (pkg, _) = split_type_name(type_name).ok_or_else(|| type_name.to_string())?;
        let text = msg_text(type_name).ok_or_else(|| type_name.to_string())?;
        let mut out = text.to_string();
        for dep in msg_dependencies(text, pkg) {
            if seen.insert(dep.clone()) {
                out.push('\n');
                out.push_str(ROS2MSG_SEPARATOR);
                out.push_str("\nMSG: ");
                out.push_str(&dep);
                out.push('\n');
                out.push_str(&append(&dep, seen, depth - 1)?);
            }
        }
        Ok(out)
    }
    append(type_name, &mut BTreeSet::new(), 50).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_from_nanos_is_exact() {
        let step_ns = 1_000_000; // 1 ms
        let t = Time::from_step(12_345, step_ns);
        assert_eq!(
            t,
            Time {
                sec: 12,
                nanosec: 345_000_000
            }
        );
        assert_eq!(t.to_nanos(), 12_345_000_000);
        assert_eq!(Time::from_nanos(999_999_999).sec, 0);
        assert_eq!(Time::from_nanos(1_000_000_000).sec, 1);
        assert_eq!(Time::from_nanos(u64::MAX).sec, i32::MAX);
        // Negative times: sec floors, nanosec stays positive.
        let n = Time::from_nanos_i64(-1);
        assert_eq!(
            n,
            Time {
                sec: -1,
                nanosec: 999_999_999
            }
        );
        assert_eq!(n.to_nanos(), -1);
    }

    #[test]
    fn time_seconds_round_trip() {
        let t = Time::from_secs_f64(1.5).unwrap();
        assert_eq!(
            t,
            Time {
                sec: 1,
                nanosec: 500_000_000
            }
        );
        assert_eq!(t.to_secs_f64(), 1.5);
        // 0.1 s is not exact in binary, but rounds to the right nanosecond.
        assert_eq!(Time::from_secs_f64(0.1).unwrap().nanosec, 100_000_000);
        assert!(Time::from_secs_f64(f64::NAN).is_err());
        assert_eq!(Time::from_nanos(1_000_000_001).to_string(), "1.000000001 s");
        assert_eq!(
            Time::from_nanos_i64(-1_500_000_000).to_string(),
            "-1.500000000 s"
        );
    }

    #[test]
    fn type_names() {
        assert_eq!(Clock::TYPE_NAME, "rosgraph_msgs/msg/Clock");
        assert_eq!(JointState::TYPE_NAME, "sensor_msgs/msg/JointState");
        assert_eq!(Imu::TYPE_NAME, "sensor_msgs/msg/Imu");
        assert_eq!(WrenchStamped::TYPE_NAME, "geometry_msgs/msg/WrenchStamped");
        assert_eq!(
            DiagnosticArray::TYPE_NAME,
            "diagnostic_msgs/msg/DiagnosticArray"
        );
    }

    #[test]
    fn dependencies_are_found_like_rosbag2() {
        let deps = msg_dependencies(WrenchStamped::MSG_TEXT, "geometry_msgs");
        assert_eq!(
            deps.into_iter().collect::<Vec<_>>(),
            ["geometry_msgs/Wrench", "std_msgs/Header"]
        );
        let deps = msg_dependencies(DiagnosticStatus::MSG_TEXT, "diagnostic_msgs");
        assert_eq!(
            deps.into_iter().collect::<Vec<_>>(),
            ["diagnostic_msgs/KeyValue"]
        );
        assert!(msg_dependencies(Time::MSG_TEXT, "builtin_interfaces").is_empty());
    }

    #[test]
    fn wrench_stamped_full_definition() {
        let sep = "=".repeat(80);
        let expected = format!(
            "{ws}\n{sep}\nMSG: geometry_msgs/Wrench\n{w}\n{sep}\nMSG: geometry_msgs/Vector3\n{v}\n{sep}\nMSG: std_msgs/Header\n{h}\n{sep}\nMSG: builtin_interfaces/Time\n{t}",
            ws = WrenchStamped::MSG_TEXT,
            w = Wrench::MSG_TEXT,
            v = Vector3::MSG_TEXT,
            h = Header::MSG_TEXT,
            t = Time::MSG_TEXT,
        );
        assert_eq!(WrenchStamped::full_definition(), expected);
        assert_eq!(ROS2MSG_SEPARATOR, sep);
        assert!(WrenchStamped::MSG_TEXT.starts_with("# A wrench with reference"));
    }

    #[test]
    fn every_type_has_a_full_definition() {
        for (name, _) in MSG_TEXTS {
            let def = ros2msg_definition(name).unwrap();
            // Each dependency appears once.
            let msgs: Vec<&str> = def.lines().filter(|l| l.starts_with("MSG: ")).collect();
            let unique: BTreeSet<&&str> = msgs.iter().collect();
            assert_eq!(msgs.len(), unique.len(), "{name}");
        }
        let imu = Imu::full_definition();
        let order: Vec<&str> = imu.lines().filter(|l| l.starts_with("MSG: ")).collect();
        assert_eq!(
            order,
            [
                "MSG: geometry_msgs/Quaternion",
                "MSG: geometry_msgs/Vector3",
                "MSG: std_msgs/Header",
                "MSG: builtin_interfaces/Time"
            ]
        );
        assert_eq!(
            ros2msg_definition("diagnostic_msgs/msg/DiagnosticArray").unwrap(),
            DiagnosticArray::full_definition()
        );
        assert!(ros2msg_definition("std_msgs/msg/String").is_none());
    }

    /// The embedded `.msg` texts are byte-for-byte those of the installed kilted interface
    /// packages, when the test venv (`requirements-test.txt`) is there to compare with.
    #[test]
    fn msg_texts_match_installed_interfaces() {
        let share = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/share");
        if !share.is_dir() {
            eprintln!("skipped: no {} (make the test venv)", share.display());
            return;
        }
        for (name, text) in MSG_TEXTS {
            let (pkg, ty) = name.split_once('/').unwrap();
            let path = share.join(pkg).join("msg").join(format!("{ty}.msg"));
            let installed = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(&installed, text, "{}", path.display());
        }
    }

    #[test]
    fn constructors() {
        let imu = Imu::vertical_accelerometer(Header::new(Time::from_nanos(5), "coach"), -9.5);
        assert_eq!(imu.linear_acceleration.z, -9.5);
        assert_eq!(imu.orientation_covariance[0], -1.0);
        assert_eq!(imu.orientation.w, 1.0);
        let w = WrenchStamped::force_z(Header::default(), 1234.5);
        assert_eq!(w.wrench.force.z, 1234.5);
        let js = JointState {
            name: vec!["coach".into(), "bogie".into()],
            position: vec![0.1, 0.2],
            ..JointState::default()
        };
        assert_eq!(js.get("bogie"), Some((Some(0.2), None, None)));
        assert_eq!(js.get("wheel_11"), None);
    }
}

//! Offered QoS profiles as rosbag2 stores them: the MCAP channel metadata `offered_qos_profiles`
//! and the `offered_qos_profiles` of each topic in `metadata.yaml`.
//!
//! rosbag2 (`rosbag2_storage/src/rosbag2_storage/qos.cpp`) writes a list of `rmw_qos_profile_t`
//! as YAML. Up to metadata version 8 the policies are integers (the `rmw_qos_*_policy_t` enum
//! values) and the whole list is one YAML *string*; from version 9 (Jazzy, Kilted) the policies
//! are names (`keep_last`, `reliable`, ...), the channel metadata is the YAML text of the list, and
//! `metadata.yaml` holds the list itself. Durations are `rmw_time_t` (`sec`, `nsec`); "infinite" is
//! `RMW_DURATION_INFINITE` = {9223372036, 854775807}, which is what rosbag2 records for a
//! publisher with no deadline/lifespan/lease. Both forms are read; the version 9 form is written.

use serde_yaml::Value;

/// `rmw_qos_history_policy_t`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum History {
    SystemDefault,
    KeepLast,
    KeepAll,
    Unknown,
}

/// `rmw_qos_reliability_policy_t`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reliability {
    SystemDefault,
    Reliable,
    BestEffort,
    Unknown,
    BestAvailable,
}

/// `rmw_qos_durability_policy_t`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    SystemDefault,
    TransientLocal,
    Volatile,
    Unknown,
    BestAvailable,
}

/// `rmw_qos_liveliness_policy_t` (value 2, the deprecated `MANUAL_BY_NODE`, reads as `Unknown`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Liveliness {
    SystemDefault,
    Automatic,
    ManualByTopic,
    Unknown,
    BestAvailable,
}

/// `rmw_time_t`: seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QosTime {
    pub sec: u64,
    pub nsec: u64,
}

impl QosTime {
    /// `RMW_DURATION_INFINITE` (`INT64_MAX` ns) as rmw writes it.
    pub const INFINITE: QosTime = QosTime {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };
    /// `RMW_DURATION_UNSPECIFIED`.
    pub const UNSPECIFIED: QosTime = QosTime { sec: 0, nsec: 0 };

    /// A duration as rosbag2 records it; `None` (no deadline, lifespan or lease) is [`QosTime::INFINITE`].
    pub fn from_duration(d: Option<std::time::Duration>) -> QosTime {
        match d {
            None => QosTime::INFINITE,
            Some(d) => QosTime {
                sec: d.as_secs(),
                nsec: u64::from(d.subsec_nanos()),
            },
        }
    }
}

/// One offered QoS profile (`rmw_qos_profile_t`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    pub history: History,
    pub depth: u64,
    pub reliability: Reliability,
    pub durability: Durability,
    pub deadline: QosTime,
    pub lifespan: QosTime,
    pub liveliness: Liveliness,
    pub liveliness_lease_duration: QosTime,
    pub avoid_ros_namespace_conventions: bool,
}

impl Qos {
    /// Keep last `depth`, reliable, volatile, automatic liveliness, infinite deadline, lifespan and
    /// lease: the QoS of every wagon topic (`wagon_ros::qos::reliable_qos`).
    pub fn reliable_volatile(depth: u64) -> Qos {
        Qos {
            history: History::KeepLast,
            depth,
            reliability: Reliability::Reliable,
            durability: Durability::Volatile,
            deadline: QosTime::INFINITE,
            lifespan: QosTime::INFINITE,
            liveliness: Liveliness::Automatic,
            liveliness_lease_duration: QosTime::INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }
}

impl History {
    fn name(self) -> &'static str {
        match self {
            History::SystemDefault => "system_default",
            History::KeepLast => "keep_last",
            History::KeepAll => "keep_all",
            History::Unknown => "unknown",
        }
    }
    fn from_value(v: &Value) -> History {
        match (
            v.as_u64(),
            v.as_str().map(str::to_ascii_lowercase).as_deref(),
        ) {
            (Some(0), _) | (_, Some("system_default")) => History::SystemDefault,
            (Some(1), _) | (_, Some("keep_last")) => History::KeepLast,
            (Some(2), _) | (_, Some("keep_all")) => History::KeepAll,
            _ => History::Unknown,
        }
    }
}

impl Reliability {
    fn name(self) -> &'static str {
        match self {
            Reliability::SystemDefault => "system_default",
            Reliability::Reliable => "reliable",
            Reliability::BestEffort => "best_effort",
            Reliability::Unknown => "unknown",
            Reliability::BestAvailable => "best_available",
        }
    }
    fn from_value(v: &Value) -> Reliability {
        match (
            v.as_u64(),
            v.as_str().map(str::to_ascii_lowercase).as_deref(),
        ) {
            (Some(0), _) | (_, Some("system_default")) => Reliability::SystemDefault,
            (Some(1), _) | (_, Some("reliable")) => Reliability::Reliable,
            (Some(2), _) | (_, Some("best_effort")) => Reliability::BestEffort,
            (Some(4), _) | (_, Some("best_available")) => Reliability::BestAvailable,
            _ => Reliability::Unknown,
        }
    }
}

impl Durability {
    fn name(self) -> &'static str {
        match self {
            Durability::SystemDefault => "system_default",
            Durability::TransientLocal => "transient_local",
            Durability::Volatile => "volatile",
            Durability::Unknown => "unknown",
            Durability::BestAvailable => "best_available",
        }
    }
    fn from_value(v: &Value) -> Durability {
        match (
            v.as_u64(),
            v.as_str().map(str::to_ascii_lowercase).as_deref(),
        ) {
            (Some(0), _) | (_, Some("system_default")) => Durability::SystemDefault,
            (Some(1), _) | (_, Some("transient_local")) => Durability::TransientLocal,
            (Some(2), _) | (_, Some("volatile")) => Durability::Volatile,
            (Some(4), _) | (_, Some("best_available")) => Durability::BestAvailable,
            _ => Durability::Unknown,
        }
    }
}

impl Liveliness {
    fn name(self) -> &'static str {
        match self {
            Liveliness::SystemDefault => "system_default",
            Liveliness::Automatic => "automatic",
            Liveliness::ManualByTopic => "manual_by_topic",
            Liveliness::Unknown => "unknown",
            Liveliness::BestAvailable => "best_available",
        }
    }
    fn from_value(v: &Value) -> Liveliness {
        match (
            v.as_u64(),
            v.as_str().map(str::to_ascii_lowercase).as_deref(),
        ) {
            (Some(0), _) | (_, Some("system_default")) => Liveliness::SystemDefault,
            (Some(1), _) | (_, Some("automatic")) => Liveliness::Automatic,
            (Some(3), _) | (_, Some("manual_by_topic")) => Liveliness::ManualByTopic,
            (Some(5), _) | (_, Some("best_available")) => Liveliness::BestAvailable,
            _ => Liveliness::Unknown,
        }
    }
}

/// The YAML text of `profiles` in the version 9 form, exactly as yaml-cpp's `YAML::Dump` lays it
/// out for rosbag2 (block sequence of block maps, no trailing newline; `[]` for none). This is the
/// value of the MCAP channel metadata key `offered_qos_profiles`.
pub fn qos_profiles_to_yaml(profiles: &[Qos]) -> String {
    if profiles.is_empty() {
        return "[]".to_string();
    }
    let mut lines = Vec::new();
    for q in profiles {
        for (i, line) in qos_lines(q).into_iter().enumerate() {
            lines.push(format!("{}{line}", if i == 0 { "- " } else { "  " }));
        }
    }
    lines.join("\n")
}

/// The lines of one profile as a YAML block map (no indentation).
pub(crate) fn qos_lines(q: &Qos) -> Vec<String> {
    let time = |name: &str, t: QosTime| {
        [
            format!("{name}:"),
            format!("  sec: {}", t.sec),
            format!("  nsec: {}", t.nsec),
        ]
    };
    let mut l = vec![
        format!("history: {}", q.history.name()),
        format!("depth: {}", q.depth),
        format!("reliability: {}", q.reliability.name()),
        format!("durability: {}", q.durability.name()),
    ];
    l.extend(time("deadline", q.deadline));
    l.extend(time("lifespan", q.lifespan));
    l.push(format!("liveliness: {}", q.liveliness.name()));
    l.extend(time(
        "liveliness_lease_duration",
        q.liveliness_lease_duration,
    ));
    l.push(format!(
        "avoid_ros_namespace_conventions: {}",
        q.avoid_ros_namespace_conventions
    ));
    l
}

/// Reads offered QoS profiles from the YAML text rosbag2 stores (metadata versions 4–9, channel
/// metadata of any rosbag2 release). An empty text is no profile.
pub fn parse_qos_profiles(text: &str) -> Result<Vec<Qos>, String> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    let value: Value =
        serde_yaml::from_str(text).map_err(|e| format!("offered_qos_profiles: {e}"))?;
    qos_from_value(&value)
}

/// Reads offered QoS profiles from a YAML node: a sequence of maps, or (metadata < 9) a string
/// holding such a sequence.
pub(crate) fn qos_from_value(value: &Value) -> Result<Vec<Qos>, String> {
    match value {
        Value::Null => Ok(Vec::new()),
        Value::String(s) => parse_qos_profiles(s),
        Value::Sequence(items) => items.iter().map(qos_from_map).collect(),
        other => Err(format!(
            "offered_qos_profiles: expected a list of profiles, got {other:?}"
        )),
    }
}

fn qos_from_map(v: &Value) -> Result<Qos, String> {
    if !v.is_mapping() {
        return Err(format!(
            "offered_qos_profiles: a profile is not a map: {v:?}"
        ));
    }
    let time = |key: &str| -> Result<QosTime, String> {
        let t = &v[key];
        match (t["sec"].as_u64(), t["nsec"].as_u64()) {
            (Some(sec), Some(nsec)) => Ok(QosTime { sec, nsec }),
            _ => Err(format!("offered_qos_profiles: `{key}` needs sec and nsec")),
        }
    };
    Ok(Qos {
        history: History::from_value(&v["history"]),
        depth: v["depth"].as_u64().unwrap_or(0),
        reliability: Reliability::from_value(&v["reliability"]),
        durability: Durability::from_value(&v["durability"]),
        deadline: time("deadline")?,
        lifespan: time("lifespan")?,
        liveliness: Liveliness::from_value(&v["liveliness"]),
        liveliness_lease_duration: time("liveliness_lease_duration")?,
        avoid_ros_namespace_conventions: v["avoid_ros_namespace_conventions"]
            .as_bool()
            .unwrap_or(false),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_9_text_layout() {
        let text = qos_profiles_to_yaml(&[Qos::reliable_volatile(100)]);
        assert_eq!(
            text,
            "- history: keep_last\n  depth: 100\n  reliability: reliable\n  durability: volatile\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: automatic\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        );
        assert_eq!(
            parse_qos_profiles(&text).unwrap(),
            [Qos::reliable_volatile(100)]
        );
        assert_eq!(qos_profiles_to_yaml(&[]), "[]");
        assert!(parse_qos_profiles("[]").unwrap().is_empty());
        assert!(parse_qos_profiles("").unwrap().is_empty());
    }

    #[test]
    fn version_8_integers_read() {
        // As in the cdr_test fixture (metadata version 7, channel metadata).
        let text = "- history: 3\n  depth: 4\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 10\n    nsec: 0\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n  avoid_ros_namespace_conventions: false";
        let q = parse_qos_profiles(text).unwrap();
        assert_eq!(q.len(), 1);
        assert_eq!(q[0].history, History::Unknown);
        assert_eq!(q[0].depth, 4);
        assert_eq!(q[0].reliability, Reliability::Reliable);
        assert_eq!(q[0].durability, Durability::Volatile);
        assert_eq!(q[0].lifespan, QosTime { sec: 10, nsec: 0 });
        assert_eq!(q[0].liveliness, Liveliness::Automatic);
        assert!(parse_qos_profiles("- history: [").is_err());
        assert!(parse_qos_profiles("- history: 1").is_err());
    }
}

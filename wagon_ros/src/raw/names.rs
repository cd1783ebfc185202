//! Name mangling between ROS and DDS: topic names (`/chatter` ↔ `rt/chatter`) and type names
//! (`std_msgs/msg/String` ↔ `std_msgs::msg::dds_::String_`).

use ros2_client::dds::rustdds::{self, QosPolicies, TopicKind};
use ros2_client::Context;

use crate::Error;

/// DDS topic prefix of ROS topics (`rt/chatter` is `/chatter`).
pub const ROS_TOPIC_PREFIX: &str = "rt";

fn is_token(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The DDS topic name of an absolute ROS topic name: `/wagon/state` → `rt/wagon/state`.
///
/// The name must be fully resolved (absolute, no `~` or `{}` substitutions, tokens of letters,
/// digits and `_` not starting with a digit, no empty tokens or trailing `/`).
pub fn ros_to_dds_topic_name(topic: &str) -> Result<String, Error> {
    let bad = |why: &str| Error::Name(format!("topic {topic:?}: {why}"));
    let rest = topic
        .strip_prefix('/')
        .ok_or_else(|| bad("not an absolute name (resolve it first, e.g. /chatter)"))?;
    if rest.is_empty() {
        return Err(bad("empty"));
    }
    for token in rest.split('/') {
        if token.is_empty() {
            return Err(bad("empty token (double or trailing '/')"));
        }
        if !is_token(token) {
            return Err(bad(&format!(
                "token {token:?} must be letters, digits and '_', not starting with a digit"
            )));
        }
    }
    Ok(format!("{ROS_TOPIC_PREFIX}{topic}"))
}

/// The ROS topic name of a DDS topic name: `rt/wagon/state` → `/wagon/state`; `None` for DDS
/// topics that are not ROS topics (services `rq/`/`rr/`, `ros_discovery_info`, DDS-only ones).
pub fn dds_to_ros_topic_name(dds: &str) -> Option<String> {
    let rest = dds.strip_prefix(ROS_TOPIC_PREFIX)?.strip_prefix('/')?;
    if rest.is_empty() {
        return None;
    }
    Some(format!("/{rest}"))
}

/// The DDS type name of a ROS type name: `std_msgs/msg/String` → `std_msgs::msg::dds_::String_`.
///
/// Accepts `pkg/msg/Name` (also `pkg/srv/...`, `pkg/action/...`) and the short `pkg/Name`
/// (taken as `pkg/msg/Name`).
pub fn ros_to_dds_type_name(type_name: &str) -> Result<String, Error> {
    let bad = |why: &str| Error::Name(format!("type {type_name:?}: {why}"));
    let parts: Vec<&str> = type_name.split('/').collect();
    let (package, kind, name) = match parts.as_slice() {
        [p, n] => (*p, "msg", *n),
        [p, k, n] => (*p, *k, *n),
        _ => return Err(bad("expected package/msg/Name")),
    };
    for (what, s) in [
        ("package", package),
        ("interface kind", kind),
        ("name", name),
    ] {
        if !is_token(s) {
            return Err(bad(&format!(
                "{what} {s:?} must be letters, digits and '_', not starting with a digit"
            )));
        }
    }
    Ok(format!("{package}::{kind}::dds_::{name}_"))
}

/// The ROS type name of a DDS type name: `std_msgs::msg::dds_::String_` → `std_msgs/msg/String`;
/// `None` if it is not in the ROS form.
pub fn dds_to_ros_type_name(dds: &str) -> Option<String> {
    let parts: Vec<&str> = dds.split("::").collect();
    match parts.as_slice() {
        [package, kind, "dds_", name] => {
            let name = name.strip_suffix('_')?;
            if [*package, *kind, name].iter().all(|s| is_token(s)) {
                Some(format!("{package}/{kind}/{name}"))
            } else {
                None
            }
        }
        _ => None,
    }
}

pub(super) fn dds_topic(
    context: &Context,
    topic: &str,
    type_name: &str,
    qos: &QosPolicies,
) -> Result<rustdds::Topic, Error> {
    let dds_name = ros_to_dds_topic_name(topic)?;
    let dds_type = ros_to_dds_type_name(type_name)?;
    context
        .domain_participant()
        .create_topic(dds_name, dds_type, qos, TopicKind::NoKey)
        .map_err(|e| Error::Dds(format!("topic {topic} ({type_name}): {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_names() {
        assert_eq!(ros_to_dds_topic_name("/chatter").unwrap(), "rt/chatter");
        assert_eq!(
            ros_to_dds_topic_name("/wagon/state").unwrap(),
            "rt/wagon/state"
        );
        assert_eq!(ros_to_dds_topic_name("/_a/b_1").unwrap(), "rt/_a/b_1");
        for bad in [
            "chatter", "/", "//a", "/a/", "/a//b", "/1a", "/a-b", "~/a", "/{x}",
        ] {
            let e = ros_to_dds_topic_name(bad).unwrap_err().to_string();
            assert!(e.contains(&format!("{bad:?}")), "{bad}: {e}");
        }
        assert_eq!(
            dds_to_ros_topic_name("rt/chatter").as_deref(),
            Some("/chatter")
        );
        assert_eq!(
            dds_to_ros_topic_name("rt/wagon/state").as_deref(),
            Some("/wagon/state")
        );
        for not_ros in [
            "rq/add_two_intsRequest",
            "rr/add_two_intsReply",
            "ros_discovery_info",
            "rt",
            "rt/",
            "rtx/a",
            "DCPSParticipant",
        ] {
            assert_eq!(dds_to_ros_topic_name(not_ros), None, "{not_ros}");
        }
    }

    #[test]
    fn type_names() {
        assert_eq!(
            ros_to_dds_type_name("std_msgs/msg/String").unwrap(),
            "std_msgs::msg::dds_::String_"
        );
        assert_eq!(
            ros_to_dds_type_name("sensor_msgs/JointState").unwrap(),
            "sensor_msgs::msg::dds_::JointState_"
        );
        assert_eq!(
            ros_to_dds_type_name("example_interfaces/srv/AddTwoInts_Request").unwrap(),
            "example_interfaces::srv::dds_::AddTwoInts_Request_"
        );
        // The same as ros2-client's mangling.
        assert_eq!(
            ros_to_dds_type_name("rosgraph_msgs/msg/Clock").unwrap(),
            ros2_client::MessageTypeName::new("rosgraph_msgs", "Clock").dds_msg_type()
        );
        for bad in [
            "String",
            "a/b/c/d",
            "std_msgs//String",
            "std_msgs/msg/",
            "1pkg/msg/A",
        ] {
            let e = ros_to_dds_type_name(bad).unwrap_err().to_string();
            assert!(e.contains(&format!("{bad:?}")), "{bad}: {e}");
        }
        assert_eq!(
            dds_to_ros_type_name("std_msgs::msg::dds_::String_").as_deref(),
            Some("std_msgs/msg/String")
        );
        assert_eq!(
            dds_to_ros_type_name("rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_").as_deref(),
            Some("rmw_dds_common/msg/ParticipantEntitiesInfo")
        );
        for not_ros in [
            "std_msgs::msg::String",
            "std_msgs::msg::dds_::String",
            "ShapeType",
            "a::b::dds_::_",
        ] {
            assert_eq!(dds_to_ros_type_name(not_ros), None, "{not_ros}");
        }
        for t in ["std_msgs/msg/String", "geometry_msgs/msg/WrenchStamped"] {
            let dds = ros_to_dds_type_name(t).unwrap();
            assert_eq!(dds_to_ros_type_name(&dds).as_deref(), Some(t));
        }
    }
}

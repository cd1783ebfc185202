//! DDS discovery: the topics known on the domain, their publishers, offered QoS and type hashes.

use std::collections::BTreeMap;

use ros2_client::dds::rustdds::GUID;
use ros2_client::Context;

use super::names::{dds_to_ros_topic_name, dds_to_ros_type_name};
use super::qos::OfferedQos;

/// A publisher found by DDS discovery.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiscoveredPublisher {
    /// The DDS writer.
    pub guid: GUID,
    /// Its participant, if announced.
    pub participant_guid: Option<GUID>,
    /// What it offers.
    pub qos: OfferedQos,
    /// The type hash it announced (`RIHS01_<64 hex digits>`), if any (rmw puts
    /// `typehash=...;` into the writer's USER_DATA from Iron on).
    pub type_hash: Option<String>,
    /// The writer's USER_DATA as announced.
    pub user_data: Vec<u8>,
}

/// A ROS topic known on the domain (one entry per name and type).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiscoveredTopic {
    /// ROS name, e.g. `/wagon/state`.
    pub name: String,
    /// ROS type, e.g. `sensor_msgs/msg/JointState`.
    pub type_name: String,
    /// DDS topic name, e.g. `rt/wagon/state`.
    pub dds_name: String,
    /// DDS type name, e.g. `sensor_msgs::msg::dds_::JointState_`.
    pub dds_type_name: String,
    /// Its publishers (in other participants).
    pub publishers: Vec<DiscoveredPublisher>,
    /// How many subscriptions (in other participants) it has.
    pub subscription_count: usize,
}

impl DiscoveredTopic {
    /// The offered QoS of every publisher (for `offered_qos_profiles`).
    pub fn offered_qos(&self) -> Vec<OfferedQos> {
        self.publishers.iter().map(|p| p.qos).collect()
    }

    /// The type hash the publishers announce, if they agree on one.
    pub fn type_hash(&self) -> Option<&str> {
        let mut hashes = self
            .publishers
            .iter()
            .filter_map(|p| p.type_hash.as_deref());
        let first = hashes.next()?;
        hashes.all(|h| h == first).then_some(first)
    }
}

/// The `typehash=` entry of an endpoint's USER_DATA (`key=value;` pairs, as rmw writes them).
pub fn type_hash_from_user_data(user_data: &[u8]) -> Option<String> {
    const KEY: &[u8] = b"typehash=";
    let start = user_data
        .windows(KEY.len())
        .position(|w| w == KEY)
        .map(|i| i + KEY.len())?;
    let value: Vec<u8> = user_data[start..]
        .iter()
        .copied()
        .take_while(|&b| b != b';' && b != 0)
        .collect();
    let value = String::from_utf8(value).ok()?;
    let value = value.trim();
    (!value.is_empty() && value.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        .then(|| value.to_string())
}

/// The ROS topics other participants on the domain publish or subscribe to, from RustDDS's
/// discovery data, sorted by name then type. DDS topics that are not ROS topics (services,
/// `ros_discovery_info`, names not starting with `rt/`, types not in ROS form) are left out,
/// and so are this process's own endpoints.
pub fn discover_topics(context: &Context) -> Vec<DiscoveredTopic> {
    let participant = context.domain_participant();
    let mut topics: BTreeMap<(String, String), DiscoveredTopic> = BTreeMap::new();
    fn entry<'a>(
        topics: &'a mut BTreeMap<(String, String), DiscoveredTopic>,
        dds_name: &str,
        dds_type: &str,
    ) -> Option<&'a mut DiscoveredTopic> {
        let name = dds_to_ros_topic_name(dds_name)?;
        let type_name = dds_to_ros_type_name(dds_type)?;
        Some(
            topics
                .entry((name.clone(), type_name.clone()))
                .or_insert_with(|| DiscoveredTopic {
                    name,
                    type_name,
                    dds_name: dds_name.to_string(),
                    dds_type_name: dds_type.to_string(),
                    publishers: Vec::new(),
                    subscription_count: 0,
                }),
        )
    }
    for w in participant.discovered_writers() {
        let p = &w.publication_topic_data;
        if let Some(t) = entry(&mut topics, &p.topic_name, &p.type_name) {
            t.publishers.push(DiscoveredPublisher {
                guid: p.key,
                participant_guid: p.participant_key,
                qos: OfferedQos::from_publication(p),
                type_hash: type_hash_from_user_data(&w.user_data),
                user_data: w.user_data.clone(),
            });
        }
    }
    for r in participant.discovered_readers() {
        let s = &r.subscription_topic_data;
        if let Some(t) = entry(&mut topics, s.topic_name(), s.type_name()) {
            t.subscription_count += 1;
        }
    }
    for t in topics.values_mut() {
        t.publishers.sort_by_key(|p| p.guid);
    }
    topics.into_values().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_hash_in_user_data() {
        let h = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18";
        assert_eq!(
            type_hash_from_user_data(format!("typehash={h};").as_bytes()).as_deref(),
            Some(h)
        );
        assert_eq!(
            type_hash_from_user_data(format!("enclave=/;typehash={h};\0").as_bytes()).as_deref(),
            Some(h)
        );
        assert_eq!(type_hash_from_user_data(b""), None);
        assert_eq!(type_hash_from_user_data(b"typehash=;"), None);
        assert_eq!(type_hash_from_user_data(b"\xff\xfe"), None);
    }
}

//! The one path from a received raw sample to a bag write, shared by `wagon_bag record`
//! ([`crate::record`]) and `wagon run`'s recording (`launch_scripts/src/run.rs`): the times a
//! sample is written with ([`message_times`]), the write itself ([`write_sample`]) and the
//! registration of its topic ([`BagTopics`], with [`topic_spec`] for a discovered topic).
//!
//! # Log time
//!
//! The log time of a received sample is its **receive time**: when DDS received it from the
//! network (RustDDS's reception timestamp, `RawMessage::dds_received_ns`), else, when the
//! middleware gives none, when it was taken from the reader (`RawMessage::received_ns`). That is
//! what rosbag2's recorder writes: `rosbag2_transport` stamps each message with the
//! `received_timestamp` of its `rmw_message_info_t` (the middleware's reception time) as log
//! (`recv_timestamp`) and the writer's `source_timestamp` as publish time (`send_timestamp`).
//! The publish time here is likewise the writer's source timestamp, else the log time.
//! (`wagon run` used to log the take time; both now use this function, docs/DESIGN.md section 5.)

use std::collections::BTreeMap;

use wagon_bag::{BagWriter, Qos, TopicId, TopicSpec};
use wagon_ros::raw::{DiscoveredTopic, RawMessage};

/// Log time (when DDS received the sample, see the [module docs](self)) and publish time (the
/// writer's stamp, else the log time) of a received sample, ns since the epoch.
pub fn message_times(m: &RawMessage) -> (u64, u64) {
    let log = m.dds_received_ns.unwrap_or(m.received_ns).max(0) as u64;
    let publish = m.source_timestamp_ns.map_or(log, |t| t.max(0) as u64);
    (log, publish)
}

/// Writes a received sample into the bag: its bytes as received (header included), with
/// [`message_times`].
pub fn write_sample(writer: &mut BagWriter, id: TopicId, m: &RawMessage) -> wagon_bag::Result<()> {
    let (log_time, publish_time) = message_times(m);
    writer.write(id, log_time, publish_time, &m.data)
}

/// The topic spec rosbag2 would write for a discovered topic: the `.msg` definition when the type
/// is known (else empty, as rosbag2 writes it), the offered QoS profiles, the announced type hash.
pub fn topic_spec(topic: &DiscoveredTopic) -> TopicSpec {
    let definition = wagon_msgs::msg::ros2msg_definition(&topic.type_name).unwrap_or_default();
    let qos: Vec<Qos> = topic
        .offered_qos()
        .iter()
        .map(crate::qos::from_offered)
        .collect();
    let spec = TopicSpec::new(&topic.name, &topic.type_name, definition).with_qos(qos);
    match topic.type_hash() {
        Some(hash) => spec.with_type_hash(hash),
        None => spec,
    }
}

/// The topics of a bag being recorded, by name: each is added to the bag once, when it is
/// registered (the recorder, on discovery) or when its first sample arrives (`wagon run`).
#[derive(Debug, Default)]
pub struct BagTopics {
    ids: BTreeMap<String, TopicId>,
}

impl BagTopics {
    /// The id of a registered topic.
    pub fn get(&self, name: &str) -> Option<TopicId> {
        self.ids.get(name).copied()
    }

    /// The id of topic `name`, adding it to the bag with `spec()` if it is new.
    pub fn register(
        &mut self,
        writer: &mut BagWriter,
        name: &str,
        spec: impl FnOnce() -> TopicSpec,
    ) -> wagon_bag::Result<TopicId> {
        if let Some(id) = self.get(name) {
            return Ok(id);
        }
        let id = writer.add_topic(spec())?;
        self.ids.insert(name.to_owned(), id);
        Ok(id)
    }

    /// Writes a received sample of topic `name` ([`write_sample`]), registering the topic with
    /// `spec()` first if it is new.
    pub fn write(
        &mut self,
        writer: &mut BagWriter,
        name: &str,
        spec: impl FnOnce() -> TopicSpec,
        m: &RawMessage,
    ) -> wagon_bag::Result<()> {
        let id = self.register(writer, name, spec)?;
        write_sample(writer, id, m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_of_a_sample() {
        let m = RawMessage {
            data: vec![0, 1, 0, 0].into(),
            source_timestamp_ns: Some(90),
            received_ns: 120,
            dds_received_ns: Some(100),
            writer_guid: wagon_ros::ros2_client::dds::rustdds::GUID::GUID_UNKNOWN,
            sequence_number: 1,
        };
        assert_eq!(message_times(&m), (100, 90));
        let bare = RawMessage {
            source_timestamp_ns: None,
            dds_received_ns: None,
            ..m
        };
        assert_eq!(message_times(&bare), (120, 120));
    }
}

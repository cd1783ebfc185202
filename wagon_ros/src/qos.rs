//! The DDS QoS of the wagon topics (docs/DESIGN.md section 4).
//!
//! Every topic is reliable, volatile, keep-last with an explicit depth
//! ([`wagon_msgs::topics::TOPIC_DEPTH`]): ros2-client's default depth of 1 would drop samples at
//! 1 kHz. A reliable volatile writer is matched by every subscriber: stock rclpy
//! (`create_subscription(..., 10)`: reliable, depth 10), `ros2 topic echo`, `ros2 bag record`,
//! and rclpy's `use_sim_time` clock subscription (best effort, depth 1).

use std::time::Duration;

use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::QosProfile;
use wagon_msgs::topics::{TopicInfo, TopicSpec};

/// How long a reliable `publish` may wait for a full send window before it fails with
/// `WouldBlock`.
pub const PUBLISH_WAIT: Duration = Duration::from_secs(2);

/// The QoS of the wagon topics with history `depth`: reliable (publishers wait up to
/// [`PUBLISH_WAIT`] for window space), volatile, keep-last `depth`.
pub fn reliable_qos(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Wait(PUBLISH_WAIT))
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// The QoS a node uses to *follow* `/clock` (as rclpy's `TimeSource`: best effort, keep last
/// 1): it matches reliable and best-effort clock publishers alike and only keeps the latest.
pub fn clock_follow_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_best_effort()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1 })
}

/// History depth and lifespan of `/rosout`, as rcl's `rcl_qos_profile_rosout_default`.
pub const ROSOUT_DEPTH: usize = 1000;
pub const ROSOUT_LIFESPAN: Duration = Duration::from_secs(10);

/// The QoS rcl publishes `/rosout` with (reliable, transient local, keep last
/// [`ROSOUT_DEPTH`], lifespan [`ROSOUT_LIFESPAN`]), except that a full writer fails at once
/// instead of waiting: a log call must not block the node.
pub fn rosout_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast {
            depth: ROSOUT_DEPTH,
        })
        .lifespan(Some(ROSOUT_LIFESPAN))
}

/// The DDS QoS of a wagon topic: [`reliable_qos`] with the topic's depth.
pub trait TopicQos {
    fn qos(&self) -> QosProfile;
}

impl<M> TopicQos for TopicSpec<M> {
    fn qos(&self) -> QosProfile {
        reliable_qos(self.depth)
    }
}

impl TopicQos for TopicInfo {
    fn qos(&self) -> QosProfile {
        reliable_qos(self.depth)
    }
}

/// The ros2-client type name of message type `M`, for topic creation.
pub fn message_type_name<M: wagon_msgs::RosMessage>() -> ros2_client::MessageTypeName {
    ros2_client::MessageTypeName::new(M::PACKAGE, M::NAME)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_client::qos::Reliability;
    use wagon_msgs::msg::Imu;
    use wagon_msgs::topics::{CLOCK, TOPIC_DEPTH};

    #[test]
    fn qos_is_explicit() {
        let q = CLOCK.qos();
        assert_eq!(q.history, History::KeepLast { depth: TOPIC_DEPTH });
        assert_eq!(q.durability, Durability::Volatile);
        assert!(matches!(q.reliability, Reliability::Reliable { .. }));
        let f = clock_follow_qos();
        assert_eq!(f.reliability, Reliability::BestEffort);
        assert_eq!(f.history, History::KeepLast { depth: 1 });
    }

    #[test]
    fn dds_type_names_follow_ros() {
        assert_eq!(
            message_type_name::<Imu>().dds_msg_type(),
            "sensor_msgs::msg::dds_::Imu_"
        );
    }
}

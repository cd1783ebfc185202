//! The DDS side of [`wagon_bag::qos`]: ros2-client's QoS profiles and the offers `wagon_ros::raw`
//! discovers, as rosbag2 records them (`offered_qos_profiles`), and back. Functions, not `From`
//! impls: the format crate knows nothing of DDS, and the orphan rule keeps the impls out of here.

use wagon_bag::qos::{Durability, History, Liveliness, Qos, QosTime, Reliability};
use wagon_ros::raw::OfferedQos;
use wagon_ros::ros2_client::QosProfile;

/// A ros2-client QoS profile (as this project's publishers use it), as rosbag2 records it.
pub fn from_profile(p: &QosProfile) -> Qos {
    use wagon_ros::ros2_client::qos as q;
    let (history, depth) = match p.history {
        q::History::KeepLast { depth } => (History::KeepLast, depth as u64),
        q::History::KeepAll => (History::KeepAll, 0),
    };
    Qos {
        history,
        depth,
        reliability: match p.reliability {
            q::Reliability::BestEffort => Reliability::BestEffort,
            q::Reliability::Reliable { .. } => Reliability::Reliable,
        },
        durability: match p.durability {
            q::Durability::Volatile => Durability::Volatile,
            q::Durability::TransientLocal => Durability::TransientLocal,
        },
        deadline: QosTime::from_duration(p.deadline),
        lifespan: QosTime::from_duration(p.lifespan),
        liveliness: match p.liveliness {
            q::Liveliness::Automatic => Liveliness::Automatic,
            q::Liveliness::ManualByTopic => Liveliness::ManualByTopic,
        },
        liveliness_lease_duration: QosTime::from_duration(p.liveliness_lease),
        avoid_ros_namespace_conventions: false,
    }
}

/// What a discovered publisher offers (`wagon_ros::raw::discover_topics`), as rosbag2 records it:
/// the only conversion from the DDS side into the YAML `wagon_bag::qos` writes.
pub fn from_offered(o: &OfferedQos) -> Qos {
    use wagon_ros::raw::{QosDurability as D, QosHistory as H, QosLiveliness as L};
    use wagon_ros::raw::{QosReliability as R, RmwDuration};
    let time = |d: RmwDuration| QosTime {
        sec: d.sec,
        nsec: d.nsec,
    };
    Qos {
        history: match o.history {
            H::SystemDefault => History::SystemDefault,
            H::KeepLast => History::KeepLast,
            H::KeepAll => History::KeepAll,
            H::Unknown => History::Unknown,
        },
        depth: o.depth,
        reliability: match o.reliability {
            R::SystemDefault => Reliability::SystemDefault,
            R::Reliable => Reliability::Reliable,
            R::BestEffort => Reliability::BestEffort,
            R::Unknown => Reliability::Unknown,
            R::BestAvailable => Reliability::BestAvailable,
        },
        durability: match o.durability {
            D::SystemDefault => Durability::SystemDefault,
            D::TransientLocal => Durability::TransientLocal,
            D::Volatile => Durability::Volatile,
            D::Unknown => Durability::Unknown,
            D::BestAvailable => Durability::BestAvailable,
        },
        deadline: time(o.deadline),
        lifespan: time(o.lifespan),
        liveliness: match o.liveliness {
            L::SystemDefault => Liveliness::SystemDefault,
            L::Automatic => Liveliness::Automatic,
            L::ManualByTopic => Liveliness::ManualByTopic,
            L::Unknown => Liveliness::Unknown,
            L::BestAvailable => Liveliness::BestAvailable,
        },
        liveliness_lease_duration: time(o.liveliness_lease_duration),
        avoid_ros_namespace_conventions: o.avoid_ros_namespace_conventions,
    }
}

/// The same profile as `wagon_ros::raw` names it (for `OfferedQos::to_qos_profile` and
/// `adapt_request_to_offers`).
pub fn to_offered(q: &Qos) -> OfferedQos {
    use wagon_ros::raw::{QosDurability as D, QosHistory as H, QosLiveliness as L};
    use wagon_ros::raw::{QosReliability as R, RmwDuration};
    let time = |t: QosTime| RmwDuration {
        sec: t.sec,
        nsec: t.nsec,
    };
    OfferedQos {
        history: match q.history {
            History::SystemDefault => H::SystemDefault,
            History::KeepLast => H::KeepLast,
            History::KeepAll => H::KeepAll,
            History::Unknown => H::Unknown,
        },
        depth: q.depth,
        reliability: match q.reliability {
            Reliability::SystemDefault => R::SystemDefault,
            Reliability::Reliable => R::Reliable,
            Reliability::BestEffort => R::BestEffort,
            Reliability::Unknown => R::Unknown,
            Reliability::BestAvailable => R::BestAvailable,
        },
        durability: match q.durability {
            Durability::SystemDefault => D::SystemDefault,
            Durability::TransientLocal => D::TransientLocal,
            Durability::Volatile => D::Volatile,
            Durability::Unknown => D::Unknown,
            Durability::BestAvailable => D::BestAvailable,
        },
        deadline: time(q.deadline),
        lifespan: time(q.lifespan),
        liveliness: match q.liveliness {
            Liveliness::SystemDefault => L::SystemDefault,
            Liveliness::Automatic => L::Automatic,
            Liveliness::ManualByTopic => L::ManualByTopic,
            Liveliness::Unknown => L::Unknown,
            Liveliness::BestAvailable => L::BestAvailable,
        },
        liveliness_lease_duration: time(q.liveliness_lease_duration),
        avoid_ros_namespace_conventions: q.avoid_ros_namespace_conventions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wagon_bag::{parse_qos_profiles, qos_profiles_to_yaml};

    #[test]
    fn from_wagon_topic_qos() {
        let q = from_profile(&wagon_ros::qos::reliable_qos(100));
        assert_eq!(q, Qos::reliable_volatile(100));
    }

    #[test]
    fn discovered_offers_as_rosbag2_records_them() {
        use wagon_ros::raw::{
            OfferedQos, QosDurability, QosHistory, QosLiveliness, QosReliability, RmwDuration,
        };
        // What DDS discovery gives for a remote transient-local publisher with a deadline:
        // history unknown, depth 0 (as rmw reports it to rosbag2).
        let offered = OfferedQos {
            history: QosHistory::Unknown,
            depth: 0,
            reliability: QosReliability::Reliable,
            durability: QosDurability::TransientLocal,
            deadline: RmwDuration {
                sec: 1,
                nsec: 500_000_000,
            },
            lifespan: RmwDuration::INFINITE,
            liveliness: QosLiveliness::Automatic,
            liveliness_lease_duration: RmwDuration::INFINITE,
            avoid_ros_namespace_conventions: false,
        };
        let q = from_offered(&offered);
        assert_eq!(to_offered(&q), offered);
        assert_eq!(
            qos_profiles_to_yaml(&[q]),
            "- history: unknown\n  depth: 0\n  reliability: reliable\n  durability: transient_local\n  deadline:\n    sec: 1\n    nsec: 500000000\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: automatic\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        );
        assert_eq!(
            parse_qos_profiles(&qos_profiles_to_yaml(&[q])).unwrap(),
            [q]
        );
        let best_effort = OfferedQos {
            reliability: QosReliability::BestEffort,
            liveliness: QosLiveliness::Unknown,
            ..offered
        };
        let b = from_offered(&best_effort);
        assert_eq!(b.reliability, Reliability::BestEffort);
        assert_eq!(b.liveliness, Liveliness::Unknown);
        assert_eq!(to_offered(&b), best_effort);
    }
}

//! The offered QoS of a publisher, as rosbag2 records it (`offered_qos_profiles`).

use std::time::Duration;

use ros2_client::dds::rustdds::{self, policy};
use ros2_client::QosProfile;

macro_rules! rmw_policy {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $variant:ident = $num:literal, $text:literal;)* }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[$vdoc])* $variant,)*
        }

        impl $name {
            /// The `rmw` enum value (what rosbag2 metadata version 8 and older writes).
            pub fn rmw_number(self) -> i64 {
                match self {
                    $(Self::$variant => $num,)*
                }
            }

            /// The `rmw_qos_*_to_str` name (what rosbag2 metadata version 9 writes), with
            /// `unknown` for the unknown value as rosbag2 writes it.
            pub fn rmw_str(self) -> &'static str {
                match self {
                    $(Self::$variant => $text,)*
                }
            }

            /// From an `rmw` number.
            pub fn from_rmw_number(n: i64) -> Option<Self> {
                match n {
                    $($num => Some(Self::$variant),)*
                    _ => None,
                }
            }

            /// From an `rmw` name; names rmw does not know are `unknown`, as in
            /// `rmw_qos_*_from_str`.
            pub fn from_rmw_str(s: &str) -> Self {
                match s {
                    $($text => Self::$variant,)*
                    _ => Self::Unknown,
                }
            }

        }
    };
}

rmw_policy! {
    /// `rmw_qos_history_policy_t`.
    QosHistory {
        SystemDefault = 0, "system_default";
        KeepLast = 1, "keep_last";
        KeepAll = 2, "keep_all";
        /// What DDS discovery gives for remote publishers (history is not announced).
        Unknown = 3, "unknown";
    }
}

rmw_policy! {
    /// `rmw_qos_reliability_policy_t`.
    QosReliability {
        SystemDefault = 0, "system_default";
        Reliable = 1, "reliable";
        BestEffort = 2, "best_effort";
        Unknown = 3, "unknown";
        BestAvailable = 4, "best_available";
    }
}

rmw_policy! {
    /// `rmw_qos_durability_policy_t`.
    QosDurability {
        SystemDefault = 0, "system_default";
        TransientLocal = 1, "transient_local";
        Volatile = 2, "volatile";
        Unknown = 3, "unknown";
        BestAvailable = 4, "best_available";
    }
}

rmw_policy! {
    /// `rmw_qos_liveliness_policy_t` (2, manual by node, is deprecated and unused).
    QosLiveliness {
        SystemDefault = 0, "system_default";
        Automatic = 1, "automatic";
        ManualByTopic = 3, "manual_by_topic";
        Unknown = 4, "unknown";
        BestAvailable = 5, "best_available";
    }
}

/// `rmw_time_t`: a QoS duration as rosbag2 writes it (`sec`, `nsec`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RmwDuration {
    pub sec: u64,
    pub nsec: u64,
}

impl RmwDuration {
    /// `RMW_DURATION_INFINITE` (`9223372036 s 854775807 ns`, i.e. `i64::MAX` ns).
    pub const INFINITE: RmwDuration = RmwDuration {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };
    /// `RMW_DURATION_UNSPECIFIED` (the middleware default; infinite for these policies).
    pub const UNSPECIFIED: RmwDuration = RmwDuration { sec: 0, nsec: 0 };

    /// Finite durations; `None` is [`RmwDuration::INFINITE`].
    pub fn from_std(d: Option<Duration>) -> RmwDuration {
        match d {
            None => RmwDuration::INFINITE,
            Some(d) => {
                let ns = d.as_nanos().min(i64::MAX as u128) as u64;
                RmwDuration {
                    sec: ns / 1_000_000_000,
                    nsec: ns % 1_000_000_000,
                }
            }
        }
    }

    /// `None` for infinite (and for unspecified, which means the default, infinite).
    pub fn to_std(self) -> Option<Duration> {
        if self == RmwDuration::UNSPECIFIED || self.is_infinite() {
            None
        } else {
            Some(Duration::new(self.sec, 0) + Duration::from_nanos(self.nsec))
        }
    }

    /// Infinite: `RMW_DURATION_INFINITE` or one of the values Foxy-era rmw used for it (which
    /// rosbag2 also reads as infinite).
    pub fn is_infinite(self) -> bool {
        self == RmwDuration::INFINITE
            || self
                == (RmwDuration {
                    sec: 0x7FFF_FFFF,
                    nsec: 0xFFFF_FFFF,
                })
            || self
                == (RmwDuration {
                    sec: 0x7FFF_FFFF,
                    nsec: 0x7FFF_FFFF,
                })
            || self
                == (RmwDuration {
                    sec: 0x7FFF_FFFF_FFFF_FFFF / 1_000_000_000,
                    nsec: 0x7FFF_FFFF_FFFF_FFFF % 1_000_000_000,
                })
    }

    /// From a DDS duration (DDS infinite is [`RmwDuration::INFINITE`], as rmw gives it).
    pub fn from_dds(d: rustdds::Duration) -> RmwDuration {
        if d == rustdds::Duration::INFINITE {
            return RmwDuration::INFINITE;
        }
        let ns = u64::try_from(d.to_nanoseconds()).unwrap_or(0);
        // to_nanoseconds truncates 2^-32 s ticks; round to the nearest ns the writer could
        // have meant (whole ns values map back exactly).
        let rounded = [ns, ns + 1]
            .into_iter()
            .find(|&n| rustdds::Duration::from_nanos(n as i64) == d)
            .unwrap_or(ns);
        RmwDuration {
            sec: rounded / 1_000_000_000,
            nsec: rounded % 1_000_000_000,
        }
    }
}

/// A QoS profile as rosbag2 records it per publisher (`offered_qos_profiles`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct OfferedQos {
    pub history: QosHistory,
    pub depth: u64,
    pub reliability: QosReliability,
    pub durability: QosDurability,
    pub deadline: RmwDuration,
    pub lifespan: RmwDuration,
    pub liveliness: QosLiveliness,
    pub liveliness_lease_duration: RmwDuration,
    pub avoid_ros_namespace_conventions: bool,
}

impl OfferedQos {
    /// What a discovered writer offers. DDS discovery does not carry history or depth, so
    /// these are `unknown` and 0, as rmw (and so rosbag2) reports them for remote publishers;
    /// policies the writer left out have their DDS defaults for writers (reliable, volatile,
    /// infinite, automatic).
    pub fn from_publication(p: &rustdds::discovery::PublicationBuiltinTopicData) -> OfferedQos {
        let reliability = match p.reliability {
            Some(policy::Reliability::BestEffort) => QosReliability::BestEffort,
            Some(policy::Reliability::Reliable { .. }) | None => QosReliability::Reliable,
        };
        let durability = match p.durability {
            Some(policy::Durability::Volatile) | None => QosDurability::Volatile,
            Some(policy::Durability::TransientLocal) => QosDurability::TransientLocal,
            // ROS has no names for these.
            Some(policy::Durability::Transient) | Some(policy::Durability::Persistent) => {
                QosDurability::Unknown
            }
        };
        let (liveliness, lease) = match p.liveliness {
            Some(policy::Liveliness::Automatic { lease_duration })
            | Some(policy::Liveliness::ManualByParticipant { lease_duration }) => (
                QosLiveliness::Automatic,
                RmwDuration::from_dds(lease_duration),
            ),
            Some(policy::Liveliness::ManualByTopic { lease_duration }) => (
                QosLiveliness::ManualByTopic,
                RmwDuration::from_dds(lease_duration),
            ),
            None => (QosLiveliness::Automatic, RmwDuration::INFINITE),
        };
        OfferedQos {
            history: QosHistory::Unknown,
            depth: 0,
            reliability,
            durability,
            deadline: p
                .deadline
                .map_or(RmwDuration::INFINITE, |policy::Deadline(d)| {
                    RmwDuration::from_dds(d)
                }),
            lifespan: p
                .lifespan
                .map_or(RmwDuration::INFINITE, |l| RmwDuration::from_dds(l.duration)),
            liveliness,
            liveliness_lease_duration: lease,
            avoid_ros_namespace_conventions: false,
        }
    }

    /// What a [`QosProfile`] offers (for this process's own publishers, e.g. a player writing
    /// the QoS it used).
    pub fn from_qos_profile(q: &QosProfile) -> OfferedQos {
        use ros2_client::qos::{Durability, History, Liveliness, Reliability};
        let (history, depth) = match q.history {
            History::KeepLast { depth } => (QosHistory::KeepLast, depth as u64),
            History::KeepAll => (QosHistory::KeepAll, 0),
        };
        OfferedQos {
            history,
            depth,
            reliability: match q.reliability {
                Reliability::BestEffort => QosReliability::BestEffort,
                Reliability::Reliable { .. } => QosReliability::Reliable,
            },
            durability: match q.durability {
                Durability::Volatile => QosDurability::Volatile,
                Durability::TransientLocal => QosDurability::TransientLocal,
            },
            deadline: RmwDuration::from_std(q.deadline),
            lifespan: RmwDuration::from_std(q.lifespan),
            liveliness: match q.liveliness {
                Liveliness::Automatic => QosLiveliness::Automatic,
                Liveliness::ManualByTopic => QosLiveliness::ManualByTopic,
            },
            liveliness_lease_duration: RmwDuration::from_std(q.liveliness_lease),
            avoid_ros_namespace_conventions: false,
        }
    }

    /// A profile offering this again (for replaying a recorded topic). History unknown or
    /// system default becomes keep last `default_depth`, as rosbag2's player does; unknown or
    /// default reliability reliable, durability volatile, liveliness automatic.
    pub fn to_qos_profile(&self, default_depth: usize) -> QosProfile {
        use ros2_client::qos::{Durability, History, Liveliness, WhenFull};
        let history = match self.history {
            QosHistory::KeepLast if self.depth > 0 => History::KeepLast {
                depth: self.depth as usize,
            },
            QosHistory::KeepAll => History::KeepAll,
            _ => History::KeepLast {
                depth: default_depth.max(1),
            },
        };
        let base = match self.reliability {
            QosReliability::BestEffort => QosProfile::subscription_default(),
            _ => QosProfile::subscription_default().reliability_reliable(WhenFull::DEFAULT),
        };
        base.durability(match self.durability {
            QosDurability::TransientLocal => Durability::TransientLocal,
            _ => Durability::Volatile,
        })
        .history(history)
        .deadline(self.deadline.to_std())
        .lifespan(self.lifespan.to_std())
        .liveliness(match self.liveliness {
            QosLiveliness::ManualByTopic => Liveliness::ManualByTopic,
            _ => Liveliness::Automatic,
        })
        .liveliness_lease(self.liveliness_lease_duration.to_std())
    }
}

/// The QoS to record a topic with, as rosbag2 chooses it: reliable if every publisher offers
/// reliable, transient local if every one offers transient local (else best effort /
/// volatile, which match all of them), keep last `depth`.
pub fn adapt_request_to_offers(offers: &[OfferedQos], depth: usize) -> QosProfile {
    use ros2_client::qos::{Durability, History, WhenFull};
    let all = |f: &dyn Fn(&OfferedQos) -> bool| !offers.is_empty() && offers.iter().all(f);
    let base = if all(&|o| o.reliability == QosReliability::Reliable) || offers.is_empty() {
        QosProfile::subscription_default().reliability_reliable(WhenFull::DEFAULT)
    } else {
        QosProfile::subscription_default()
    };
    base.durability(if all(&|o| o.durability == QosDurability::TransientLocal) {
        Durability::TransientLocal
    } else {
        Durability::Volatile
    })
    .history(History::KeepLast {
        depth: depth.max(1),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations() {
        use rustdds::Duration as D;
        assert_eq!(RmwDuration::from_dds(D::INFINITE), RmwDuration::INFINITE);
        assert_eq!(
            RmwDuration::from_dds(D::from_millis(1500)),
            RmwDuration {
                sec: 1,
                nsec: 500_000_000
            }
        );
        for ns in [1i64, 100_000_000, 123_456_789, 2_000_000_001] {
            let r = RmwDuration::from_dds(D::from_nanos(ns));
            assert_eq!(r.sec * 1_000_000_000 + r.nsec, ns as u64, "{ns}");
        }
        assert_eq!(RmwDuration::INFINITE.to_std(), None);
        assert_eq!(RmwDuration::UNSPECIFIED.to_std(), None);
        assert!(RmwDuration {
            sec: 0x7FFF_FFFF,
            nsec: 0xFFFF_FFFF
        }
        .is_infinite());
        assert_eq!(
            RmwDuration::from_std(Some(Duration::from_millis(2250))).to_std(),
            Some(Duration::from_millis(2250))
        );
        assert_eq!(RmwDuration::from_std(None), RmwDuration::INFINITE);
    }

    fn sample_qos() -> OfferedQos {
        OfferedQos {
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
        }
    }

    #[test]
    fn rmw_policy_numbers_and_names() {
        // The offered_qos_profiles YAML itself is written and read by wagon_bag::qos.
        for (n, h) in [
            (0, QosHistory::SystemDefault),
            (1, QosHistory::KeepLast),
            (2, QosHistory::KeepAll),
            (3, QosHistory::Unknown),
        ] {
            assert_eq!(h.rmw_number(), n);
            assert_eq!(QosHistory::from_rmw_number(n), Some(h));
            assert_eq!(QosHistory::from_rmw_str(h.rmw_str()), h);
        }
        assert_eq!(QosHistory::from_rmw_number(7), None);
        assert_eq!(
            QosLiveliness::from_rmw_str("manual_by_topic").rmw_number(),
            3
        );
        assert_eq!(QosLiveliness::Unknown.rmw_number(), 4);
        assert_eq!(QosHistory::from_rmw_str("sideways"), QosHistory::Unknown);
        assert_eq!(QosReliability::BestEffort.rmw_number(), 2);
        assert_eq!(QosReliability::BestEffort.rmw_str(), "best_effort");
        assert_eq!(QosDurability::Volatile.rmw_number(), 2);
        assert_eq!(QosDurability::TransientLocal.rmw_str(), "transient_local");
        assert_eq!(QosHistory::KeepLast.rmw_number(), 1);
    }

    #[test]
    fn qos_conversions() {
        use ros2_client::qos::{Durability, History, Reliability};
        let q = sample_qos();
        let p = q.to_qos_profile(10);
        assert!(matches!(p.reliability, Reliability::Reliable { .. }));
        assert_eq!(p.durability, Durability::TransientLocal);
        assert_eq!(p.history, History::KeepLast { depth: 10 });
        assert_eq!(p.deadline, Some(Duration::from_millis(1500)));
        assert_eq!(p.lifespan, None);
        let back = OfferedQos::from_qos_profile(&p);
        assert_eq!(back.history, QosHistory::KeepLast);
        assert_eq!(back.depth, 10);
        assert_eq!(back.deadline, q.deadline);
        let best_effort = OfferedQos {
            reliability: QosReliability::BestEffort,
            durability: QosDurability::Volatile,
            ..q
        };
        let r = adapt_request_to_offers(&[q, q], 100);
        assert!(matches!(r.reliability, Reliability::Reliable { .. }));
        assert_eq!(r.durability, Durability::TransientLocal);
        assert_eq!(r.history, History::KeepLast { depth: 100 });
        let r = adapt_request_to_offers(&[q, best_effort], 10);
        assert_eq!(r.reliability, Reliability::BestEffort);
        assert_eq!(r.durability, Durability::Volatile);
        let r = adapt_request_to_offers(&[], 10);
        assert!(matches!(r.reliability, Reliability::Reliable { .. }));
        assert_eq!(r.durability, Durability::Volatile);
    }
}

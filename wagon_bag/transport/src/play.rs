//! `wagon_bag play`: the ROS 2 node `/wagon_player`, which republishes a bag (ours or one
//! written by rosbag2) as `ros2 bag play` does.
//!
//! * Each topic gets a [`RawPublisher`] of its recorded type that publishes the recorded bytes
//!   as they are. Its QoS comes from the topic's `offered_qos_profiles` ([`playback_qos`]):
//!   best effort only if every recorded publisher was, transient local only if every one was,
//!   deadline, lifespan and liveliness kept when all agree, keep last
//!   max([`PLAY_DEPTH`], recorded depths); a topic without profiles is reliable, volatile, keep
//!   last [`PLAY_DEPTH`]. Topic names are resolved as a node's (a relative `topic1` of an old bag
//!   plays on `/topic1`) and can be remapped with `--ros-args -r`.
//! * Timing: message `i` goes out `(log_time_i - start) / rate` after playback starts, `start`
//!   the bag's first log time plus `--start-offset` (messages before it are skipped). A timer
//!   wakes the player shortly before each message and it spins the rest of the way, so messages
//!   leave within tens of microseconds of their time on an idle machine. Each is stamped with
//!   the current time as source timestamp, as rosbag2's player does.
//! * `--clock [HZ]` publishes `rosgraph_msgs/Clock` on `/clock` with the bag time
//!   (`start + elapsed × rate`) at HZ (default [`DEFAULT_CLOCK_HZ`]); `--clock 0` publishes it
//!   once before each message, with that message's log time. A `/clock` topic in the bag is then
//!   not played.
//! * Before starting, the player waits (at most `--wait-for-subscribers` seconds) until every
//!   topic it will publish on has a subscriber, so that the first messages are not published
//!   before anyone listens. At the end it waits (at most 5 s) for reliable readers to
//!   acknowledge everything, so the last messages are not lost with the process.
//! * `--loop` plays the bag again and again until SIGINT/SIGTERM; SIGINT/SIGTERM ends playback
//!   at any time.

use std::collections::{BTreeMap, BTreeSet};
use std::error::Error;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use futures::FutureExt;
use smol::Timer;
use wagon_msgs::msg::{Clock, Time};

use crate::args::{check_non_negative, check_positive, InvalidOption};
use wagon_msgs::topics;
use wagon_ros::node::WagonNode;
use wagon_ros::raw::{discover_topics, system_now_ns, OfferedQos, QosHistory, RawPublisher};
use wagon_ros::raw::{QosDurability, QosLiveliness, QosReliability, RmwDuration};
use wagon_ros::ros2_client::qos::{Reliability, WhenFull};
use wagon_ros::ros2_client::QosProfile;
use wagon_ros::{context_from_env, RosArgs};

use wagon_bag::qos::{Durability, History, Liveliness};
use wagon_bag::reader::{Bag, ReadOptions};
use wagon_bag::Qos;

/// History depth of the player's writers (at least; more if a recorded publisher kept more).
pub const PLAY_DEPTH: u64 = 100;

/// How long before a message's time the player stops sleeping and spins.
const SPIN: Duration = Duration::from_micros(1500);

/// After all subscribers are seen, let them match the player's writers too.
const SETTLE: Duration = Duration::from_millis(200);

/// At the end, how long to wait for reliable readers to acknowledge the last messages.
const ACK_WAIT: Duration = Duration::from_secs(5);

/// Default playback speed factor.
pub const DEFAULT_RATE: f64 = 1.0;

/// Default time skipped from the start of the bag, s.
pub const DEFAULT_START_OFFSET_S: f64 = 0.0;

/// Rate of `/clock` when it is asked for without one (`--clock`), Hz.
pub const DEFAULT_CLOCK_HZ: f64 = 100.0;

/// Default longest wait for every played topic to have a subscriber, s.
pub const DEFAULT_WAIT_FOR_SUBSCRIBERS_S: f64 = 5.0;

/// What to play, and how ([`run`]): the options of `wagon_bag play`, whose command line
/// (`wagon_bag_cli`) fills them in. [`PlayOptions::new`] gives the defaults of the command.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayOptions {
    /// The bag: a bag directory (ours or rosbag2's) or an .mcap file.
    pub bag: PathBuf,
    /// Playback speed factor (2: twice as fast), > 0. Default [`DEFAULT_RATE`].
    pub rate: f64,
    /// Play the bag again and again, until SIGINT/SIGTERM.
    pub looping: bool,
    /// Only these topics (names as in the bag); empty: all.
    pub topics: Vec<String>,
    /// Skip this many seconds from the start of the bag. Default [`DEFAULT_START_OFFSET_S`].
    pub start_offset: f64,
    /// Publish /clock (rosgraph_msgs/Clock) with the bag time at this rate, Hz (0: once before
    /// each message; `None`: no /clock).
    pub clock: Option<f64>,
    /// Wait at most this long (s) for every played topic to have a subscriber before starting
    /// (0: do not wait). Default [`DEFAULT_WAIT_FOR_SUBSCRIBERS_S`].
    pub wait_for_subscribers: f64,
}

impl PlayOptions {
    /// Every number in range, or the error naming the first option that is not (as its flag).
    /// [`run`] calls it first.
    pub fn validate(&self) -> Result<(), InvalidOption> {
        check_positive("--rate", self.rate)?;
        check_non_negative("--start-offset", self.start_offset)?;
        if let Some(hz) = self.clock {
            check_non_negative("--clock", hz)?;
        }
        check_non_negative("--wait-for-subscribers", self.wait_for_subscribers)?;
        Ok(())
    }

    /// Plays `bag` with the defaults of `wagon_bag play`.
    pub fn new(bag: impl Into<PathBuf>) -> Self {
        PlayOptions {
            bag: bag.into(),
            rate: DEFAULT_RATE,
            looping: false,
            topics: Vec::new(),
            start_offset: DEFAULT_START_OFFSET_S,
            clock: None,
            wait_for_subscribers: DEFAULT_WAIT_FOR_SUBSCRIBERS_S,
        }
    }
}

/// What a playback did.
#[derive(Debug, Clone, Default)]
pub struct PlaySummary {
    /// Messages published, per topic (bag names).
    pub published: BTreeMap<String, u64>,
    /// Messages that could not be published (unsupported encoding, full window), per topic.
    pub failed: BTreeMap<String, u64>,
    /// Passes over the bag (more than one with `--loop`).
    pub passes: u64,
    /// Whether SIGINT/SIGTERM ended it.
    pub interrupted: bool,
    /// Topics that had no subscriber when playback started.
    pub unsubscribed: Vec<String>,
    /// Wall time of the playback proper (after the wait for subscribers).
    pub elapsed: Duration,
}

impl PlaySummary {
    pub fn message_count(&self) -> u64 {
        self.published.values().sum()
    }
}

/// The QoS to republish a topic with, from the profiles its recorded publishers offered (see the
/// [module docs](self)).
pub fn playback_qos(offers: &[Qos]) -> QosProfile {
    let all = |f: &dyn Fn(&Qos) -> bool| !offers.is_empty() && offers.iter().all(f);
    let agreed = |f: &dyn Fn(&Qos) -> wagon_bag::qos::QosTime| {
        let first = offers.first().map(f)?;
        offers.iter().all(|q| f(q) == first).then_some(first)
    };
    let time = |t: Option<wagon_bag::qos::QosTime>| {
        t.map_or(RmwDuration::INFINITE, |t| RmwDuration {
            sec: t.sec,
            nsec: t.nsec,
        })
    };
    let depth = offers
        .iter()
        .filter(|q| q.history == History::KeepLast)
        .map(|q| q.depth)
        .max()
        .unwrap_or(0)
        .max(PLAY_DEPTH);
    let merged = OfferedQos {
        history: QosHistory::KeepLast,
        depth,
        reliability: if all(&|q| q.reliability == wagon_bag::qos::Reliability::BestEffort) {
            QosReliability::BestEffort
        } else {
            QosReliability::Reliable
        },
        durability: if all(&|q| q.durability == Durability::TransientLocal) {
            QosDurability::TransientLocal
        } else {
            QosDurability::Volatile
        },
        deadline: time(agreed(&|q| q.deadline)),
        lifespan: time(agreed(&|q| q.lifespan)),
        liveliness: if all(&|q| q.liveliness == Liveliness::ManualByTopic) {
            QosLiveliness::ManualByTopic
        } else {
            QosLiveliness::Automatic
        },
        liveliness_lease_duration: time(agreed(&|q| q.liveliness_lease_duration)),
        avoid_ros_namespace_conventions: false,
    };
    let profile = merged.to_qos_profile(PLAY_DEPTH as usize);
    match profile.reliability {
        // Wait for window space as the wagon nodes do, rather than drop a message.
        Reliability::Reliable { .. } => {
            profile.reliability_reliable(WhenFull::Wait(wagon_ros::qos::PUBLISH_WAIT))
        }
        Reliability::BestEffort => profile,
    }
}

/// A played topic.
struct Played {
    /// Name in the bag.
    name: String,
    /// Name published on.
    resolved: String,
    publisher: RawPublisher,
    count: u64,
}

/// Publishes `/clock`.
struct ClockOut {
    publisher: wagon_ros::ros2_client::Publisher<Clock>,
    /// `None`: once per message.
    period: Option<Duration>,
    next: Instant,
}

impl ClockOut {
    fn publish(&self, bag_time_ns: u64) {
        if let Err(e) = self.publisher.publish(Clock {
            clock: Time::from_nanos(bag_time_ns),
        }) {
            log::warn!("cannot publish /clock: {e:?}");
        }
    }
}

/// Plays a bag as `args` says. Logs what it publishes on; returns what it did.
pub fn run(args: &PlayOptions, ros_args: &RosArgs) -> Result<PlaySummary, Box<dyn Error>> {
    args.validate()?;
    let bag = Bag::open(&args.bag)?;
    let context = context_from_env(ros_args, topics::node_names::WAGON_PLAYER)?;
    let mut node = WagonNode::new(&context, ros_args, topics::node_names::WAGON_PLAYER, &[])?;

    let wanted: BTreeSet<&str> = args.topics.iter().map(String::as_str).collect();
    for t in &wanted {
        if bag.topic(t).is_none() {
            log::warn!("{}: the bag has no topic {t}", args.bag.display());
        }
    }
    let clock_resolved = node.resolve_topic(topics::CLOCK.name);
    let mut played: Vec<Option<Played>> = Vec::new();
    for t in bag.topics() {
        let selected = wanted.is_empty() || wanted.contains(t.name.as_str());
        let resolved = node.resolve_topic(&t.name);
        if !selected {
            played.push(None);
            continue;
        }
        if args.clock.is_some() && resolved == clock_resolved {
            log::warn!("{}: not played, --clock publishes it", t.name);
            played.push(None);
            continue;
        }
        let offers = t.qos().unwrap_or_else(|e| {
            log::warn!("{}: {e}; playing with the default QoS", t.name);
            Vec::new()
        });
        let qos = playback_qos(&offers);
        match RawPublisher::new(&context, Some(&node.node), &resolved, &t.type_name, &qos) {
            Ok(publisher) => {
                log::info!(
                    "playing {} ({}, {} message(s)){}",
                    t.name,
                    t.type_name,
                    t.message_count,
                    if resolved != t.name {
                        format!(" on {resolved}")
                    } else {
                        String::new()
                    }
                );
                played.push(Some(Played {
                    name: t.name.clone(),
                    resolved,
                    publisher,
                    count: 0,
                }));
            }
            Err(e) => {
                log::warn!("{}: not played: {e}", t.name);
                played.push(None);
            }
        }
    }
    let names: BTreeSet<String> = played.iter().flatten().map(|p| p.name.clone()).collect();
    if names.is_empty() {
        return Err(format!("{}: no topic to play", args.bag.display()).into());
    }
    let mut clock = match args.clock {
        Some(hz) => Some(ClockOut {
            publisher: node.publisher(&topics::CLOCK)?,
            period: (hz > 0.0).then(|| Duration::from_secs_f64(1.0 / hz)),
            next: Instant::now(),
        }),
        None => None,
    };
    let serve = node.serve_parameters()?;
    let shutdown = wagon_ros::shutdown::on_signal()?;

    let offset_ns = (args.start_offset * 1e9).round() as u64;
    let start_ns = bag.start_time().saturating_add(offset_ns);
    let read = ReadOptions {
        topics: Some(names),
        start: Some(start_ns),
        end: None,
    };
    // Topics that will carry a message: those whose subscribers are waited for.
    let mut to_wait: BTreeSet<String> = BTreeSet::new();
    for p in played.iter().flatten() {
        let t = bag.topic(&p.name).expect("a topic of the bag");
        if t.message_count > 0 || bag.metadata().is_none() {
            to_wait.insert(p.resolved.clone());
        }
    }

    let executor = smol::Executor::new();
    executor.spawn(serve).detach();
    let rate = args.rate;
    let mut summary = PlaySummary::default();
    let outcome: Result<(), Box<dyn Error>> = smol::block_on(executor.run(async {
        let mut shutdown = Box::pin(shutdown.fuse());
        // Wait for subscribers.
        let wait = Duration::from_secs_f64(args.wait_for_subscribers);
        let give_up = Instant::now() + wait;
        let mut seen: BTreeSet<String> = BTreeSet::new();
        while !wait.is_zero() {
            seen = discover_topics(&context)
                .into_iter()
                .filter(|t| t.subscription_count > 0 && to_wait.contains(&t.name))
                .map(|t| t.name)
                .collect();
            if seen.len() == to_wait.len() || Instant::now() >= give_up {
                break;
            }
            futures::select_biased! {
                _ = shutdown.as_mut() => {
                    summary.interrupted = true;
                    return Ok(());
                }
                _ = FutureExt::fuse(Timer::after(Duration::from_millis(20))) => {}
            }
        }
        if !seen.is_empty() {
            Timer::after(SETTLE).await;
        }
        summary.unsubscribed = to_wait.difference(&seen).cloned().collect();
        if !wait.is_zero() && !summary.unsubscribed.is_empty() {
            log::info!(
                "starting without subscribers on {} (waited {} s)",
                summary.unsubscribed.join(" "),
                args.wait_for_subscribers
            );
        }

        let began = Instant::now();
        let mut warned: BTreeSet<usize> = BTreeSet::new();
        'passes: loop {
            summary.passes += 1;
            // The start of the pass: when its first message is in hand (reading the first chunk
            // takes a moment, which would otherwise make the first message late).
            let mut pass_start: Option<Instant> = None;
            let mut any = false;
            for m in bag.messages_with(read.clone()) {
                let m = m?;
                let Some(p) = played.get_mut(m.topic_index).and_then(Option::as_mut) else {
                    continue;
                };
                any = true;
                let wall0 = *pass_start.get_or_insert_with(|| {
                    let now = Instant::now();
                    if let Some(c) = clock.as_mut() {
                        c.next = now;
                    }
                    now
                });
                let bag_dt = m.log_time.saturating_sub(start_ns);
                let due = wall0 + Duration::from_secs_f64(bag_dt as f64 / 1e9 / rate);
                // Sleep (publishing /clock ticks) until the message is due.
                loop {
                    if shutdown.as_mut().now_or_never().is_some() {
                        summary.interrupted = true;
                        break 'passes;
                    }
                    let now = Instant::now();
                    let mut wake = due;
                    if let Some(c) = clock.as_mut() {
                        if let Some(period) = c.period {
                            if c.next <= now {
                                let elapsed = now.duration_since(wall0).as_secs_f64() * rate;
                                c.publish(start_ns.saturating_add((elapsed * 1e9) as u64));
                                while c.next <= now {
                                    c.next += period;
                                }
                            }
                            wake = wake.min(c.next);
                        }
                    }
                    if now >= due {
                        break;
                    }
                    if wake.saturating_duration_since(now) > SPIN {
                        futures::select_biased! {
                            _ = shutdown.as_mut() => {
                                summary.interrupted = true;
                                break 'passes;
                            }
                            _ = FutureExt::fuse(Timer::at(wake - SPIN)) => {}
                        }
                    } else {
                        while Instant::now() < wake {
                            std::hint::spin_loop();
                        }
                    }
                }
                if let Some(c) = clock.as_ref() {
                    if c.period.is_none() {
                        c.publish(m.log_time);
                    }
                }
                match p
                    .publisher
                    .async_publish_at(&m.data, Some(system_now_ns()))
                    .await
                {
                    Ok(()) => p.count += 1,
                    Err(e) => {
                        *summary.failed.entry(p.name.clone()).or_default() += 1;
                        if warned.insert(m.topic_index) {
                            log::warn!("{}: a message was not published: {e}", p.name);
                        }
                    }
                }
            }
            if !args.looping || !any {
                break;
            }
        }
        summary.elapsed = began.elapsed();
        Ok(())
    }));
    outcome?;
    let give_up = Instant::now() + ACK_WAIT;
    for p in played.iter().flatten() {
        let left = give_up.saturating_duration_since(Instant::now());
        match p.publisher.wait_for_acknowledgments(left) {
            Ok(true) => {}
            Ok(false) => log::warn!(
                "{}: not every subscriber acknowledged the last messages within {} s",
                p.name,
                ACK_WAIT.as_secs()
            ),
            Err(e) => log::warn!("{e}"),
        }
    }
    for p in played.into_iter().flatten() {
        summary.published.insert(p.name, p.count);
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wagon_bag::qos::QosTime;
    use wagon_ros::ros2_client::qos::{Durability as D, History as H};

    #[test]
    fn a_library_callers_bad_number_is_refused_before_dds_naming_the_flag() {
        type Spoil = fn(&mut PlayOptions);
        let cases: [(&str, Spoil); 5] = [
            ("--rate", |o| o.rate = 0.0),
            ("--rate", |o| o.rate = f64::INFINITY),
            ("--start-offset", |o| o.start_offset = -1.0),
            ("--clock", |o| o.clock = Some(f64::NAN)),
            ("--wait-for-subscribers", |o| o.wait_for_subscribers = -0.5),
        ];
        assert_eq!(PlayOptions::new("bag").validate(), Ok(()));
        for (flag, spoil) in cases {
            let mut options = PlayOptions::new("no/such/bag");
            spoil(&mut options);
            let e = run(&options, &RosArgs::default()).unwrap_err().to_string();
            assert!(e.starts_with(&format!("{flag}: ")), "{flag}: {e}");
        }
    }

    #[test]
    fn qos_of_a_replayed_topic() {
        // No profile (old bags): reliable, volatile, depth 100.
        let q = playback_qos(&[]);
        assert!(matches!(q.reliability, Reliability::Reliable { .. }));
        assert_eq!(q.durability, D::Volatile);
        assert_eq!(q.history, H::KeepLast { depth: 100 });
        assert_eq!(
            (q.deadline, q.lifespan, q.liveliness_lease),
            (None, None, None)
        );

        // The talker fixture's /rosout: history unknown, transient local, lifespan 10 s.
        let rosout = Qos {
            history: History::Unknown,
            depth: 0,
            durability: Durability::TransientLocal,
            lifespan: QosTime { sec: 10, nsec: 0 },
            deadline: QosTime::UNSPECIFIED,
            liveliness_lease_duration: QosTime::UNSPECIFIED,
            ..Qos::reliable_volatile(0)
        };
        let q = playback_qos(&[rosout]);
        assert_eq!(q.durability, D::TransientLocal);
        assert_eq!(q.lifespan, Some(Duration::from_secs(10)));
        assert_eq!(q.deadline, None);
        assert_eq!(q.history, H::KeepLast { depth: 100 });

        // Mixed offers: reliable (serves both kinds of readers), volatile; deeper history kept.
        let best_effort = Qos {
            reliability: wagon_bag::qos::Reliability::BestEffort,
            ..Qos::reliable_volatile(500)
        };
        let q = playback_qos(&[best_effort, rosout]);
        assert!(matches!(q.reliability, Reliability::Reliable { .. }));
        assert_eq!(q.durability, D::Volatile);
        assert_eq!(q.history, H::KeepLast { depth: 500 });
        assert_eq!(q.lifespan, None, "offers disagree on the lifespan");
        let q = playback_qos(&[best_effort]);
        assert_eq!(q.reliability, Reliability::BestEffort);
    }
}

//! `wagon_bag record`: the ROS 2 node `/wagon_recorder`, which records topics into a bag as
//! `ros2 bag record -s mcap` does.
//!
//! * Topics: those named (`--topics`, resolved and remapped as `--ros-args` says), or with
//!   `--all` every topic discovered on the domain. Discovery keeps running while recording
//!   (every `--polling-interval`), so topics that appear later are added as their first
//!   publisher is seen. `--all` leaves out ROS internals ([`INTERNAL_TOPICS`]) and hidden topics
//!   (a name token starting with `_`) unless asked (`--include-internal`,
//!   `--include-hidden-topics`) or named with `--topics`. A topic is subscribed once, with the
//!   type of the first publisher seen; publishers of another type on the same name are reported
//!   and not recorded.
//! * Each topic is read by a [`RawSubscription`] (the bytes as they arrived) with the QoS its
//!   publishers offer ([`adapt_request_to_offers`]: reliable unless one offers best effort,
//!   transient local only if all do) and a deep history (`--reader-depth`, default
//!   [`DEFAULT_READER_DEPTH`]): keep-last publishers do not wait for the recorder, and a reader
//!   that falls behind by more than its depth, or more than a publisher keeps for it, loses the
//!   oldest samples; [`Continuity`] finds them from the publishers' sequence numbers, and they are
//!   reported (a warning, and `lost N messages on TOPIC` at the end). A task per topic takes
//!   each sample as it arrives and queues it (unbounded) for the bag writer, so the depth only
//!   has to cover the time the recorder's thread is held up (a slow disk write, the machine
//!   being busy): 100 000 samples is 100 s of a 1 kHz topic. The depth also bounds memory:
//!   RustDDS keeps samples in its topic cache, taken or not, up to the reader's depth (about
//!   500 B per small message, measured: 17 MB for 34 000 messages), so a deeper history costs
//!   memory on long recordings (at 1 000 000, up to ~0.5 GB per busy topic). `KeepAll` is not
//!   used: without resource limits RustDDS caps it at 64 samples.
//! * Written with [`BagWriter`]: schema from [`wagon_msgs::msg::ros2msg_definition`] when the type
//!   is known (else an empty schema, as rosbag2 writes for a type it has no definition of), the
//!   offered QoS profiles (as rosbag2 v9 records them: [`wagon_bag::qos`]), the type hash the
//!   publishers announce (else [`wagon_bag::known_type_hash`]), log time = when DDS received the
//!   sample, publish time = the writer's source timestamp ([`crate::sample`], the path `wagon run`
//!   shares).
//! * Ends on SIGINT / SIGTERM or after `--max-duration`: stops reading, writes what was already
//!   received (nothing is dropped: the queue and every reader's cache are drained), finishes the
//!   bag (summary, indexes, `metadata.yaml`) and returns. Complete chunks reach the file every
//!   `--flush-interval` (and every `--chunk-size` bytes), so a recorder killed with SIGKILL leaves
//!   a file [`wagon_bag::recover()`] gets them back from.

use std::collections::{BTreeMap, BTreeSet};
use std::error::Error;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use futures::{FutureExt, StreamExt};
use smol::Timer;
use wagon_msgs::topics;

use crate::args::{check_non_negative, check_positive, InvalidOption};
use wagon_ros::node::WagonNode;
use wagon_ros::raw::{adapt_request_to_offers, discover_topics, RawMessage};
use wagon_ros::raw::{OfferedQos, QosDurability, QosReliability, RawSubscription};
use wagon_ros::ros2_client::qos::{Durability, Reliability};
use wagon_ros::ros2_client::QosProfile;
use wagon_ros::{context_from_env, RosArgs};

use crate::sample::{topic_spec, write_sample, BagTopics};
use wagon_bag::metadata::BagMetadata;
use wagon_bag::writer::{BagWriter, Compression, TopicId, WriterOptions, DEFAULT_CHUNK_SIZE};

/// Default history depth of the recorder's readers (see the [module docs](self)).
pub const DEFAULT_READER_DEPTH: usize = 100_000;

/// Default age at which the open chunk is finished so that it reaches the file, s.
pub const DEFAULT_FLUSH_INTERVAL_S: f64 = 1.0;

/// Default interval between looks for new topics and publishers, ms.
pub const DEFAULT_POLLING_INTERVAL_MS: u64 = 100;

/// ROS topics `--all` does not record unless asked: every node publishes them.
pub const INTERNAL_TOPICS: [&str; 2] = ["/rosout", "/parameter_events"];

/// What to record, and how ([`run`]): the options of `wagon_bag record`, whose command line
/// (`wagon_bag_cli`) fills them in. [`Default`] gives the defaults of the command.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordOptions {
    /// The bag directory to write (`None`: [`default_bag_name`], as ros2 bag record).
    pub output: Option<PathBuf>,
    /// Topics to record (resolved like a node's topics: relative names under `/`).
    pub topics: Vec<String>,
    /// Record every topic discovered, also those that appear while recording.
    pub all: bool,
    /// With `all`, also record /rosout and /parameter_events ([`INTERNAL_TOPICS`]).
    pub include_internal: bool,
    /// With `all`, also record hidden topics (a name token starting with `_`).
    pub include_hidden_topics: bool,
    /// Chunk compression.
    pub compression: Compression,
    /// Replace the output directory if it exists and is not empty.
    pub overwrite: bool,
    /// Stop after this many seconds (`None`: until SIGINT/SIGTERM).
    pub max_duration: Option<f64>,
    /// Finish the open chunk once it is this old, s, so that it reaches the file (0: by size
    /// only). Default [`DEFAULT_FLUSH_INTERVAL_S`].
    pub flush_interval: f64,
    /// Finish a chunk once it holds this many bytes of records. Default [`DEFAULT_CHUNK_SIZE`].
    pub chunk_size: u64,
    /// History depth of each topic's reader. Default [`DEFAULT_READER_DEPTH`].
    pub reader_depth: usize,
    /// How often to look for new topics and publishers, ms. Default
    /// [`DEFAULT_POLLING_INTERVAL_MS`].
    pub polling_interval: u64,
}

impl RecordOptions {
    /// Every number in range, or the error naming the first option that is not (as its flag).
    /// [`run`] calls it first.
    pub fn validate(&self) -> Result<(), InvalidOption> {
        if let Some(s) = self.max_duration {
            check_positive("--max-duration", s)?;
        }
        check_non_negative("--flush-interval", self.flush_interval)?;
        if self.reader_depth == 0 {
            return Err(InvalidOption {
                option: "--reader-depth",
                value: 0.0,
                expected: "at least 1",
            });
        }
        Ok(())
    }
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            output: None,
            topics: Vec::new(),
            all: false,
            include_internal: false,
            include_hidden_topics: false,
            compression: Compression::default(),
            overwrite: false,
            max_duration: None,
            flush_interval: DEFAULT_FLUSH_INTERVAL_S,
            chunk_size: DEFAULT_CHUNK_SIZE,
            reader_depth: DEFAULT_READER_DEPTH,
            polling_interval: DEFAULT_POLLING_INTERVAL_MS,
        }
    }
}

/// Why a recording ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// SIGINT or SIGTERM.
    Signal,
    /// `--max-duration` elapsed.
    MaxDuration,
}

/// What a recording wrote.
#[derive(Debug, Clone)]
pub struct RecordSummary {
    /// The bag directory.
    pub dir: PathBuf,
    /// Its metadata (as in `metadata.yaml`).
    pub metadata: BagMetadata,
    pub stopped_by: StopReason,
    /// Named topics that never had a publisher.
    pub never_seen: Vec<String>,
    /// Messages that were published while the recorder was subscribed but never reached it, per
    /// topic (only topics that lost some): see [`Continuity`].
    pub lost: BTreeMap<String, u64>,
}

/// Finds the messages a recorder never received from each publisher's sequence numbers. A DDS
/// writer numbers its samples 1, 2, 3, …; a reliable one sends a GAP for those it no longer
/// holds, so numbers missing between the first and the last seen from one writer are samples
/// lost: the recorder fell further behind than the publisher keeps samples for it (a stalled or
/// starved recorder), or than its own `--reader-depth`. After a stall RustDDS may deliver a
/// repaired sample after newer ones; it is then no longer counted as lost. What a publisher
/// sent before the recorder matched it is not counted.
#[derive(Debug, Default)]
pub struct Continuity {
    writers: std::collections::HashMap<(TopicId, [u8; 16]), SeenFrom>,
}

#[derive(Debug, Clone, Copy)]
struct SeenFrom {
    first: i64,
    last: i64,
    received: u64,
}

impl SeenFrom {
    fn missing(&self) -> u64 {
        ((self.last - self.first + 1) as u64).saturating_sub(self.received)
    }
}

impl Continuity {
    /// Notes sample `sequence_number` of writer `writer` on `topic`; returns how many numbers
    /// of that writer it skipped past (not yet received; they may still arrive late).
    pub fn see(&mut self, topic: TopicId, writer: [u8; 16], sequence_number: i64) -> u64 {
        let seen = self.writers.entry((topic, writer)).or_insert(SeenFrom {
            first: sequence_number,
            last: sequence_number - 1,
            received: 0,
        });
        if sequence_number == seen.last {
            return 0; // a repeat
        }
        seen.received += 1;
        if sequence_number < seen.first {
            // Older than the first one seen: the range starts earlier.
            seen.first = sequence_number;
            return 0;
        }
        let skipped = (sequence_number - seen.last - 1).max(0) as u64;
        seen.last = seen.last.max(sequence_number);
        skipped
    }

    /// Messages on `topic` missing so far: numbers between the first and the last seen from each
    /// of its writers that never arrived.
    pub fn lost(&self, topic: TopicId) -> u64 {
        self.writers
            .iter()
            .filter(|((t, _), _)| *t == topic)
            .map(|(_, s)| s.missing())
            .sum()
    }
}

/// The default bag directory name, as `ros2 bag record` makes it (local time).
pub fn default_bag_name() -> PathBuf {
    PathBuf::from(timestamped_name("rosbag2"))
}

/// `prefix` and the local time as `ros2 bag record` writes it into a bag's name:
/// `prefix_YYYY_MM_DD-HH_MM_SS`.
pub fn timestamped_name(prefix: &str) -> String {
    format!(
        "{prefix}_{}",
        chrono::Local::now().format("%Y_%m_%d-%H_%M_%S")
    )
}

/// Whether a topic is hidden (a token starting with `_`), as rosbag2 decides it.
pub fn is_hidden_topic(name: &str) -> bool {
    name.split('/').any(|token| token.starts_with('_'))
}

/// What to record.
#[derive(Debug, Clone)]
struct Selection {
    named: BTreeSet<String>,
    all: bool,
    include_internal: bool,
    include_hidden: bool,
}

impl Selection {
    fn wants(&self, name: &str) -> bool {
        if self.named.contains(name) {
            return true;
        }
        self.all
            && (self.include_internal || !INTERNAL_TOPICS.contains(&name))
            && (self.include_hidden || !is_hidden_topic(name))
    }
}

/// A topic being recorded.
struct Recorded {
    type_name: String,
    subscription: Arc<RawSubscription>,
    task: Option<smol::Task<()>>,
}

/// Whether a reader with `requested` QoS matches every one of `offers` (reliability and
/// durability: what decides matching between ROS publishers and subscriptions).
fn compatible(requested: &QosProfile, offers: &[OfferedQos]) -> bool {
    let reliable = matches!(requested.reliability, Reliability::Reliable { .. });
    let transient = requested.durability == Durability::TransientLocal;
    offers.iter().all(|o| {
        (!reliable || o.reliability != QosReliability::BestEffort)
            && (!transient || o.durability != QosDurability::Volatile)
    })
}

fn describe(q: &QosProfile) -> &'static str {
    match (
        matches!(q.reliability, Reliability::Reliable { .. }),
        q.durability == Durability::TransientLocal,
    ) {
        (true, true) => "reliable, transient local",
        (true, false) => "reliable, volatile",
        (false, true) => "best effort, transient local",
        (false, false) => "best effort, volatile",
    }
}

/// Writes `m` into the bag, noting (and warning of, throttled) samples of its writer that never
/// arrived.
fn keep(
    writer: &mut BagWriter,
    continuity: &mut Continuity,
    throttle: &mut wagon_msgs::faults::Throttle,
    id: TopicId,
    m: &RawMessage,
) -> Result<(), Box<dyn Error>> {
    let skipped = continuity.see(id, m.writer_guid.to_bytes(), m.sequence_number);
    if skipped > 0 {
        let topic = writer.topic_name(id);
        throttle.log(
            log::Level::Warn,
            topic,
            format_args!(
                "{topic}: {skipped} messages before #{} of publisher {:?} are missing (the \
                 recorder fell behind what the publisher keeps for it); {} missing on this topic",
                m.sequence_number,
                m.writer_gid(),
                continuity.lost(id)
            ),
        );
    }
    write_sample(writer, id, m)?;
    Ok(())
}

/// Records as `args` says until SIGINT/SIGTERM or `--max-duration`. Logs what it subscribes
/// to; returns what it wrote.
pub fn run(args: &RecordOptions, ros_args: &RosArgs) -> Result<RecordSummary, Box<dyn Error>> {
    if args.topics.is_empty() && !args.all {
        return Err("nothing to record: name topics with --topics or record all with --all".into());
    }
    args.validate()?;
    // Names and the bag first: what is refused is reported before DDS is opened.
    let default_name = topics::node_names::WAGON_RECORDER;
    let node_name = ros_args.node_name(default_name);
    let namespace = ros_args.namespace(default_name, "/");
    let selection = Selection {
        named: args
            .topics
            .iter()
            .map(|t| ros_args.resolve_topic(&node_name, &namespace, t))
            .collect(),
        all: args.all,
        include_internal: args.include_internal,
        include_hidden: args.include_hidden_topics,
    };
    for t in &selection.named {
        wagon_ros::raw::ros_to_dds_topic_name(t)?;
    }
    let options = WriterOptions {
        compression: args.compression,
        chunk_size: args.chunk_size,
        flush_interval: (args.flush_interval > 0.0)
            .then(|| Duration::from_secs_f64(args.flush_interval)),
        overwrite: args.overwrite,
        ..WriterOptions::default()
    };
    let dir = args.output.clone().unwrap_or_else(default_bag_name);
    let mut writer = BagWriter::create(&dir, options).map_err(|e| -> Box<dyn Error> {
        match e {
            wagon_bag::BagError::NotEmpty { path } => format!(
                "{}: exists and is not empty (give --overwrite to replace it)",
                path.display()
            )
            .into(),
            e => e.into(),
        }
    })?;
    let context = context_from_env(ros_args, default_name)?;
    let mut node = WagonNode::new(&context, ros_args, default_name, &[])?;
    let serve = node.serve_parameters()?;
    let shutdown = wagon_ros::shutdown::on_signal()?;
    log::info!(
        "{} recording into {} ({})",
        node.fully_qualified_name(),
        writer.dir().display(),
        if selection.all {
            "all topics".to_string()
        } else {
            selection
                .named
                .iter()
                .cloned()
                .collect::<Vec<_>>()
                .join(" ")
        }
    );

    let executor = smol::Executor::new();
    executor.spawn(serve).detach();
    let (tx, rx) = smol::channel::unbounded::<(TopicId, RawMessage)>();
    let mut recorded: BTreeMap<String, (TopicId, Recorded)> = BTreeMap::new();
    let mut bag_topics = BagTopics::default();
    let mut refused: BTreeSet<(String, String)> = BTreeSet::new();
    let mut continuity = Continuity::default();
    let mut throttle = wagon_msgs::faults::Throttle::default();
    let poll = Duration::from_millis(args.polling_interval.max(1));
    let started = Instant::now();
    let deadline = args
        .max_duration
        .map(|s| started + Duration::from_secs_f64(s));

    let outcome: Result<StopReason, Box<dyn Error>> = smol::block_on(executor.run(async {
        let mut shutdown = Box::pin(shutdown.fuse());
        let mut next_poll = Instant::now();
        let stopped_by = loop {
            let now = Instant::now();
            if now >= next_poll {
                for topic in discover_topics(&context) {
                    if topic.publishers.is_empty() || !selection.wants(&topic.name) {
                        continue;
                    }
                    if let Some((_, r)) = recorded.get(&topic.name) {
                        if r.type_name != topic.type_name
                            && refused.insert((topic.name.clone(), topic.type_name.clone()))
                        {
                            log::warn!(
                                "{} is recorded with type {}; its publishers of type {} are not recorded",
                                topic.name,
                                r.type_name,
                                topic.type_name
                            );
                        } else if r.type_name == topic.type_name
                            && !compatible(r.subscription.qos(), &topic.offered_qos())
                            && refused.insert((topic.name.clone(), "qos".to_string()))
                        {
                            log::warn!(
                                "{}: a publisher that appeared later offers a QoS the recorder's \
                                 reader (subscribed {}) does not match; its messages are not \
                                 recorded",
                                topic.name,
                                describe(r.subscription.qos())
                            );
                        }
                        continue;
                    }
                    let offers = topic.offered_qos();
                    let qos = adapt_request_to_offers(&offers, args.reader_depth);
                    let subscription = match RawSubscription::new(
                        &context,
                        Some(&node.node),
                        &topic.name,
                        &topic.type_name,
                        &qos,
                    ) {
                        Ok(s) => Arc::new(s),
                        Err(e) => {
                            if refused.insert((topic.name.clone(), topic.type_name.clone())) {
                                log::warn!("cannot subscribe to {}: {e}", topic.name);
                            }
                            continue;
                        }
                    };
                    let id = bag_topics.register(&mut writer, &topic.name, || topic_spec(&topic))?;
                    let reading = subscription.clone();
                    let tx = tx.clone();
                    let name = topic.name.clone();
                    let task = executor.spawn(async move {
                        let mut samples = std::pin::pin!(reading.async_stream());
                        while let Some(sample) = samples.next().await {
                            match sample {
                                // Unbounded: never waits, so a cancelled task loses nothing it took.
                                Ok(m) => {
                                    if tx.try_send((id, m)).is_err() {
                                        break;
                                    }
                                }
                                Err(e) => log::warn!("{name}: {e}"),
                            }
                        }
                    });
                    log::info!(
                        "recording {} ({}, {} publisher(s), {})",
                        topic.name,
                        topic.type_name,
                        topic.publishers.len(),
                        describe(&qos)
                    );
                    recorded.insert(
                        topic.name.clone(),
                        (
                            id,
                            Recorded {
                                type_name: topic.type_name.clone(),
                                subscription,
                                task: Some(task),
                            },
                        ),
                    );
                }
                writer.flush_if_due()?;
                next_poll = Instant::now() + poll;
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                break StopReason::MaxDuration;
            }
            let wake = deadline.map_or(next_poll, |d| d.min(next_poll));
            futures::select_biased! {
                _ = shutdown.as_mut() => break StopReason::Signal,
                m = rx.recv().fuse() => {
                    if let Ok((id, m)) = m {
                        keep(&mut writer, &mut continuity, &mut throttle, id, &m)?;
                        // Whatever else is queued, without going round the loop.
                        while let Ok((id, m)) = rx.try_recv() {
                            keep(&mut writer, &mut continuity, &mut throttle, id, &m)?;
                        }
                    }
                }
                _ = FutureExt::fuse(Timer::at(wake)) => {}
            }
        };
        // Stop the readers' tasks, then write what they queued and what is still in the readers.
        for (_, r) in recorded.values_mut() {
            if let Some(task) = r.task.take() {
                task.cancel().await;
            }
        }
        while let Ok((id, m)) = rx.try_recv() {
            keep(&mut writer, &mut continuity, &mut throttle, id, &m)?;
        }
        for (id, r) in recorded.values() {
            while let Some(m) = r.subscription.take()? {
                keep(&mut writer, &mut continuity, &mut throttle, *id, &m)?;
            }
        }
        Ok(stopped_by)
    }));
    let stopped_by = match outcome {
        Ok(s) => s,
        Err(e) => {
            // Keep what was written: the bag is finished (complete and indexed) on the way out.
            if let Err(f) = writer.finish() {
                log::error!("finishing the bag after an error: {f}");
            }
            return Err(e);
        }
    };
    let never_seen: Vec<String> = selection
        .named
        .iter()
        .filter(|t| !recorded.contains_key(*t))
        .cloned()
        .collect();
    for t in &never_seen {
        log::warn!("{t}: no publisher was seen; not recorded");
    }
    let lost: BTreeMap<String, u64> = recorded
        .iter()
        .map(|(name, (id, _))| (name.clone(), continuity.lost(*id)))
        .filter(|(_, n)| *n > 0)
        .collect();
    for (t, n) in &lost {
        log::warn!("{t}: {n} messages were published but never reached the recorder");
    }
    drop(recorded);
    let metadata = writer.finish()?;
    Ok(RecordSummary {
        dir,
        metadata,
        stopped_by,
        never_seen,
        lost,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_library_callers_bad_number_is_refused_before_dds_naming_the_flag() {
        type Spoil = fn(&mut RecordOptions);
        let cases: [(&str, Spoil); 4] = [
            ("--max-duration", |o| o.max_duration = Some(0.0)),
            ("--max-duration", |o| o.max_duration = Some(f64::NAN)),
            ("--flush-interval", |o| o.flush_interval = -1.0),
            ("--reader-depth", |o| o.reader_depth = 0),
        ];
        let output = std::env::temp_dir().join(format!("wagon_bag_refused_{}", std::process::id()));
        for (flag, spoil) in cases {
            let mut options = RecordOptions {
                output: Some(output.clone()),
                all: true,
                ..RecordOptions::default()
            };
            assert_eq!(options.validate(), Ok(()));
            spoil(&mut options);
            let e = run(&options, &RosArgs::default()).unwrap_err().to_string();
            assert!(e.starts_with(&format!("{flag}: ")), "{flag}: {e}");
            assert!(
                !output.exists(),
                "{flag}: a refused recording wrote {output:?}"
            );
        }
    }

    #[test]
    fn continuity_counts_the_numbers_each_writer_skipped() {
        // Two topics of a bag (TopicId has no public constructor).
        let tmp = std::env::temp_dir().join(format!("wagon_bag_continuity_{}", std::process::id()));
        let mut w = BagWriter::create(&tmp, WriterOptions::default()).unwrap();
        let spec =
            |name: &str| wagon_bag::TopicSpec::new(name, "std_msgs/msg/Empty", String::new());
        let (a, b) = (
            w.add_topic(spec("/a")).unwrap(),
            w.add_topic(spec("/b")).unwrap(),
        );
        drop(w);
        let _ = std::fs::remove_dir_all(&tmp);
        let (w1, w2) = ([1; 16], [2; 16]);
        let mut c = Continuity::default();
        // Joined late: the first number seen is not a loss.
        assert_eq!(c.see(a, w1, 41), 0);
        assert_eq!(c.see(a, w1, 42), 0);
        assert_eq!(c.see(a, w1, 50), 7);
        assert_eq!(c.lost(a), 7);
        // Another writer on the same topic has numbers of its own.
        assert_eq!(c.see(a, w2, 1), 0);
        assert_eq!(c.see(a, w2, 3), 1);
        assert_eq!(c.lost(a), 8);
        // A repeat is not a loss; a late (repaired) sample is no longer one.
        assert_eq!(c.see(a, w1, 50), 0);
        assert_eq!(c.see(a, w1, 45), 0);
        assert_eq!(c.lost(a), 7);
        assert_eq!(c.see(a, w1, 51), 0);
        assert_eq!(c.lost(a), 7);
        assert_eq!(c.see(b, w1, 1), 0);
        assert_eq!(c.lost(b), 0);
    }

    #[test]
    fn selection() {
        let s = Selection {
            named: ["/rosout".to_string(), "/a".to_string()].into(),
            all: false,
            include_internal: false,
            include_hidden: false,
        };
        assert!(s.wants("/a") && s.wants("/rosout") && !s.wants("/b"));
        let all = Selection {
            named: BTreeSet::new(),
            all: true,
            include_internal: false,
            include_hidden: false,
        };
        assert!(all.wants("/b") && all.wants("/wagon/state"));
        assert!(!all.wants("/rosout") && !all.wants("/parameter_events"));
        assert!(!all.wants("/_hidden/x") && !all.wants("/a/_x"));
        let everything = Selection {
            include_internal: true,
            include_hidden: true,
            ..all
        };
        assert!(everything.wants("/rosout") && everything.wants("/_hidden/x"));
    }

    #[test]
    fn default_bag_name_is_that_of_ros2_bag_record() {
        let name = default_bag_name().to_string_lossy().into_owned();
        assert!(name.starts_with("rosbag2_") && name.len() == "rosbag2_2025_01_01-00_00_00".len());
    }

    #[test]
    fn qos_compatibility() {
        let offer = |reliability, durability| OfferedQos {
            history: wagon_ros::raw::QosHistory::Unknown,
            depth: 0,
            reliability,
            durability,
            deadline: wagon_ros::raw::RmwDuration::INFINITE,
            lifespan: wagon_ros::raw::RmwDuration::INFINITE,
            liveliness: wagon_ros::raw::QosLiveliness::Automatic,
            liveliness_lease_duration: wagon_ros::raw::RmwDuration::INFINITE,
            avoid_ros_namespace_conventions: false,
        };
        let rel = offer(QosReliability::Reliable, QosDurability::Volatile);
        let be = offer(QosReliability::BestEffort, QosDurability::Volatile);
        let latched = offer(QosReliability::Reliable, QosDurability::TransientLocal);
        let reader = adapt_request_to_offers(&[rel], 10);
        assert!(compatible(&reader, &[rel, latched]));
        assert!(!compatible(&reader, &[rel, be]));
        assert_eq!(describe(&reader), "reliable, volatile");
        let reader = adapt_request_to_offers(&[rel, be], 10);
        assert!(compatible(&reader, &[rel, be, latched]));
        assert_eq!(describe(&reader), "best effort, volatile");
        let reader = adapt_request_to_offers(&[latched], 10);
        assert_eq!(describe(&reader), "reliable, transient local");
        assert!(!compatible(&reader, &[latched, rel]));
    }
}

//! [`Bag`]: reading a bag — a rosbag2 directory (`metadata.yaml` versions 1–9 and its MCAP
//! files), a directory with MCAP files and no `metadata.yaml`, or a bare `.mcap` file — written by
//! rosbag2 or by [`crate::BagWriter`].
//!
//! Opening scans each file's top-level records (reading record headers and seeking over chunk data); messages are read chunk
//! by chunk and merged in log-time order, so memory holds only the chunks whose time ranges
//! overlap the current message (one chunk for a recording written in time order).
//!
//! A damaged file is refused with an error naming the file and the damage: a file that ends early
//! ([`BagError::Truncated`], what a killed writer leaves), a chunk that does not decompress or
//! fails its CRC ([`BagError::CorruptChunk`], reported by the message iterator when it reaches
//! it), a record that cannot be read. With [`OpenOptions::salvage`] the bag opens anyway: every
//! chunk is checked at open, damaged ones are skipped with a warning (see [`Bag::issues`]), and the
//! topics, counts and times are those of what can be read.

use std::any::Any;
use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap, HashMap, VecDeque};
use std::fmt;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{io_err, BagError, Result};
use crate::mcapfile::{self, Block, BlockKind, ChannelDef, ChunkContent, ProblemKind, Scan};
use crate::metadata::BagMetadata;
use crate::qos::{parse_qos_profiles, Qos};

/// How to open a bag.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OpenOptions {
    /// Open a damaged bag: read every chunk at open, skip (with a warning) the chunks that do not
    /// decompress or fail their CRC and whatever follows a truncation, and report the counts and
    /// times of what is left.
    pub salvage: bool,
}

impl OpenOptions {
    pub fn salvage(salvage: bool) -> OpenOptions {
        OpenOptions { salvage }
    }
}

/// A topic of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    pub name: String,
    /// `pkg/msg/Type` (older bags: `pkg/Type`).
    pub type_name: String,
    /// `cdr`.
    pub serialization_format: String,
    /// Offered QoS profiles as YAML text, as stored (see [`TopicInfo::qos`]).
    pub offered_qos_profiles: String,
    /// RIHS01 hash, or empty.
    pub type_description_hash: String,
    pub message_count: u64,
    /// Schema encoding (`ros2msg`, `ros2idl`), empty when the file has no schema.
    pub definition_encoding: String,
    /// The schema text (the complete message definition).
    pub definition: String,
}

impl TopicInfo {
    /// The offered QoS profiles, parsed.
    pub fn qos(&self) -> std::result::Result<Vec<Qos>, String> {
        parse_qos_profiles(&self.offered_qos_profiles)
    }
}

/// A message read from a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMessage {
    pub topic: Arc<str>,
    /// Index of the topic in [`Bag::topics`].
    pub topic_index: usize,
    /// Receive time (ns).
    pub log_time: u64,
    /// Send time (ns); rosbag2 before Jazzy writes the receive time here too.
    pub publish_time: u64,
    pub sequence: u32,
    /// The serialized message (CDR with its encapsulation header).
    pub data: Vec<u8>,
}

/// What [`Bag::messages_with`] reads.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// Only these topics (all when `None`).
    pub topics: Option<BTreeSet<String>>,
    /// Only messages with `log_time >= start`.
    pub start: Option<u64>,
    /// Only messages with `log_time < end`.
    pub end: Option<u64>,
}

/// What kind of damage an [`Issue`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IssueKind {
    /// The file ends early (or a chunk was never finished); nothing after `offset` is read.
    Truncated,
    /// A chunk that does not decompress, fails its CRC or has a broken header; skipped.
    CorruptChunk,
    /// A record that cannot be parsed; skipped.
    BadRecord,
    /// Garbage where a record should start; nothing after `offset` is read.
    Unreadable,
}

/// Damage found in a bag opened with [`OpenOptions::salvage`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issue {
    pub file: PathBuf,
    pub offset: u64,
    pub kind: IssueKind,
    pub detail: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.detail)
    }
}

/// A chunk of one of the bag's files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChunkInfo {
    pub file: PathBuf,
    /// Offset of the chunk record.
    pub offset: u64,
    /// Record length, opcode and length field included.
    pub length: u64,
    /// File range of the (compressed) chunk data.
    pub data_offset: u64,
    pub data_length: u64,
    pub compression: String,
    pub uncompressed_size: u64,
    /// Log time range of its messages (0, 0 for a chunk without messages).
    pub start_time: u64,
    pub end_time: u64,
}

struct BagFile {
    scan: Scan,
    /// Channel id → topic index.
    channel_topic: HashMap<u16, usize>,
    /// Offsets of blocks found damaged at open (salvage).
    bad_blocks: BTreeSet<u64>,
}

/// An open bag. See the [module docs](self).
pub struct Bag {
    path: PathBuf,
    dir: Option<PathBuf>,
    metadata: Option<BagMetadata>,
    files: Vec<BagFile>,
    topics: Vec<TopicInfo>,
    topic_names: Vec<Arc<str>>,
    start: u64,
    end: u64,
    message_count: u64,
    options: OpenOptions,
    issues: Vec<Issue>,
    message_compression: bool,
}

impl fmt::Debug for Bag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Bag")
            .field("path", &self.path)
            .field("files", &self.files())
            .field("topics", &self.topics)
            .field("message_count", &self.message_count)
            .finish_non_exhaustive()
    }
}

/// Deep-scan totals of one file.
#[derive(Default)]
struct Counts {
    per_channel: BTreeMap<u16, u64>,
    bounds: Option<(u64, u64)>,
}

fn problem_error(scan: &Scan, p: &mcapfile::Problem) -> BagError {
    let path = scan.path.clone();
    match p.kind {
        ProblemKind::Truncated => BagError::Truncated {
            path,
            detail: p.detail.clone(),
        },
        ProblemKind::BadChunk => BagError::CorruptChunk {
            path,
            offset: p.offset,
            detail: p.detail.clone(),
        },
        ProblemKind::BadRecord | ProblemKind::Unreadable => BagError::Malformed {
            path,
            detail: format!(
                "{} (open with OpenOptions {{ salvage: true, .. }} to read the rest)",
                p.detail
            ),
        },
    }
}

impl Bag {
    /// Opens a bag directory or an `.mcap` file, refusing damaged files.
    pub fn open(path: impl AsRef<Path>) -> Result<Bag> {
        Bag::open_with(path, OpenOptions::default())
    }

    /// Opens a bag directory or an `.mcap` file.
    pub fn open_with(path: impl AsRef<Path>, options: OpenOptions) -> Result<Bag> {
        let path = path.as_ref().to_path_buf();
        let meta = std::fs::metadata(&path).map_err(io_err(&path))?;
        let (dir, metadata, file_paths) = if meta.is_dir() {
            let yaml = path.join("metadata.yaml");
            if yaml.is_file() {
                let text = std::fs::read_to_string(&yaml).map_err(io_err(&yaml))?;
                let m = BagMetadata::from_yaml(&text).map_err(|detail| BagError::Metadata {
                    path: yaml.clone(),
                    detail,
                })?;
                if m.storage_identifier != "mcap" {
                    return Err(BagError::Unsupported {
                        path: yaml,
                        detail: format!("storage `{}` (only mcap is read)", m.storage_identifier),
                    });
                }
                if m.compression_mode.eq_ignore_ascii_case("file") {
                    return Err(BagError::Unsupported {
                        path: yaml,
                        detail: format!(
                            "file compression ({}): decompress the files first",
                            m.compression_format
                        ),
                    });
                }
                if m.compression_mode.eq_ignore_ascii_case("message")
                    && m.compression_format != "zstd"
                {
                    return Err(BagError::Unsupported {
                        path: yaml,
                        detail: format!("message compression `{}`", m.compression_format),
                    });
                }
                let mut files = Vec::new();
                for rel in &m.relative_file_paths {
                    let direct = path.join(rel);
                    // Before version 4 the paths include the bag directory's name.
                    let by_name = Path::new(rel).file_name().map(|n| path.join(n));
                    let found = if direct.is_file() {
                        direct
                    } else if let Some(p) = by_name.filter(|p| p.is_file()) {
                        p
                    } else {
                        return Err(BagError::MissingFile {
                            metadata: yaml,
                            file: direct,
                        });
                    };
                    files.push(found);
                }
                (Some(path.clone()), Some(m), files)
            } else {
                let mut files: Vec<PathBuf> = std::fs::read_dir(&path)
                    .map_err(io_err(&path))?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "mcap"))
                    .collect();
                files.sort();
                if files.is_empty() {
                    return Err(BagError::NoBag { path });
                }
                (Some(path.clone()), None, files)
            }
        } else {
            (None, None, vec![path.clone()])
        };

        let mut issues = Vec::new();
        let mut files = Vec::new();
        for p in &file_paths {
            let scan = mcapfile::scan(p)?;
            for problem in &scan.problems {
                if !options.salvage {
                    return Err(problem_error(&scan, problem));
                }
                let issue = Issue {
                    file: scan.path.clone(),
                    offset: problem.offset,
                    kind: match problem.kind {
                        ProblemKind::Truncated => IssueKind::Truncated,
                        ProblemKind::BadChunk => IssueKind::CorruptChunk,
                        ProblemKind::BadRecord => IssueKind::BadRecord,
                        ProblemKind::Unreadable => IssueKind::Unreadable,
                    },
                    detail: problem.detail.clone(),
                };
                log::warn!("{issue}");
                issues.push(issue);
            }
            if scan.profile != "ros2" && !scan.profile.is_empty() {
                log::warn!(
                    "{}: MCAP profile is `{}`, not ros2",
                    scan.path.display(),
                    scan.profile
                );
            }
            files.push(BagFile {
                scan,
                channel_topic: HashMap::new(),
                bad_blocks: BTreeSet::new(),
            });
        }

        // Read every chunk when damage is to be skipped, or when the file does not say what
        // it holds (no statistics, or channels only inside chunks).
        let mut deep: Vec<Option<Counts>> = Vec::new();
        for f in &mut files {
            let need = options.salvage
                || f.scan.statistics.is_none()
                || (f.scan.channels.is_empty() && !f.scan.blocks.is_empty());
            if !need {
                deep.push(None);
                continue;
            }
            let mut counts = Counts::default();
            let mut file = File::open(&f.scan.path).map_err(io_err(&f.scan.path))?;
            for b in &f.scan.blocks {
                match mcapfile::load_block(&mut file, b).map_err(io_err(&f.scan.path))? {
                    Ok(content) => {
                        for (id, s) in content.schemas {
                            f.scan.schemas.entry(id).or_insert(s);
                        }
                        for (id, c) in content.channels {
                            f.scan.channels.entry(id).or_insert(c);
                        }
                        for m in &content.messages {
                            *counts.per_channel.entry(m.channel_id).or_default() += 1;
                            counts.bounds = Some(match counts.bounds {
                                None => (m.log_time, m.log_time),
                                Some((a, z)) => (a.min(m.log_time), z.max(m.log_time)),
                            });
                        }
                    }
                    Err(detail) => {
                        if !options.salvage {
                            return Err(BagError::CorruptChunk {
                                path: f.scan.path.clone(),
                                offset: b.offset,
                                detail,
                            });
                        }
                        let issue = Issue {
                            file: f.scan.path.clone(),
                            offset: b.offset,
                            kind: IssueKind::CorruptChunk,
                            detail: format!("chunk at offset {}: {detail}; skipped", b.offset),
                        };
                        log::warn!("{issue}");
                        issues.push(issue);
                        f.bad_blocks.insert(b.offset);
                    }
                }
            }
            deep.push(Some(counts));
        }

        // Topics: from the channels, by name, across files.
        let mut topics: Vec<TopicInfo> = Vec::new();
        let mut by_name: HashMap<String, usize> = HashMap::new();
        if let Some(m) = &metadata {
            for t in &m.topics {
                by_name.insert(t.name.clone(), topics.len());
                topics.push(TopicInfo {
                    name: t.name.clone(),
                    type_name: t.type_name.clone(),
                    serialization_format: t.serialization_format.clone(),
                    offered_qos_profiles: t.offered_qos_profiles.clone(),
                    type_description_hash: t.type_description_hash.clone(),
                    message_count: t.message_count,
                    definition_encoding: String::new(),
                    definition: String::new(),
                });
            }
        }
        let from_metadata = topics.len();
        for f in &mut files {
            for (&id, ch) in &f.scan.channels {
                let schema = f.scan.schemas.get(&ch.schema_id);
                let i = *by_name.entry(ch.topic.clone()).or_insert_with(|| {
                    topics.push(topic_from_channel(ch, schema));
                    topics.len() - 1
                });
                let t = &mut topics[i];
                if t.definition.is_empty() {
                    if let Some(s) = schema {
                        t.definition_encoding = s.encoding.clone();
                        t.definition = String::from_utf8_lossy(&s.data).into_owned();
                    }
                }
                if t.offered_qos_profiles.is_empty() {
                    if let Some(q) = ch.metadata.get("offered_qos_profiles") {
                        t.offered_qos_profiles = q.clone();
                    }
                }
                if t.type_description_hash.is_empty() {
                    if let Some(h) = ch.metadata.get("topic_type_hash") {
                        t.type_description_hash = h.clone();
                    }
                }
                f.channel_topic.insert(id, i);
            }
        }
        let mut counted = vec![0u64; topics.len()];
        let mut bounds: Option<(u64, u64)> = None;
        let mut merge = |a: u64, z: u64| {
            bounds = Some(match bounds {
                None => (a, z),
                Some((x, y)) => (x.min(a), y.max(z)),
            })
        };
        for (f, d) in files.iter().zip(&deep) {
            let (per_channel, b) = match (d, &f.scan.statistics) {
                (Some(c), _) => (c.per_channel.clone(), c.bounds),
                (None, Some(st)) => (
                    st.channel_message_counts.clone(),
                    (st.message_count > 0).then_some((st.message_start_time, st.message_end_time)),
                ),
                (None, None) => unreachable!("files without statistics are read in full"),
            };
            for (id, n) in per_channel {
                if let Some(&i) = f.channel_topic.get(&id) {
                    counted[i] += n;
                }
            }
            if let Some((a, z)) = b {
                merge(a, z);
            }
        }
        let use_metadata_counts = metadata.is_some() && !options.salvage;
        for (i, t) in topics.iter_mut().enumerate() {
            if !(use_metadata_counts && i < from_metadata) {
                t.message_count = counted[i];
            }
        }
        let (start, end, message_count) = match &metadata {
            Some(m) if !options.salvage => (
                m.starting_time_ns,
                m.starting_time_ns.saturating_add(m.duration_ns),
                m.message_count,
            ),
            _ => {
                let (a, z) = bounds.unwrap_or((0, 0));
                (a, z, counted.iter().sum())
            }
        };
        let message_compression = metadata
            .as_ref()
            .is_some_and(|m| m.compression_mode.eq_ignore_ascii_case("message"));
        let topic_names = topics.iter().map(|t| Arc::from(t.name.as_str())).collect();
        Ok(Bag {
            path,
            dir,
            metadata,
            files,
            topics,
            topic_names,
            start,
            end,
            message_count,
            options,
            issues,
            message_compression,
        })
    }

    /// The path this bag was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The bag directory (`None` for a bare `.mcap` file).
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// The MCAP files.
    pub fn files(&self) -> Vec<&Path> {
        self.files.iter().map(|f| f.scan.path.as_path()).collect()
    }

    /// The `metadata.yaml`, when the bag has one.
    pub fn metadata(&self) -> Option<&BagMetadata> {
        self.metadata.as_ref()
    }

    /// The topics: those of `metadata.yaml` in its order, then any other channel of the files.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// A topic by name.
    pub fn topic(&self, name: &str) -> Option<&TopicInfo> {
        self.topics.iter().find(|t| t.name == name)
    }

    /// Log time of the first message (ns).
    pub fn start_time(&self) -> u64 {
        self.start
    }

    /// Log time of the last message (ns).
    pub fn end_time(&self) -> u64 {
        self.end
    }

    /// `end_time - start_time` (ns).
    pub fn duration(&self) -> u64 {
        self.end - self.start
    }

    pub fn message_count(&self) -> u64 {
        self.message_count
    }

    /// `storage_identifier` (`mcap`).
    pub fn storage_identifier(&self) -> &str {
        self.metadata
            .as_ref()
            .map(|m| m.storage_identifier.as_str())
            .unwrap_or("mcap")
    }

    /// `ros_distro` of `metadata.yaml`, empty when not known.
    pub fn ros_distro(&self) -> &str {
        self.metadata
            .as_ref()
            .map(|m| m.ros_distro.as_str())
            .unwrap_or("")
    }

    /// rosbag2's `compression_format` and `compression_mode` (empty when none).
    pub fn compression(&self) -> (&str, &str) {
        self.metadata
            .as_ref()
            .map(|m| (m.compression_format.as_str(), m.compression_mode.as_str()))
            .unwrap_or(("", ""))
    }

    /// The MCAP chunk compressions used (`""` for none), e.g. `["zstd"]`.
    pub fn chunk_compressions(&self) -> Vec<String> {
        let mut all = BTreeSet::new();
        for f in &self.files {
            all.extend(f.scan.chunk_compressions());
        }
        all.into_iter().collect()
    }

    /// The MCAP header's library string of each file.
    pub fn libraries(&self) -> Vec<&str> {
        self.files.iter().map(|f| f.scan.library.as_str()).collect()
    }

    /// Every chunk of every file, in file order.
    pub fn chunks(&self) -> Vec<ChunkInfo> {
        let mut out = Vec::new();
        for f in &self.files {
            for b in &f.scan.blocks {
                if let BlockKind::Chunk {
                    compression,
                    uncompressed_size,
                    data,
                    ..
                } = &b.kind
                {
                    out.push(ChunkInfo {
                        file: f.scan.path.clone(),
                        offset: b.offset,
                        length: data.end - b.offset,
                        data_offset: data.start,
                        data_length: data.end - data.start,
                        compression: compression.clone(),
                        uncompressed_size: *uncompressed_size,
                        start_time: b.start_time,
                        end_time: b.end_time,
                    });
                }
            }
        }
        out
    }

    /// Damage found and skipped (only with [`OpenOptions::salvage`]).
    pub fn issues(&self) -> &[Issue] {
        &self.issues
    }

    /// Bytes on disk, as `ros2 bag info` counts them: the files directly in the bag directory
    /// (`metadata.yaml` included), or the file.
    pub fn size_bytes(&self) -> u64 {
        match &self.dir {
            Some(d) => std::fs::read_dir(d)
                .map(|entries| {
                    entries
                        .filter_map(|e| e.ok()?.metadata().ok())
                        .filter(|m| m.is_file())
                        .map(|m| m.len())
                        .sum()
                })
                .unwrap_or(0),
            None => self.files.iter().map(|f| f.scan.file_len).sum(),
        }
    }

    /// Reads every chunk and checks it (decompression, CRC, records).
    pub fn verify(&self) -> Result<()> {
        for f in &self.files {
            let mut file = File::open(&f.scan.path).map_err(io_err(&f.scan.path))?;
            for b in &f.scan.blocks {
                if f.bad_blocks.contains(&b.offset) {
                    continue;
                }
                if let Err(detail) =
                    mcapfile::load_block(&mut file, b).map_err(io_err(&f.scan.path))?
                {
                    return Err(BagError::CorruptChunk {
                        path: f.scan.path.clone(),
                        offset: b.offset,
                        detail,
                    });
                }
            }
        }
        Ok(())
    }

    /// Every message, in log-time order (ties in file order).
    pub fn messages(&self) -> Messages<'_> {
        self.messages_with(ReadOptions::default())
    }

    /// The messages `options` selects, in log-time order.
    pub fn messages_with(&self, options: ReadOptions) -> Messages<'_> {
        let mut order: Vec<(u64, usize, u64, usize)> = Vec::new();
        for (fi, f) in self.files.iter().enumerate() {
            for (bi, b) in f.scan.blocks.iter().enumerate() {
                if f.bad_blocks.contains(&b.offset) {
                    continue;
                }
                order.push((b.start_time, fi, b.offset, bi));
            }
        }
        order.sort_unstable();
        let topic_filter = options.topics.as_ref().map(|set| {
            self.topics
                .iter()
                .map(|t| set.contains(&t.name))
                .collect::<Vec<bool>>()
        });
        Messages {
            bag: self,
            files: self.files.iter().map(|_| None).collect(),
            blocks: order.into_iter().map(|(_, fi, _, bi)| (fi, bi)).collect(),
            next_block: 0,
            heap: BinaryHeap::new(),
            straight: VecDeque::new(),
            slots: Vec::new(),
            free: Vec::new(),
            topic_filter,
            start: options.start.unwrap_or(0),
            end: options.end.unwrap_or(u64::MAX),
            decompressed: Vec::new(),
            handed_out: None,
            prefetched: None,
        }
    }
}

fn topic_from_channel(ch: &ChannelDef, schema: Option<&mcapfile::SchemaDef>) -> TopicInfo {
    TopicInfo {
        name: ch.topic.clone(),
        type_name: schema.map(|s| s.name.clone()).unwrap_or_default(),
        serialization_format: ch.message_encoding.clone(),
        offered_qos_profiles: ch
            .metadata
            .get("offered_qos_profiles")
            .cloned()
            .unwrap_or_default(),
        type_description_hash: ch
            .metadata
            .get("topic_type_hash")
            .cloned()
            .unwrap_or_default(),
        message_count: 0,
        definition_encoding: schema.map(|s| s.encoding.clone()).unwrap_or_default(),
        definition: schema
            .map(|s| String::from_utf8_lossy(&s.data).into_owned())
            .unwrap_or_default(),
    }
}

struct Slot {
    content: ChunkContent,
    /// What [`Messages::for_each_mapped`]'s reader made of each message (a `Vec<Option<T>>`).
    mapped: Option<Box<dyn Any + Send>>,
    file: usize,
    remaining: usize,
}

/// A chunk read ahead: (file, block, its content, its messages mapped).
type Prefetched = (
    usize,
    usize,
    Result<ChunkContent>,
    Option<Box<dyn Any + Send>>,
);

/// A message borrowed from the chunk it is in (see [`Messages::for_each`]).
#[derive(Debug)]
pub struct MessageRef<'m> {
    pub topic: &'m Arc<str>,
    /// Index of the topic in [`Bag::topics`].
    pub topic_index: usize,
    /// Receive time (ns).
    pub log_time: u64,
    /// Send time (ns).
    pub publish_time: u64,
    pub sequence: u32,
    /// The serialized message (CDR with its encapsulation header).
    pub data: &'m [u8],
}

/// A pending message in [`Messages`]' merge heap (ordered by log time first).
type HeapEntry = (u64, u64, usize, usize, usize);

/// Iterator over messages in log-time order: a merge of the chunks by their start times.
///
/// Chunks that follow each other in time (what a recorder writes) are read straight through;
/// only messages of chunks that overlap in time go through the merge heap.
pub struct Messages<'a> {
    bag: &'a Bag,
    files: Vec<Option<File>>,
    /// (file, block) in the order of their start times.
    blocks: Vec<(usize, usize)>,
    next_block: usize,
    /// (log time, order, slot, message index, topic index).
    heap: BinaryHeap<Reverse<HeapEntry>>,
    /// Messages of a chunk in log-time order that no other loaded chunk overlaps:
    /// (slot, message index, topic index).
    straight: VecDeque<(usize, usize, usize)>,
    slots: Vec<Option<Slot>>,
    free: Vec<usize>,
    topic_filter: Option<Vec<bool>>,
    start: u64,
    end: u64,
    /// Buffer for a message decompressed on its own (rosbag2's per-message zstd).
    decompressed: Vec<u8>,
    /// (slot, message index, topic index) of the message handed out last, released at the next
    /// call (it borrows from it).
    handed_out: Option<(usize, usize, usize)>,
    /// Chunks read ahead by [`Messages::for_each`]'s reader thread, in the order `load` asks.
    prefetched: Option<Prefetcher>,
}

/// Threads of [`Messages::for_each_mapped`] that read, decompress and map chunks ahead.
const READERS: usize = 2;

/// The receiving ends of the reader threads, asked in turn.
struct Prefetcher {
    receivers: Vec<std::sync::mpsc::Receiver<Prefetched>>,
    next: usize,
}

impl Prefetcher {
    fn next_chunk(&mut self) -> Option<Prefetched> {
        let got = self.receivers[self.next % self.receivers.len()].recv().ok();
        self.next += 1;
        got
    }
}

/// Reads and decompresses block `bi` of file `fi`, opening the file in `files` if needed.
fn read_block(bag: &Bag, files: &mut [Option<File>], fi: usize, bi: usize) -> Result<ChunkContent> {
    let bag_file = &bag.files[fi];
    let block = &bag_file.scan.blocks[bi];
    let path = &bag_file.scan.path;
    if files[fi].is_none() {
        files[fi] = Some(File::open(path).map_err(io_err(path))?);
    }
    let file = files[fi].as_mut().expect("opened above");
    mcapfile::load_block(file, block)
        .map_err(io_err(path))?
        .map_err(|detail| BagError::CorruptChunk {
            path: path.clone(),
            offset: block.offset,
            detail,
        })
}

impl Messages<'_> {
    fn load(&mut self, fi: usize, bi: usize, order: u64) -> Result<()> {
        let bag_file = &self.bag.files[fi];
        let block = &bag_file.scan.blocks[bi];
        let path = &bag_file.scan.path;
        let (content, mapped) = match &mut self.prefetched {
            Some(p) => match p.next_chunk() {
                Some((f, b, content, mapped)) if (f, b) == (fi, bi) => (content?, mapped),
                _ => {
                    return Err(BagError::Usage(format!(
                        "{}: internal: the chunk reader went out of step",
                        path.display()
                    )))
                }
            },
            None => (read_block(self.bag, &mut self.files, fi, bi)?, None),
        };
        let slot = self.free.pop().unwrap_or_else(|| {
            self.slots.push(None);
            self.slots.len() - 1
        });
        let mut kept: Vec<(u64, usize, usize)> = Vec::with_capacity(content.messages.len());
        for (i, m) in content.messages.iter().enumerate() {
            let Some(&topic) = bag_file.channel_topic.get(&m.channel_id) else {
                log::warn!(
                    "{}: a message of unknown channel {} in the block at offset {} is skipped",
                    path.display(),
                    m.channel_id,
                    block.offset
                );
                continue;
            };
            if m.log_time < self.start || m.log_time >= self.end {
                continue;
            }
            if let Some(filter) = &self.topic_filter {
                if !filter[topic] {
                    continue;
                }
            }
            kept.push((m.log_time, i, topic));
        }
        let in_order = kept.windows(2).all(|w| w[0].0 <= w[1].0);
        let last_time = kept.last().map_or(0, |k| k.0);
        // No later block starts before this chunk's last message (blocks are sorted by start and
        // `next_block` is already past this one; a tie goes after this chunk, as in the merge).
        let alone = self.heap.is_empty()
            && self.straight.is_empty()
            && self
                .blocks
                .get(self.next_block)
                .is_none_or(|&(f, b)| self.bag.files[f].scan.blocks[b].start_time >= last_time);
        if in_order && alone {
            self.straight
                .extend(kept.iter().map(|&(_, i, topic)| (slot, i, topic)));
        } else {
            for &(t, i, topic) in &kept {
                self.heap
                    .push(Reverse((t, (order << 24) | i as u64, slot, i, topic)));
            }
        }
        if kept.is_empty() {
            self.free.push(slot);
        } else {
            self.slots[slot] = Some(Slot {
                content,
                mapped,
                file: fi,
                remaining: kept.len(),
            });
        }
        Ok(())
    }

    /// The next (slot, message index, topic index), loading blocks as needed.
    fn next_entry(&mut self) -> Option<Result<(usize, usize, usize)>> {
        if let Some(entry) = self.straight.pop_front() {
            return Some(Ok(entry));
        }
        while self.next_block < self.blocks.len() {
            let (fi, bi) = self.blocks[self.next_block];
            let block = &self.bag.files[fi].scan.blocks[bi];
            if let Some(Reverse((t, ..))) = self.heap.peek() {
                if block.start_time > *t {
                    break;
                }
            }
            let order = self.next_block as u64;
            self.next_block += 1;
            // (A chunk without messages, times 0..0, holds only definitions, which the open has
            // read: skipping it is right.)
            if !self.in_range(block) {
                continue;
            }
            if let Err(e) = self.load(fi, bi, order) {
                return Some(Err(e));
            }
            if let Some(entry) = self.straight.pop_front() {
                return Some(Ok(entry));
            }
        }
        let Reverse((_, _, slot, i, topic)) = self.heap.pop()?;
        Some(Ok((slot, i, topic)))
    }

    /// Marks message `slot`/`i` as handed out, freeing its chunk after the last one.
    fn release(&mut self, slot: usize) {
        let s = self.slots[slot]
            .as_mut()
            .expect("a slot with pending messages");
        s.remaining -= 1;
        if s.remaining == 0 {
            self.slots[slot] = None;
            self.free.push(slot);
        }
    }

    /// Moves to the next message (decompressing it if the bag compresses messages one by one);
    /// `None` at the end. [`Messages::current`] then borrows it.
    fn advance(&mut self) -> Option<Result<()>> {
        if let Some((slot, ..)) = self.handed_out.take() {
            self.release(slot);
        }
        let (slot, i, topic_index) = match self.next_entry()? {
            Ok(e) => e,
            Err(e) => return Some(Err(e)),
        };
        self.handed_out = Some((slot, i, topic_index));
        if self.bag.message_compression {
            let s = self.slots[slot]
                .as_ref()
                .expect("a slot with pending messages");
            let m = &s.content.messages[i];
            match zstd::stream::decode_all(&s.content.buf[m.data.clone()]) {
                Ok(d) => self.decompressed = d,
                Err(e) => {
                    return Some(Err(BagError::Malformed {
                        path: self.bag.files[s.file].scan.path.clone(),
                        detail: format!(
                            "a message of {} at {} ns does not decompress (zstd): {e}",
                            self.bag.topic_names[topic_index], m.log_time
                        ),
                    }))
                }
            }
        }
        Some(Ok(()))
    }

    /// The message [`Messages::advance`] moved to.
    fn current(&self) -> MessageRef<'_> {
        let (slot, i, topic_index) = self.handed_out.expect("advance() moved to a message");
        let s = self.slots[slot]
            .as_ref()
            .expect("a slot with pending messages");
        let m = &s.content.messages[i];
        MessageRef {
            topic: &self.bag.topic_names[topic_index],
            topic_index,
            log_time: m.log_time,
            publish_time: m.publish_time,
            sequence: m.sequence,
            data: if self.bag.message_compression {
                &self.decompressed
            } else {
                &s.content.buf[m.data.clone()]
            },
        }
    }

    /// What the reader thread mapped the current message to.
    fn take_mapped<T: 'static>(&mut self) -> Option<T> {
        let (slot, i, _) = self.handed_out?;
        let mapped = self.slots[slot].as_mut()?.mapped.as_mut()?;
        mapped.downcast_mut::<Vec<Option<T>>>()?.get_mut(i)?.take()
    }

    /// The next message, borrowed from its chunk; `None` at the end.
    pub fn next_ref(&mut self) -> Option<Result<MessageRef<'_>>> {
        match self.advance()? {
            Ok(()) => Some(Ok(self.current())),
            Err(e) => Some(Err(e)),
        }
    }

    /// Whether `block` may hold messages of the time range.
    fn in_range(&self, block: &Block) -> bool {
        !(block.end_time < self.start || block.start_time >= self.end)
    }

    /// Calls `f` with every message in log-time order, borrowed (no copy of its data): the fast
    /// way through a large bag. Two threads read and decompress the chunks ahead (one each at
    /// most) while `f` runs.
    pub fn for_each<E: From<BagError>>(
        self,
        mut f: impl FnMut(MessageRef<'_>) -> std::result::Result<(), E>,
    ) -> std::result::Result<(), E> {
        self.for_each_mapped(|_, _| (), |m, ()| f(m))
    }

    /// As [`Messages::for_each`], with `map(topic_index, data)` applied to every message by the
    /// reader threads, chunk by chunk ahead of `f`, which gets each message with what `map` made
    /// of it: for decoding on the other cores.
    pub fn for_each_mapped<T: Send + 'static, E: From<BagError>>(
        mut self,
        map: impl Fn(usize, &[u8]) -> T + Sync,
        mut f: impl FnMut(MessageRef<'_>, T) -> std::result::Result<(), E>,
    ) -> std::result::Result<(), E> {
        let bag = self.bag;
        let ahead: Vec<(usize, usize)> = self.blocks[self.next_block..]
            .iter()
            .copied()
            .filter(|&(fi, bi)| self.in_range(&bag.files[fi].scan.blocks[bi]))
            .collect();
        let (start, end) = (self.start, self.end);
        let filter = self.topic_filter.clone();
        let map = &map;
        std::thread::scope(|scope| {
            // Reader k takes every READERS-th chunk (k, k + READERS, …), so `load` receives the
            // chunks in order by asking the readers in turn.
            let mut receivers = Vec::with_capacity(READERS);
            for k in 0..READERS {
                let (tx, rx) = std::sync::mpsc::sync_channel::<Prefetched>(1);
                receivers.push(rx);
                let mine: Vec<(usize, usize)> =
                    ahead.iter().copied().skip(k).step_by(READERS).collect();
                let filter = &filter;
                scope.spawn(move || {
                    let mut files = (0..bag.files.len()).map(|_| None).collect::<Vec<_>>();
                    for (fi, bi) in mine {
                        let content = read_block(bag, &mut files, fi, bi);
                        let mapped = content.as_ref().ok().map(|c| {
                            let values: Vec<Option<T>> = c
                                .messages
                                .iter()
                                .map(|m| {
                                    let &topic = bag.files[fi].channel_topic.get(&m.channel_id)?;
                                    let wanted = m.log_time >= start
                                        && m.log_time < end
                                        && filter.as_ref().is_none_or(|f| f[topic]);
                                    let raw = &c.buf[m.data.clone()];
                                    match (wanted, bag.message_compression) {
                                        (false, _) => None,
                                        (true, false) => Some(map(topic, raw)),
                                        // Per-message zstd: `next_ref` reports a failure.
                                        (true, true) => zstd::stream::decode_all(raw)
                                            .ok()
                                            .map(|d| map(topic, &d)),
                                    }
                                })
                                .collect();
                            Box::new(values) as Box<dyn Any + Send>
                        });
                        let failed = content.is_err();
                        // The receiver is gone when `f` stopped early: nothing more to read.
                        if tx.send((fi, bi, content, mapped)).is_err() || failed {
                            break;
                        }
                    }
                });
            }
            self.prefetched = Some(Prefetcher { receivers, next: 0 });
            let mut visit = || loop {
                match self.advance() {
                    None => return Ok(()),
                    Some(Err(e)) => return Err(E::from(e)),
                    Some(Ok(())) => {}
                }
                let value = self.take_mapped::<T>();
                let m = self.current();
                match value {
                    Some(v) => f(m, v)?,
                    None => {
                        return Err(E::from(BagError::Usage(format!(
                            "a message of {} at {} ns was not read ahead",
                            m.topic, m.log_time
                        ))))
                    }
                }
            };
            let result = visit();
            // Drop the receiver before the scope joins the reader, which may wait to send.
            self.prefetched = None;
            result
        })
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<BagMessage>;

    fn next(&mut self) -> Option<Result<BagMessage>> {
        Some(self.next_ref()?.map(|m| BagMessage {
            topic: m.topic.clone(),
            topic_index: m.topic_index,
            log_time: m.log_time,
            publish_time: m.publish_time,
            sequence: m.sequence,
            data: m.data.to_vec(),
        }))
    }
}

impl Bag {
    /// Whether this bag was opened with [`OpenOptions::salvage`].
    pub fn salvaged(&self) -> bool {
        self.options.salvage
    }
}

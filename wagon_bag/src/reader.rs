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

mod messages;
mod open;

pub use messages::{MessageRef, Messages};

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

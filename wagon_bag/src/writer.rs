//! [`BagWriter`]: a rosbag2 bag directory with one MCAP file, as `ros2 bag record -s mcap` writes.
//!
//! Layout (docs/DESIGN.md section 5; rosbag2 `rosbag2_storage_mcap` and `rosbag2_storage/yaml.hpp`):
//!
//! * `<dir>/<name>_0.mcap`, `<name>` the directory's name. MCAP header profile `ros2`, library
//!   `wagon_bag <version> (mcap-rust/<version>)`.
//! * One schema per message type: name `pkg/msg/Type`, encoding `ros2msg`, data the complete
//!   `.msg` text with its dependencies. One channel per topic: message encoding `cdr`, metadata
//!   `offered_qos_profiles` (YAML text, version 9 form) and `topic_type_hash` (RIHS01 or empty).
//! * Messages: `log_time` = receive time, `publish_time` = send time (ns), data = the CDR bytes as
//!   received (with their 4-byte encapsulation header), `sequence` counting from 1 per channel.
//! * Chunked (default 768 KiB of uncompressed records, libmcap's and so rosbag2's default; no
//!   compression by default, as rosbag2), with chunk CRCs, message indexes, and a summary with
//!   schemas, channels, statistics, chunk indexes and summary offsets. A metadata record `rosbag2`
//!   holds the `metadata.yaml` text under `serialized_metadata`, as rosbag2 does.
//! * `<dir>/metadata.yaml`, version 9, written by [`BagWriter::finish`] (also on drop).
//!
//! # Crash safety and memory
//!
//! Each topic's schema and channel are written in a chunk of their own as the topic is added, and
//! a chunk is finished (its header and CRC filled in, its message indexes written) and handed to
//! the operating system as soon as it holds `chunk_size` bytes or has been open for
//! `flush_interval`; [`BagWriter::flush`] finishes it at any time. A process killed with SIGKILL
//! therefore leaves a file whose complete chunks [`crate::recover()`] gets back: what is lost is
//! the open chunk (at most `chunk_size` bytes, or `flush_interval` of data) and `metadata.yaml`.
//!
//! Message data is not kept in memory: the MCAP writer streams each record through the compressor
//! into the file (it rewrites the chunk header in place when the chunk ends). What memory the
//! writer holds is the open chunk's message index (16 bytes per message), the compressor state
//! (none: nothing; lz4: about 100 KiB; zstd, single-threaded: a few MiB), a 64 KiB write buffer,
//! and the summary's chunk index entries (about 100 bytes per finished chunk). The test
//! `tests/memory.rs` measures it.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::error::{io_err, BagError, Result};
use crate::metadata::{BagMetadata, FileInformation, TopicMetadata, METADATA_VERSION, ROS_DISTRO};
use crate::qos::{qos_profiles_to_yaml, Qos};
use crate::type_hash::known_type_hash;

/// Default uncompressed chunk size: 768 KiB, libmcap's `DefaultChunkSize`, which rosbag2 uses.
pub const DEFAULT_CHUNK_SIZE: u64 = 768 * 1024;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// No compression (rosbag2's default for MCAP).
    #[default]
    None,
    Zstd,
    Lz4,
}

impl Compression {
    fn to_mcap(self) -> Option<mcap::Compression> {
        match self {
            Compression::None => None,
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
        }
    }

    /// The MCAP chunk compression name (`""`, `"zstd"`, `"lz4"`).
    pub fn mcap_name(self) -> &'static str {
        match self {
            Compression::None => "",
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
        }
    }

    /// From an MCAP chunk compression name.
    pub fn from_mcap_name(name: &str) -> Option<Compression> {
        match name {
            "" => Some(Compression::None),
            "zstd" => Some(Compression::Zstd),
            "lz4" => Some(Compression::Lz4),
            _ => None,
        }
    }

    /// The name a command-line option takes (`none`, `zstd`, `lz4`), as rosbag2's
    /// `--compression-format` names them.
    pub fn option_name(self) -> &'static str {
        match self {
            Compression::None => "none",
            c => c.mcap_name(),
        }
    }

    /// From [`Compression::option_name`] (any case; an empty name is `none`): the value parser of
    /// the `--compression` options of `wagon_bag record` and `wagon simulate --bag`.
    pub fn from_option_name(name: &str) -> std::result::Result<Compression, String> {
        match name.to_ascii_lowercase().as_str() {
            "none" | "" => Ok(Compression::None),
            "zstd" => Ok(Compression::Zstd),
            "lz4" => Ok(Compression::Lz4),
            _ => Err(format!(
                "unknown compression `{name}`; expected none, zstd or lz4"
            )),
        }
    }
}

#[cfg(test)]
mod compression_tests {
    use super::Compression;

    #[test]
    fn option_names_read_back() {
        assert_eq!(Compression::from_option_name("zstd"), Ok(Compression::Zstd));
        assert_eq!(Compression::from_option_name("LZ4"), Ok(Compression::Lz4));
        assert_eq!(Compression::from_option_name("none"), Ok(Compression::None));
        assert!(Compression::from_option_name("gzip")
            .unwrap_err()
            .contains("gzip"));
        for c in [Compression::None, Compression::Zstd, Compression::Lz4] {
            assert_eq!(Compression::from_option_name(c.option_name()), Ok(c));
        }
    }
}

/// How a [`BagWriter`] writes.
#[derive(Debug, Clone)]
pub struct WriterOptions {
    pub compression: Compression,
    /// Finish a chunk once it holds this many bytes of (uncompressed) records.
    pub chunk_size: u64,
    /// Finish a chunk that has been open this long when the next message comes (or at
    /// [`BagWriter::flush_if_due`]), so that a slow recording also reaches the file. `None`: only
    /// by size.
    pub flush_interval: Option<Duration>,
    /// Replace an existing non-empty directory (it is deleted first).
    pub overwrite: bool,
    /// `custom_data` of `metadata.yaml`.
    pub custom_data: BTreeMap<String, String>,
    /// `ros_distro` of `metadata.yaml`.
    pub ros_distro: String,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            compression: Compression::None,
            chunk_size: DEFAULT_CHUNK_SIZE,
            flush_interval: Some(Duration::from_secs(1)),
            overwrite: false,
            custom_data: BTreeMap::new(),
            ros_distro: ROS_DISTRO.to_string(),
        }
    }
}

/// A topic to record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicSpec {
    /// Topic name, e.g. `/wagon/state`.
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    /// Message encoding: `cdr`.
    pub serialization_format: String,
    /// Schema encoding: `ros2msg` (empty: no schema).
    pub definition_encoding: String,
    /// The complete definition (`.msg` text with dependencies).
    pub definition: String,
    /// The QoS profiles the topic's publishers offered.
    pub offered_qos_profiles: Vec<Qos>,
    /// RIHS01 hash or empty.
    pub type_hash: String,
}

impl TopicSpec {
    /// A `cdr` topic with a `ros2msg` definition; no QoS profiles, and the type hash of
    /// [`known_type_hash`] (empty for other types: set [`TopicSpec::type_hash`]).
    pub fn new(
        name: impl Into<String>,
        type_name: impl Into<String>,
        definition: impl Into<String>,
    ) -> TopicSpec {
        let type_name = type_name.into();
        let definition = definition.into();
        TopicSpec {
            name: name.into(),
            type_hash: known_type_hash(&type_name).unwrap_or("").to_string(),
            type_name,
            serialization_format: "cdr".into(),
            definition_encoding: if definition.is_empty() {
                String::new()
            } else {
                "ros2msg".into()
            },
            definition,
            offered_qos_profiles: Vec::new(),
        }
    }

    /// A topic of message type `M` with the given offered QoS.
    pub fn for_message<M: wagon_msgs::RosMessage>(
        name: impl Into<String>,
        qos: &[Qos],
    ) -> TopicSpec {
        TopicSpec::new(name, M::TYPE_NAME, M::full_definition()).with_qos(qos.to_vec())
    }

    /// A wagon topic (`wagon_msgs::topics`): its type's full definition and hash, and the QoS its
    /// publishers offer (reliable, volatile, keep last with the topic's depth).
    pub fn wagon(info: &wagon_msgs::topics::TopicInfo) -> TopicSpec {
        TopicSpec::new(info.name, info.type_name, info.definition())
            .with_qos(vec![Qos::reliable_volatile(info.depth as u64)])
    }

    pub fn with_qos(mut self, qos: Vec<Qos>) -> TopicSpec {
        self.offered_qos_profiles = qos;
        self
    }

    pub fn with_type_hash(mut self, hash: impl Into<String>) -> TopicSpec {
        self.type_hash = hash.into();
        self
    }
}

/// A topic added to a [`BagWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicId(usize);

struct WriterTopic {
    spec: TopicSpec,
    channel_id: u16,
    count: u64,
    sequence: u32,
}

/// Writes a bag directory. See the [module docs](self).
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap_path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    sync_file: File,
    options: WriterOptions,
    topics: Vec<WriterTopic>,
    by_name: HashMap<String, usize>,
    chunk_bytes: u64,
    chunk_opened: Option<Instant>,
    bounds: Option<(u64, u64)>,
    count: u64,
    flushed: u64,
}

/// Bytes of a message record besides its data: opcode, length, channel, sequence, two times.
const MESSAGE_RECORD_OVERHEAD: u64 = 1 + 8 + 2 + 4 + 8 + 8;

impl BagWriter {
    /// Creates the bag directory `dir` (refusing a non-empty one unless `options.overwrite`) and
    /// starts `<dir>/<name>_0.mcap`.
    pub fn create(dir: impl AsRef<Path>, options: WriterOptions) -> Result<BagWriter> {
        let dir = dir.as_ref().to_path_buf();
        if dir.exists() {
            if !dir.is_dir() {
                return Err(BagError::Usage(format!(
                    "{}: exists and is not a directory",
                    dir.display()
                )));
            }
            let non_empty = std::fs::read_dir(&dir)
                .map_err(io_err(&dir))?
                .next()
                .is_some();
            if non_empty {
                if !options.overwrite {
                    return Err(BagError::NotEmpty { path: dir });
                }
                std::fs::remove_dir_all(&dir).map_err(io_err(&dir))?;
            }
        }
        std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
        let name = dir
            .canonicalize()
            .ok()
            .and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| "bag".to_string());
        let file_name = format!("{name}_0.mcap");
        let mcap_path = dir.join(&file_name);
        let file = File::options()
            .write(true)
            .create_new(true)
            .open(&mcap_path)
            .map_err(io_err(&mcap_path))?;
        let sync_file = file.try_clone().map_err(io_err(&mcap_path))?;
        if options.chunk_size == 0 {
            return Err(BagError::Usage("chunk_size must be positive".into()));
        }
        let mcap_options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!(
                "wagon_bag {} ({})",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ))
            .compression(options.compression.to_mcap())
            // Chunks are finished here (by size and age), so that each is flushed as it ends.
            .chunk_size(None)
            .use_chunks(true)
            // Single-threaded zstd streams the chunk; worker threads would buffer it.
            .compression_threads(0)
            .calculate_chunk_crcs(true);
        let writer = mcap_options
            .create(BufWriter::with_capacity(64 * 1024, file))
            .map_err(|source| BagError::Mcap {
                path: mcap_path.clone(),
                source,
            })?;
        let mut w = BagWriter {
            dir,
            file_name,
            mcap_path,
            writer: Some(writer),
            sync_file,
            options,
            topics: Vec::new(),
            by_name: HashMap::new(),
            chunk_bytes: 0,
            chunk_opened: None,
            bounds: None,
            count: 0,
            flushed: 0,
        };
        w.flush()?;
        Ok(w)
    }

    fn mcap_err(&self) -> impl FnOnce(mcap::McapError) -> BagError {
        let path = self.mcap_path.clone();
        move |source| match source {
            mcap::McapError::Io(source) => BagError::Io { path, source },
            source => BagError::Mcap { path, source },
        }
    }

    fn writer(&mut self) -> Result<&mut mcap::Writer<BufWriter<File>>> {
        match self.writer.as_mut() {
            Some(w) => Ok(w),
            None => Err(BagError::Usage(format!(
                "{}: the bag is already finished",
                self.mcap_path.display()
            ))),
        }
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The MCAP file.
    pub fn mcap_path(&self) -> &Path {
        &self.mcap_path
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.count
    }

    /// Messages in finished chunks, handed to the operating system: what survives the process
    /// being killed now.
    pub fn flushed_message_count(&self) -> u64 {
        self.flushed
    }

    /// Adds a topic: its schema (once per type) and channel go into a chunk of their own, which is
    /// finished at once. Adding a topic again with the same type returns its id; with another type
    /// it is an error.
    pub fn add_topic(&mut self, spec: TopicSpec) -> Result<TopicId> {
        if let Some(&i) = self.by_name.get(&spec.name) {
            let have = &self.topics[i].spec;
            if have.type_name == spec.type_name {
                return Ok(TopicId(i));
            }
            return Err(BagError::Usage(format!(
                "{}: topic {} is already recorded with type {}, not {}",
                self.mcap_path.display(),
                spec.name,
                have.type_name,
                spec.type_name
            )));
        }
        self.flush()?;
        let err = self.mcap_err();
        let w = self.writer()?;
        let schema_id = if spec.definition_encoding.is_empty() && spec.definition.is_empty() {
            // rosbag2 writes a schema even without a definition; an empty encoding says "none".
            w.add_schema(&spec.type_name, "", &[])
        } else {
            w.add_schema(
                &spec.type_name,
                &spec.definition_encoding,
                spec.definition.as_bytes(),
            )
        };
        let schema_id = schema_id.map_err(err)?;
        let metadata = BTreeMap::from([
            (
                "offered_qos_profiles".to_string(),
                qos_profiles_to_yaml(&spec.offered_qos_profiles),
            ),
            ("topic_type_hash".to_string(), spec.type_hash.clone()),
        ]);
        let err = self.mcap_err();
        let channel_id = self
            .writer()?
            .add_channel(schema_id, &spec.name, &spec.serialization_format, &metadata)
            .map_err(err)?;
        self.flush()?;
        let i = self.topics.len();
        self.by_name.insert(spec.name.clone(), i);
        self.topics.push(WriterTopic {
            spec,
            channel_id,
            count: 0,
            sequence: 0,
        });
        Ok(TopicId(i))
    }

    /// The id of an added topic.
    pub fn topic_id(&self, name: &str) -> Option<TopicId> {
        self.by_name.get(name).map(|&i| TopicId(i))
    }

    /// The name of an added topic.
    pub fn topic_name(&self, topic: TopicId) -> &str {
        &self.topics[topic.0].spec.name
    }

    /// Writes one message: `log_time` the receive time and `publish_time` the send time (ns since
    /// the epoch, or sim time), `data` the serialized message as received (CDR with its
    /// encapsulation header).
    pub fn write(
        &mut self,
        topic: TopicId,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<()> {
        let Some(t) = self.topics.get_mut(topic.0) else {
            return Err(BagError::Usage(format!(
                "{}: no topic with id {}",
                self.mcap_path.display(),
                topic.0
            )));
        };
        t.sequence = t.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: t.channel_id,
            sequence: t.sequence,
            log_time,
            publish_time,
        };
        if self.flush_due() {
            self.flush()?;
        }
        let err = self.mcap_err();
        self.writer()?
            .write_to_known_channel(&header, data)
            .map_err(err)?;
        self.topics[topic.0].count += 1;
        self.count += 1;
        self.bounds = Some(match self.bounds {
            None => (log_time, log_time),
            Some((a, b)) => (a.min(log_time), b.max(log_time)),
        });
        self.chunk_bytes += MESSAGE_RECORD_OVERHEAD + data.len() as u64;
        self.chunk_opened.get_or_insert_with(Instant::now);
        if self.chunk_bytes >= self.options.chunk_size {
            self.flush()?;
        }
        Ok(())
    }

    fn flush_due(&self) -> bool {
        match (self.chunk_opened, self.options.flush_interval) {
            (Some(opened), Some(interval)) => opened.elapsed() >= interval,
            _ => false,
        }
    }

    /// Finishes the open chunk if it is older than `flush_interval` (for a timer of the caller's
    /// while no messages come). Whether it did.
    pub fn flush_if_due(&mut self) -> Result<bool> {
        if self.flush_due() {
            self.flush()?;
            return Ok(true);
        }
        Ok(false)
    }

    /// Finishes the open chunk (if any) and hands everything written so far to the operating
    /// system: it survives the process being killed.
    pub fn flush(&mut self) -> Result<()> {
        let err = self.mcap_err();
        self.writer()?.flush().map_err(err)?;
        self.flushed = self.count;
        self.chunk_bytes = 0;
        self.chunk_opened = None;
        Ok(())
    }

    /// [`flush`](Self::flush), then `fdatasync`: what is written also survives a power loss.
    pub fn sync(&mut self) -> Result<()> {
        self.flush()?;
        self.sync_file.sync_data().map_err(io_err(&self.mcap_path))
    }

    /// The metadata of what is written so far.
    pub fn metadata(&self) -> BagMetadata {
        let (start, end) = self.bounds.unwrap_or((0, 0));
        let duration = end - start;
        BagMetadata {
            version: METADATA_VERSION,
            storage_identifier: "mcap".into(),
            duration_ns: duration,
            starting_time_ns: start,
            message_count: self.count,
            topics: self
                .topics
                .iter()
                .map(|t| TopicMetadata {
                    name: t.spec.name.clone(),
                    type_name: t.spec.type_name.clone(),
                    serialization_format: t.spec.serialization_format.clone(),
                    offered_qos_profiles: qos_profiles_to_yaml(&t.spec.offered_qos_profiles),
                    type_description_hash: t.spec.type_hash.clone(),
                    message_count: t.count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![self.file_name.clone()],
            files: vec![FileInformation {
                path: self.file_name.clone(),
                starting_time_ns: start,
                duration_ns: duration,
                message_count: self.count,
            }],
            custom_data: self.options.custom_data.clone(),
            ros_distro: self.options.ros_distro.clone(),
        }
    }

    /// Finishes the MCAP file (summary, footer) and writes `metadata.yaml`. Returns the metadata.
    pub fn finish(mut self) -> Result<BagMetadata> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<BagMetadata> {
        let metadata = self.metadata();
        let yaml = metadata.to_yaml();
        let err = self.mcap_err();
        let Some(mut writer) = self.writer.take() else {
            return Err(BagError::Usage(format!(
                "{}: the bag is already finished",
                self.mcap_path.display()
            )));
        };
        // rosbag2 keeps a copy of the metadata in the file (under the name `rosbag2`).
        let inner = yaml
            .strip_prefix("rosbag2_bagfile_information:\n")
            .map(|body| {
                body.lines()
                    .map(|l| l.strip_prefix("  ").unwrap_or(l))
                    .collect::<Vec<_>>()
                    .join("\n")
            })
            .unwrap_or_default();
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "rosbag2".into(),
                metadata: BTreeMap::from([("serialized_metadata".to_string(), inner)]),
            })
            .map_err(err)?;
        let err = self.mcap_err();
        writer.finish().map_err(err)?;
        let mut buffered = writer.into_inner();
        buffered.flush().map_err(io_err(&self.mcap_path))?;
        drop(buffered);
        self.sync_file.sync_all().map_err(io_err(&self.mcap_path))?;
        let tmp = self.dir.join("metadata.yaml.tmp");
        let path = self.dir.join("metadata.yaml");
        std::fs::write(&tmp, yaml).map_err(io_err(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(io_err(&path))?;
        Ok(metadata)
    }
}

impl std::fmt::Debug for BagWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagWriter")
            .field("mcap_path", &self.mcap_path)
            .field("topics", &self.topics.len())
            .field("message_count", &self.count)
            .finish_non_exhaustive()
    }
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        if self.writer.is_some() {
            if let Err(e) = self.finish_inner() {
                log::warn!("{}: finishing the bag on drop: {e}", self.dir.display());
            }
        }
    }
}

//! Bags as `ros2 bag record -s mcap` writes them (docs/DESIGN.md section 5): a directory with
//! `metadata.yaml` (rosbag2 version 9) and `<name>_0.mcap` (profile `ros2`, `ros2msg` schemas,
//! `cdr` messages, channel metadata `offered_qos_profiles` and `topic_type_hash`, chunked and
//! fully indexed).
//!
//! This crate is the format only (as `rosbag2_storage` / `rosbag2_cpp` are for rosbag2, and
//! mcap's `rust/` library for MCAP): no DDS, no command line. The layers above it:
//!
//! * `wagon_bag_transport` (`wagon_bag/transport/`): `record` and `play` over DDS (the ROS 2
//!   nodes `/wagon_recorder`, `/wagon_player`, on `wagon_ros::raw`), the one path from a received
//!   sample to a bag write that `wagon run` shares, the QoS conversions from the DDS side.
//! * `wagon_bag_analysis` (`wagon_bag/analysis/`): the figures of a recorded wagon run
//!   (`wagon_bag analyze`), as `wagon simulate` prints them.
//! * `wagon_bag_cli` (`wagon_bag/cli/`): the `wagon_bag` executable, one file per command.
//!
//! What is here:
//!
//! * [`BagWriter`] writes a bag, chunk by chunk, so that a killed recording loses only its open
//!   chunk ([`writer`] says how and how much memory it takes).
//! * [`Bag`] reads one — ours, rosbag2's (metadata versions 1–9), a directory of `.mcap` files, a
//!   bare `.mcap` — and gives its topics, times and messages in log-time order; damaged files are
//!   refused with an error naming the file and the damage, or salvaged on request.
//! * [`recover()`] turns a killed recording into a complete bag.
//! * [`type_hash`]: RIHS01 type hashes; [`qos`]: offered QoS profiles as rosbag2 stores them;
//!   [`metadata`]: `metadata.yaml`; [`format_info`]: what `ros2 bag info` prints.
//!
//! ```no_run
//! use wagon_bag::{Bag, BagWriter, TopicSpec, WriterOptions};
//!
//! let mut w = BagWriter::create("runs/passive", WriterOptions::default())?;
//! let state = w.add_topic(TopicSpec::wagon(&wagon_msgs::topics::WAGON_STATE.info()))?;
//! # let cdr = vec![0u8, 1, 0, 0];
//! w.write(state, 1_000, 1_000, &cdr)?; // receive time, send time, CDR bytes as received
//! w.finish()?;
//!
//! let bag = Bag::open("runs/passive")?;
//! for m in bag.messages() {
//!     let m = m?;
//!     println!("{} {} {} bytes", m.log_time, m.topic, m.data.len());
//! }
//! # Ok::<(), wagon_bag::BagError>(())
//! ```

pub mod columns;
pub mod error;
pub mod info;
mod mcapfile;
pub mod metadata;
pub mod qos;
pub mod reader;
pub mod recover;
pub mod type_hash;
pub mod writer;

pub use error::{BagError, Result};
pub use info::{format_info, format_size, InfoTimeZone};
pub use metadata::{BagMetadata, FileInformation, TopicMetadata};
pub use qos::{parse_qos_profiles, qos_profiles_to_yaml, Qos};
pub use reader::{
    Bag, BagMessage, ChunkInfo, Issue, IssueKind, Messages, OpenOptions, ReadOptions, TopicInfo,
};
pub use recover::{recover, recover_with, RecoveryReport};
pub use type_hash::{known_type_hash, rihs01_from_ros2msg};
pub use writer::{BagWriter, Compression, TopicId, TopicSpec, WriterOptions, DEFAULT_CHUNK_SIZE};

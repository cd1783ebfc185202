//! `wagon_bag record`: its command line ([`RecordArgs`], into
//! `wagon_bag_transport::record::RecordOptions`), the recorder node
//! (`wagon_bag_transport::record`) and its summary.

use std::path::PathBuf;

use wagon_bag::{Compression, DEFAULT_CHUNK_SIZE};
use wagon_bag_transport::args::{non_negative, positive};
use wagon_bag_transport::record::{RecordOptions, StopReason};
use wagon_bag_transport::record::{
    DEFAULT_FLUSH_INTERVAL_S, DEFAULT_POLLING_INTERVAL_MS, DEFAULT_READER_DEPTH,
};
use wagon_ros::RosArgs;

/// `wagon_bag record`.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordArgs {
    /// The bag directory to write (default `rosbag2_YYYY_MM_DD-HH_MM_SS`, as ros2 bag record).
    #[arg(short = 'o', long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Topics to record (resolved like a node's topics: relative names under `/`); as
    /// `ros2 bag record`, also given without `--topics`.
    #[arg(value_name = "TOPIC")]
    pub topic_args: Vec<String>,
    /// Topics to record, as the positional TOPIC arguments (both may be given).
    #[arg(long, num_args = 1.., value_name = "TOPIC")]
    pub topics: Vec<String>,
    /// Record every topic discovered, also those that appear while recording.
    #[arg(short = 'a', long)]
    pub all: bool,
    /// With --all, also record /rosout and /parameter_events.
    #[arg(long)]
    pub include_internal: bool,
    /// With --all, also record hidden topics (a name token starting with `_`).
    #[arg(long)]
    pub include_hidden_topics: bool,
    /// Chunk compression.
    #[arg(long, value_name = "none|zstd|lz4", default_value = RecordOptions::default().compression.option_name(), value_parser = Compression::from_option_name)]
    pub compression: Compression,
    /// Replace the output directory if it exists and is not empty.
    #[arg(long)]
    pub overwrite: bool,
    /// Stop after this many seconds (default: until SIGINT/SIGTERM).
    #[arg(long, value_name = "S", value_parser = positive)]
    pub max_duration: Option<f64>,
    /// Finish the open chunk once it is this old, so that it reaches the file (0: by size only).
    #[arg(long, value_name = "S", default_value_t = DEFAULT_FLUSH_INTERVAL_S, value_parser = non_negative)]
    pub flush_interval: f64,
    /// Finish a chunk once it holds this many bytes of records.
    #[arg(long, value_name = "BYTES", default_value_t = DEFAULT_CHUNK_SIZE)]
    pub chunk_size: u64,
    /// History depth of each topic's reader.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_READER_DEPTH)]
    pub reader_depth: usize,
    /// How often to look for new topics and publishers, ms.
    #[arg(long, value_name = "MS", default_value_t = DEFAULT_POLLING_INTERVAL_MS)]
    pub polling_interval: u64,
}

impl From<RecordArgs> for RecordOptions {
    fn from(a: RecordArgs) -> Self {
        let RecordArgs {
            output,
            topic_args,
            mut topics,
            all,
            include_internal,
            include_hidden_topics,
            compression,
            overwrite,
            max_duration,
            flush_interval,
            chunk_size,
            reader_depth,
            polling_interval,
        } = a;
        topics.extend(topic_args);
        RecordOptions {
            output,
            topics,
            all,
            include_internal,
            include_hidden_topics,
            compression,
            overwrite,
            max_duration,
            flush_interval,
            chunk_size,
            reader_depth,
            polling_interval,
        }
    }
}

pub fn run(args: RecordArgs, ros_args: &RosArgs) -> crate::Result {
    let s = wagon_bag_transport::record::run(&args.into(), ros_args)?;
    let m = &s.metadata;
    println!(
        "recorded {} messages on {} topics ({:.3} s) into {}{}",
        m.message_count,
        m.topics.len(),
        m.duration_ns as f64 / 1e9,
        s.dir.display(),
        match s.stopped_by {
            StopReason::Signal => "",
            StopReason::MaxDuration => " (--max-duration reached)",
        }
    );
    for (topic, n) in &s.lost {
        println!("lost {n} messages on {topic}: published, never received");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_those_of_the_library() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            record: RecordArgs,
        }
        use clap::Parser;
        let a = Cli::try_parse_from(["record"]).unwrap();
        assert_eq!(RecordOptions::from(a.record), RecordOptions::default());
        // rosbag2's forms: positional topics, --topics, or both.
        for line in [
            "record /clock /wagon/state",
            "record --topics /clock /wagon/state",
            "record /clock --topics /wagon/state",
        ] {
            let a = Cli::try_parse_from(line.split(' ')).unwrap();
            let mut topics = RecordOptions::from(a.record).topics;
            topics.sort();
            assert_eq!(topics, ["/clock", "/wagon/state"], "{line}");
        }
    }
}

//! `wagon_bag`: record, play and inspect rosbag2 bags (MCAP storage) of the wagon runs.
//!
//! ```text
//! wagon_bag record [-o DIR] [--topics T...] [--all] [--compression none|zstd|lz4] [--overwrite]
//!                  [--max-duration S] [--flush-interval S] ...   [--ros-args ...]
//! wagon_bag play BAG [--rate R] [--loop] [--topics T...] [--start-offset S] [--clock [HZ]]
//!                    [--wait-for-subscribers S]                    [--ros-args ...]
//! wagon_bag info BAG [--utc]
//! wagon_bag analyze BAG [--compare OTHER_BAG] [--plot DIR] [--csv DIR] [--json] ...
//! ```
//!
//! `record` and `play` are ROS 2 nodes (`/wagon_recorder`, `/wagon_player`): the standard
//! `--ros-args` section (remaps, `__node:=`, `__ns:=`, parameters) and `ROS_DOMAIN_ID` /
//! `ROS_AUTOMATIC_DISCOVERY_RANGE` apply. See `wagon_bag::record` and `wagon_bag::play`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use wagon_bag::play::PlayArgs;
use wagon_bag::record::{RecordArgs, StopReason};
use wagon_bag::{format_info, Bag, InfoTimeZone};
use wagon_ros::RosArgs;

#[derive(Parser)]
#[command(
    name = "wagon_bag",
    version,
    about = "Record, play and inspect rosbag2 bags (MCAP storage) of the wagon runs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Record topics into a bag (node /wagon_recorder) until Ctrl-C, SIGTERM or --max-duration.
    Record(RecordArgs),
    /// Republish a bag with its original timing (node /wagon_player).
    Play(PlayArgs),
    /// The figures of a recorded wagon run (peak, RMS and settling per body, comfort indices),
    /// optionally against a second bag, and the paper's figures as PNG.
    Analyze(wagon_bag::analyze::AnalyzeArgs),
    /// Recover a bag whose recorder was killed (no index, no metadata.yaml), or salvage a bag with
    /// corrupted chunks: every complete, intact chunk goes into a new bag; the original is not
    /// touched.
    Recover {
        /// The damaged .mcap file or bag directory.
        input: PathBuf,
        /// The new bag directory (must not exist or be empty).
        output: PathBuf,
    },
    /// Print what `ros2 bag info` prints for a bag.
    Info {
        /// A bag directory or an .mcap file.
        bag: PathBuf,
        /// Start and end times in UTC instead of the local time zone.
        #[arg(long)]
        utc: bool,
    },
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or("info,rustdds=warn"),
    )
    .init();
    let ros_args = match RosArgs::from_env() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("wagon_bag: {e}");
            return ExitCode::from(2);
        }
    };
    let cli = Cli::parse_from(&ros_args.user_args);
    let result: Result<(), Box<dyn std::error::Error>> = match cli.command {
        Command::Record(args) => wagon_bag::record::run(&args, &ros_args).map(|s| {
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
        }),
        Command::Play(args) => wagon_bag::play::run(&args, &ros_args).map(|s| {
            println!(
                "played {} messages on {} topics in {:.3} s ({} pass{}){}",
                s.message_count(),
                s.published.len(),
                s.elapsed.as_secs_f64(),
                s.passes,
                if s.passes == 1 { "" } else { "es" },
                if s.interrupted { ", interrupted" } else { "" }
            );
        }),
        Command::Analyze(args) => wagon_bag::analyze::run(&args).map_err(Into::into),
        Command::Recover { input, output } => wagon_bag::recover(&input, &output)
            .map_err(Into::into)
            .map(|r| {
                for issue in &r.issues {
                    eprintln!("wagon_bag recover: {issue}");
                }
                println!(
                    "recovered {} messages from {} intact chunks into {}",
                    r.messages(),
                    r.chunks_recovered,
                    r.output.display()
                );
            }),
        Command::Info { bag, utc } => Bag::open(&bag).map_err(Into::into).map(|b| {
            let zone = if utc {
                InfoTimeZone::Utc
            } else {
                InfoTimeZone::Local
            };
            print!("{}", format_info(&b, zone));
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("wagon_bag: {e}");
            ExitCode::FAILURE
        }
    }
}

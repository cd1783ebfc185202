//! `wagon_bag`: record, play and inspect rosbag2 bags (MCAP storage) of the wagon runs.
//!
//! ```text
//! wagon_bag record [-o DIR] [--topics T...] [--all] [--compression none|zstd|lz4] [--overwrite]
//!                  [--max-duration S] [--flush-interval S] ...   [--ros-args ...]
//! wagon_bag play BAG [--rate R] [--loop] [--topics T...] [--start-offset S] [--clock [HZ]]
//!                    [--wait-for-subscribers S]                    [--ros-args ...]
//! wagon_bag info BAG [--utc]
//! wagon_bag analyze BAG [--compare OTHER_BAG] [--plot DIR] [--csv DIR] [--json] ...
//! wagon_bag recover FILE_OR_DIR NEW_DIR
//! ```
//!
//! `record` and `play` are ROS 2 nodes (`/wagon_recorder`, `/wagon_player`): the standard
//! `--ros-args` section (remaps, `__node:=`, `__ns:=`, parameters) and `ROS_DOMAIN_ID` /
//! `ROS_AUTOMATIC_DISCOVERY_RANGE` apply. See `wagon_bag_transport::record` and
//! `wagon_bag_transport::play`. One file per command, each with its clap `Args` (turned into the
//! plain options of its library: `RecordOptions`, `PlayOptions`, `AnalyzeOptions`); the format is
//! `wagon_bag`, the DDS side `wagon_bag_transport`, the figures `wagon_bag_analysis`.

mod analyze;
mod info;
mod play;
mod record;
mod recover;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use wagon_ros::RosArgs;

type Result = std::result::Result<(), Box<dyn std::error::Error>>;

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
    Record(record::RecordArgs),
    /// Republish a bag with its original timing (node /wagon_player).
    Play(play::PlayArgs),
    /// The figures of a recorded wagon run (peak, RMS and settling per body, comfort indices),
    /// optionally against a second bag, and the paper's figures as PNG.
    Analyze(analyze::AnalyzeArgs),
    /// Recover a bag whose recorder was killed (no index, no metadata.yaml), or salvage a bag with
    /// corrupted chunks: every complete, intact chunk goes into a new bag; the original is not
    /// touched.
    Recover(recover::RecoverArgs),
    /// Print what `ros2 bag info` prints for a bag.
    Info(info::InfoArgs),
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
    let result = match cli.command {
        Command::Record(args) => record::run(args, &ros_args),
        Command::Play(args) => play::run(args, &ros_args),
        Command::Analyze(args) => analyze::run(args),
        Command::Recover(args) => recover::run(&args),
        Command::Info(args) => info::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("wagon_bag: {e}");
            ExitCode::FAILURE
        }
    }
}

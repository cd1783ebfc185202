//! `wagon_bag play`: its command line ([`PlayArgs`], into
//! `wagon_bag_transport::play::PlayOptions`), the player node (`wagon_bag_transport::play`) and
//! its summary.

use std::path::PathBuf;
use std::sync::OnceLock;

use wagon_bag_transport::args::{non_negative, positive};
use wagon_bag_transport::play::{PlayOptions, DEFAULT_CLOCK_HZ, DEFAULT_RATE};
use wagon_bag_transport::play::{DEFAULT_START_OFFSET_S, DEFAULT_WAIT_FOR_SUBSCRIBERS_S};
use wagon_ros::RosArgs;

/// `wagon_bag play`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlayArgs {
    /// The bag: a bag directory (ours or rosbag2's) or an .mcap file.
    pub bag: PathBuf,
    /// Playback speed factor (2: twice as fast).
    #[arg(short, long, default_value_t = DEFAULT_RATE, value_parser = positive)]
    pub rate: f64,
    /// Play the bag again and again, until SIGINT/SIGTERM.
    #[arg(short = 'l', long = "loop")]
    pub looping: bool,
    /// Only these topics (names as in the bag).
    #[arg(long, num_args = 1.., value_name = "TOPIC")]
    pub topics: Vec<String>,
    /// Skip this many seconds from the start of the bag.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_START_OFFSET_S, value_parser = non_negative)]
    pub start_offset: f64,
    /// Publish /clock (rosgraph_msgs/Clock) with the bag time at HZ (default 100; 0: once
    /// before each message). Give the bag first when using it without a value.
    #[arg(long, value_name = "HZ", num_args = 0..=1, default_missing_value = default_clock_hz(), value_parser = non_negative)]
    pub clock: Option<f64>,
    /// Wait at most this long (s) for every played topic to have a subscriber before starting
    /// (0: do not wait).
    #[arg(long, value_name = "S", default_value_t = DEFAULT_WAIT_FOR_SUBSCRIBERS_S, value_parser = non_negative)]
    pub wait_for_subscribers: f64,
}

/// [`DEFAULT_CLOCK_HZ`] as the text clap parses when `--clock` has no value.
fn default_clock_hz() -> &'static str {
    static TEXT: OnceLock<String> = OnceLock::new();
    TEXT.get_or_init(|| DEFAULT_CLOCK_HZ.to_string())
}

impl From<PlayArgs> for PlayOptions {
    fn from(a: PlayArgs) -> Self {
        let PlayArgs {
            bag,
            rate,
            looping,
            topics,
            start_offset,
            clock,
            wait_for_subscribers,
        } = a;
        PlayOptions {
            bag,
            rate,
            looping,
            topics,
            start_offset,
            clock,
            wait_for_subscribers,
        }
    }
}

pub fn run(args: PlayArgs, ros_args: &RosArgs) -> crate::Result {
    let s = wagon_bag_transport::play::run(&args.into(), ros_args)?;
    println!(
        "played {} messages on {} topics in {:.3} s ({} pass{}){}",
        s.message_count(),
        s.published.len(),
        s.elapsed.as_secs_f64(),
        s.passes,
        if s.passes == 1 { "" } else { "es" },
        if s.interrupted { ", interrupted" } else { "" }
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            play: PlayArgs,
        }
        use clap::Parser;
        let a = Cli::try_parse_from(["play", "bag", "--rate", "2", "--clock"]).unwrap();
        assert_eq!((a.play.rate, a.play.clock), (2.0, Some(100.0)));
        assert_eq!(a.play.wait_for_subscribers, 5.0);
        for (option, bad) in [
            ("--rate", "0"),
            ("--start-offset", "-1"),
            ("--clock", "nan"),
        ] {
            let arg = format!("{option}={bad}");
            let e = Cli::try_parse_from(["play", "bag", &arg])
                .err()
                .unwrap()
                .to_string();
            assert!(e.contains(option) && e.contains(&format!("`{bad}`")), "{e}");
        }
    }

    #[test]
    fn the_defaults_are_those_of_the_library() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            play: PlayArgs,
        }
        use clap::Parser;
        let a = Cli::try_parse_from(["play", "bag"]).unwrap();
        assert_eq!(PlayOptions::from(a.play), PlayOptions::new("bag"));
        let a = Cli::try_parse_from(["play", "bag", "--clock"]).unwrap();
        assert_eq!(a.play.clock, Some(DEFAULT_CLOCK_HZ));
    }
}

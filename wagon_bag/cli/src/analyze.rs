//! `wagon_bag analyze`: its command line ([`AnalyzeArgs`], into
//! `wagon_bag_analysis::AnalyzeOptions`) and the figures of a recorded run
//! (`wagon_bag_analysis`).

use std::path::PathBuf;

use wagon_bag_analysis::{AnalyzeOptions, DEFAULT_COMFORT_WINDOW_S};

/// `wagon_bag analyze`: the figures of a recorded run.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct AnalyzeArgs {
    /// The bag: a rosbag2 directory (or an .mcap file) of a wagon run.
    #[arg(value_name = "BAG")]
    pub bag: PathBuf,
    /// A second bag (e.g. the controlled run) to compare with the first, side by side with the
    /// improvement of this one over BAG in percent.
    #[arg(long, value_name = "OTHER_BAG")]
    pub compare: Option<PathBuf>,
    /// Draw the paper's figures (coach and bogie displacement, velocity and acceleration against
    /// time, coach-acceleration PSD) of the bag(s) as PNG files into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Write each bag's samples as CSV into this directory (`<run>.csv`, the columns of
    /// `wagon simulate --trace-csv`).
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Measure settling times from this sim time on, s (default: the bag's `settle_after`, else 0).
    #[arg(long, value_name = "S")]
    pub settle_after: Option<f64>,
    /// Half-width of the settling band, m (default: the bag's `settling_band`, else 0.02).
    #[arg(long, value_name = "M")]
    pub band: Option<f64>,
    /// Window of the running comfort figures, s: those of the last window of the run, as the
    /// plant's last `/ride/comfort` message has them with the same `comfort_window`.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_COMFORT_WINDOW_S)]
    pub comfort_window: f64,
    /// Print the figures as JSON (the `runs` and `improvement_percent` of `wagon simulate --json`).
    #[arg(long)]
    pub json: bool,
}

impl From<AnalyzeArgs> for AnalyzeOptions {
    fn from(a: AnalyzeArgs) -> Self {
        let AnalyzeArgs {
            bag,
            compare,
            plot,
            csv,
            settle_after,
            band,
            comfort_window,
            json,
        } = a;
        AnalyzeOptions {
            bag,
            compare,
            plot,
            csv,
            settle_after,
            band,
            comfort_window,
            json,
        }
    }
}

pub fn run(args: AnalyzeArgs) -> crate::Result {
    wagon_bag_analysis::run(&args.into()).map_err(Into::into)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_those_of_the_library() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            analyze: AnalyzeArgs,
        }
        use clap::Parser;
        let a = Cli::try_parse_from(["analyze", "bag"]).unwrap();
        assert_eq!(AnalyzeOptions::from(a.analyze), AnalyzeOptions::new("bag"));
    }
}

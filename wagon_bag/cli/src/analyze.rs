//! `wagon_bag analyze`: the figures of a recorded run (`wagon_bag_analysis`).

use wagon_bag_analysis::AnalyzeArgs;

pub fn run(args: &AnalyzeArgs) -> crate::Result {
    wagon_bag_analysis::run(args).map_err(Into::into)
}

//! `wagon_bag info`: what `ros2 bag info` prints, from the bag's index (`wagon_bag::format_info`).

use std::path::PathBuf;

use wagon_bag::{format_info, Bag, InfoTimeZone};

#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// A bag directory or an .mcap file.
    bag: PathBuf,
    /// Start and end times in UTC instead of the local time zone.
    #[arg(long)]
    utc: bool,
}

pub fn run(args: &InfoArgs) -> crate::Result {
    let b = Bag::open(&args.bag)?;
    let zone = if args.utc {
        InfoTimeZone::Utc
    } else {
        InfoTimeZone::Local
    };
    print!("{}", format_info(&b, zone));
    Ok(())
}

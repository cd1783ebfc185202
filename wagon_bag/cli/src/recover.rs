//! `wagon_bag recover`: a killed or damaged recording into a new, complete bag
//! (`wagon_bag::recover`).

use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct RecoverArgs {
    /// The damaged .mcap file or bag directory.
    input: PathBuf,
    /// The new bag directory (must not exist or be empty).
    output: PathBuf,
}

pub fn run(args: &RecoverArgs) -> crate::Result {
    let r = wagon_bag::recover(&args.input, &args.output)?;
    for issue in &r.issues {
        eprintln!("wagon_bag recover: {issue}");
    }
    println!(
        "recovered {} messages from {} intact chunks into {}",
        r.messages(),
        r.chunks_recovered,
        r.output.display()
    );
    Ok(())
}

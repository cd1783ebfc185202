//! `wagon comfort FILE`: every comfort figure of a measured acceleration record: a CSV file
//! (streamed row by row, `ride_comfort::CsvRows` into `ride_comfort::StreamingComfort`, so an
//! hour at 1 kHz runs in the memory of a few 5 s windows) or an Imu topic of a bag (`--topic`,
//! `wagon_bag_analysis::imu_record`), with `--json` and `--plot DIR` (the weighted spectra and the
//! continuous comfort against time).

use std::path::{Path, PathBuf};

use ride_comfort::{Axis, CsvOptions, CsvRows, Psd, RecordComfort, StreamingComfort};
use serde_json::json;
use wagon_bag_transport::args::positive;
use wagon_plot::{psd_plot, time_plot, Series, Spectrum};

/// The command line of `wagon comfort`.
#[derive(Debug, Clone, clap::Args)]
pub struct ComfortArgs {
    /// A CSV file (a `time` column in s and acceleration columns `a_x`, `a_y`, `a_z` in m/s²) or
    /// a bag (a directory or an .mcap file, with --topic).
    pub file: PathBuf,
    /// The bag's `sensor_msgs/Imu` topic to read.
    #[arg(long, value_name = "TOPIC")]
    pub topic: Option<String>,
    /// Read the CSV column NAME as axis x, y or z (repeatable).
    #[arg(long = "axis", value_name = "NAME=x|y|z", value_parser = parse_axis_column)]
    pub axes: Vec<(String, Axis)>,
    /// The sample rate, Hz, of a CSV file without a `time` column.
    #[arg(long, value_name = "HZ", value_parser = positive)]
    pub rate: Option<f64>,
    /// Print the figures as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Draw the weighted spectra and the continuous comfort as PNG files into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// `NAME=x|y|z`.
pub fn parse_axis_column(s: &str) -> std::result::Result<(String, Axis), String> {
    let (name, axis) = s
        .rsplit_once('=')
        .ok_or_else(|| format!("`{s}` is not NAME=x|y|z"))?;
    let axis = Axis::ALL
        .into_iter()
        .find(|a| a.letter() == axis)
        .ok_or_else(|| format!("`{axis}` in `{s}` is not an axis: x, y or z"))?;
    if name.is_empty() {
        return Err(format!("`{s}` names no column"));
    }
    Ok((name.to_string(), axis))
}

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// Whether `path` is a bag: a directory, or an `.mcap` file.
fn is_bag(path: &Path) -> bool {
    path.is_dir() || path.extension().is_some_and(|e| e == "mcap")
}

/// Streams the record `args` name into the figures' accumulator: a CSV file row by row (it is
/// never held), a bag's Imu topic from its record.
pub fn read_comfort(args: &ComfortArgs) -> Result<StreamingComfort> {
    if is_bag(&args.file) {
        let Some(topic) = &args.topic else {
            return Err(format!(
                "{} is a bag: name its Imu topic with --topic",
                args.file.display()
            )
            .into());
        };
        if !args.axes.is_empty() || args.rate.is_some() {
            return Err("--axis and --rate are for CSV files; a bag's Imu gives both".into());
        }
        let record = wagon_bag_analysis::imu_record(&args.file, topic)?;
        let axes: Vec<(Axis, String)> = record
            .axes
            .iter()
            .map(|a| (a.axis, a.column.clone()))
            .collect();
        let in_file = |e: ride_comfort::ComfortError| format!("{}: {e}", args.file.display());
        let mut comfort = StreamingComfort::new(record.sample_rate_hz, &axes).map_err(in_file)?;
        let mut row = Vec::with_capacity(axes.len());
        for i in 0..record.len() {
            row.clear();
            row.extend(record.axes.iter().map(|a| a.samples[i]));
            comfort.push(&row).map_err(in_file)?;
        }
        return Ok(comfort);
    }
    if args.topic.is_some() {
        return Err(format!(
            "{} is not a bag (a directory or an .mcap file): --topic is for bags",
            args.file.display()
        )
        .into());
    }
    let options = CsvOptions {
        axes: args.axes.clone(),
        sample_rate_hz: args.rate,
    };
    Ok(StreamingComfort::of_csv(CsvRows::open(
        &args.file, &options,
    )?)?)
}

/// Runs `wagon comfort`: what it prints.
pub fn run(args: &ComfortArgs) -> Result<String> {
    let streamed = read_comfort(args)?;
    let comfort = streamed
        .finish()
        .map_err(|e| format!("{}: {e}", args.file.display()))?;
    let plots = match &args.plot {
        Some(dir) => plot(dir, &streamed, &comfort)?,
        None => Vec::new(),
    };
    if args.json {
        let value = json!({
            "source": args.file,
            "topic": args.topic,
            "comfort": comfort,
            "mean_comfort_scale": comfort.mean_comfort.scale().as_str(),
            "figures_written": plots,
        });
        return Ok(serde_json::to_string_pretty(&value)? + "\n");
    }
    let mut out = format!(
        "{}{}: {}",
        args.file.display(),
        args.topic
            .as_ref()
            .map_or(String::new(), |t| format!(" {t}")),
        comfort.table()
    );
    for p in &plots {
        out.push_str(&format!("wrote {}\n", p.display()));
    }
    Ok(out)
}

/// `DIR/comfort_psd.png`: each axis's PSD (the accumulator's Welch, Sperling's 5 s segments),
/// unweighted and times the squared magnitude of its EN 12299 weighting;
/// `DIR/comfort_cc.png`: each axis's Cc against time.
fn plot(dir: &Path, streamed: &StreamingComfort, comfort: &RecordComfort) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut psds = Vec::new();
    for ((_, psd), figures) in streamed.spectra()?.into_iter().zip(&comfort.axes) {
        let weighting = figures.en_12299_weighting;
        let weighted = Psd {
            frequency_hz: psd.frequency_hz.clone(),
            density: psd
                .frequency_hz
                .iter()
                .zip(&psd.density)
                .map(|(&f, &g)| weighting.magnitude(f).powi(2) * g)
                .collect(),
        };
        let letter = figures.axis.letter();
        psds.push((format!("{letter} ({})", figures.source), psd));
        psds.push((format!("{letter}, {} weighted", weighting.name()), weighted));
    }
    let spectra: Vec<Spectrum<'_>> = psds
        .iter()
        .map(|(label, psd)| Spectrum {
            label,
            frequency_hz: &psd.frequency_hz,
            density: &psd.density,
        })
        .collect();
    let psd_path = dir.join("comfort_psd.png");
    psd_plot(
        &psd_path,
        "acceleration PSD, unweighted and EN 12299 weighted",
        "PSD ((m/s²)²/Hz)",
        &spectra,
    )?;
    let labels: Vec<String> = comfort
        .axes
        .iter()
        .map(|a| format!("Cc {}", a.axis.letter()))
        .collect();
    let series: Vec<Series<'_>> = comfort
        .axes
        .iter()
        .zip(&labels)
        .map(|(a, label)| Series {
            label,
            time: &a.cc.time_s,
            values: &a.cc.value_m_s2,
        })
        .collect();
    let cc_path = dir.join("comfort_cc.png");
    time_plot(
        &cc_path,
        "EN 12299 continuous comfort (5 s RMS, each second)",
        "Cc (m/s²)",
        &series,
    )?;
    Ok(vec![psd_path, cc_path])
}

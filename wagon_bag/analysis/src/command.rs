//! The command `wagon_bag analyze` ([`AnalyzeOptions`], [`run`]) and its outputs: the table, JSON,
//! CSV and the plots.

use super::*;

/// Default settling band when neither the bag nor `--band` gives one, m (the scenarios' default).
pub const DEFAULT_SETTLING_BAND: f64 = 0.02;

/// Default window of the running comfort figures, s: that of the plant's `/ride/comfort`.
pub use ride_comfort::DEFAULT_COMFORT_WINDOW_S;

/// What to analyse, and how ([`run`], [`analyze_bags`], [`analyze_to`]): the options of
/// `wagon_bag analyze`, whose command line (`wagon_bag_cli`) fills them in.
/// [`AnalyzeOptions::new`] gives the defaults of the command.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyzeOptions {
    /// The bag: a rosbag2 directory (or an .mcap file) of a wagon run.
    pub bag: PathBuf,
    /// A second bag (e.g. the controlled run) to compare with the first, side by side with the
    /// improvement of this one over `bag` in percent.
    pub compare: Option<PathBuf>,
    /// Draw the paper's figures (coach and bogie displacement, velocity and acceleration against
    /// time, coach-acceleration PSD) of the bag(s) as PNG files into this directory.
    pub plot: Option<PathBuf>,
    /// Write each bag's samples as CSV into this directory (`<run>.csv`, the columns of
    /// `wagon simulate --trace-csv`).
    pub csv: Option<PathBuf>,
    /// Measure settling times from this sim time on, s (`None`: the bag's `settle_after`, else 0).
    pub settle_after: Option<f64>,
    /// Half-width of the settling band, m (`None`: the bag's `settling_band`, else
    /// [`DEFAULT_SETTLING_BAND`]).
    pub band: Option<f64>,
    /// Window of the running comfort figures, s: those of the last window of the run, as the
    /// plant's last `/ride/comfort` message has them with the same `comfort_window`. Default
    /// [`DEFAULT_COMFORT_WINDOW_S`].
    pub comfort_window: f64,
    /// Print the figures as JSON (the `runs` and `improvement_percent` of `wagon simulate --json`).
    pub json: bool,
}

impl AnalyzeOptions {
    /// Analyses `bag` with the defaults of `wagon_bag analyze`.
    pub fn new(bag: impl Into<PathBuf>) -> Self {
        AnalyzeOptions {
            bag: bag.into(),
            compare: None,
            plot: None,
            csv: None,
            settle_after: None,
            band: None,
            comfort_window: DEFAULT_COMFORT_WINDOW_S,
            json: false,
        }
    }
}

/// A bag read for the command, with the settling it was analysed with.
#[derive(Debug, Clone)]
pub struct AnalyzedRun {
    pub data: RunData,
    pub settle_after: f64,
    pub band: f64,
    pub figures: RunFigures,
    /// Window of `running_comfort`, s.
    pub comfort_window: f64,
    /// Per reported body, the comfort figures of the last window.
    pub running_comfort: Vec<(&'static str, WindowComfort)>,
}

/// The JSON `analyze --json` prints: `bags` (what each bag held), `runs` (name, coupling, bodies
/// with their figures) and `improvement_percent` (of the last run over the first, or null), the
/// last two as `wagon simulate --json` has them.
pub fn json_report(runs: &[AnalyzedRun], figures_written: &[PathBuf]) -> Result<serde_json::Value> {
    let bags = runs
        .iter()
        .map(|r| -> Result<serde_json::Value> {
            let d = &r.data;
            let signals: serde_json::Map<_, _> = d
                .signals
                .iter()
                .filter(|c| c.expected)
                .map(|c| {
                    (
                        c.signal.topic().name.to_owned(),
                        json!({"messages": c.messages, "missing_steps": c.missing}),
                    )
                })
                .collect();
            Ok(json!({
                "path": d.source.display().to_string(),
                "scenario": d.info.scenario,
                "run": d.info.run,
                "coupling": d.info.coupling,
                "control_period": wagon_plant::seconds(d.period_ns),
                "first_step": d.first_step,
                "last_step": d.last_step,
                "steps": d.rows,
                "settle_after": r.settle_after,
                "settling_band": r.band,
                "topics": signals,
                "refused": d.refused,
                "duplicates": d.duplicates,
                "late": d.late,
                "csv": d.csv.as_ref().map(|p| p.display().to_string()),
                "running_comfort": {
                    "window_s": r.comfort_window,
                    "at": d.series.time.last(),
                    "bodies": r.running_comfort.iter().map(|(n, f)| Ok((n.to_string(), serde_json::to_value(f)?))).collect::<std::result::Result<serde_json::Map<_, _>, serde_json::Error>>()?,
                },
            }))
        })
        .collect::<Result<Vec<_>>>()?;
    let figures: Vec<RunFigures> = runs.iter().map(|r| r.figures.clone()).collect();
    let runs_json = figures
        .iter()
        .map(|f| {
            let bodies: serde_json::Map<_, _> = f
                .bodies
                .iter()
                .map(|(n, b)| Ok((n.clone(), serde_json::to_value(b)?)))
                .collect::<std::result::Result<_, serde_json::Error>>()?;
            Ok(json!({"name": f.run, "coupling": f.coupling, "bodies": bodies}))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(json!({
        "bags": bags,
        "runs": runs_json,
        "improvement_percent": serde_json::to_value(improvements(&figures))?,
        "figures": figures_written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
    }))
}

/// Reads the bag(s) of `args`, writes CSVs and figures if asked, and returns what was analysed.
pub fn analyze_bags(args: &AnalyzeOptions) -> Result<(Vec<AnalyzedRun>, Vec<PathBuf>)> {
    if !(args.comfort_window.is_finite() && args.comfort_window > 0.0) {
        return Err(AnalyzeError::Usage(format!(
            "--comfort-window {}: must be a finite number of seconds > 0",
            args.comfort_window
        )));
    }
    for (what, v) in [("--settle-after", args.settle_after), ("--band", args.band)] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) || (what == "--band" && v == 0.0) {
                return Err(AnalyzeError::Usage(format!(
                    "{what} {v}: must be a finite number {}",
                    if what == "--band" { "> 0" } else { ">= 0" }
                )));
            }
        }
    }
    let paths: Vec<&Path> = std::iter::once(args.bag.as_path())
        .chain(args.compare.as_deref())
        .collect();
    let opened = paths.iter().map(BagRun::open).collect::<Result<Vec<_>>>()?;
    if let Some(dir) = &args.csv {
        std::fs::create_dir_all(dir).map_err(|e| {
            std::io::Error::new(
                e.kind(),
                format!("cannot create CSV directory {}: {e}", dir.display()),
            )
        })?;
    }
    let mut used_names = BTreeSet::new();
    let mut runs = Vec::new();
    for b in &opened {
        let csv = args.csv.as_ref().map(|dir| {
            let mut name = b.info.run.clone();
            let mut n = 2;
            while !used_names.insert(name.clone()) {
                name = format!("{}-{n}", b.info.run);
                n += 1;
            }
            dir.join(format!("{name}.csv"))
        });
        let data = b.read(csv.as_deref())?;
        let settle_after = args.settle_after.or(data.info.settle_after).unwrap_or(0.0);
        let band = args
            .band
            .or(data.info.settling_band)
            .unwrap_or(DEFAULT_SETTLING_BAND);
        let figures = data.figures(settle_after, band)?;
        let running_comfort = data.running_comfort(args.comfort_window)?;
        runs.push(AnalyzedRun {
            data,
            settle_after,
            band,
            figures,
            comfort_window: args.comfort_window,
            running_comfort,
        });
    }
    let written = match &args.plot {
        Some(dir) => {
            let series: Vec<RunSeries> = runs.iter().map(|r| r.data.series.clone()).collect();
            wagon_plot::paper_figures(dir, &series)?
        }
        None => Vec::new(),
    };
    Ok((runs, written))
}

/// Writes the report of `args` (table or JSON) to `out`; notes on what the bags lacked go to
/// stderr.
pub fn analyze_to(args: &AnalyzeOptions, out: &mut dyn Write) -> Result<()> {
    if let Some(runs) = two_bogie_runs(args)? {
        return analyze_two_bogie(args, &runs, out);
    }
    let (runs, written) = analyze_bags(args)?;
    for r in &runs {
        for n in r.data.notes() {
            eprintln!("wagon_bag analyze: {}: {n}", r.data.source.display());
        }
    }
    if args.json {
        let v = json_report(&runs, &written)?;
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    for r in &runs {
        let d = &r.data;
        let what = match (&d.info.scenario, &d.info.coupling) {
            (Some(s), Some(c)) => format!("run `{}` of scenario {s}, coupling {c}", d.info.run),
            (Some(s), None) => format!("run `{}` of scenario {s}", d.info.run),
            (None, Some(c)) => format!("run `{}`, coupling {c}", d.info.run),
            (None, None) => format!("run `{}`", d.info.run),
        };
        let (t0, t1) = match (d.series.time.first(), d.series.time.last()) {
            (Some(a), Some(b)) => (*a, *b),
            _ => (0.0, 0.0),
        };
        writeln!(out, "Bag {}: {what}", d.source.display())?;
        writeln!(
            out,
            "  {} steps of {} s, t = {t0} s to {t1} s; settling after t = {} s within ±{} m",
            d.rows,
            wagon_plant::seconds(d.period_ns),
            r.settle_after,
            r.band
        )?;
        for (body, f) in &r.running_comfort {
            writeln!(
                out,
                "  {body}, last {} s (as /ride/comfort): Wk RMS {:.4} m/s² ({}), Wb RMS {:.4} m/s², Cc_z {:.4} m/s², Sperling Wz {}, peak {:.4} m/s², RMS {:.4} m/s²",
                f.window_s,
                f.weighted_rms_wk,
                f.label,
                f.weighted_rms_wb,
                f.continuous_comfort_cc_z,
                f.sperling_wz.map_or("-".into(), |w| format!("{w:.3}")),
                f.peak,
                f.rms
            )?;
        }
    }
    writeln!(out)?;
    let figures: Vec<RunFigures> = runs.iter().map(|r| r.figures.clone()).collect();
    write!(out, "{}", table(&figures))?;
    let csvs: Vec<&PathBuf> = runs.iter().filter_map(|r| r.data.csv.as_ref()).collect();
    if !csvs.is_empty() {
        writeln!(out, "\nSamples written:")?;
        for p in csvs {
            writeln!(out, "  {}", p.display())?;
        }
    }
    if !written.is_empty() {
        writeln!(out, "\nFigures written:")?;
        for p in &written {
            writeln!(out, "  {}", p.display())?;
        }
    }
    Ok(())
}

/// The two-bogie runs of `args`' bags when the first is a two-bogie coach's (and then the one to
/// compare must be one too), else `None`.
fn two_bogie_runs(args: &AnalyzeOptions) -> Result<Option<Vec<TwoBogieBagRun>>> {
    let first = Bag::open(&args.bag)?;
    if !is_two_bogie(&first) {
        return Ok(None);
    }
    let mut runs = vec![read_two_bogie(
        &args.bag,
        &first,
        &run_name_of_path(&args.bag),
    )?];
    if let Some(other) = &args.compare {
        let bag = Bag::open(other)?;
        if !is_two_bogie(&bag) {
            return Err(AnalyzeError::Usage(format!(
                "{} is a two-bogie bag and {} is not: --compare needs two bags of one model",
                args.bag.display(),
                other.display()
            )));
        }
        runs.push(read_two_bogie(other, &bag, &run_name_of_path(other))?);
    }
    Ok(Some(runs))
}

/// `wagon_bag analyze`: prints the report of `args` on stdout.
pub fn run(args: &AnalyzeOptions) -> Result<()> {
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    analyze_to(args, &mut lock)?;
    lock.flush()?;
    Ok(())
}

//! A bag of the two-bogie coach (`model: two_bogie`, the topics of `wagon_msgs::two_bogie`) for
//! `wagon_bag analyze`: its floor accelerometers and actuator forces, aligned by stamp, and the
//! figures per floor position of `ride_comfort::report` ([`TwoBogieFigures`], [`floor_table`]),
//! the ones `wagon simulate` prints for the run, computed by the same code from the same series.

use ride_comfort::report::{figures_json, floor_table, improvements_json, TwoBogieFigures};
use wagon_msgs::two_bogie::{ACTUATOR_FORCES, ACTUATOR_NAMES, CAR_BODY_ACCELEROMETERS};
use wagon_plant::two_bogie::FLOOR_POINT_NAMES;
use wagon_plot::FloorRunSeries;

use super::*;

/// Whether `bag` holds a two-bogie run: messages on its centre floor accelerometer.
pub fn is_two_bogie(bag: &Bag) -> bool {
    bag.topic(CAR_BODY_ACCELEROMETERS[1].name)
        .is_some_and(|t| t.message_count > 0)
}

/// A two-bogie bag read for the figures.
#[derive(Debug, Clone)]
pub struct TwoBogieBagRun {
    pub source: PathBuf,
    pub info: RunInfo,
    /// Control period, ns.
    pub period_ns: u64,
    /// Sim time of each step, s (every topic has every step from the first to the last).
    pub time: Vec<f64>,
    /// The floor accelerometers' samples, front, centre, rear, m/s².
    pub floor_acceleration: [Vec<f64>; 3],
    /// The actuators' applied forces, front, rear, N.
    pub actuator_forces: [Vec<f64>; 2],
}

impl TwoBogieBagRun {
    /// The run's figures per floor position.
    pub fn figures(&self) -> Result<TwoBogieFigures> {
        TwoBogieFigures::of(
            self.floor_acceleration.each_ref().map(Vec::as_slice),
            self.actuator_forces.each_ref().map(Vec::as_slice),
            1e9 / self.period_ns as f64,
        )
        .map_err(|source| AnalyzeError::Figures {
            path: self.source.clone(),
            run: self.info.run.clone(),
            source,
        })
    }
}

/// Reads the floor accelerometers and applied forces of the two-bogie bag `bag` (opened from
/// `path`, named `fallback` without metadata). Every step from the first stamp to the last must
/// be on every one of those topics, once; the error names the topic and the first step missing.
pub fn read_two_bogie(path: &Path, bag: &Bag, fallback: &str) -> Result<TwoBogieBagRun> {
    let invalid = |detail: String| AnalyzeError::Invalid {
        path: path.to_path_buf(),
        detail,
    };
    let info = match bag.metadata() {
        Some(m) => RunInfo::from_custom_data(&m.custom_data, fallback).map_err(invalid)?,
        None => RunInfo::named(fallback),
    };
    let topics: Vec<&'static str> = CAR_BODY_ACCELEROMETERS
        .iter()
        .map(|t| t.name)
        .chain(ACTUATOR_FORCES.iter().map(|t| t.name))
        .collect();
    let missing: Vec<&str> = topics
        .iter()
        .copied()
        .filter(|t| bag.topic(t).is_none_or(|t| t.message_count == 0))
        .collect();
    if !missing.is_empty() {
        return Err(AnalyzeError::NotAWagonRun {
            path: path.to_path_buf(),
            detail: format!(
                "a two-bogie bag (it has {}) without messages on {}, which the figures need",
                CAR_BODY_ACCELEROMETERS[1].name,
                missing.join(", ")
            ),
            missing,
        });
    }
    // (stamp ns, value) of each topic, in the order of `topics`.
    let mut samples: Vec<Vec<(u64, f64)>> = vec![Vec::new(); topics.len()];
    let wanted: BTreeSet<String> = topics.iter().map(|t| (*t).to_owned()).collect();
    for m in bag.messages_with(ReadOptions {
        topics: Some(wanted),
        ..ReadOptions::default()
    }) {
        let m = m?;
        let Some(index) = topics.iter().position(|t| *t == &*m.topic) else {
            continue;
        };
        let topic = topics[index];
        let decoded = if index < CAR_BODY_ACCELEROMETERS.len() {
            wagon_msgs::cdr::deserialize::<Imu>(&m.data)
                .map_err(|e| e.to_string())
                .and_then(|imu| wire::parse_accelerometer(topic, &imu).map_err(|e| e.to_string()))
        } else {
            wagon_msgs::cdr::deserialize::<WrenchStamped>(&m.data)
                .map_err(|e| e.to_string())
                .and_then(|w| wire::parse_force(topic, &w).map_err(|e| e.to_string()))
        };
        let sample = decoded
            .map_err(|e| invalid(format!("{topic}, message {}: {e}", samples[index].len())))?;
        samples[index].push(sample);
    }
    let period_ns = match info.control_period {
        Some(p) => period_ns_of(p).map_err(|e| invalid(format!("metadata.yaml: {e}")))?,
        None => match samples[1].as_slice() {
            [(a, _), (b, _), ..] if b > a => b - a,
            _ => {
                return Err(invalid(format!(
                    "cannot tell the control period: the metadata has no `control_period` and \
                     {} has fewer than two increasing stamps",
                    CAR_BODY_ACCELEROMETERS[1].name
                )))
            }
        },
    };
    for s in &mut samples {
        s.sort_by_key(|&(stamp, _)| stamp);
    }
    let first = samples[1][0].0;
    let steps = samples[1].len();
    for (topic, s) in topics.iter().zip(&samples) {
        for (k, &(stamp, _)) in s.iter().enumerate() {
            let expected = first + k as u64 * period_ns;
            if stamp != expected {
                return Err(invalid(format!(
                    "{topic}: step {} (t = {} s) is {}",
                    k,
                    wagon_plant::seconds(expected),
                    if stamp > expected {
                        "missing"
                    } else {
                        "there twice"
                    }
                )));
            }
        }
        if s.len() != steps {
            return Err(invalid(format!(
                "{topic} has {} steps, {} has {steps}",
                s.len(),
                CAR_BODY_ACCELEROMETERS[1].name
            )));
        }
    }
    let values = |i: usize| -> Vec<f64> { samples[i].iter().map(|&(_, v)| v).collect() };
    Ok(TwoBogieBagRun {
        source: path.to_path_buf(),
        info,
        period_ns,
        time: samples[1]
            .iter()
            .map(|&(stamp, _)| wagon_plant::seconds(stamp))
            .collect(),
        floor_acceleration: [values(0), values(1), values(2)],
        actuator_forces: [values(3), values(4)],
    })
}

/// `wagon_bag analyze` of two-bogie bags: the per-floor-position table of `wagon simulate` (or
/// its figures as JSON), and the floor figures with `--plot`. The paper model's `--csv`,
/// `--settle-after` and `--band` do not apply and are refused.
pub(crate) fn analyze_two_bogie(
    args: &AnalyzeOptions,
    runs: &[TwoBogieBagRun],
    out: &mut dyn Write,
) -> Result<()> {
    let unsupported: Vec<&str> = [
        ("--csv", args.csv.is_some()),
        ("--settle-after", args.settle_after.is_some()),
        ("--band", args.band.is_some()),
    ]
    .into_iter()
    .filter_map(|(option, given)| given.then_some(option))
    .collect();
    if !unsupported.is_empty() {
        return Err(AnalyzeError::Usage(format!(
            "{}: {} not for a two-bogie bag (its figures are per floor position, with no \
             settling time)",
            args.bag.display(),
            unsupported.join(", ")
        )));
    }
    let figures = runs
        .iter()
        .map(TwoBogieBagRun::figures)
        .collect::<Result<Vec<_>>>()?;
    let columns: Vec<String> = runs.iter().map(|r| r.info.run.clone()).collect();
    let written = match &args.plot {
        Some(dir) => {
            let series: Vec<FloorRunSeries> = runs
                .iter()
                .map(|r| FloorRunSeries {
                    name: r.info.run.clone(),
                    time: r.time.clone(),
                    acceleration: r.floor_acceleration.to_vec(),
                })
                .collect();
            wagon_plot::floor_figures(dir, &FLOOR_POINT_NAMES, &series)?
        }
        None => Vec::new(),
    };
    if args.json {
        let bags: Vec<serde_json::Value> = runs
            .iter()
            .map(|r| {
                json!({
                    "path": r.source.display().to_string(),
                    "model": "two_bogie",
                    "scenario": r.info.scenario,
                    "run": r.info.run,
                    "control_period": wagon_plant::seconds(r.period_ns),
                    "steps": r.time.len(),
                })
            })
            .collect();
        let run_figures: Vec<serde_json::Value> = runs
            .iter()
            .zip(&figures)
            .map(|(r, f)| {
                let mut run = serde_json::Map::new();
                run.insert("name".to_owned(), json!(r.info.run));
                run.extend(figures_json(&FLOOR_POINT_NAMES, &ACTUATOR_NAMES, f));
                serde_json::Value::Object(run)
            })
            .collect();
        let document = json!({
            "bags": bags,
            "runs": run_figures,
            "improvement_percent": improvements_json(&FLOOR_POINT_NAMES, &columns, &figures),
            "figures": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&document)?)?;
        return Ok(());
    }
    for r in runs {
        let what = match &r.info.scenario {
            Some(s) => format!("run `{}` of scenario {s}", r.info.run),
            None => format!("run `{}`", r.info.run),
        };
        let (t0, t1) = (
            r.time.first().copied().unwrap_or(0.0),
            r.time.last().copied().unwrap_or(0.0),
        );
        writeln!(
            out,
            "Bag {}: {what} (two-bogie coach)\n  {} steps of {} s, t = {t0} s to {t1} s",
            r.source.display(),
            r.time.len(),
            wagon_plant::seconds(r.period_ns)
        )?;
    }
    writeln!(out)?;
    write!(
        out,
        "{}",
        floor_table(&FLOOR_POINT_NAMES, &ACTUATOR_NAMES, columns, &figures)
    )?;
    if !written.is_empty() {
        writeln!(out, "\nFigures written:")?;
        for p in &written {
            writeln!(out, "  {}", p.display())?;
        }
    }
    Ok(())
}

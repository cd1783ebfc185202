//! The figures of a wagon run, per body, the comparison table of several runs, and the per-sample
//! CSV of a run — from plain series, so that every front end prints the same numbers: `wagon
//! simulate` (in process), `wagon run` (over DDS, from its bag) and `wagon_bag analyze` (from any
//! recorded bag).
//!
//! - [`BodyFigures`]: peak |x|, |ẋ|, |ẍ|, RMS ẍ, settling time, ISO 2631-1 Wk RMS and its comfort
//!   label, Sperling Wz of one body;
//! - [`RunFigures`]: those of every body of a run, from [`BodySignals`];
//! - [`table`]: runs side by side, with the improvement of the last over the first;
//!   [`Improvement`] / [`improvements`] the same percentages as data (for JSON);
//! - [`FigureTable`]: the renderer of every such table (the two-bogie coach's per floor
//!   position too), with one improvement column or one per run ([`Comparison`]);
//! - [`TraceCsv`]: one row per control step, every value printed round-trip exact;
//! - [`FloorFigures`], [`TwoBogieFigures`], [`floor_table`]: the two-bogie coach's, per floor
//!   position.
//!
//! ```
//! use ride_comfort::report::{table, BodySignals, RunFigures};
//!
//! let fs = 1000.0;
//! let x: Vec<f64> = (0..5000).map(|i| (-(i as f64) / 500.0).exp()).collect();
//! let v: Vec<f64> = x.iter().map(|x| -2.0 * x).collect();
//! let a: Vec<f64> = x.iter().map(|x| 4.0 * x).collect();
//! let coach = BodySignals {
//!     name: "coach",
//!     displacement: &x,
//!     velocity: &v,
//!     acceleration: &a,
//!     sample_rate: fs,
//! };
//! let run = RunFigures::new("passive", "passive", &[coach], 0.0, 0.02)?;
//! assert_eq!(run.body("coach").unwrap().peak_displacement, 1.0);
//! assert!(table(&[run]).contains("peak |x| (m)"));
//! # Ok::<(), ride_comfort::ComfortError>(())
//! ```

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

mod floor_figures;
pub use floor_figures::{
    figures_json, floor_table, improvements_json, FloorFigures, TwoBogieFigures, FLOOR_FIGURES,
};

use crate::{
    peak_abs, rms, settling_time_from, sperling_wz, weighted_rms, Axis, ComfortError, ComfortLabel,
    ContinuousComfort, MeanComfort, MeanComfortScale, Weighting, EN12299_WINDOW_S,
};

/// The bodies the table reports: the coach (what passengers feel) and the bogie frame, by the
/// names the wagon uses for them (`wagon_plant::BODY_NAMES`, `/wagon/state` joint names).
pub const REPORTED_BODIES: [&str; 2] = ["coach", "bogie"];

/// Figures of one body over one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyFigures {
    /// Peak |x|, m.
    pub peak_displacement: f64,
    /// Peak |ẋ|, m/s.
    pub peak_velocity: f64,
    /// Peak |ẍ|, m/s².
    pub peak_acceleration: f64,
    /// RMS of ẍ, m/s².
    pub rms_acceleration: f64,
    /// Time after `settle_after` until the displacement stays within the band of its final value, s
    /// (`None`: still outside the band at the end).
    pub settling_time: Option<f64>,
    /// ISO 2631-1 Wk-weighted RMS of ẍ, m/s².
    pub wk_rms: f64,
    /// ISO 2631-1 Annex C comfort label of the Wk-weighted RMS.
    pub comfort: ComfortLabel,
    /// Sperling ride index Wz (vertical).
    pub sperling_wz: f64,
    /// EN 12299 Wb-weighted RMS of ẍ, m/s².
    pub wb_rms: f64,
    /// The largest EN 12299 continuous comfort of the vertical axis, Cc_z, m/s² (`None`: the
    /// run is shorter than one 5 s window).
    pub cc_max: Option<f64>,
    /// EN 12299's simplified mean comfort N_MV of the vertical axis alone (the vertical term;
    /// the standard's N_MV adds the lateral and longitudinal ones, which a vertical model has
    /// not); `None` for a run shorter than 5 s.
    pub n_mv_vertical: Option<f64>,
}

impl BodyFigures {
    /// Figures from series sampled at `sample_rate` Hz, the first sample at t = 0; settling is
    /// measured from `settle_after` s within ±`band` m of the last displacement sample.
    pub fn from_series(
        displacement: &[f64],
        velocity: &[f64],
        acceleration: &[f64],
        sample_rate: f64,
        settle_after: f64,
        band: f64,
    ) -> Result<Self, ComfortError> {
        let wk_rms = weighted_rms(acceleration, sample_rate, Weighting::Wk)?;
        let long_enough = acceleration.len() as f64 >= EN12299_WINDOW_S * sample_rate;
        let (cc_max, n_mv_vertical) = if long_enough {
            (
                Some(ContinuousComfort::of(acceleration, sample_rate, Axis::Vertical)?.max()),
                Some(MeanComfort::vertical(acceleration, sample_rate)?.n_mv),
            )
        } else {
            (None, None)
        };
        let final_value = displacement.last().copied().unwrap_or(0.0);
        let start = (settle_after * sample_rate).round() as usize;
        Ok(Self {
            peak_displacement: peak_abs(displacement),
            peak_velocity: peak_abs(velocity),
            peak_acceleration: peak_abs(acceleration),
            rms_acceleration: rms(acceleration),
            settling_time: settling_time_from(
                displacement,
                1.0 / sample_rate,
                start,
                final_value,
                band,
            ),
            wk_rms,
            comfort: ComfortLabel::from_weighted_rms(wk_rms)?,
            sperling_wz: sperling_wz(acceleration, sample_rate)?,
            wb_rms: weighted_rms(acceleration, sample_rate, Weighting::Wb)?,
            cc_max,
            n_mv_vertical,
        })
    }

    /// The figures in the order of [`BODY_FIGURES`]; settling time NaN when never settled, the
    /// EN 12299 block figures NaN for a run shorter than 5 s.
    pub fn values(&self) -> [f64; 10] {
        [
            self.peak_displacement,
            self.peak_velocity,
            self.peak_acceleration,
            self.rms_acceleration,
            self.settling_time.unwrap_or(f64::NAN),
            self.wk_rms,
            self.sperling_wz,
            self.wb_rms,
            self.cc_max.unwrap_or(f64::NAN),
            self.n_mv_vertical.unwrap_or(f64::NAN),
        ]
    }
}

/// The numeric figures of a body, in the order of [`BodyFigures::values`]: each as (key, row label
/// of [`table`]); the key is the figure's field name (and JSON key) in [`BodyFigures`].
pub const BODY_FIGURES: [(&str, &str); 10] = [
    ("peak_displacement", "peak |x| (m)"),
    ("peak_velocity", "peak |v| (m/s)"),
    ("peak_acceleration", PEAK_ACCELERATION_ROW),
    ("rms_acceleration", RMS_ACCELERATION_ROW),
    ("settling_time", SETTLING_ROW),
    ("wk_rms", WK_RMS_ROW),
    ("sperling_wz", SPERLING_ROW),
    ("wb_rms", WB_RMS_ROW),
    ("cc_max", CC_MAX_ROW),
    ("n_mv_vertical", N_MV_VERTICAL_ROW),
];

/// The motion of one body over a run, as plain series: one value per sample, the first at t = 0,
/// sampled at `sample_rate` Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodySignals<'a> {
    /// The body's name, e.g. `"coach"`.
    pub name: &'a str,
    /// Vertical displacement, m.
    pub displacement: &'a [f64],
    /// Vertical velocity, m/s.
    pub velocity: &'a [f64],
    /// Vertical acceleration, m/s².
    pub acceleration: &'a [f64],
    /// Sample rate, Hz.
    pub sample_rate: f64,
}

/// Figures of every body of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunFigures {
    /// The run's name, e.g. `"passive"`.
    pub run: String,
    /// Its coupling (or any label), e.g. `"paper"`; the table shows it after the name when the two
    /// differ.
    pub coupling: String,
    /// (body name, figures), in the order given.
    pub bodies: Vec<(String, BodyFigures)>,
}

impl RunFigures {
    /// The figures of each of `bodies` (see [`BodyFigures::from_series`]).
    pub fn new(
        run: impl Into<String>,
        coupling: impl Into<String>,
        bodies: &[BodySignals<'_>],
        settle_after: f64,
        band: f64,
    ) -> Result<Self, ComfortError> {
        let bodies = bodies
            .iter()
            .map(|b| {
                BodyFigures::from_series(
                    b.displacement,
                    b.velocity,
                    b.acceleration,
                    b.sample_rate,
                    settle_after,
                    band,
                )
                .map(|f| (b.name.to_owned(), f))
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            run: run.into(),
            coupling: coupling.into(),
            bodies,
        })
    }

    pub fn body(&self, name: &str) -> Option<&BodyFigures> {
        self.bodies.iter().find(|(n, _)| n == name).map(|(_, f)| f)
    }
}

/// Improvement of `other` over `reference` in percent: positive when `other` is smaller.
pub fn improvement_percent(reference: f64, other: f64) -> f64 {
    100.0 * (reference - other) / reference
}

/// The improvement (%, [`improvement_percent`]) of one body's figures over a reference run's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Improvement {
    pub peak_displacement: f64,
    pub peak_velocity: f64,
    pub peak_acceleration: f64,
    pub rms_acceleration: f64,
    pub wk_rms: f64,
    pub sperling_wz: f64,
    pub wb_rms: f64,
}

impl Improvement {
    pub fn of(reference: &BodyFigures, other: &BodyFigures) -> Improvement {
        let p = |r: f64, o: f64| improvement_percent(r, o);
        Improvement {
            peak_displacement: p(reference.peak_displacement, other.peak_displacement),
            peak_velocity: p(reference.peak_velocity, other.peak_velocity),
            peak_acceleration: p(reference.peak_acceleration, other.peak_acceleration),
            rms_acceleration: p(reference.rms_acceleration, other.rms_acceleration),
            wk_rms: p(reference.wk_rms, other.wk_rms),
            sperling_wz: p(reference.sperling_wz, other.sperling_wz),
            wb_rms: p(reference.wb_rms, other.wb_rms),
        }
    }
}

/// With two or more runs, the improvement of the last over the first for each of
/// [`REPORTED_BODIES`] that both have (what the table's last column shows); `None` otherwise.
pub fn improvements(runs: &[RunFigures]) -> Option<BTreeMap<String, Improvement>> {
    let (first, last) = match runs {
        [first, .., last] => (first, last),
        _ => return None,
    };
    Some(
        REPORTED_BODIES
            .iter()
            .filter_map(|&name| {
                let (p, c) = (first.body(name)?, last.body(name)?);
                Some((name.to_owned(), Improvement::of(p, c)))
            })
            .collect(),
    )
}

/// The comparison table: one column per run and, with two or more runs, the improvement of the
/// last run over the first; rows for each of [`REPORTED_BODIES`].
pub fn table(runs: &[RunFigures]) -> String {
    let columns = runs
        .iter()
        .map(|r| {
            if r.run == r.coupling {
                r.run.clone()
            } else {
                format!("{} ({})", r.run, r.coupling)
            }
        })
        .collect();
    let sections = if runs.is_empty() {
        Vec::new()
    } else {
        REPORTED_BODIES
            .iter()
            .map(|&name| {
                let values: Vec<_> = runs
                    .iter()
                    .map(|r| r.body(name).map(BodyFigures::values))
                    .collect();
                TableSection {
                    name: name.to_owned(),
                    rows: BODY_FIGURES
                        .iter()
                        .enumerate()
                        .map(|(i, (_, label))| TableRow {
                            label: (*label).to_owned(),
                            values: values
                                .iter()
                                .map(|v| v.map_or(f64::NAN, |v| v[i]))
                                .collect(),
                        })
                        .collect(),
                    notes: runs
                        .iter()
                        .filter_map(|r| {
                            r.body(name).map(|f| {
                                let en_12299 = f.n_mv_vertical.map_or(String::new(), |n| {
                                    format!(
                                        "; EN 12299 mean comfort (vertical term): {}",
                                        MeanComfortScale::of(n).as_str()
                                    )
                                });
                                format!(
                                    "ISO 2631 comfort, {}: {}{en_12299}",
                                    r.run,
                                    f.comfort.as_str()
                                )
                            })
                        })
                        .collect(),
                }
            })
            .collect()
    };
    FigureTable {
        columns,
        sections,
        comparison: Comparison::LastOverFirst,
    }
    .render()
}

/// Row label of a peak |acceleration| (m/s²), the same in every table.
pub const PEAK_ACCELERATION_ROW: &str = "peak |a| (m/s²)";
/// Row label of an RMS acceleration (m/s²).
pub const RMS_ACCELERATION_ROW: &str = "RMS a (m/s²)";
/// Row label of an ISO 2631-1 Wk-weighted RMS acceleration (m/s²).
pub const WK_RMS_ROW: &str = "ISO 2631 Wk RMS (m/s²)";
/// Row label of an EN 12299 Wb-weighted RMS acceleration (m/s²).
pub const WB_RMS_ROW: &str = "EN 12299 Wb RMS (m/s²)";
/// Row label of a settling time (s); its missing value reads `not settled`.
pub const SETTLING_ROW: &str = "settling time (s)";
/// Row label of Sperling's ride index Wz.
pub const SPERLING_ROW: &str = "Sperling Wz";
/// Row label of the largest EN 12299 continuous comfort of the vertical axis (m/s²).
pub const CC_MAX_ROW: &str = "EN 12299 Cc_z max (m/s²)";
/// Row label of EN 12299's mean comfort N_MV of the vertical axis alone.
pub const N_MV_VERTICAL_ROW: &str = "EN 12299 N_MV (vertical)";

/// Which improvement columns a [`FigureTable`] shows (each [`improvement_percent`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparison {
    /// With two or more columns, one `improvement` column: the last over the first.
    LastOverFirst,
    /// One `Δ <column>` column for each column after the first, over the first.
    EachOverFirst,
}

/// One row of a [`FigureTable`]: a label and one value per column (NaN, a figure the run has
/// not, shows as `—`, and as `not settled` in the [`SETTLING_ROW`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TableRow {
    pub label: String,
    pub values: Vec<f64>,
}

/// A titled group of rows (a body, a floor position), followed by free-text notes.
#[derive(Debug, Clone, PartialEq)]
pub struct TableSection {
    pub name: String,
    pub rows: Vec<TableRow>,
    pub notes: Vec<String>,
}

/// Figures of several runs side by side: the one renderer of every comparison table ([`table`]
/// and the two-bogie coach's per-floor-position table).
#[derive(Debug, Clone, PartialEq)]
pub struct FigureTable {
    /// Column headers, one per run; the first is the reference of the improvements.
    pub columns: Vec<String>,
    pub sections: Vec<TableSection>,
    pub comparison: Comparison,
}

impl FigureTable {
    /// The table as text, one line per row, values right-aligned under their column.
    pub fn render(&self) -> String {
        const LABEL_WIDTH: usize = 26;
        const VALUE_WIDTH: usize = 16;
        const IMPROVEMENT_WIDTH: usize = 14;
        let mut out = String::new();
        let _ = write!(out, "{:LABEL_WIDTH$}", "");
        for header in &self.columns {
            let _ = write!(out, "{header:>VALUE_WIDTH$}");
        }
        // (reference column, compared column, width) of each improvement column.
        let compared: Vec<(usize, usize, usize)> = match (self.comparison, self.columns.len()) {
            (_, 0 | 1) => Vec::new(),
            (Comparison::LastOverFirst, n) => {
                let _ = write!(out, "{:>IMPROVEMENT_WIDTH$}", "improvement");
                vec![(0, n - 1, IMPROVEMENT_WIDTH)]
            }
            (Comparison::EachOverFirst, n) => (1..n)
                .map(|i| {
                    let _ = write!(out, "{:>VALUE_WIDTH$}", format!("Δ {}", self.columns[i]));
                    (0, i, VALUE_WIDTH)
                })
                .collect(),
        };
        out.push('\n');
        for section in &self.sections {
            let _ = writeln!(out, "{}", section.name);
            for row in &section.rows {
                let _ = write!(out, "  {:w$}", row.label, w = LABEL_WIDTH - 2);
                let missing = if row.label == SETTLING_ROW {
                    "not settled"
                } else {
                    "—"
                };
                for v in &row.values {
                    let _ = write!(out, "{:>VALUE_WIDTH$}", format_value(*v, missing));
                }
                for &(reference, other, width) in &compared {
                    let value = |i: usize| row.values.get(i).copied().unwrap_or(f64::NAN);
                    let pct = improvement_percent(value(reference), value(other));
                    let text = if pct.is_finite() {
                        format!("{pct:+.1} %")
                    } else {
                        "—".to_owned()
                    };
                    let _ = write!(out, "{text:>width$}");
                }
                out.push('\n');
            }
            for note in &section.notes {
                let _ = writeln!(out, "  {note}");
            }
        }
        out
    }
}

fn format_value(v: f64, missing: &str) -> String {
    if v.is_nan() {
        missing.to_owned()
    } else if v.abs() >= 100.0 {
        format!("{v:.1}")
    } else if v.abs() >= 1.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.4}")
    }
}

/// The rail-height columns of a [`TraceCsv`]: under wheels 11, 12, 21 and 22.
pub const RAIL_COLUMNS: [&str; 4] = ["rail_11", "rail_12", "rail_21", "rail_22"];

/// One control step of a run for [`TraceCsv`]: one value per body (in the writer's body order)
/// of each quantity; NaN where a value is unknown (e.g. not published).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceRow<'a> {
    pub step: u64,
    /// Sim time, s.
    pub time: f64,
    pub displacement: &'a [f64],
    pub velocity: &'a [f64],
    pub acceleration: &'a [f64],
    /// Rail height under each wheel ([`RAIL_COLUMNS`]), m.
    pub rail_heights: &'a [f64; 4],
    /// Force command of the step, N.
    pub force_command: f64,
    /// Force acting on the bodies, N.
    pub applied_force: f64,
}

impl TraceRow<'_> {
    /// The row's values after `step`, in the order of [`trace_columns`] (from `time` on).
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        std::iter::once(self.time)
            .chain(self.displacement.iter().copied())
            .chain(self.velocity.iter().copied())
            .chain(self.acceleration.iter().copied())
            .chain(self.rail_heights.iter().copied())
            .chain([self.force_command, self.applied_force])
    }
}

/// The columns of a run's samples: `step,time`, then `x_<body>`, `v_<body>`, `a_<body>` for every
/// body, the [`RAIL_COLUMNS`], `force_command,applied_force`.
pub fn trace_columns(body_names: &[&str]) -> Vec<String> {
    let mut columns = vec!["step".to_owned(), "time".to_owned()];
    for quantity in ["x", "v", "a"] {
        columns.extend(body_names.iter().map(|body| format!("{quantity}_{body}")));
    }
    columns.extend(RAIL_COLUMNS.iter().map(|rail| (*rail).to_owned()));
    columns.extend(["force_command".to_owned(), "applied_force".to_owned()]);
    columns
}

/// The samples of a run as CSV ([`trace_columns`]), written row by row. Values are printed
/// round-trip exact (`{:?}`: shortest form that parses back to the same `f64`; `NaN`).
pub struct TraceCsv {
    out: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
    bodies: usize,
}

impl TraceCsv {
    /// Creates `path` and writes the header for `body_names`.
    pub fn create(path: &Path, body_names: &[&str]) -> std::io::Result<TraceCsv> {
        let file = std::fs::File::create(path).map_err(|e| annotate(path, e))?;
        let mut csv = TraceCsv {
            out: std::io::BufWriter::new(file),
            path: path.to_owned(),
            bodies: body_names.len(),
        };
        let header = trace_columns(body_names).join(",") + "\n";
        csv.out
            .write_all(header.as_bytes())
            .map_err(|e| annotate(&csv.path, e))?;
        Ok(csv)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one row. Each per-body slice must have one value per body of the header.
    pub fn write_row(&mut self, row: &TraceRow<'_>) -> std::io::Result<()> {
        for (what, values) in [
            ("displacement", row.displacement),
            ("velocity", row.velocity),
            ("acceleration", row.acceleration),
        ] {
            if values.len() != self.bodies {
                return Err(annotate(
                    &self.path,
                    std::io::Error::new(
                        std::io::ErrorKind::InvalidInput,
                        format!(
                            "step {}: {} {what} values for {} bodies",
                            row.step,
                            values.len(),
                            self.bodies
                        ),
                    ),
                ));
            }
        }
        let mut line = row.step.to_string();
        for v in row.values() {
            let _ = write!(line, ",{v:?}");
        }
        line.push('\n');
        self.out
            .write_all(line.as_bytes())
            .map_err(|e| annotate(&self.path, e))
    }

    /// Flushes the file.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.out.flush().map_err(|e| annotate(&self.path, e))
    }
}

fn annotate(path: &Path, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(
        e.kind(),
        format!("cannot write trace {}: {e}", path.display()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figures(run: &str, coupling: &str, scale: f64) -> RunFigures {
        let fs = 1000.0;
        let x: Vec<f64> = (0..4000)
            .map(|i| scale * (i as f64 / 100.0).sin() * (-(i as f64) / 800.0).exp())
            .collect();
        let v: Vec<f64> = x.iter().map(|x| 3.0 * x).collect();
        let a: Vec<f64> = x.iter().map(|x| 9.0 * x).collect();
        let body = |name| BodySignals {
            name,
            displacement: &x,
            velocity: &v,
            acceleration: &a,
            sample_rate: fs,
        };
        RunFigures::new(run, coupling, &[body("coach"), body("bogie")], 0.0, 0.02).unwrap()
    }

    #[test]
    fn table_compares_the_last_run_with_the_first() {
        let runs = [
            figures("passive", "passive", 1.0),
            figures("pid", "paper", 0.5),
        ];
        let t = table(&runs);
        let header = t.lines().next().unwrap();
        assert!(header.contains("passive") && header.contains("pid (paper)"));
        assert!(header.ends_with("improvement"));
        let peak = t.lines().find(|l| l.contains("peak |x|")).unwrap();
        assert!(peak.ends_with("+50.0 %"), "{peak}");
        let imp = improvements(&runs).unwrap();
        assert_eq!(imp["coach"].peak_displacement, 50.0);
        assert!(improvements(&runs[..1]).is_none());
        assert_eq!(table(&[]), format!("{:26}\n", ""));
    }

    /// The EN 12299 rows are the library's batch figures of the run; a run shorter than one 5 s
    /// window has no Cc or N_MV (a dash in the table, not a made-up number).
    #[test]
    fn en_12299_figures_are_the_batch_ones_and_need_five_seconds() {
        let fs = 1000.0;
        let a: Vec<f64> = (0..12_000)
            .map(|i| (i as f64 * 0.011).sin() + 0.3 * (i as f64 * 0.05).sin())
            .collect();
        let f = BodyFigures::from_series(&a, &a, &a, fs, 0.0, 0.02).unwrap();
        assert_eq!(f.wb_rms, weighted_rms(&a, fs, Weighting::Wb).unwrap());
        let cc = ContinuousComfort::of(&a, fs, Axis::Vertical).unwrap();
        assert_eq!(f.cc_max, Some(cc.max()));
        let n_mv = MeanComfort::vertical(&a, fs).unwrap().n_mv;
        assert_eq!(f.n_mv_vertical, Some(n_mv));
        let short =
            BodyFigures::from_series(&a[..4_999], &a[..4_999], &a[..4_999], fs, 0.0, 0.02).unwrap();
        assert_eq!((short.cc_max, short.n_mv_vertical), (None, None));
        let t = table(&[figures("passive", "passive", 1.0)]);
        let row = t
            .lines()
            .find(|l| l.trim_start().starts_with(N_MV_VERTICAL_ROW));
        let row = row.unwrap_or_else(|| panic!("no N_MV row in\n{t}"));
        assert!(row.ends_with('—'), "4 s runs have no N_MV: {row}");
        assert!(t.contains(WB_RMS_ROW) && t.contains(CC_MAX_ROW), "{t}");
    }

    #[test]
    fn a_figure_table_compares_each_column_with_the_first() {
        let table = FigureTable {
            columns: vec!["passive".into(), "a".into(), "b".into()],
            sections: vec![TableSection {
                name: "floor, centre".into(),
                rows: vec![TableRow {
                    label: WB_RMS_ROW.into(),
                    values: vec![0.5, 0.25, 0.75],
                }],
                notes: vec!["a note".into()],
            }],
            comparison: Comparison::EachOverFirst,
        };
        let text = table.render();
        let lines: Vec<_> = text.lines().collect();
        assert!(lines[0].ends_with("Δ a             Δ b"), "{text}");
        assert_eq!(lines[1], "floor, centre");
        assert!(lines[2].starts_with("  EN 12299 Wb RMS (m/s²)"), "{text}");
        assert!(lines[2].ends_with("+50.0 %         -50.0 %"), "{text}");
        assert_eq!(lines[3], "  a note");
        // A value ends in the same character column as its header.
        let header_end = lines[0].find("passive").unwrap() + "passive".len();
        let row: String = lines[2].chars().take(header_end).collect();
        assert!(row.ends_with(" 0.5000"), "{text}");
    }

    #[test]
    fn csv_rows_are_exact_and_checked() {
        let dir = std::env::temp_dir().join(format!("ride_comfort_csv_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        let mut csv = TraceCsv::create(&path, &["coach", "bogie"]).unwrap();
        let row = TraceRow {
            step: 3,
            time: 0.003,
            displacement: &[0.1, 1.0 / 3.0],
            velocity: &[0.0, -2.5],
            acceleration: &[f64::NAN, 1e-20],
            rail_heights: &[1.0, 1.0, 0.0, 0.0],
            force_command: 0.0,
            applied_force: -12.25,
        };
        csv.write_row(&row).unwrap();
        let bad = TraceRow {
            velocity: &[0.0],
            ..row
        };
        let e = csv.write_row(&bad).unwrap_err().to_string();
        assert!(e.contains("t.csv") && e.contains("velocity"), "{e}");
        csv.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "step,time,x_coach,x_bogie,v_coach,v_bogie,a_coach,a_bogie,rail_11,rail_12,rail_21,rail_22,force_command,applied_force\n\
             3,0.003,0.1,0.3333333333333333,0.0,-2.5,NaN,1e-20,1.0,1.0,0.0,0.0,0.0,-12.25\n"
        );
        let _ = std::fs::remove_dir_all(&dir);
        let e = TraceCsv::create(&dir.join("no/such/dir.csv"), &["coach"])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("cannot write trace") && e.contains("dir.csv"),
            "{e}"
        );
    }

    /// The sweep's column names are these keys: each must be the figure's own field, in order.
    #[test]
    fn body_figure_keys_are_the_field_names_in_value_order() {
        let fs = 1000.0;
        let x: Vec<f64> = (0..6000).map(|i| (i as f64 * 0.01).sin()).collect();
        let f = BodyFigures::from_series(&x, &x, &x, fs, 0.0, 0.02).unwrap();
        let json = serde_json::to_value(&f).unwrap();
        let values = f.values();
        for ((key, _), value) in BODY_FIGURES.iter().zip(values) {
            let field = json[key].as_f64().unwrap_or(f64::NAN);
            assert!(
                field == value || (field.is_nan() && value.is_nan()),
                "{key}: {field} vs {value}"
            );
        }
        let numeric = json
            .as_object()
            .unwrap()
            .values()
            .filter(|v| v.is_number() || v.is_null())
            .count();
        assert_eq!(numeric, BODY_FIGURES.len());
    }
}

//! `wagon sweep --plot DIR`: the study picture of each swept quantity — the base scenario's
//! comfort figure ([`BaseScenario::comfort_figure`]) against the axis's values, one line per run
//! of the scenario (the controllers), each the mean over the other axes (the seeds, the other
//! quantities) in a band from their 5th to their 95th percentile.
//!
//! Drawn from `runs.csv` in one pass that keeps the figure (8 bytes) per run and controller.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use wagon_plot::{band_plot, Band};

use super::base::BaseScenario;
use super::parquet_table::{axis_kind, Kind};
use super::spec::{SweepSpec, SEED_KEY};
use super::summary::quantile;
use super::table;

/// The band's edges, as fractions.
pub const BAND: (f64, f64) = (0.05, 0.95);

/// The axes drawn: numeric, other than the seeds, with at least two values.
fn plotted_axes(spec: &SweepSpec) -> Vec<usize> {
    (0..spec.axes.len())
        .filter(|&a| {
            let axis = &spec.axes[a];
            axis.key != SEED_KEY
                && axis.values.len() >= 2
                && matches!(axis_kind(axis), Kind::Int64 | Kind::Double)
        })
        .collect()
}

/// Draws one figure per [`plotted_axes`] into `dir` (created); returns their paths (none when
/// only the seeds are swept).
pub fn study_figures(
    spec: &SweepSpec,
    base: &BaseScenario,
    runs_csv: &Path,
    dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    let axes = plotted_axes(spec);
    if axes.is_empty() {
        return Ok(Vec::new());
    }
    let figure = base.comfort_figure();
    let runs = base.run_names();
    let io = |e: std::io::Error| format!("{}: {e}", runs_csv.display());
    let mut lines = BufReader::new(File::open(runs_csv).map_err(io)?).lines();
    let header = table::split(&lines.next().ok_or("runs.csv is empty")?.map_err(io)?);
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("{}: no column {name}", runs_csv.display()))
    };
    let axis_columns: Vec<usize> = axes
        .iter()
        .map(|&a| column(&spec.axes[a].key))
        .collect::<Result<_, _>>()?;
    let figure_columns: Vec<usize> = runs
        .iter()
        .map(|run| column(&format!("{run}.{figure}")))
        .collect::<Result<_, _>>()?;
    // values[axis][run]: axis value (as bits, ordered by value below) -> the figure of each row.
    let mut values: Vec<Vec<BTreeMap<u64, Vec<f64>>>> =
        vec![vec![BTreeMap::new(); runs.len()]; axes.len()];
    for line in lines {
        let fields = table::split(&line.map_err(io)?);
        for (a, &axis_column) in axis_columns.iter().enumerate() {
            let Ok(x) = fields[axis_column].parse::<f64>() else {
                continue;
            };
            for (r, &figure_column) in figure_columns.iter().enumerate() {
                if let Ok(y) = fields[figure_column].parse::<f64>() {
                    values[a][r].entry(x.to_bits()).or_default().push(y);
                }
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut written = Vec::new();
    for (a, &axis) in axes.iter().enumerate() {
        let key = &spec.axes[axis].key;
        // Per run: x, mean, low, high, sorted by x.
        let mut series: Vec<(String, [Vec<f64>; 4])> = Vec::new();
        for (r, run) in runs.iter().enumerate() {
            let mut points: Vec<(f64, Vec<f64>)> = std::mem::take(&mut values[a][r])
                .into_iter()
                .map(|(bits, ys)| (f64::from_bits(bits), ys))
                .collect();
            points.sort_by(|p, q| p.0.total_cmp(&q.0));
            let mut columns: [Vec<f64>; 4] = Default::default();
            for (x, mut ys) in points {
                let mean = ys.iter().sum::<f64>() / ys.len() as f64;
                let low = quantile(&mut ys, BAND.0).unwrap_or(mean);
                let high = quantile(&mut ys, BAND.1).unwrap_or(mean);
                for (c, v) in columns.iter_mut().zip([x, mean, low, high]) {
                    c.push(v);
                }
            }
            if !columns[0].is_empty() {
                series.push((run.clone(), columns));
            }
        }
        if series.is_empty() {
            continue;
        }
        let bands: Vec<Band> = series
            .iter()
            .map(|(label, [x, mean, low, high])| Band {
                label,
                x,
                mean,
                low,
                high,
            })
            .collect();
        let path = dir.join(format!(
            "{}_vs_{}.png",
            figure.replace('.', "_"),
            key.replace('.', "_")
        ));
        band_plot(
            &path,
            &format!(
                "{figure} against {key}: mean and {:.0}–{:.0} % over the other axes",
                BAND.0 * 100.0,
                BAND.1 * 100.0
            ),
            key,
            &format!("{figure} (m/s²)"),
            &bands,
        )
        .map_err(|e| e.to_string())?;
        written.push(path);
    }
    Ok(written)
}

//! `summary.csv`: for each value of each axis, the mean and the 95th percentile of every figure
//! over the runs that have that value (over the other axes: the seeds, the other speeds).
//!
//! Computed from `runs.csv` once the runs are done, in one pass that keeps 8 bytes per figure
//! per run (a column of numbers, not the rows' text).

use std::io::Write;
use std::path::Path;

use super::spec::{display_value, SweepSpec};
use super::table::{self, field, number, STATUS_OK};

/// The p-quantile (0 ≤ p ≤ 1) of `values`, sorted in place: linear between the order
/// statistics at rank p·(n − 1) (NumPy's default). `None` when empty.
pub fn quantile(values: &mut [f64], p: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let rank = p * (values.len() - 1) as f64;
    let (lo, hi) = (rank.floor() as usize, rank.ceil() as usize);
    Some(values[lo] + (rank - lo as f64) * (values[hi] - values[lo]))
}

/// How many runs the table holds and how many of them failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tally {
    pub runs: usize,
    pub failed: usize,
}

/// Writes `summary.csv` from `runs.csv` (`runs`): one row per axis value, `axis,value,runs,
/// failed` then `<figure>.mean,<figure>.p95` for each figure column (`figures`, the table's
/// last columns); a figure no run of the group has is empty.
pub fn write_summary(
    spec: &SweepSpec,
    runs: &Path,
    figures: &[String],
    out: &Path,
) -> Result<Tally, String> {
    let first_figure = 2 + spec.axes.len();
    let mut run_index: Vec<usize> = Vec::new();
    let mut ok: Vec<bool> = Vec::new();
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); figures.len()];
    table::for_each_row(runs, |fields| {
        let index = fields[0]
            .parse()
            .map_err(|_| format!("{}: bad run index `{}`", runs.display(), fields[0]))?;
        run_index.push(index);
        ok.push(fields[1 + spec.axes.len()] == STATUS_OK);
        for (column, text) in columns.iter_mut().zip(&fields[first_figure..]) {
            column.push(if text.is_empty() {
                f64::NAN
            } else {
                text.parse().map_err(|_| {
                    format!("{}: run {index}: `{text}` is not a number", runs.display())
                })?
            });
        }
        Ok(())
    })?;
    let mut header = vec![
        "axis".to_owned(),
        "value".into(),
        "runs".into(),
        "failed".into(),
    ];
    for f in figures {
        header.push(field(&format!("{f}.mean")));
        header.push(field(&format!("{f}.p95")));
    }
    let write_error = |e: std::io::Error| format!("cannot write {}: {e}", out.display());
    let mut text = std::io::BufWriter::new(std::fs::File::create(out).map_err(write_error)?);
    writeln!(text, "{}", header.join(",")).map_err(write_error)?;
    let mut group = Vec::new();
    for (a, axis) in spec.axes.iter().enumerate() {
        // The rows of each value of this axis, in one pass over the rows.
        let mut groups: Vec<Vec<usize>> = vec![Vec::new(); axis.values.len()];
        for (r, &index) in run_index.iter().enumerate() {
            groups[spec.value_indices(index)[a]].push(r);
        }
        for (value, rows) in axis.values.iter().zip(&groups) {
            let failed = rows.iter().filter(|&&r| !ok[r]).count();
            let mut line = vec![
                field(&axis.key),
                field(&display_value(value)),
                rows.len().to_string(),
                failed.to_string(),
            ];
            for column in &columns {
                group.clear();
                group.extend(rows.iter().map(|&r| column[r]).filter(|x| !x.is_nan()));
                let mean =
                    (!group.is_empty()).then(|| group.iter().sum::<f64>() / group.len() as f64);
                line.push(number(mean));
                line.push(number(quantile(&mut group, 0.95)));
            }
            writeln!(text, "{}", line.join(",")).map_err(write_error)?;
        }
    }
    text.flush().map_err(write_error)?;
    Ok(Tally {
        runs: run_index.len(),
        failed: ok.iter().filter(|&&o| !o).count(),
    })
}

#[cfg(test)]
mod tests {
    use super::quantile;

    #[test]
    fn quantile_interpolates_like_numpy() {
        let mut v = vec![4.0, 1.0, 3.0, 2.0, 5.0];
        assert_eq!(quantile(&mut v, 0.95), Some(4.8));
        assert_eq!(quantile(&mut v, 0.0), Some(1.0));
        assert_eq!(quantile(&mut [], 0.95), None);
    }
}

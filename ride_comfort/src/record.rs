//! An acceleration record from a CSV file (a data logger's, or any tool's): the input of
//! `wagon comfort`.
//!
//! The first row names the columns. A `time` column (s) gives the sample rate, and must rise by
//! one even step per row; without it the rate is given ([`CsvOptions::sample_rate_hz`]). The
//! columns `a_x`, `a_y`, `a_z` (m/s²) are read as those axes; any other column is read only if
//! [`CsvOptions::axes`] maps it to an axis, and is otherwise left out (a logger's speed or GPS
//! columns). Every refusal names the file, the line (the header is line 1) and the column.

use std::fmt;
use std::io::Read;
use std::path::Path;

use crate::en12299::Axis;

/// The column names read as the axes without a mapping.
pub const AXIS_COLUMNS: [(&str, Axis); 3] = [
    ("a_x", Axis::Longitudinal),
    ("a_y", Axis::Lateral),
    ("a_z", Axis::Vertical),
];
/// The name of the time column.
pub const TIME_COLUMN: &str = "time";
/// How far one time step may stray from the record's mean step, as a fraction of it, before the
/// record is refused as uneven (a logger's clock jitter and rounding stay well inside).
pub const TIME_STEP_TOLERANCE: f64 = 0.01;

/// How to read a CSV record.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CsvOptions {
    /// Columns that are not `a_x`, `a_y`, `a_z` to read as an axis: (column name, axis).
    pub axes: Vec<(String, Axis)>,
    /// The sample rate (Hz), for a file without a `time` column.
    pub sample_rate_hz: Option<f64>,
}

/// One axis of a record.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordAxis {
    pub axis: Axis,
    /// The column it was read from.
    pub column: String,
    /// The samples, m/s².
    pub samples: Vec<f64>,
}

/// An acceleration record: one to three axes sampled together.
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerationRecord {
    pub sample_rate_hz: f64,
    /// In x, y, z order.
    pub axes: Vec<RecordAxis>,
}

/// Why a CSV record was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordError {
    /// The file (or `-`).
    pub source: String,
    /// The line (1: the header), when the fault is on one.
    pub line: Option<u64>,
    pub reason: String,
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}, line {line}: {}", self.source, self.reason),
            None => write!(f, "{}: {}", self.source, self.reason),
        }
    }
}

impl std::error::Error for RecordError {}

impl AccelerationRecord {
    /// Reads the CSV file at `path`.
    pub fn from_csv_file(path: &Path, options: &CsvOptions) -> Result<Self, RecordError> {
        Self::from_rows(CsvRows::open(path, options)?)
    }

    /// Reads a CSV record from `reader`; `source` names it in errors.
    pub fn from_csv(
        reader: impl Read,
        source: &str,
        options: &CsvOptions,
    ) -> Result<Self, RecordError> {
        Self::from_rows(CsvRows::new(reader, source, options)?)
    }

    /// Holds every row of `rows`.
    fn from_rows<R: Read>(mut rows: CsvRows<R>) -> Result<Self, RecordError> {
        let mut axes: Vec<RecordAxis> = rows
            .axes()
            .into_iter()
            .map(|(axis, column)| RecordAxis {
                axis,
                column,
                samples: Vec::new(),
            })
            .collect();
        while let Some(row) = rows.next_row()? {
            for (a, &x) in axes.iter_mut().zip(row) {
                a.samples.push(x);
            }
        }
        Ok(AccelerationRecord {
            sample_rate_hz: rows.sample_rate_hz(),
            axes,
        })
    }

    /// The samples of `axis`, if the record has it.
    pub fn axis(&self, axis: Axis) -> Option<&[f64]> {
        self.axes
            .iter()
            .find(|a| a.axis == axis)
            .map(|a| a.samples.as_slice())
    }

    /// Samples per axis.
    pub fn len(&self) -> usize {
        self.axes.first().map_or(0, |a| a.samples.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Rows of a record read from its CSV before the sample rate is fixed. The rate of a file with
/// a `time` column is that of its first rows (their span, checked even as
/// [`even_sample_rate`] checks a whole record), and every later row's step is checked against
/// their median step: so a record streams in the memory of these rows, and a file no longer
/// than them is judged exactly as a whole record is. 4 096 rows at 1 kHz span 4 s: a time
/// rounded to 1 µs leaves the rate within 3·10⁻⁷.
pub const RATE_LEAD_IN_ROWS: usize = 4096;

/// A CSV record read row by row ([`CsvRows::next_row`]), each row's samples checked as it comes:
/// what `wagon comfort` streams into [`crate::StreamingComfort`], and what
/// [`AccelerationRecord::from_csv`] holds.
#[derive(Debug)]
pub struct CsvRows<R: Read> {
    source: String,
    csv: csv::Reader<R>,
    header: Vec<String>,
    /// The axis columns, in x, y, z order.
    columns: Vec<(Axis, usize)>,
    time: Option<usize>,
    sample_rate_hz: f64,
    /// The median step of the lead-in rows, s (with a `time` column).
    step_s: f64,
    previous_time_s: f64,
    /// The lead-in rows' samples, row after row, and how many of them were handed out.
    lead_in: Vec<f64>,
    lead_in_given: usize,
    /// Bytes, not a `StringRecord`: only the cells read need be UTF-8, and checking the
    /// whole row was a good part of the time of an hour's file.
    record: csv::ByteRecord,
    /// The line of the last row read (1: the header).
    line: u64,
    /// The samples of the row handed out.
    row: Vec<f64>,
}

impl CsvRows<std::fs::File> {
    /// Opens the CSV file at `path` and reads its header and lead-in rows.
    pub fn open(path: &Path, options: &CsvOptions) -> Result<Self, RecordError> {
        let source = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| RecordError {
            source: source.clone(),
            line: None,
            reason: e.to_string(),
        })?;
        CsvRows::new(file, &source, options)
    }
}

impl<R: Read> CsvRows<R> {
    /// Reads the header and the first [`RATE_LEAD_IN_ROWS`] rows of `reader` (`source` names it
    /// in errors), which fix the sample rate.
    pub fn new(reader: R, source: &str, options: &CsvOptions) -> Result<Self, RecordError> {
        let refuse = |line: Option<u64>, reason: String| RecordError {
            source: source.to_string(),
            line,
            reason,
        };
        // Cells are trimmed as they are parsed: csv's own trimming builds a new record per row,
        // which took a third of the time of an hour's file.
        let mut csv = csv::ReaderBuilder::new()
            .has_headers(true)
            .buffer_capacity(1 << 16)
            .from_reader(reader);
        let header: Vec<String> = csv
            .headers()
            .map_err(|e| refuse(Some(1), e.to_string()))?
            .iter()
            .map(|h| h.trim().to_string())
            .collect();
        let column = |name: &str| header.iter().position(|h| h == name);

        let mut columns: Vec<(Axis, usize)> = Vec::new();
        for (name, axis) in &options.axes {
            let index = column(name).ok_or_else(|| {
                refuse(
                    Some(1),
                    format!(
                        "no column `{name}` to read as axis {} (the columns: {})",
                        axis.letter(),
                        header.join(", ")
                    ),
                )
            })?;
            columns.push((*axis, index));
        }
        for (name, axis) in AXIS_COLUMNS {
            let mapped = options.axes.iter().any(|(n, _)| n == name);
            if let (Some(index), false) = (column(name), mapped) {
                columns.push((axis, index));
            }
        }
        columns.sort_by_key(|(axis, _)| *axis);
        if let Some(pair) = columns.windows(2).find(|p| p[0].0 == p[1].0) {
            return Err(refuse(
                Some(1),
                format!(
                    "two columns for axis {}: `{}` and `{}`",
                    pair[0].0.letter(),
                    header[pair[0].1],
                    header[pair[1].1]
                ),
            ));
        }
        if columns.is_empty() {
            return Err(refuse(
                Some(1),
                format!(
                    "no acceleration column (the columns: {}): name them a_x, a_y, a_z or map one with --axis NAME=x|y|z",
                    header.join(", ")
                ),
            ));
        }
        let time = column(TIME_COLUMN);
        match (time, options.sample_rate_hz) {
            (Some(_), Some(_)) => {
                return Err(refuse(
                    None,
                    "the file has a `time` column, which gives the sample rate: do not give one"
                        .into(),
                ))
            }
            (None, None) => {
                return Err(refuse(
                    None,
                    "no `time` column: give the sample rate (--rate HZ)".into(),
                ))
            }
            (None, Some(rate)) if !(rate.is_finite() && rate > 0.0) => {
                return Err(refuse(
                    None,
                    format!("the sample rate {rate} Hz is not a finite number > 0"),
                ))
            }
            _ => {}
        }

        let width = columns.len();
        let mut rows = CsvRows {
            source: source.to_string(),
            csv,
            header,
            columns,
            time,
            sample_rate_hz: options.sample_rate_hz.unwrap_or(f64::NAN),
            step_s: f64::NAN,
            previous_time_s: f64::NAN,
            lead_in: Vec::with_capacity(RATE_LEAD_IN_ROWS * width),
            lead_in_given: 0,
            record: csv::ByteRecord::new(),
            line: 1,
            row: vec![0.0; width],
        };
        let mut times = Vec::new();
        let mut lines = Vec::new();
        while times.len() < RATE_LEAD_IN_ROWS {
            let Some(t) = rows.read_row()? else { break };
            times.push(t);
            lines.push(rows.line);
            rows.lead_in.extend_from_slice(&rows.row);
        }
        if times.len() < 2 {
            return Err(refuse(
                None,
                format!("{} sample(s): a record needs at least 2", times.len()),
            ));
        }
        if rows.time.is_some() {
            rows.sample_rate_hz =
                even_sample_rate(&times).map_err(|e| refuse(Some(lines[e.index]), e.reason))?;
            rows.step_s = median_step(&times);
            rows.previous_time_s = times[times.len() - 1];
        }
        Ok(rows)
    }

    /// Reads the next row of the file into `self.row`: its time (NaN without a `time`
    /// column), or `None` at the end.
    fn read_row(&mut self) -> Result<Option<f64>, RecordError> {
        match self.csv.read_byte_record(&mut self.record) {
            Ok(true) => {}
            Ok(false) => return Ok(None),
            Err(e) => {
                let at = e.position().map_or(self.line + 1, |p| p.line());
                return Err(self.refuse(at, e.to_string()));
            }
        }
        self.line = self.record.position().map_or(self.line + 1, |p| p.line());
        let (record, header, line, source) = (&self.record, &self.header, self.line, &self.source);
        let number = |index: usize| -> Result<f64, RecordError> {
            let bytes = record.get(index).unwrap_or_default().trim_ascii();
            match std::str::from_utf8(bytes).map(str::parse::<f64>) {
                Ok(Ok(x)) if x.is_finite() => Ok(x),
                _ => Err(RecordError {
                    source: source.clone(),
                    line: Some(line),
                    reason: format!(
                        "column `{}`: `{}` is not a finite number",
                        header[index],
                        String::from_utf8_lossy(bytes)
                    ),
                }),
            }
        };
        let time = self.time.map(number).transpose()?.unwrap_or(f64::NAN);
        for (sample, &(_, index)) in self.row.iter_mut().zip(&self.columns) {
            *sample = number(index)?;
        }
        Ok(Some(time))
    }

    fn refuse(&self, line: u64, reason: String) -> RecordError {
        RecordError {
            source: self.source.clone(),
            line: Some(line),
            reason,
        }
    }

    /// The next row's samples (m/s²), one per axis in the order of [`CsvRows::axes`], or `None`
    /// after the last.
    ///
    /// # Errors
    /// A cell that is not a finite number, a row of the wrong width (the line and column), and
    /// a time that does not rise by the lead-in rows' step (the line).
    pub fn next_row(&mut self) -> Result<Option<&[f64]>, RecordError> {
        let width = self.row.len();
        let held = self.lead_in.len() / width;
        if self.lead_in_given < held {
            let start = self.lead_in_given * width;
            self.lead_in_given += 1;
            return Ok(Some(&self.lead_in[start..start + width]));
        }
        if !self.lead_in.is_empty() {
            self.lead_in = Vec::new();
            self.lead_in_given = 0;
        }
        let Some(t) = self.read_row()? else {
            return Ok(None);
        };
        if self.time.is_some() {
            let previous = self.previous_time_s;
            if t <= previous {
                return Err(self.refuse(self.line, not_rising(t, previous)));
            }
            let dt = t - previous;
            if off_step(dt, self.step_s) {
                return Err(self.refuse(self.line, uneven_step(dt, self.step_s)));
            }
            self.previous_time_s = t;
        }
        Ok(Some(&self.row))
    }

    /// The sample rate, Hz: given, or from the lead-in rows' times.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// The axes and the columns they are read from, in x, y, z order.
    pub fn axes(&self) -> Vec<(Axis, String)> {
        self.columns
            .iter()
            .map(|&(axis, index)| (axis, self.header[index].clone()))
            .collect()
    }

    /// The file (or what names the reader), as errors give it.
    pub fn source(&self) -> &str {
        &self.source
    }
}

/// A time that breaks a record's even sampling.
#[derive(Debug, Clone, PartialEq)]
pub struct UnevenTime {
    /// The index of the time, in the series given.
    pub index: usize,
    pub reason: String,
}

/// The sample rate (Hz) of evenly spaced, rising `times` (s, at least 2), or the first time
/// that is not: one that does not rise, or a step more than [`TIME_STEP_TOLERANCE`] off the
/// record's (its median step, so that a gap is reported where it is).
pub fn even_sample_rate(times: &[f64]) -> Result<f64, UnevenTime> {
    if times.len() < 2 {
        return Err(UnevenTime {
            index: times.len(),
            reason: format!("{} time(s): a record needs at least 2", times.len()),
        });
    }
    if let Some(i) = times.windows(2).position(|p| p[1] <= p[0]) {
        return Err(UnevenTime {
            index: i + 1,
            reason: not_rising(times[i + 1], times[i]),
        });
    }
    let step = median_step(times);
    for (i, pair) in times.windows(2).enumerate() {
        let dt = pair[1] - pair[0];
        if off_step(dt, step) {
            return Err(UnevenTime {
                index: i + 1,
                reason: uneven_step(dt, step),
            });
        }
    }
    // The rate from the whole span: the rounding of the logged times averages out.
    Ok((times.len() - 1) as f64 / (times[times.len() - 1] - times[0]))
}

/// The median step of rising `times` (at least 2), s.
fn median_step(times: &[f64]) -> f64 {
    let mut steps: Vec<f64> = times.windows(2).map(|p| p[1] - p[0]).collect();
    steps.sort_by(f64::total_cmp);
    steps[steps.len() / 2]
}

/// Whether the step `dt_s` strays from the record's `step_s` by more than
/// [`TIME_STEP_TOLERANCE`].
fn off_step(dt_s: f64, step_s: f64) -> bool {
    ((dt_s - step_s) / step_s).abs() > TIME_STEP_TOLERANCE
}

fn not_rising(time_s: f64, previous_s: f64) -> String {
    format!("time {time_s} s does not rise from the previous row's {previous_s} s")
}

fn uneven_step(dt_s: f64, step_s: f64) -> String {
    format!("time step {dt_s} s where the record's is {step_s} s: samples are uneven or missing")
}

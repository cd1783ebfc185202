//! Every comfort figure of an acceleration record, per axis and together: what `wagon comfort`
//! prints for a CSV file or a bag's Imu topic.

use serde::Serialize;

use crate::en12299::{Axis, ContinuousComfort, MeanComfort};
use crate::error::ComfortError;
use crate::record::AccelerationRecord;
use crate::streaming_comfort::StreamingComfort;
use crate::weighting::Weighting;

/// The figures of one axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisComfort {
    pub axis: Axis,
    /// The column or field it was read from.
    pub source: String,
    pub peak_m_s2: f64,
    pub rms_m_s2: f64,
    /// ISO 2631-1 weighted RMS: Wk vertical, Wd horizontal, m/s².
    pub iso_2631_rms_m_s2: f64,
    /// The ISO 2631-1 weighting used.
    pub iso_2631_weighting: Weighting,
    /// EN 12299 weighted RMS: Wb vertical, Wd horizontal, m/s².
    pub en_12299_rms_m_s2: f64,
    /// The EN 12299 weighting used.
    pub en_12299_weighting: Weighting,
    /// Sperling's Wz: vertical for z, lateral for y; none for x (Sperling has no longitudinal
    /// weighting).
    pub sperling_wz: Option<f64>,
    /// The largest continuous comfort Cc, m/s².
    pub cc_max_m_s2: f64,
    /// The 95th percentile of the 5 s EN 12299 RMS values, the axis's term of N_MV, m/s².
    pub a_p95_m_s2: f64,
    /// Cc each second.
    pub cc: ContinuousComfort,
}

/// The figures of a record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordComfort {
    pub sample_rate_hz: f64,
    pub samples: usize,
    /// In x, y, z order.
    pub axes: Vec<AxisComfort>,
    /// N_MV over the axes the record has.
    pub mean_comfort: MeanComfort,
}

impl RecordComfort {
    /// The figures of `record`: [`StreamingComfort`] fed its rows.
    ///
    /// # Errors
    /// [`ComfortError::SignalTooShort`] for less than 5 s (one EN 12299 window), and a sample
    /// rate too low for a weighting ([`ComfortError::SampleRateTooLow`]).
    pub fn of(record: &AccelerationRecord) -> Result<RecordComfort, ComfortError> {
        let axes: Vec<(Axis, String)> = record
            .axes
            .iter()
            .map(|a| (a.axis, a.column.clone()))
            .collect();
        let len = record.len();
        if record.axes.iter().any(|a| a.samples.len() != len) {
            return Err(ComfortError::InvalidParameter {
                name: "signal length",
                value: len as f64,
                reason: "every axis needs as many samples as the first",
            });
        }
        let mut comfort = StreamingComfort::new(record.sample_rate_hz, &axes)?;
        let mut row = Vec::with_capacity(axes.len());
        for i in 0..len {
            row.clear();
            row.extend(record.axes.iter().map(|a| a.samples[i]));
            comfort.push(&row)?;
        }
        comfort.finish()
    }

    /// The figures as the table `wagon comfort` prints.
    pub fn table(&self) -> String {
        let mut out = format!(
            "{} samples at {} Hz ({} s)\n\n",
            self.samples,
            self.sample_rate_hz,
            self.samples as f64 / self.sample_rate_hz
        );
        let header: Vec<String> = self
            .axes
            .iter()
            .map(|a| format!("{} ({})", a.axis.letter(), a.source))
            .collect();
        out.push_str(&format!("{:<34}", ""));
        for h in &header {
            out.push_str(&format!("{h:>16}"));
        }
        out.push('\n');
        type Row = (&'static str, fn(&AxisComfort) -> Option<f64>);
        let rows: [Row; 7] = [
            ("peak |a| (m/s²)", |a| Some(a.peak_m_s2)),
            ("RMS a (m/s²)", |a| Some(a.rms_m_s2)),
            ("ISO 2631 Wk/Wd RMS (m/s²)", |a| Some(a.iso_2631_rms_m_s2)),
            ("EN 12299 Wb/Wd RMS (m/s²)", |a| Some(a.en_12299_rms_m_s2)),
            ("Sperling Wz", |a| a.sperling_wz),
            ("EN 12299 Cc max (m/s²)", |a| Some(a.cc_max_m_s2)),
            ("EN 12299 a_P95 (m/s²)", |a| Some(a.a_p95_m_s2)),
        ];
        for (label, value) in rows {
            out.push_str(&format!("  {label:<32}"));
            for a in &self.axes {
                out.push_str(&match value(a) {
                    Some(v) => format!("{v:>16.4}"),
                    None => format!("{:>16}", "-"),
                });
            }
            out.push('\n');
        }
        let m = &self.mean_comfort;
        out.push_str(&format!(
            "\nEN 12299 mean comfort N_MV {:.3}{} over {} blocks of 5 s: {}\n",
            m.n_mv,
            if m.is_vertical_only() {
                " (the vertical term alone)"
            } else {
                ""
            },
            m.blocks,
            m.scale()
        ));
        out
    }
}

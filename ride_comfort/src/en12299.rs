//! The comfort indices of EN 12299 (railway applications, ride comfort for passengers): the
//! continuous comfort Cc and the simplified mean comfort N_MV.
//!
//! Both start from the floor accelerations weighted per axis ([`Axis::weighting`]: Wd for the
//! longitudinal x and lateral y axes, Wb for the vertical z axis), each filter run over the whole
//! record from rest, and from RMS values over 5 s ([`EN12299_WINDOW_S`]):
//!
//! - **Cc** of an axis at time t is the RMS of its weighted acceleration over the 5 s before t,
//!   evaluated every second ([`CC_INTERVAL_S`]) from t = 5 s on.
//! - **N_MV** = 6 · √(a_XP95² + a_YP95² + a_ZP95²), a_P95 the 95th percentile of an axis's RMS
//!   values over the consecutive 5 s blocks of the record (the standard measures 5 min: 60
//!   blocks). The percentile interpolates linearly between the sorted block values (numpy's
//!   default), so it is the largest value for fewer than 20 blocks. Axes that were not measured
//!   are left out of the sum: N_MV of a vertical accelerometer alone is the vertical term alone,
//!   6·a_ZP95, and [`MeanComfort::axes`] says so.
//!
//! The standard's words for N_MV are [`MeanComfortScale`].

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::{check_sample_rate, check_signal, ComfortError};
use crate::time_domain::rms;
use crate::weighting::{Weighting, WeightingFilter};

/// The length of the RMS windows and blocks, s.
pub const EN12299_WINDOW_S: f64 = 5.0;
/// How often Cc is evaluated, s.
pub const CC_INTERVAL_S: f64 = 1.0;
/// The percentile of the block values in N_MV.
pub const MEAN_COMFORT_PERCENTILE: f64 = 95.0;
/// The factor of N_MV.
const MEAN_COMFORT_FACTOR: f64 = 6.0;

/// An axis of a floor accelerometer (REP 103: x forward, y left, z up).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    Longitudinal,
    Lateral,
    Vertical,
}

impl Axis {
    pub const ALL: [Axis; 3] = [Axis::Longitudinal, Axis::Lateral, Axis::Vertical];

    /// The weighting EN 12299 gives the axis.
    pub fn weighting(self) -> Weighting {
        match self {
            Axis::Longitudinal | Axis::Lateral => Weighting::Wd,
            Axis::Vertical => Weighting::Wb,
        }
    }

    /// `x`, `y` or `z`.
    pub fn letter(self) -> &'static str {
        match self {
            Axis::Longitudinal => "x",
            Axis::Lateral => "y",
            Axis::Vertical => "z",
        }
    }
}

/// Samples in `seconds` at `sample_rate_hz`, at least 1.
pub(crate) fn samples_in(seconds: f64, sample_rate_hz: f64) -> usize {
    ((seconds * sample_rate_hz).round() as usize).max(1)
}

/// `signal` weighted for `axis`, after checking that it holds one 5 s window.
fn weighted(signal: &[f64], sample_rate_hz: f64, axis: Axis) -> Result<Vec<f64>, ComfortError> {
    check_signal(signal)?;
    check_sample_rate(sample_rate_hz)?;
    let window = samples_in(EN12299_WINDOW_S, sample_rate_hz);
    if signal.len() < window {
        return Err(ComfortError::SignalTooShort {
            len: signal.len(),
            needed: window,
            what: "one 5 s window of EN 12299",
        });
    }
    Ok(WeightingFilter::new(axis.weighting(), sample_rate_hz)?.filter(signal))
}

/// The continuous comfort of one axis: a value each second from 5 s on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContinuousComfort {
    pub axis: Axis,
    /// The end of each value's window, s from the first sample.
    pub time_s: Vec<f64>,
    /// Cc, m/s².
    pub value_m_s2: Vec<f64>,
}

impl ContinuousComfort {
    /// Cc of `signal` (m/s², the `axis` acceleration) sampled at `sample_rate_hz`.
    ///
    /// # Errors
    /// [`ComfortError::SignalTooShort`] for less than 5 s, and those of the signal, the sample
    /// rate and the weighting filter.
    pub fn of(
        signal: &[f64],
        sample_rate_hz: f64,
        axis: Axis,
    ) -> Result<ContinuousComfort, ComfortError> {
        let weighted = weighted(signal, sample_rate_hz, axis)?;
        let window = samples_in(EN12299_WINDOW_S, sample_rate_hz);
        let interval = samples_in(CC_INTERVAL_S, sample_rate_hz);
        let ends: Vec<usize> = (window..=weighted.len()).step_by(interval).collect();
        Ok(ContinuousComfort {
            axis,
            time_s: ends.iter().map(|&e| e as f64 / sample_rate_hz).collect(),
            value_m_s2: ends
                .iter()
                .map(|&e| rms(&weighted[e - window..e]))
                .collect(),
        })
    }

    /// The largest value, m/s².
    pub fn max(&self) -> f64 {
        self.value_m_s2.iter().copied().fold(0.0, f64::max)
    }
}

/// The simplified mean comfort of a record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeanComfort {
    /// N_MV (dimensionless).
    pub n_mv: f64,
    /// The axes that entered it, with their a_P95 (m/s²), in x, y, z order.
    pub axes: Vec<(Axis, f64)>,
    /// The 5 s blocks of each axis.
    pub blocks: usize,
}

impl MeanComfort {
    /// N_MV of the measured axes: each `(axis, signal)` (m/s²) sampled at `sample_rate_hz`,
    /// every signal as long as the first (the blocks are the same 5 s for every axis).
    ///
    /// # Errors
    /// [`ComfortError::InvalidParameter`] for no axis, an axis given twice or signals of
    /// different lengths; [`ComfortError::SignalTooShort`] for less than 5 s; and those of the
    /// signals, the sample rate and the filters.
    pub fn of(axes: &[(Axis, &[f64])], sample_rate_hz: f64) -> Result<MeanComfort, ComfortError> {
        let Some((_, first)) = axes.first() else {
            return Err(ComfortError::InvalidParameter {
                name: "axes",
                value: 0.0,
                reason: "N_MV needs at least one axis",
            });
        };
        let block = samples_in(EN12299_WINDOW_S, sample_rate_hz);
        let mut entered: Vec<(Axis, f64)> = Vec::with_capacity(axes.len());
        for &(axis, signal) in axes {
            if entered.iter().any(|(a, _)| *a == axis) {
                return Err(ComfortError::InvalidParameter {
                    name: "axes",
                    value: axes.len() as f64,
                    reason: "an axis is given twice",
                });
            }
            if signal.len() != first.len() {
                return Err(ComfortError::InvalidParameter {
                    name: "signal length",
                    value: signal.len() as f64,
                    reason: "every axis needs as many samples as the first",
                });
            }
            let weighted = weighted(signal, sample_rate_hz, axis)?;
            let block_rms: Vec<f64> = weighted.chunks_exact(block).map(rms).collect();
            entered.push((axis, percentile(block_rms, MEAN_COMFORT_PERCENTILE)));
        }
        Ok(MeanComfort::of_percentiles(entered, first.len() / block))
    }

    /// N_MV of the 5 s block RMS values (m/s², weighted, at least one block) of each axis.
    pub(crate) fn of_block_rms(axes: &[(Axis, &[f64])]) -> MeanComfort {
        let blocks = axes.first().map_or(0, |(_, b)| b.len());
        let entered = axes
            .iter()
            .map(|&(axis, block_rms)| {
                (
                    axis,
                    percentile(block_rms.to_vec(), MEAN_COMFORT_PERCENTILE),
                )
            })
            .collect();
        MeanComfort::of_percentiles(entered, blocks)
    }

    /// The standard's formula over each axis's a_P95.
    fn of_percentiles(mut entered: Vec<(Axis, f64)>, blocks: usize) -> MeanComfort {
        entered.sort_by_key(|(axis, _)| *axis);
        let sum_of_squares: f64 = entered.iter().map(|(_, p)| p * p).sum();
        MeanComfort {
            n_mv: MEAN_COMFORT_FACTOR * sum_of_squares.sqrt(),
            axes: entered,
            blocks,
        }
    }

    /// N_MV of a vertical accelerometer alone: the vertical term.
    pub fn vertical(signal: &[f64], sample_rate_hz: f64) -> Result<MeanComfort, ComfortError> {
        MeanComfort::of(&[(Axis::Vertical, signal)], sample_rate_hz)
    }

    /// Whether only the vertical axis entered (the figure is then the vertical term alone).
    pub fn is_vertical_only(&self) -> bool {
        matches!(self.axes.as_slice(), [(Axis::Vertical, _)])
    }

    /// The standard's words for the value.
    pub fn scale(&self) -> MeanComfortScale {
        MeanComfortScale::of(self.n_mv)
    }
}

/// The `p`th percentile (0–100) of `values` (not empty), interpolating linearly between the
/// sorted values at rank `p/100 · (n − 1)`.
fn percentile(mut values: Vec<f64>, p: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    let rank = p / 100.0 * (values.len() - 1) as f64;
    let (below, fraction) = (rank.floor() as usize, rank.fract());
    match values.get(below + 1) {
        Some(above) => values[below] + fraction * (above - values[below]),
        None => values[below],
    }
}

/// The EN 12299 comfort scale of N_MV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeanComfortScale {
    /// N_MV < 1.
    VeryComfortable,
    /// 1 ≤ N_MV < 2.
    Comfortable,
    /// 2 ≤ N_MV < 4.
    Medium,
    /// 4 ≤ N_MV < 5.
    Uncomfortable,
    /// N_MV ≥ 5.
    VeryUncomfortable,
}

impl MeanComfortScale {
    /// Lower boundary of each class above the first, in order.
    pub const BOUNDARIES: [f64; 4] = [1.0, 2.0, 4.0, 5.0];
    const ALL: [MeanComfortScale; 5] = [
        MeanComfortScale::VeryComfortable,
        MeanComfortScale::Comfortable,
        MeanComfortScale::Medium,
        MeanComfortScale::Uncomfortable,
        MeanComfortScale::VeryUncomfortable,
    ];

    /// The class of `n_mv` (NaN reads as the worst class: a figure that cannot be trusted is
    /// not called comfortable).
    pub fn of(n_mv: f64) -> MeanComfortScale {
        let class = Self::BOUNDARIES.iter().take_while(|&&b| n_mv >= b).count();
        if n_mv.is_nan() {
            MeanComfortScale::VeryUncomfortable
        } else {
            Self::ALL[class]
        }
    }

    /// The standard's words.
    pub fn as_str(self) -> &'static str {
        match self {
            MeanComfortScale::VeryComfortable => "very comfortable",
            MeanComfortScale::Comfortable => "comfortable",
            MeanComfortScale::Medium => "medium",
            MeanComfortScale::Uncomfortable => "uncomfortable",
            MeanComfortScale::VeryUncomfortable => "very uncomfortable",
        }
    }
}

impl fmt::Display for MeanComfortScale {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_percentile_interpolates_between_ranks() {
        let values: Vec<f64> = (1..=21).map(f64::from).collect();
        // Rank 0.95 · 20 = 19: the 20th value.
        assert_eq!(percentile(values.clone(), 95.0), 20.0);
        // Rank 0.95 · 9 = 8.55 of 1..=10: 9 + 0.55.
        assert!((percentile((1..=10).map(f64::from).collect(), 95.0) - 9.55).abs() < 1e-12);
        assert_eq!(percentile(vec![3.0], 95.0), 3.0);
        assert_eq!(percentile(vec![2.0, 1.0], 0.0), 1.0);
    }

    #[test]
    fn the_scale_has_the_standards_classes() {
        for (n, class) in [
            (0.0, MeanComfortScale::VeryComfortable),
            (0.999, MeanComfortScale::VeryComfortable),
            (1.0, MeanComfortScale::Comfortable),
            (3.9, MeanComfortScale::Medium),
            (4.0, MeanComfortScale::Uncomfortable),
            (5.0, MeanComfortScale::VeryUncomfortable),
            (f64::INFINITY, MeanComfortScale::VeryUncomfortable),
            (f64::NAN, MeanComfortScale::VeryUncomfortable),
        ] {
            assert_eq!(MeanComfortScale::of(n), class, "{n}");
        }
        assert_eq!(MeanComfortScale::Medium.to_string(), "medium");
    }
}

//! Running-window comfort figures for a live acceleration stream.

use std::collections::VecDeque;

use serde::Serialize;

use crate::en12299::EN12299_WINDOW_S;
use crate::error::{check_sample_rate, ComfortError};
use crate::label::ComfortLabel;
use crate::sperling::sperling_wz;
use crate::time_domain::{peak_abs, rms};
use crate::weighting::{Weighting, WeightingFilter};

/// Default window of the running figures, s: `/ride/comfort`'s `comfort_window` and
/// `wagon_bag analyze --comfort-window` (EN 12299 evaluates comfort in 5 s blocks).
pub const DEFAULT_COMFORT_WINDOW_S: f64 = 5.0;

/// Comfort figures over the most recent `window_s` seconds of a vertical acceleration
/// stream (m/s²), for a live `/ride/comfort` topic.
///
/// Push samples as they arrive; ask for figures when you publish. The ISO 2631-1 Wk and the
/// EN 12299 Wb filters run continuously over the whole stream (so there is no filter start-up
/// transient in each window); the window keeps the raw and the Wk-weighted samples, and the
/// Wb-weighted ones over the window or EN 12299's 5 s, whichever is longer (the continuous
/// comfort Cc is always the last 5 s, whatever the window). Each getter
/// recomputes its figure from the window with this crate's batch functions ([`rms`],
/// [`peak_abs`], [`sperling_wz`]), so a running figure is by construction the batch figure
/// of the last window.
#[derive(Debug, Clone)]
pub struct RunningComfort {
    sample_rate_hz: f64,
    capacity: usize,
    filter: WeightingFilter,
    raw: VecDeque<f64>,
    weighted: VecDeque<f64>,
    /// Samples in one EN 12299 window.
    en_12299_len: usize,
    wb_filter: WeightingFilter,
    /// The last `max(capacity, en_12299_len)` Wb-weighted samples.
    wb_weighted: VecDeque<f64>,
}

impl RunningComfort {
    /// A running calculator over windows of `window_s` seconds at `sample_rate_hz` (Hz).
    /// The window holds `round(window_s · sample_rate_hz)` samples.
    ///
    /// # Errors
    /// [`ComfortError::InvalidSampleRate`] or [`ComfortError::SampleRateTooLow`] (the Wk
    /// filter needs more than 200 Hz), and [`ComfortError::InvalidParameter`] if the window
    /// is not finite or holds fewer than 2 samples.
    pub fn new(sample_rate_hz: f64, window_s: f64) -> Result<Self, ComfortError> {
        check_sample_rate(sample_rate_hz)?;
        let samples = window_s * sample_rate_hz;
        if !(samples.is_finite() && samples.round() >= 2.0) {
            return Err(ComfortError::InvalidParameter {
                name: "window_s",
                value: window_s,
                reason: "the window must be finite and span at least 2 samples",
            });
        }
        let capacity = samples.round() as usize;
        let en_12299_len = (EN12299_WINDOW_S * sample_rate_hz).round() as usize;
        Ok(RunningComfort {
            sample_rate_hz,
            capacity,
            filter: WeightingFilter::new(Weighting::Wk, sample_rate_hz)?,
            raw: VecDeque::with_capacity(capacity),
            weighted: VecDeque::with_capacity(capacity),
            en_12299_len,
            wb_filter: WeightingFilter::new(Weighting::Wb, sample_rate_hz)?,
            wb_weighted: VecDeque::with_capacity(capacity.max(en_12299_len)),
        })
    }

    /// Adds one vertical acceleration sample (m/s²), dropping the oldest once the window
    /// is full.
    ///
    /// # Errors
    /// [`ComfortError::NonFiniteSample`] (index 0) for NaN or infinity; the sample is not
    /// stored and the filter state is left untouched, so one bad reading does not poison
    /// the stream.
    pub fn push(&mut self, acceleration_m_s2: f64) -> Result<(), ComfortError> {
        if !acceleration_m_s2.is_finite() {
            return Err(ComfortError::NonFiniteSample {
                index: 0,
                value: acceleration_m_s2,
            });
        }
        if self.raw.len() == self.capacity {
            self.raw.pop_front();
            self.weighted.pop_front();
        }
        self.raw.push_back(acceleration_m_s2);
        self.weighted
            .push_back(self.filter.filter_sample(acceleration_m_s2));
        if self.wb_weighted.len() == self.capacity.max(self.en_12299_len) {
            self.wb_weighted.pop_front();
        }
        self.wb_weighted
            .push_back(self.wb_filter.filter_sample(acceleration_m_s2));
        Ok(())
    }

    /// Clears the window and the filter state.
    pub fn reset(&mut self) {
        self.raw.clear();
        self.weighted.clear();
        self.filter.reset();
        self.wb_weighted.clear();
        self.wb_filter.reset();
    }

    /// Sample rate (Hz).
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Number of samples a full window holds.
    pub fn window_len(&self) -> usize {
        self.capacity
    }

    /// Number of samples currently in the window.
    pub fn len(&self) -> usize {
        self.raw.len()
    }

    /// True if no sample has been pushed since creation or [`RunningComfort::reset`].
    pub fn is_empty(&self) -> bool {
        self.raw.is_empty()
    }

    /// True once the window holds `window_len()` samples; before that the figures cover
    /// only what has arrived.
    pub fn is_full(&self) -> bool {
        self.raw.len() == self.capacity
    }

    /// The raw samples in the window, oldest first (m/s²).
    pub fn window(&self) -> Vec<f64> {
        contiguous(&self.raw)
    }

    /// ISO 2631-1 Wk-weighted RMS acceleration over the window (m/s²); 0 if empty.
    pub fn weighted_rms_wk(&self) -> f64 {
        rms(&contiguous(&self.weighted))
    }

    /// EN 12299 Wb-weighted RMS acceleration over the window (m/s²); 0 if empty.
    pub fn weighted_rms_wb(&self) -> f64 {
        self.wb_rms_of_last(self.capacity)
    }

    /// EN 12299 continuous comfort of the vertical axis, Cc_z: the Wb-weighted RMS of the last
    /// 5 s (of what has arrived, before 5 s have), m/s².
    pub fn continuous_comfort_vertical(&self) -> f64 {
        self.wb_rms_of_last(self.en_12299_len)
    }

    fn wb_rms_of_last(&self, count: usize) -> f64 {
        let skip = self.wb_weighted.len().saturating_sub(count);
        let last: Vec<f64> = self.wb_weighted.iter().skip(skip).copied().collect();
        rms(&last)
    }

    /// ISO 2631-1 Annex C label of [`RunningComfort::weighted_rms_wk`].
    pub fn label(&self) -> ComfortLabel {
        // The weighted RMS of finite samples is finite and ≥ 0, so this cannot fail.
        ComfortLabel::from_weighted_rms(self.weighted_rms_wk())
            .unwrap_or(ComfortLabel::ExtremelyUncomfortable)
    }

    /// Peak absolute (unweighted) acceleration over the window (m/s²); 0 if empty.
    pub fn peak(&self) -> f64 {
        peak_abs(&self.window())
    }

    /// RMS of the (unweighted) acceleration over the window (m/s²); 0 if empty.
    pub fn rms(&self) -> f64 {
        rms(&self.window())
    }

    /// Sperling's ride index Wz of the window, recomputed from the raw samples.
    ///
    /// # Errors
    /// [`ComfortError::SignalTooShort`] / [`ComfortError::EmptySignal`] until 2 samples
    /// have arrived.
    pub fn sperling_wz(&self) -> Result<f64, ComfortError> {
        sperling_wz(&self.window(), self.sample_rate_hz)
    }
}

/// The comfort figures of one window, as `/ride/comfort` carries them and
/// `wagon_bag analyze --comfort-window` prints them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowComfort {
    /// Samples in the window (fewer than a full window at the start of a stream).
    pub samples: usize,
    /// Length of the window the samples span, s (`samples / sample_rate`).
    pub window_s: f64,
    /// ISO 2631-1 Wk-weighted RMS acceleration, m/s².
    pub weighted_rms_wk: f64,
    /// ISO 2631-1 Annex C label of `weighted_rms_wk`.
    pub label: ComfortLabel,
    /// EN 12299 Wb-weighted RMS acceleration over the window, m/s².
    pub weighted_rms_wb: f64,
    /// EN 12299 continuous comfort of the vertical axis, Cc_z: the Wb-weighted RMS of the last
    /// 5 s whatever the window (of fewer samples at the start of a stream), m/s².
    pub continuous_comfort_cc_z: f64,
    /// Sperling's Wz of the window; `None` below 2 samples.
    pub sperling_wz: Option<f64>,
    /// Peak absolute unweighted acceleration, m/s².
    pub peak: f64,
    /// RMS of the unweighted acceleration, m/s².
    pub rms: f64,
}

impl RunningComfort {
    /// Every figure of the current window at once (one copy of the window, not one per figure).
    pub fn figures(&self) -> WindowComfort {
        let raw = self.window();
        let weighted_rms_wk = rms(&contiguous(&self.weighted));
        WindowComfort {
            samples: raw.len(),
            window_s: raw.len() as f64 / self.sample_rate_hz,
            weighted_rms_wk,
            label: ComfortLabel::from_weighted_rms(weighted_rms_wk)
                .unwrap_or(ComfortLabel::ExtremelyUncomfortable),
            weighted_rms_wb: self.weighted_rms_wb(),
            continuous_comfort_cc_z: self.continuous_comfort_vertical(),
            sperling_wz: sperling_wz(&raw, self.sample_rate_hz).ok(),
            peak: peak_abs(&raw),
            rms: rms(&raw),
        }
    }

    /// The figures of the last `window_s` seconds of a whole recorded series `acceleration`
    /// (m/s², sampled at `sample_rate_hz`), with the Wk filter run from the first sample: what a
    /// [`RunningComfort`] fed the same samples reports after the last one.
    ///
    /// # Errors
    /// As [`RunningComfort::new`] and [`RunningComfort::push`] (the index of a non-finite
    /// sample is its index in `acceleration`).
    pub fn of_series(
        acceleration: &[f64],
        sample_rate_hz: f64,
        window_s: f64,
    ) -> Result<WindowComfort, ComfortError> {
        let mut running = RunningComfort::new(sample_rate_hz, window_s)?;
        for (index, &a) in acceleration.iter().enumerate() {
            running
                .push(a)
                .map_err(|_| ComfortError::NonFiniteSample { index, value: a })?;
        }
        Ok(running.figures())
    }
}

/// The comfort figures of each body, by name.
pub type BodyFigures = Vec<(&'static str, WindowComfort)>;

/// Running comfort of several bodies, reported once per `period_ns` of sim time: what the plant
/// publishes on `/ride/comfort` and `wagon simulate --bag` writes, from one schedule.
#[derive(Debug, Clone)]
pub struct PeriodicComfort {
    bodies: Vec<(&'static str, RunningComfort)>,
    period_ns: u64,
    next_ns: u64,
}

impl PeriodicComfort {
    /// One [`RunningComfort`] per body of `bodies`, figures due every `period_ns` (from
    /// `period_ns` on, not at time 0).
    ///
    /// # Errors
    /// As [`RunningComfort::new`], and [`ComfortError::InvalidParameter`] for a zero period.
    pub fn new(
        bodies: &[&'static str],
        sample_rate_hz: f64,
        window_s: f64,
        period_ns: u64,
    ) -> Result<Self, ComfortError> {
        if period_ns == 0 {
            return Err(ComfortError::InvalidParameter {
                name: "period_ns",
                value: 0.0,
                reason: "the reporting period must be > 0",
            });
        }
        Ok(PeriodicComfort {
            bodies: bodies
                .iter()
                .map(|&b| Ok((b, RunningComfort::new(sample_rate_hz, window_s)?)))
                .collect::<Result<_, ComfortError>>()?,
            period_ns,
            next_ns: period_ns,
        })
    }

    /// Adds the samples of sim time `stamp_ns` (one per body, in the order of `bodies`, m/s²) and
    /// returns the figures if a report is due: at the first sample at or after each multiple of
    /// the period. A non-finite sample is left out of its body's window (its error is returned in
    /// the second element, by body).
    pub fn push(
        &mut self,
        stamp_ns: u64,
        samples: &[f64],
    ) -> (Option<BodyFigures>, Vec<(&'static str, ComfortError)>) {
        let mut refused = Vec::new();
        for ((body, running), &a) in self.bodies.iter_mut().zip(samples) {
            if let Err(e) = running.push(a) {
                refused.push((*body, e));
            }
        }
        if stamp_ns < self.next_ns {
            return (None, refused);
        }
        while self.next_ns <= stamp_ns {
            self.next_ns += self.period_ns;
        }
        let figures = self
            .bodies
            .iter()
            .map(|(body, running)| (*body, running.figures()))
            .collect();
        (Some(figures), refused)
    }
}

/// The samples of a ring buffer as one slice-able vector (the batch functions take slices).
fn contiguous(buffer: &VecDeque<f64>) -> Vec<f64> {
    buffer.iter().copied().collect()
}

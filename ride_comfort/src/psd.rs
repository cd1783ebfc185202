//! Power spectral density by Welch's method.

use rustfft::{num_complex::Complex, FftPlanner};
use serde::Serialize;

use crate::error::{check_sample_rate, check_signal, ComfortError};

/// A one-sided power spectral density.
///
/// `density[k]` is the PSD at `frequency_hz[k]`, in (signal unit)²/Hz — for an acceleration in
/// m/s², (m/s²)²/Hz. It is scaled so that `Σ density[k] · Δf ≈ variance` of the signal, where
/// `Δf = frequency_hz[1] − frequency_hz[0]` (see [`Psd::integral`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Psd {
    /// Frequencies of the bins (Hz), from 0 to the Nyquist frequency, evenly spaced.
    pub frequency_hz: Vec<f64>,
    /// One-sided density at each frequency ((signal unit)²/Hz).
    pub density: Vec<f64>,
}

impl Psd {
    /// Frequency spacing of the bins (Hz); 0 if there are fewer than two bins.
    pub fn resolution_hz(&self) -> f64 {
        match self.frequency_hz.as_slice() {
            [f0, f1, ..] => f1 - f0,
            _ => 0.0,
        }
    }

    /// Integral of the density over `[f_lo_hz, f_hi_hz]` ((signal unit)²), as the rectangle sum
    /// `Σ density[k] · Δf` over the bins whose frequency lies in the interval.
    ///
    /// A rectangle sum (not trapezoids) is used because it is the one that makes the integral
    /// over all bins equal the variance exactly (Parseval), whatever the window.
    pub fn integral(&self, f_lo_hz: f64, f_hi_hz: f64) -> f64 {
        let df = self.resolution_hz();
        self.frequency_hz
            .iter()
            .zip(&self.density)
            .filter(|(f, _)| **f >= f_lo_hz && **f <= f_hi_hz)
            .map(|(_, p)| p * df)
            .sum()
    }

    /// Integral of the density over all bins ((signal unit)²): the variance of the signal.
    pub fn total_power(&self) -> f64 {
        self.integral(f64::NEG_INFINITY, f64::INFINITY)
    }
}

/// The periodic ("DFT-even") Hann window of length `n`, as `scipy.signal.get_window("hann", n)`.
///
/// The periodic form is the one Welch's method uses: it tiles exactly under 50 % overlap.
pub fn hann_window(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let s = (std::f64::consts::PI * i as f64 / n as f64).sin();
            s * s
        })
        .collect()
}

/// Welch's estimate of the one-sided power spectral density of `signal`.
///
/// The signal is cut into segments of `segment_len` samples that overlap by `overlap` samples;
/// each segment has its mean removed, is multiplied by a periodic Hann window and
/// transformed; the periodograms are averaged. The density is scaled by `1 / (fs · Σw²)` and
/// doubled for every bin except DC and (for even `segment_len`) Nyquist, so that the integral of
/// the PSD over frequency equals the variance of the signal. This is exactly what
/// `scipy.signal.welch(x, fs, window="hann", nperseg=segment_len, noverlap=overlap,
/// detrend="constant", scaling="density")` returns; trailing samples that do not fill a whole
/// segment are ignored, as scipy does.
///
/// Frequencies are `k · fs / segment_len` for `k = 0 ..= segment_len / 2`, so the resolution is
/// `fs / segment_len` Hz.
///
/// # Errors
/// - [`ComfortError::EmptySignal`] / [`ComfortError::NonFiniteSample`] for an empty signal or one
///   holding NaN or infinity;
/// - [`ComfortError::InvalidSampleRate`] unless `sample_rate_hz` is finite and > 0;
/// - [`ComfortError::InvalidParameter`] if `segment_len < 2` or `overlap >= segment_len`;
/// - [`ComfortError::SignalTooShort`] if the signal is shorter than one segment (scipy would
///   silently shorten the segment; here the caller decides).
pub fn welch_psd(
    signal: &[f64],
    sample_rate_hz: f64,
    segment_len: usize,
    overlap: usize,
) -> Result<Psd, ComfortError> {
    check_signal(signal)?;
    let mut welch = StreamingWelch::new(sample_rate_hz, segment_len, overlap)?;
    if signal.len() < segment_len {
        return Err(ComfortError::SignalTooShort {
            len: signal.len(),
            needed: segment_len,
            what: "one Welch segment",
        });
    }
    welch.push_slice(signal);
    welch.psd()
}

/// Welch's estimate built as the samples arrive: each segment is transformed and added to the
/// average as soon as it is full, so the memory is one segment whatever the record's length.
/// [`welch_psd`] is this over a whole slice: for the same samples the two give the same bits.
pub struct StreamingWelch {
    sample_rate_hz: f64,
    segment_len: usize,
    /// Samples between the starts of consecutive segments.
    step: usize,
    window: Vec<f64>,
    window_power: f64,
    fft: std::sync::Arc<dyn rustfft::Fft<f64>>,
    /// The samples of the segment being filled, oldest first.
    pending: Vec<f64>,
    buffer: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    /// Σ |X_k|² over the segments so far, bins 0 ..= segment_len / 2.
    accum: Vec<f64>,
    segments: usize,
}

impl std::fmt::Debug for StreamingWelch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StreamingWelch")
            .field("sample_rate_hz", &self.sample_rate_hz)
            .field("segment_len", &self.segment_len)
            .field("step", &self.step)
            .field("segments", &self.segments)
            .finish_non_exhaustive()
    }
}

impl StreamingWelch {
    /// An empty estimate with the segments of [`welch_psd`].
    ///
    /// # Errors
    /// [`ComfortError::InvalidSampleRate`], and [`ComfortError::InvalidParameter`] if
    /// `segment_len < 2` or `overlap >= segment_len`.
    pub fn new(
        sample_rate_hz: f64,
        segment_len: usize,
        overlap: usize,
    ) -> Result<StreamingWelch, ComfortError> {
        check_sample_rate(sample_rate_hz)?;
        if segment_len < 2 {
            return Err(ComfortError::InvalidParameter {
                name: "segment_len",
                value: segment_len as f64,
                reason: "a Welch segment needs at least 2 samples",
            });
        }
        if overlap >= segment_len {
            return Err(ComfortError::InvalidParameter {
                name: "overlap",
                value: overlap as f64,
                reason: "overlap must be smaller than segment_len",
            });
        }
        let window = hann_window(segment_len);
        let window_power = window.iter().map(|w| w * w).sum();
        let fft = FftPlanner::<f64>::new().plan_fft_forward(segment_len);
        let scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        Ok(StreamingWelch {
            sample_rate_hz,
            segment_len,
            step: segment_len - overlap,
            window,
            window_power,
            fft,
            pending: Vec::with_capacity(segment_len),
            buffer: vec![Complex::new(0.0, 0.0); segment_len],
            scratch,
            accum: vec![0.0; segment_len / 2 + 1],
            segments: 0,
        })
    }

    /// Adds one sample (the caller vouches that it is finite).
    pub fn push(&mut self, x: f64) {
        self.pending.push(x);
        if self.pending.len() == self.segment_len {
            self.add_segment();
        }
    }

    /// Adds the samples of `signal` in order.
    pub fn push_slice(&mut self, signal: &[f64]) {
        let mut rest = signal;
        while !rest.is_empty() {
            let take = (self.segment_len - self.pending.len()).min(rest.len());
            self.pending.extend_from_slice(&rest[..take]);
            rest = &rest[take..];
            if self.pending.len() == self.segment_len {
                self.add_segment();
            }
        }
    }

    /// Transforms the full pending segment, adds its periodogram and keeps the overlap.
    fn add_segment(&mut self) {
        let n = self.segment_len;
        let mean = self.pending.iter().sum::<f64>() / n as f64;
        for ((b, x), w) in self.buffer.iter_mut().zip(&self.pending).zip(&self.window) {
            *b = Complex::new((x - mean) * w, 0.0);
        }
        self.fft
            .process_with_scratch(&mut self.buffer, &mut self.scratch);
        for (a, b) in self.accum.iter_mut().zip(&self.buffer) {
            *a += b.norm_sqr();
        }
        self.segments += 1;
        self.pending.drain(..self.step.min(n));
    }

    /// The segments averaged so far.
    pub fn segments(&self) -> usize {
        self.segments
    }

    /// The samples one segment holds.
    pub fn segment_len(&self) -> usize {
        self.segment_len
    }

    /// The density of the segments so far; trailing samples that do not fill a segment are
    /// left out, as [`welch_psd`] leaves them out.
    ///
    /// # Errors
    /// [`ComfortError::SignalTooShort`] before the first segment is full.
    pub fn psd(&self) -> Result<Psd, ComfortError> {
        if self.segments == 0 {
            return Err(ComfortError::SignalTooShort {
                len: self.pending.len(),
                needed: self.segment_len,
                what: "one Welch segment",
            });
        }
        let (fs, n) = (self.sample_rate_hz, self.segment_len);
        let n_bins = self.accum.len();
        let scale = 1.0 / (fs * self.window_power * self.segments as f64);
        let nyquist_bin = (n % 2 == 0).then_some(n_bins - 1);
        let density = self
            .accum
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let one_sided = if k == 0 || Some(k) == nyquist_bin {
                    1.0
                } else {
                    2.0
                };
                p * scale * one_sided
            })
            .collect();
        let frequency_hz = (0..n_bins).map(|k| k as f64 * fs / n as f64).collect();
        Ok(Psd {
            frequency_hz,
            density,
        })
    }
}

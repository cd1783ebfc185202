//! Sperling's ride index Wz, from the power spectral density of the acceleration.
//!
//! The form used (Garg & Dukkipati, *Dynamics of Railway Vehicle Systems*, 1984, ch. 11; as in
//! Dumitriu & Stănică, *Applied Sciences* 11, 2021, and most ride studies that compare Wz with
//! EN 12299):
//!
//! ```text
//! Wz = ( ∫ B(f)² · G(f) df )^(1/6.67),   0.5 Hz ≤ f ≤ 30 Hz
//! ```
//!
//! with `G(f)` the one-sided PSD of the acceleration in (cm/s²)²/Hz and the closed-form
//! frequency weighting
//!
//! ```text
//! B(f) = c · √( (1.911 f² + (0.25 f²)²) / ((1 − 0.277 f²)² + (1.563 f − 0.0368 f³)²) )
//! ```
//!
//! where `c` = 0.588 for vertical and 0.737 for lateral vibration ([`SperlingDirection`]).
//!
//! Because the integrand is a density, the index of a stationary signal does not depend on the
//! record length: a 5 s window (as `/ride/comfort` gives) and a whole run measure the same thing.
//! (Sperling's original sum over the lines of one spectrum, `Σ a³·F(f)/f`, grows with the number
//! of lines, so its value falls as the record gets longer.) For a pure sine of peak amplitude `A`
//! the integral is `B(f)²·A²/2` ([`sperling_wz_of_sine`]).
//!
//! The PSD is Welch's ([`crate::welch_psd`]): periodic Hann window, segments of
//! [`SPERLING_SEGMENT_S`] (the whole record if it is shorter), half overlapping; the integral is
//! the sum over the bins whose frequency lies in the band times the resolution. A record shorter
//! than 2 s has a resolution coarser than the band's 0.5 Hz lower edge, so its index leaves out
//! what lies below its first bin (1/T): a short run still gets a figure, a coarser one. A record
//! needs a bin inside the band, at least 1/30 s.

use crate::error::{check_sample_rate, check_signal, ComfortError};
use crate::psd::{welch_psd, Psd};

/// Lower and upper edge of the band Wz integrates over, Hz.
pub const SPERLING_BAND_HZ: (f64, f64) = (0.5, 30.0);
/// Length of a Welch segment, s: a resolution of 0.2 Hz.
pub const SPERLING_SEGMENT_S: f64 = 5.0;
/// The exponent of the index, as the form above writes it.
const EXPONENT: f64 = 1.0 / 6.67;
/// (cm/s²)² per (m/s²)².
const CM_PER_M_SQUARED: f64 = 1e4;

/// The direction of the vibration, which sets the constant of the weighting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SperlingDirection {
    Vertical,
    Lateral,
}

impl SperlingDirection {
    fn constant(self) -> f64 {
        match self {
            SperlingDirection::Vertical => 0.588,
            SperlingDirection::Lateral => 0.737,
        }
    }

    /// The weighting `B(f)` (dimensionless, acting on acceleration) at `frequency_hz`.
    ///
    /// Returns NaN for a negative or NaN frequency.
    pub fn weighting(self, frequency_hz: f64) -> f64 {
        if frequency_hz.is_nan() || frequency_hz < 0.0 {
            return f64::NAN;
        }
        let f = frequency_hz;
        let f2 = f * f;
        let numerator = 1.911 * f2 + (0.25 * f2).powi(2);
        let denominator = (1.0 - 0.277 * f2).powi(2) + (1.563 * f - 0.0368 * f2 * f).powi(2);
        self.constant() * (numerator / denominator).sqrt()
    }

    /// Wz of `signal` (m/s²) sampled at `sample_rate_hz`; see the module documentation. A
    /// constant signal gives 0.
    ///
    /// # Errors
    /// [`ComfortError::SignalTooShort`] for a record with no PSD bin in the band (shorter than
    /// 1/30 s, or 2 samples),
    /// [`ComfortError::EmptySignal`], [`ComfortError::NonFiniteSample`],
    /// [`ComfortError::InvalidSampleRate`].
    pub fn wz(self, signal: &[f64], sample_rate_hz: f64) -> Result<f64, ComfortError> {
        check_signal(signal)?;
        check_sample_rate(sample_rate_hz)?;
        // The first bin, fs/N, must lie in the band.
        let needed = ((sample_rate_hz / SPERLING_BAND_HZ.1).ceil() as usize).max(2);
        if signal.len() < needed {
            return Err(ComfortError::SignalTooShort {
                len: signal.len(),
                needed,
                what: "Sperling's Wz (a PSD bin below 30 Hz)",
            });
        }
        let segment = Self::segment_len(sample_rate_hz, signal.len());
        let psd = welch_psd(signal, sample_rate_hz, segment, segment / 2)?;
        Ok(self.wz_of_psd(&psd))
    }

    /// Wz of an acceleration PSD ((m/s²)²/Hz): the sum of `B(f)²·G(f)` over the bins in the
    /// band times the resolution, to the power 1/6.67 (what [`SperlingDirection::wz`] does
    /// with the Welch PSD of a record, and [`crate::StreamingComfort`] with its streamed one).
    pub fn wz_of_psd(self, psd: &Psd) -> f64 {
        let (low, high) = SPERLING_BAND_HZ;
        let weighted_power: f64 = psd
            .frequency_hz
            .iter()
            .zip(&psd.density)
            .filter(|(f, _)| (low..=high).contains(*f))
            .map(|(&f, &g)| self.weighting(f).powi(2) * g)
            .sum::<f64>()
            * psd.resolution_hz();
        (CM_PER_M_SQUARED * weighted_power).powf(EXPONENT)
    }

    /// The Welch segment of the PSD behind Wz, samples: [`SPERLING_SEGMENT_S`] at
    /// `sample_rate_hz`, at most the record's `len`, half overlapping.
    pub fn segment_len(sample_rate_hz: f64, len: usize) -> usize {
        ((SPERLING_SEGMENT_S * sample_rate_hz).round() as usize).min(len)
    }

    /// Wz of a pure sine of peak amplitude `amplitude_m_s2` (m/s², sign ignored) at
    /// `frequency_hz`: `(B(f)² · (100·A)² / 2)^(1/6.67)`. NaN unless the frequency is finite
    /// and > 0 and the amplitude a number; outside the band the sine does not count (0).
    pub fn wz_of_sine(self, amplitude_m_s2: f64, frequency_hz: f64) -> f64 {
        if !(frequency_hz.is_finite() && frequency_hz > 0.0) || amplitude_m_s2.is_nan() {
            return f64::NAN;
        }
        let (low, high) = SPERLING_BAND_HZ;
        if !(low..=high).contains(&frequency_hz) {
            return 0.0;
        }
        let mean_square = CM_PER_M_SQUARED * amplitude_m_s2 * amplitude_m_s2 / 2.0;
        (self.weighting(frequency_hz).powi(2) * mean_square).powf(EXPONENT)
    }
}

/// Sperling's vertical weighting `B(f)`: [`SperlingDirection::Vertical`]'s.
pub fn sperling_vertical_weighting(frequency_hz: f64) -> f64 {
    SperlingDirection::Vertical.weighting(frequency_hz)
}

/// Vertical Wz of a record: [`SperlingDirection::wz`] of [`SperlingDirection::Vertical`].
pub fn sperling_wz(signal: &[f64], sample_rate_hz: f64) -> Result<f64, ComfortError> {
    SperlingDirection::Vertical.wz(signal, sample_rate_hz)
}

/// Vertical Wz of a sine: [`SperlingDirection::wz_of_sine`] of [`SperlingDirection::Vertical`].
pub fn sperling_wz_of_sine(amplitude_m_s2: f64, frequency_hz: f64) -> f64 {
    SperlingDirection::Vertical.wz_of_sine(amplitude_m_s2, frequency_hz)
}

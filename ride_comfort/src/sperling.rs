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
        Ok(self.wz_of_welch(&psd))
    }

    /// Wz of a Welch PSD ((m/s²)²/Hz, on its even grid): the sum of `B(f)²·G(f)` over the bins
    /// in the band times the resolution, to the power 1/6.67 (what [`SperlingDirection::wz`]
    /// does with the Welch PSD of a record, and [`crate::StreamingComfort`] with its streamed
    /// one). [`SperlingDirection::wz_of_psd`] takes a density on any grid.
    pub fn wz_of_welch(self, psd: &Psd) -> f64 {
        let (low, high) = SPERLING_BAND_HZ;
        let weighted_power: f64 = psd
            .frequency_hz
            .iter()
            .zip(&psd.density)
            .filter(|(f, _)| (low..=high).contains(*f))
            .map(|(&f, &g)| self.weighting(f).powi(2) * g)
            .sum::<f64>()
            * psd.resolution_hz();
        wz_of_weighted_power(weighted_power)
    }

    /// Wz of an acceleration whose one-sided PSD (m²/s⁴/Hz) is `density_m2_s4_per_hz` at the
    /// increasing frequencies `frequency_hz` (any grid, e.g. a log one): `∫ B(f)²·G(f) df` over
    /// [`SPERLING_BAND_HZ`] by the trapezoid rule, the segments that straddle a band edge cut at
    /// it (the integrand interpolated linearly there). A grid that does not reach a band edge
    /// leaves out what lies beyond it. A density that is 0 everywhere gives 0.
    ///
    /// # Errors
    /// [`ComfortError::InvalidParameter`] naming `frequency_hz` (not increasing, negative or not
    /// finite) or `density` (a length other than the frequencies', a negative or non-finite value).
    pub fn wz_of_psd(
        self,
        frequency_hz: &[f64],
        density_m2_s4_per_hz: &[f64],
    ) -> Result<f64, ComfortError> {
        let weighting = |f: f64| self.weighting(f).powi(2);
        let power = band_integral(
            frequency_hz,
            density_m2_s4_per_hz,
            SPERLING_BAND_HZ,
            weighting,
        )?;
        Ok(wz_of_weighted_power(power))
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
        let mean_square = amplitude_m_s2 * amplitude_m_s2 / 2.0;
        wz_of_weighted_power(self.weighting(frequency_hz).powi(2) * mean_square)
    }
}

/// The index of a B-weighted mean square `∫ B²·G df` in (m/s²)²: `(10⁴ · it)^(1/6.67)`, G in
/// (cm/s²)²/Hz as the form is written.
fn wz_of_weighted_power(weighted_power_m2_s4: f64) -> f64 {
    (CM_PER_M_SQUARED * weighted_power_m2_s4).powf(EXPONENT)
}

/// `∫ weight(f)·density(f) df` over `band` (Hz) by the trapezoid rule on the grid
/// `frequency_hz`, the segments straddling a band edge cut at the edge with the integrand
/// interpolated linearly.
///
/// # Errors
/// [`ComfortError::InvalidParameter`] naming `frequency_hz` or `density`, as
/// [`SperlingDirection::wz_of_psd`] says.
pub fn band_integral(
    frequency_hz: &[f64],
    density: &[f64],
    band: (f64, f64),
    weight: impl Fn(f64) -> f64,
) -> Result<f64, ComfortError> {
    let invalid = |name, value: f64, reason| ComfortError::InvalidParameter {
        name,
        value,
        reason,
    };
    if density.len() != frequency_hz.len() {
        return Err(invalid(
            "density",
            density.len() as f64,
            "needs one value per frequency (this is its length)",
        ));
    }
    if let Some(&f) = frequency_hz.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
        return Err(invalid("frequency_hz", f, "must be finite and >= 0"));
    }
    if let Some(w) = frequency_hz.windows(2).find(|w| w[1] <= w[0]) {
        return Err(invalid("frequency_hz", w[1], "must increase"));
    }
    if let Some(&g) = density.iter().find(|g| !(g.is_finite() && **g >= 0.0)) {
        return Err(invalid("density", g, "must be finite and >= 0"));
    }
    let (low, high) = band;
    let integrand: Vec<f64> = frequency_hz
        .iter()
        .zip(density)
        .map(|(&f, &g)| if g == 0.0 { 0.0 } else { weight(f) * g })
        .collect();
    let mut total = 0.0;
    for i in 1..frequency_hz.len() {
        let (f0, f1) = (frequency_hz[i - 1], frequency_hz[i]);
        let (a, b) = (f0.max(low), f1.min(high));
        if b <= a {
            continue;
        }
        let at =
            |f: f64| integrand[i - 1] + (integrand[i] - integrand[i - 1]) * (f - f0) / (f1 - f0);
        total += 0.5 * (at(a) + at(b)) * (b - a);
    }
    Ok(total)
}

/// Sperling's vertical weighting `B(f)`: [`SperlingDirection::Vertical`]'s.
pub fn sperling_vertical_weighting(frequency_hz: f64) -> f64 {
    SperlingDirection::Vertical.weighting(frequency_hz)
}

/// Vertical Wz of a PSD: [`SperlingDirection::wz_of_psd`] of [`SperlingDirection::Vertical`].
pub fn sperling_wz_of_psd(
    frequency_hz: &[f64],
    density_m2_s4_per_hz: &[f64],
) -> Result<f64, ComfortError> {
    SperlingDirection::Vertical.wz_of_psd(frequency_hz, density_m2_s4_per_hz)
}

/// Vertical Wz of a record: [`SperlingDirection::wz`] of [`SperlingDirection::Vertical`].
pub fn sperling_wz(signal: &[f64], sample_rate_hz: f64) -> Result<f64, ComfortError> {
    SperlingDirection::Vertical.wz(signal, sample_rate_hz)
}

/// Vertical Wz of a sine: [`SperlingDirection::wz_of_sine`] of [`SperlingDirection::Vertical`].
pub fn sperling_wz_of_sine(amplitude_m_s2: f64, frequency_hz: f64) -> f64 {
    SperlingDirection::Vertical.wz_of_sine(amplitude_m_s2, frequency_hz)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PSD that is a narrow triangle of area P around f0 has the Wz of a sine of mean square P.
    #[test]
    fn wz_of_psd_of_a_narrow_line_is_that_of_the_sine() {
        let (f0, amplitude) = (4.0, 0.5);
        let width = 1e-4;
        let frequency_hz = [0.1, f0 - width, f0, f0 + width, 50.0];
        let peak = amplitude * amplitude / 2.0 / width;
        let density = [0.0, 0.0, peak, 0.0, 0.0];
        let wz = sperling_wz_of_psd(&frequency_hz, &density).unwrap();
        let sine = sperling_wz_of_sine(amplitude, f0);
        assert!((wz / sine - 1.0).abs() < 1e-6, "{wz} vs {sine}");
    }

    #[test]
    fn the_band_cuts_the_integral_at_its_edges() {
        // Unit weight, unit density over 0 … 100 Hz: the band's width.
        let f: Vec<f64> = (0..=10).map(|i| 10.0 * i as f64).collect();
        let g = vec![1.0; f.len()];
        let power = band_integral(&f, &g, SPERLING_BAND_HZ, |_| 1.0).unwrap();
        assert!((power - 29.5).abs() < 1e-12, "{power}");
    }

    #[test]
    fn bad_psd_is_refused_by_name() {
        let err = sperling_wz_of_psd(&[1.0, 2.0], &[1.0]).unwrap_err();
        assert!(err.to_string().contains("density"), "{err}");
        let err = sperling_wz_of_psd(&[2.0, 1.0], &[1.0, 1.0]).unwrap_err();
        assert!(err.to_string().contains("frequency_hz"), "{err}");
        let err = sperling_wz_of_psd(&[1.0, 2.0], &[1.0, f64::NAN]).unwrap_err();
        assert!(err.to_string().contains("density"), "{err}");
    }
}

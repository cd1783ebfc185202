//! The response of a linear coach to a random track computed directly from its frequency
//! response: no time simulation.
//!
//! The track is what [`track_input::RandomProfile`] generates (a [`RandomProfileSpec`]): a
//! profile of one-sided spatial PSD `S(Ω)` (m²/(rad/m)) over the wavelengths
//! `min_wavelength … max_wavelength`, sampled every `spacing` m and linearly interpolated
//! between samples, the same profile on both rails or (with `independent_rails`) an independent
//! one on the right rail. Passed over at the speed `v`, the height under a wheel is a process in
//! time whose one-sided PSD is
//!
//! ```text
//! S_t(f) = S(Ω = 2πf/v) · 2π/v · sinc⁴(Ω·spacing/2),    v/max_wavelength ≤ f ≤ v/min_wavelength
//! ```
//!
//! (m²/Hz; 0 outside that band). `2π/v` keeps the variance: `∫ S dΩ = ∫ S_t df`. The `sinc⁴`
//! (`sinc x = sin x / x`) is the power gain of the linear interpolation between samples, which is
//! what the wheels see in the time domain: 0.936 at 1 m wavelength with 0.1 m spacing. (The
//! interpolation also leaves weak images above the sampling wavenumber, which this leaves out.)
//!
//! Wheel `i` (column `columns[i]` of H) meets the profile `τᵢ = wheel_positions[i]/v` after the
//! leading wheel, on rail [`Rail::of_wheel`]`(i)` (wheels 0, 2 left; 1, 3 right), as
//! [`track_input::MovingTrack`] feeds both models. The response PSD of each output is
//!
//! ```text
//! S_y(f) = Σ_rails |Σ_{i on the rail} Hᵢ(f)·e^(−j2πfτᵢ)|² · S_t(f)
//! ```
//!
//! with one rail group holding all four wheels when the rails share the profile (fully
//! correlated) and two uncorrelated groups when they are independent. From it: the RMS
//! `√∫ S_y df`, the weighted RMS `√∫ |W(f)|²·S_y df` for EN 12299 Wb and ISO 2631-1 Wk
//! ([`Weighting::magnitude`]), and Sperling's Wz ([`ride_comfort::sperling_wz_of_psd`], the
//! same B(f), band and constants as the time-domain index).
//!
//! The integrals are the trapezoid rule on the frequency grid of the [`FrequencyResponse`],
//! over the track band, cut at its edges. The grid must cover the band; on a log grid of
//! 2 000 frequencies over 0.1 … 100 Hz (667 per decade, 0.35 % steps) the RMS figures change by
//! less than 0.1 % when the grid is made finer.

use std::f64::consts::PI;
use std::fmt;

use ride_comfort::{band_integral, sperling_wz_of_psd, ComfortError, Weighting};
use track_input::{Rail, RandomProfileSpec, TrackPsd};
use wagon_plant::{FrequencyResponse, PlantError};

/// Prefix of the names of H's columns that are rail heights: `rail_height.wheel_11`,
/// `rail_height.wheelset_1`.
pub const RAIL_INPUT_PREFIX: &str = "rail_height.";

/// The columns of `frf` that are rail heights, in its order (the wheels' order).
pub fn rail_input_columns(frf: &FrequencyResponse) -> Vec<usize> {
    frf.input_names
        .iter()
        .enumerate()
        .filter(|(_, name)| name.starts_with(RAIL_INPUT_PREFIX))
        .map(|(i, _)| i)
        .collect()
}

/// How the wheels meet the track: for each wheel, its column of H and its distance behind the
/// leading wheel (m, ≥ 0, as [`track_input::MovingTrack`] takes it). Its rail is
/// [`Rail::of_wheel`] of its place in the list.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelInputs {
    pub columns: Vec<usize>,
    pub wheel_positions_m: Vec<f64>,
}

impl WheelInputs {
    /// The rail columns of `frf` ([`rail_input_columns`]) with the wheels at `wheel_positions_m`.
    pub fn of(frf: &FrequencyResponse, wheel_positions_m: &[f64]) -> Self {
        Self {
            columns: rail_input_columns(frf),
            wheel_positions_m: wheel_positions_m.to_vec(),
        }
    }

    /// Each wheel's delay behind the leading one at `speed_m_s`, s.
    pub fn delays_s(&self, speed_m_s: f64) -> Vec<f64> {
        self.wheel_positions_m
            .iter()
            .map(|p| p / speed_m_s)
            .collect()
    }
}

/// The random track as its generator makes it (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StochasticTrack {
    pub psd: TrackPsd,
    /// Shortest and longest wavelength generated, m.
    pub min_wavelength_m: f64,
    pub max_wavelength_m: f64,
    /// Distance between the samples the wheels interpolate, m.
    pub spacing_m: f64,
    /// Whether the right rail has its own profile (else both rails share one).
    pub independent_rails: bool,
}

impl StochasticTrack {
    /// The track [`track_input::RandomProfile::generate`] makes from `spec`.
    pub fn of_spec(spec: &RandomProfileSpec) -> Self {
        Self {
            psd: spec.psd,
            min_wavelength_m: spec.min_wavelength,
            max_wavelength_m: spec.max_wavelength,
            spacing_m: spec.spacing,
            independent_rails: spec.independent_rails,
        }
    }

    /// The band of frequencies the track excites at `speed_m_s`, Hz.
    pub fn band_hz(&self, speed_m_s: f64) -> (f64, f64) {
        (
            speed_m_s / self.max_wavelength_m,
            speed_m_s / self.min_wavelength_m,
        )
    }

    /// `S_t(f)`, m²/Hz, of the height under one wheel at `speed_m_s`: 0 outside the band.
    pub fn temporal_psd(&self, frequency_hz: f64, speed_m_s: f64) -> f64 {
        let (low, high) = self.band_hz(speed_m_s);
        if !(low..=high).contains(&frequency_hz) {
            return 0.0;
        }
        let omega = 2.0 * PI * frequency_hz / speed_m_s;
        let x = 0.5 * omega * self.spacing_m;
        let interpolation = if x == 0.0 { 1.0 } else { (x.sin() / x).powi(4) };
        self.psd.psd(omega) * 2.0 * PI / speed_m_s * interpolation
    }

    fn check(&self) -> Result<(), StochasticError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(StochasticError::InvalidTrack {
                    name,
                    reason: format!("must be finite and > 0, got {v}"),
                })
            }
        };
        positive("min_wavelength", self.min_wavelength_m)?;
        positive("max_wavelength", self.max_wavelength_m)?;
        positive("spacing", self.spacing_m)?;
        if self.min_wavelength_m >= self.max_wavelength_m {
            return Err(StochasticError::InvalidTrack {
                name: "min_wavelength",
                reason: format!(
                    "{} m must be below max_wavelength {} m",
                    self.min_wavelength_m, self.max_wavelength_m
                ),
            });
        }
        Ok(())
    }
}

/// The stochastic response of one output.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputStochastic {
    /// The output's name (a row of H).
    pub output: String,
    /// One-sided PSD of the output at each frequency of the grid, (m/s²)²/Hz.
    pub psd_m2_s4_per_hz: Vec<f64>,
    pub rms_m_s2: f64,
    /// EN 12299 Wb-weighted RMS, m/s².
    pub wb_rms_m_s2: f64,
    /// ISO 2631-1 Wk-weighted RMS, m/s².
    pub wk_rms_m_s2: f64,
    pub sperling_wz: f64,
}

/// The stochastic response of every output of a [`FrequencyResponse`].
#[derive(Debug, Clone, PartialEq)]
pub struct StochasticResponse {
    /// The track's name (`FRA class 4`).
    pub track: String,
    pub speed_m_s: f64,
    /// The band the track excites and the integrals cover, Hz.
    pub band_hz: (f64, f64),
    /// The grid of the PSDs (the frequency response's), Hz.
    pub frequency_hz: Vec<f64>,
    pub outputs: Vec<OutputStochastic>,
}

/// Why a stochastic response could not be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum StochasticError {
    /// The speed is not a finite number > 0.
    InvalidSpeed(f64),
    /// The wheels' columns or positions do not fit the frequency response.
    InvalidWheels(String),
    /// A setting of the track is unusable.
    InvalidTrack {
        name: &'static str,
        reason: String,
    },
    /// The frequency grid does not reach a band edge.
    GridDoesNotCoverBand {
        grid_hz: (f64, f64),
        band_hz: (f64, f64),
    },
    Plant(PlantError),
    Comfort(ComfortError),
}

impl fmt::Display for StochasticError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidSpeed(v) => write!(f, "speed {v} m/s: must be a finite number > 0"),
            Self::InvalidWheels(reason) => write!(f, "wheel inputs: {reason}"),
            Self::InvalidTrack { name, reason } => write!(f, "track `{name}`: {reason}"),
            Self::GridDoesNotCoverBand { grid_hz, band_hz } => write!(
                f,
                "frequency grid {} … {} Hz does not cover the track's band {:.4} … {:.4} Hz \
                 at this speed (widen the grid)",
                grid_hz.0, grid_hz.1, band_hz.0, band_hz.1
            ),
            Self::Plant(e) => e.fmt(f),
            Self::Comfort(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for StochasticError {}

impl From<PlantError> for StochasticError {
    fn from(e: PlantError) -> Self {
        Self::Plant(e)
    }
}

impl From<ComfortError> for StochasticError {
    fn from(e: ComfortError) -> Self {
        Self::Comfort(e)
    }
}

/// The response of every output of `frf` to `track` passed over at `speed_m_s` by `wheels`; see
/// the module documentation.
///
/// # Errors
/// [`StochasticError::InvalidSpeed`], [`StochasticError::InvalidWheels`] (no wheel, columns and
/// positions of different lengths, a column that is not a rail height of `frf`, a negative or
/// non-finite position), [`StochasticError::InvalidTrack`],
/// [`StochasticError::GridDoesNotCoverBand`].
pub fn stochastic_response(
    frf: &FrequencyResponse,
    wheels: &WheelInputs,
    track: &StochasticTrack,
    speed_m_s: f64,
) -> Result<StochasticResponse, StochasticError> {
    if !(speed_m_s.is_finite() && speed_m_s > 0.0) {
        return Err(StochasticError::InvalidSpeed(speed_m_s));
    }
    check_wheels(frf, wheels)?;
    track.check()?;
    let band_hz = track.band_hz(speed_m_s);
    let grid_hz = match (frf.frequency_hz.first(), frf.frequency_hz.last()) {
        (Some(&lo), Some(&hi)) => (lo, hi),
        _ => (f64::NAN, f64::NAN),
    };
    // A grid built to the band's edges in another unit order may miss them by rounding.
    let slack = 1e-9;
    if !(grid_hz.0 <= band_hz.0 * (1.0 + slack) && grid_hz.1 >= band_hz.1 * (1.0 - slack)) {
        return Err(StochasticError::GridDoesNotCoverBand { grid_hz, band_hz });
    }

    let delays = wheels.delays_s(speed_m_s);
    // The wheels whose rail heights are one and the same random process.
    let groups: Vec<Vec<usize>> = if track.independent_rails {
        [Rail::Left, Rail::Right]
            .into_iter()
            .map(|rail| {
                (0..wheels.columns.len())
                    .filter(|&i| Rail::of_wheel(i) == rail)
                    .collect::<Vec<_>>()
            })
            .filter(|g| !g.is_empty())
            .collect()
    } else {
        vec![(0..wheels.columns.len()).collect()]
    };
    let outputs = frf.output_names.len();
    let mut gain = vec![vec![0.0; frf.frequency_hz.len()]; outputs];
    for group in &groups {
        let columns: Vec<usize> = group.iter().map(|&i| wheels.columns[i]).collect();
        let group_delays: Vec<f64> = group.iter().map(|&i| delays[i]).collect();
        let response = frf.profile_response(&columns, &group_delays)?;
        for (k, per_output) in response.iter().enumerate() {
            for (o, h) in per_output.iter().enumerate() {
                gain[o][k] += h.norm_sqr();
            }
        }
    }
    let input_psd: Vec<f64> = frf
        .frequency_hz
        .iter()
        .map(|&f| track.temporal_psd(f, speed_m_s))
        .collect();
    let f = &frf.frequency_hz;
    let outputs = frf
        .output_names
        .iter()
        .zip(gain)
        .map(|(name, gain)| {
            let psd: Vec<f64> = gain.iter().zip(&input_psd).map(|(g, s)| g * s).collect();
            let weighted_rms = |weight: &dyn Fn(f64) -> f64| {
                band_integral(f, &psd, band_hz, weight).map(f64::sqrt)
            };
            Ok(OutputStochastic {
                output: name.clone(),
                rms_m_s2: weighted_rms(&|_| 1.0)?,
                wb_rms_m_s2: weighted_rms(&|f| Weighting::Wb.magnitude(f).powi(2))?,
                wk_rms_m_s2: weighted_rms(&|f| Weighting::Wk.magnitude(f).powi(2))?,
                sperling_wz: sperling_wz_of_psd(f, &psd)?,
                psd_m2_s4_per_hz: psd,
            })
        })
        .collect::<Result<Vec<_>, StochasticError>>()?;
    Ok(StochasticResponse {
        track: track.psd.name(),
        speed_m_s,
        band_hz,
        frequency_hz: frf.frequency_hz.clone(),
        outputs,
    })
}

fn check_wheels(frf: &FrequencyResponse, wheels: &WheelInputs) -> Result<(), StochasticError> {
    let refuse = |reason: String| Err(StochasticError::InvalidWheels(reason));
    if wheels.columns.is_empty() {
        return refuse("no wheel (the frequency response has no rail_height input?)".into());
    }
    if wheels.columns.len() != wheels.wheel_positions_m.len() {
        return refuse(format!(
            "{} rail columns but {} wheel positions",
            wheels.columns.len(),
            wheels.wheel_positions_m.len()
        ));
    }
    for &c in &wheels.columns {
        match frf.input_names.get(c) {
            Some(name) if name.starts_with(RAIL_INPUT_PREFIX) => {}
            Some(name) => return refuse(format!("column {c} is `{name}`, not a rail height")),
            None => {
                return refuse(format!(
                    "column {c}: the frequency response has {} inputs",
                    frf.input_names.len()
                ))
            }
        }
    }
    if let Some(p) = wheels
        .wheel_positions_m
        .iter()
        .find(|p| !(p.is_finite() && **p >= 0.0))
    {
        return refuse(format!(
            "wheel position {p} m: must be finite and >= 0 (m behind the leading wheel)"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use track_input::{TrackPsd, DEFAULT_WHEEL_POSITIONS_M};
    use wagon_plant::{log_frequency_grid, Coupling, StateSpace, WagonParameters};

    fn paper_frf(low: f64, high: f64) -> FrequencyResponse {
        let model = StateSpace::new(WagonParameters::default(), Coupling::Passive).unwrap();
        FrequencyResponse::of_paper(&model, &log_frequency_grid(low, high, 400).unwrap()).unwrap()
    }

    fn track() -> StochasticTrack {
        StochasticTrack::of_spec(&RandomProfileSpec::new(TrackPsd::fra(4).unwrap(), 1))
    }

    #[test]
    fn the_temporal_psd_keeps_the_variance_of_the_band() {
        let t = StochasticTrack {
            spacing_m: 1e-9, // no interpolation loss
            ..track()
        };
        let v = 40.0;
        let (lo, hi) = t.band_hz(v);
        let f = log_frequency_grid(lo, hi, 20_000).unwrap();
        let s: Vec<f64> = f.iter().map(|&f| t.temporal_psd(f, v)).collect();
        let variance = band_integral(&f, &s, (lo, hi), |_| 1.0).unwrap();
        let spatial = t.psd.band_variance(2.0 * PI / 100.0, 2.0 * PI / 1.0);
        assert!(
            (variance / spatial - 1.0).abs() < 1e-6,
            "{variance} {spatial}"
        );
    }

    #[test]
    fn bad_input_is_refused_by_name() {
        let frf = paper_frf(0.1, 100.0);
        let wheels = WheelInputs::of(&frf, &DEFAULT_WHEEL_POSITIONS_M);
        let err = |r: Result<StochasticResponse, StochasticError>| r.unwrap_err().to_string();
        let e = err(stochastic_response(&frf, &wheels, &track(), 0.0));
        assert!(e.contains("speed"), "{e}");
        let short = WheelInputs {
            wheel_positions_m: vec![0.0; 3],
            ..wheels.clone()
        };
        let e = err(stochastic_response(&frf, &short, &track(), 40.0));
        assert!(e.contains("wheel positions"), "{e}");
        let force = WheelInputs {
            columns: vec![0, 1, 2, 4],
            ..wheels.clone()
        };
        let e = err(stochastic_response(&frf, &force, &track(), 40.0));
        assert!(e.contains("actuator_force"), "{e}");
        let narrow = paper_frf(1.0, 100.0);
        let e = err(stochastic_response(&narrow, &wheels, &track(), 40.0));
        assert!(e.contains("does not cover"), "{e}");
        let bad_track = StochasticTrack {
            spacing_m: -1.0,
            ..track()
        };
        let e = err(stochastic_response(&frf, &wheels, &bad_track, 40.0));
        assert!(e.contains("spacing"), "{e}");
    }

    #[test]
    fn independent_rails_halve_the_bounce_of_a_symmetric_coach() {
        // The paper coach is symmetric left/right in its bounce: with the rails uncorrelated,
        // half the power of each rail group's sum reaches the coach, so the bounce power falls
        // where the left and right wheels' transmissibilities are equal.
        let frf = paper_frf(0.1, 100.0);
        let wheels = WheelInputs::of(&frf, &DEFAULT_WHEEL_POSITIONS_M);
        let shared = stochastic_response(&frf, &wheels, &track(), 30.0).unwrap();
        let independent = stochastic_response(
            &frf,
            &wheels,
            &StochasticTrack {
                independent_rails: true,
                ..track()
            },
            30.0,
        )
        .unwrap();
        let ratio = independent.outputs[0].rms_m_s2 / shared.outputs[0].rms_m_s2;
        assert!((ratio - 0.5f64.sqrt()).abs() < 0.01, "{ratio}");
    }
}

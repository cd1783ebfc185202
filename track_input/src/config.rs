//! The track as written in a scenario file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::TrackError;
use crate::measured::MeasuredProfile;
use crate::profile::{
    check_motion, CosineBump, MovingTrack, SineProfile, TrackProfile, DEFAULT_WHEEL_POSITIONS_M,
};
use crate::psd::PsdConfig;
use crate::random::{RandomProfile, RandomProfileSpec};
use crate::steps::{StepInput, PAPER_STEP_AMPLITUDES_M, PAPER_STEP_TIMES_S};
use crate::track::Track;

/// Default train speed of the moving profiles (m/s): 30 m/s = 108 km/h, a typical ICF coach
/// speed.
pub const DEFAULT_SPEED_M_PER_S: f64 = 30.0;

/// Configuration of the track input, as it appears under `track:` in a YAML scenario.
///
/// The `kind` key selects the variant; every other key has a default except `path` (measured)
/// and `psd` (random). Unknown keys are rejected. Units: m, s, m/s, rad.
///
/// ```yaml
/// kind: steps                       # the paper's input (these are the defaults)
/// step_times: [0.0, 5.0, 10.0, 15.0]
/// amplitudes: [1.0, 1.0, 1.0, 1.0]
/// ---
/// kind: random
/// psd: { standard: fra, class: 4 }  # or { standard: ore_b176, interference: low }
/// seed: 42
/// speed: 30.0
/// ```
///
/// Moving kinds (all but `steps`) take `speed` (m/s, ≥ 0, default
/// [`DEFAULT_SPEED_M_PER_S`]) and `wheel_positions` (m behind the leading wheel, default
/// [`DEFAULT_WHEEL_POSITIONS_M`] = leading axle at 0 m, trailing axle one ICF wheelbase
/// 2.896 m behind); wheel `i` sees the profile at `speed·t − wheel_positions[i]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrackConfig {
    /// Per-wheel steps in time: height 0 before `step_times[i]`, `amplitudes[i]` from then on.
    Steps {
        /// Step time of each wheel (s). Default: the paper's 0, 5, 10, 15 s.
        #[serde(default = "paper_step_times")]
        step_times: [f64; 4],
        /// Step amplitude of each wheel (m). Default: the paper's 1 m.
        #[serde(default = "paper_amplitudes")]
        amplitudes: [f64; 4],
    },
    /// A cosine bump `z(s) = height/2·(1 − cos(2π(s − start)/length))` on
    /// `start ≤ s ≤ start + length`, 0 elsewhere.
    Bump {
        /// Height at the middle of the bump (m, negative for a dip). Default 0.01 m.
        #[serde(default = "default_bump_height")]
        height: f64,
        /// Length of the bump along the track (m, > 0). Default 5 m.
        #[serde(default = "default_bump_length")]
        length: f64,
        /// Distance along the track where the bump starts (m). Default 10 m.
        #[serde(default = "default_bump_start")]
        start: f64,
        /// Train speed (m/s).
        #[serde(default = "default_speed")]
        speed: f64,
        /// Distance of each wheel behind the leading wheel (m).
        #[serde(default = "default_wheel_positions")]
        wheel_positions: [f64; 4],
    },
    /// A sinusoid `z(s) = amplitude·sin(2π s/wavelength + phase)`.
    Sine {
        /// Amplitude (m). Default 0.005 m.
        #[serde(default = "default_sine_amplitude")]
        amplitude: f64,
        /// Wavelength along the track (m, > 0). Default 20 m.
        #[serde(default = "default_sine_wavelength")]
        wavelength: f64,
        /// Phase at distance 0 (rad). Default 0.
        #[serde(default)]
        phase: f64,
        /// Train speed (m/s).
        #[serde(default = "default_speed")]
        speed: f64,
        /// Distance of each wheel behind the leading wheel (m).
        #[serde(default = "default_wheel_positions")]
        wheel_positions: [f64; 4],
    },
    /// A measured profile: CSV of `distance,height` (m, m), linearly interpolated, held at the
    /// ends (see [`MeasuredProfile::from_csv_path`]).
    Measured {
        /// The CSV file. A relative path is resolved against the directory given to
        /// [`TrackConfig::build_with_base_dir`] (normally the scenario file's), or against the
        /// working directory by [`TrackConfig::build`].
        path: PathBuf,
        /// Factor applied to the file's heights (e.g. 0.001 for millimetres). Default 1.
        #[serde(default = "one")]
        height_scale: f64,
        /// Train speed (m/s).
        #[serde(default = "default_speed")]
        speed: f64,
        /// Distance of each wheel behind the leading wheel (m).
        #[serde(default = "default_wheel_positions")]
        wheel_positions: [f64; 4],
    },
    /// Random irregularity from a standard PSD (see [`RandomProfile`]).
    Random {
        /// The PSD: `{ standard: fra, class: 1..=6 }` or
        /// `{ standard: ore_b176, interference: low | high }`.
        psd: PsdConfig,
        /// Seed of the random phases. Default 0.
        #[serde(default)]
        seed: u64,
        /// Shortest wavelength generated (m). Default 1 m.
        #[serde(default = "one")]
        min_wavelength: f64,
        /// Longest wavelength generated (m). Default 100 m.
        #[serde(default = "default_max_wavelength")]
        max_wavelength: f64,
        /// Sample spacing of the precomputed profile (m). Default 0.1 m.
        #[serde(default = "default_spacing")]
        spacing: f64,
        /// Length (period) of the generated profile (m). Default 5000 m.
        #[serde(default = "default_track_length")]
        track_length: f64,
        /// Give the right rail its own independent profile. Default false (same profile on
        /// both rails: vertical irregularity of the track centreline).
        #[serde(default)]
        independent_rails: bool,
        /// Fade the irregularity in over this distance from 0 (m); level track before 0.
        /// Default 0 (no fade).
        #[serde(default)]
        fade_in: f64,
        /// Train speed (m/s).
        #[serde(default = "default_speed")]
        speed: f64,
        /// Distance of each wheel behind the leading wheel (m).
        #[serde(default = "default_wheel_positions")]
        wheel_positions: [f64; 4],
    },
}

fn paper_step_times() -> [f64; 4] {
    PAPER_STEP_TIMES_S
}
fn paper_amplitudes() -> [f64; 4] {
    PAPER_STEP_AMPLITUDES_M
}
fn default_bump_height() -> f64 {
    0.01
}
fn default_bump_length() -> f64 {
    5.0
}
fn default_bump_start() -> f64 {
    10.0
}
fn default_sine_amplitude() -> f64 {
    0.005
}
fn default_sine_wavelength() -> f64 {
    20.0
}
fn default_speed() -> f64 {
    DEFAULT_SPEED_M_PER_S
}
fn default_wheel_positions() -> [f64; 4] {
    DEFAULT_WHEEL_POSITIONS_M
}
fn one() -> f64 {
    1.0
}
fn default_max_wavelength() -> f64 {
    100.0
}
fn default_spacing() -> f64 {
    0.1
}
fn default_track_length() -> f64 {
    5000.0
}

impl Default for TrackConfig {
    /// The paper's steps.
    fn default() -> Self {
        Self::paper()
    }
}

impl TrackConfig {
    /// The paper's input: 1 m steps under wheel_11, wheel_12, wheel_21, wheel_22 at t = 0, 5,
    /// 10, 15 s.
    pub fn paper() -> Self {
        Self::Steps {
            step_times: PAPER_STEP_TIMES_S,
            amplitudes: PAPER_STEP_AMPLITUDES_M,
        }
    }

    /// A random track with every default but the PSD and the seed.
    pub fn random(psd: PsdConfig, seed: u64) -> Self {
        Self::Random {
            psd,
            seed,
            min_wavelength: 1.0,
            max_wavelength: default_max_wavelength(),
            spacing: default_spacing(),
            track_length: default_track_length(),
            independent_rails: false,
            fade_in: 0.0,
            speed: DEFAULT_SPEED_M_PER_S,
            wheel_positions: DEFAULT_WHEEL_POSITIONS_M,
        }
    }

    /// Sets the train speed (m/s) and each wheel's distance behind the leading wheel (m) of a
    /// moving kind (values checked when the track is built); `false` for `steps`, whose steps
    /// are in time and do not move.
    pub fn set_motion(&mut self, speed: f64, wheel_positions: [f64; 4]) -> bool {
        match self {
            Self::Steps { .. } => false,
            Self::Bump {
                speed: s,
                wheel_positions: w,
                ..
            }
            | Self::Sine {
                speed: s,
                wheel_positions: w,
                ..
            }
            | Self::Measured {
                speed: s,
                wheel_positions: w,
                ..
            }
            | Self::Random {
                speed: s,
                wheel_positions: w,
                ..
            } => {
                *s = speed;
                *w = wheel_positions;
                true
            }
        }
    }

    /// What a `random` track generates its profile from (its PSD validated), `None` for the
    /// other kinds: what a frequency-domain analysis of the same track needs.
    ///
    /// # Errors
    /// [`TrackError::FraClassOutOfRange`] for an FRA class outside `1..=6`.
    pub fn random_spec(&self) -> Result<Option<RandomProfileSpec>, TrackError> {
        let Self::Random {
            psd,
            seed,
            min_wavelength,
            max_wavelength,
            spacing,
            track_length,
            independent_rails,
            fade_in,
            ..
        } = self
        else {
            return Ok(None);
        };
        Ok(Some(RandomProfileSpec {
            psd: psd.build()?,
            seed: *seed,
            min_wavelength: *min_wavelength,
            max_wavelength: *max_wavelength,
            spacing: *spacing,
            track_length: *track_length,
            independent_rails: *independent_rails,
            fade_in: *fade_in,
        }))
    }

    /// The train speed (m/s) and each wheel's distance behind the leading wheel (m) of a moving
    /// kind, `None` for `steps`.
    pub fn motion(&self) -> Option<(f64, [f64; 4])> {
        match self {
            Self::Steps { .. } => None,
            Self::Bump {
                speed,
                wheel_positions,
                ..
            }
            | Self::Sine {
                speed,
                wheel_positions,
                ..
            }
            | Self::Measured {
                speed,
                wheel_positions,
                ..
            }
            | Self::Random {
                speed,
                wheel_positions,
                ..
            } => Some((*speed, *wheel_positions)),
        }
    }

    /// Validates the configuration and builds the track; a relative measured-profile path is
    /// taken relative to the working directory.
    ///
    /// # Errors
    /// A [`TrackError`] naming the offending field, or the CSV file and line.
    pub fn build(&self) -> Result<Track, TrackError> {
        self.build_with_base_dir(Path::new(""))
    }

    /// As [`TrackConfig::build`], resolving a relative measured-profile path against `dir`
    /// (normally the directory of the scenario file).
    ///
    /// # Errors
    /// A [`TrackError`] naming the offending field, or the CSV file and line.
    pub fn build_with_base_dir(&self, dir: &Path) -> Result<Track, TrackError> {
        let (profile, speed, wheel_positions) = match self {
            Self::Steps {
                step_times,
                amplitudes,
            } => return Ok(Track::Steps(StepInput::new(*step_times, *amplitudes)?)),
            Self::Bump {
                height,
                length,
                start,
                speed,
                wheel_positions,
            } => (
                TrackProfile::Bump(CosineBump::new(*height, *length, *start)?),
                *speed,
                *wheel_positions,
            ),
            Self::Sine {
                amplitude,
                wavelength,
                phase,
                speed,
                wheel_positions,
            } => (
                TrackProfile::Sine(SineProfile::new(*amplitude, *wavelength, *phase)?),
                *speed,
                *wheel_positions,
            ),
            Self::Measured {
                path,
                height_scale,
                speed,
                wheel_positions,
            } => {
                // Validate the cheap fields before reading the file.
                check_motion(*speed, wheel_positions)?;
                let full = if path.is_relative() {
                    dir.join(path)
                } else {
                    path.clone()
                };
                (
                    TrackProfile::Measured(MeasuredProfile::from_csv_path(&full, *height_scale)?),
                    *speed,
                    *wheel_positions,
                )
            }
            Self::Random {
                speed,
                wheel_positions,
                ..
            } => {
                let Some(spec) = self.random_spec()? else {
                    unreachable!("a random track has a random profile spec")
                };
                // Validate the cheap fields before generating.
                check_motion(*speed, wheel_positions)?;
                (
                    TrackProfile::Random(RandomProfile::generate(&spec)?),
                    *speed,
                    *wheel_positions,
                )
            }
        };
        Ok(Track::Moving(MovingTrack::new(
            profile,
            speed,
            wheel_positions,
        )?))
    }
}

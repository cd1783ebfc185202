//! Profiles along the track (height as a function of distance) and the moving track that
//! turns one into rail heights under the four wheels at a train speed.

use std::f64::consts::PI;

use crate::error::{finite, non_negative, positive, TrackError};
use crate::measured::MeasuredProfile;
use crate::random::RandomProfile;

/// Default distance of each wheel behind the leading wheel (m), in the order of
/// [`crate::WHEEL_NAMES`].
///
/// Interpretation: `wheel_11` and `wheel_12` are the left- and right-rail wheels of the leading
/// axle, at 0 m; `wheel_21` and `wheel_22` those of the trailing axle of the same bogie, one
/// ICF bogie wheelbase (2.896 m) behind.
pub const DEFAULT_WHEEL_POSITIONS_M: [f64; 4] =
    [0.0, 0.0, ICF_BOGIE_WHEELBASE_M, ICF_BOGIE_WHEELBASE_M];

/// Wheelbase of the ICF (Integral Coach Factory) bogie, m.
pub const ICF_BOGIE_WHEELBASE_M: f64 = 2.896;

/// Which rail a wheel runs on.
///
/// `wheel_11` and `wheel_21` run on the left rail, `wheel_12` and `wheel_22` on the right rail.
/// Only a random profile with independent rails tells them apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rail {
    /// Left rail (`wheel_11`, `wheel_21`).
    Left,
    /// Right rail (`wheel_12`, `wheel_22`).
    Right,
}

impl Rail {
    /// The rail of wheel `index` (0 ..= 3, in the order of [`crate::WHEEL_NAMES`]).
    pub fn of_wheel(index: usize) -> Self {
        if index.is_multiple_of(2) {
            Self::Left
        } else {
            Self::Right
        }
    }
}

/// A single cosine bump: `z(s) = h/2·(1 − cos(2π(s − d0)/L))` for `d0 ≤ s ≤ d0 + L`, else 0.
///
/// Height `h` (m, negative for a dip) is reached at the middle, `s = d0 + L/2`; height and slope
/// are continuous at both ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CosineBump {
    height: f64,
    length: f64,
    start: f64,
}

impl CosineBump {
    /// A bump of `height_m` (m) and `length_m` (m, > 0) starting at distance `start_m` (m).
    ///
    /// # Errors
    /// [`TrackError::NotFinite`] / [`TrackError::NotPositive`] naming `height`, `length` or
    /// `start`.
    pub fn new(height_m: f64, length_m: f64, start_m: f64) -> Result<Self, TrackError> {
        Ok(Self {
            height: finite("height", height_m)?,
            length: positive("length", length_m)?,
            start: finite("start", start_m)?,
        })
    }

    /// Height of the bump (m).
    pub fn height(&self) -> f64 {
        self.height
    }

    /// Length of the bump along the track (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Distance along the track where the bump starts (m).
    pub fn start(&self) -> f64 {
        self.start
    }

    /// Height (m) at distance `s` (m).
    pub fn height_at(&self, s: f64) -> f64 {
        let x = s - self.start;
        if (0.0..=self.length).contains(&x) {
            0.5 * self.height * (1.0 - (2.0 * PI * x / self.length).cos())
        } else if x.is_nan() {
            f64::NAN
        } else {
            0.0
        }
    }
}

/// A sinusoidal profile `z(s) = A·sin(2π s/λ + φ)` over the whole track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineProfile {
    amplitude: f64,
    wavelength: f64,
    phase: f64,
}

impl SineProfile {
    /// Amplitude `amplitude_m` (m), wavelength `wavelength_m` (m, > 0), phase `phase_rad` (rad).
    ///
    /// # Errors
    /// [`TrackError::NotFinite`] / [`TrackError::NotPositive`] naming `amplitude`, `wavelength`
    /// or `phase`.
    pub fn new(amplitude_m: f64, wavelength_m: f64, phase_rad: f64) -> Result<Self, TrackError> {
        Ok(Self {
            amplitude: finite("amplitude", amplitude_m)?,
            wavelength: positive("wavelength", wavelength_m)?,
            phase: finite("phase", phase_rad)?,
        })
    }

    /// Amplitude (m).
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// Wavelength (m).
    pub fn wavelength(&self) -> f64 {
        self.wavelength
    }

    /// Phase at s = 0 (rad).
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// Height (m) at distance `s` (m).
    pub fn height_at(&self, s: f64) -> f64 {
        self.amplitude * (2.0 * PI * s / self.wavelength + self.phase).sin()
    }
}

/// A vertical profile along the track: rail height (m) as a function of distance (m).
#[derive(Debug, Clone, PartialEq)]
pub enum TrackProfile {
    /// A single cosine bump.
    Bump(CosineBump),
    /// A sinusoid.
    Sine(SineProfile),
    /// A measured profile read from a file, linearly interpolated.
    Measured(MeasuredProfile),
    /// Random irregularity generated from a standard PSD.
    Random(RandomProfile),
}

impl TrackProfile {
    /// Height (m) of `rail` at distance `s` (m) along the track. Only a random profile with
    /// independent rails depends on `rail`.
    pub fn height_at(&self, rail: Rail, s: f64) -> f64 {
        match self {
            Self::Bump(p) => p.height_at(s),
            Self::Sine(p) => p.height_at(s),
            Self::Measured(p) => p.height_at(s),
            Self::Random(p) => p.height_at(rail, s),
        }
    }
}

/// A profile passed over by the wagon at constant speed.
///
/// Wheel `i` is `wheel_positions[i]` metres behind the leading wheel, which is at distance
/// `s = v·t` along the track at time `t`; so wheel `i` sees `profile(v·t − wheel_positions[i])`,
/// and a rear wheel sees what the front wheel saw `wheel_positions[i]/v` seconds earlier.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingTrack {
    profile: TrackProfile,
    speed: f64,
    wheel_positions: [f64; 4],
}

impl MovingTrack {
    /// `profile` passed over at `speed_m_per_s` (m/s, ≥ 0), the wheels `wheel_positions_m`
    /// (m, ≥ 0) behind the leading wheel (see [`DEFAULT_WHEEL_POSITIONS_M`]).
    ///
    /// # Errors
    /// [`TrackError::NotFinite`] / [`TrackError::Negative`] naming `speed` or
    /// `wheel_positions[i]`.
    pub fn new(
        profile: TrackProfile,
        speed_m_per_s: f64,
        wheel_positions_m: [f64; 4],
    ) -> Result<Self, TrackError> {
        check_motion(speed_m_per_s, &wheel_positions_m)?;
        Ok(Self {
            profile,
            speed: speed_m_per_s,
            wheel_positions: wheel_positions_m,
        })
    }

    /// The profile along the track.
    pub fn profile(&self) -> &TrackProfile {
        &self.profile
    }

    /// Train speed (m/s).
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Distance of each wheel behind the leading wheel (m).
    pub fn wheel_positions(&self) -> [f64; 4] {
        self.wheel_positions
    }

    /// Distance along the track (m) of each wheel at time `t` (s): `v·t − wheel_positions[i]`.
    pub fn wheel_distances(&self, t: f64) -> [f64; 4] {
        let front = self.speed * t;
        std::array::from_fn(|i| front - self.wheel_positions[i])
    }

    /// Rail height under each wheel (m) at time `t` (s). NaN or infinite `t` gives NaN heights.
    pub fn rail_heights(&self, t: f64) -> [f64; 4] {
        if !t.is_finite() {
            return [f64::NAN; 4];
        }
        let s = self.wheel_distances(t);
        std::array::from_fn(|i| self.profile.height_at(Rail::of_wheel(i), s[i]))
    }
}

/// Checks a train speed and wheel positions (finite, ≥ 0), naming the field.
pub(crate) fn check_motion(speed: f64, wheel_positions: &[f64; 4]) -> Result<(), TrackError> {
    non_negative("speed", speed)?;
    for (i, p) in wheel_positions.iter().enumerate() {
        non_negative(&format!("wheel_positions[{i}]"), *p)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn bump_shape_and_maximum() {
        let b = CosineBump::new(0.02, 4.0, 10.0).unwrap();
        assert_eq!(b.height_at(9.999), 0.0);
        assert_eq!(b.height_at(14.001), 0.0);
        assert_relative_eq!(b.height_at(10.0), 0.0, epsilon = 1e-15);
        assert_relative_eq!(b.height_at(12.0), 0.02, epsilon = 1e-15);
        assert_relative_eq!(b.height_at(11.0), 0.01, epsilon = 1e-15);
        assert_relative_eq!(b.height_at(13.0), 0.01, epsilon = 1e-15);
        assert_relative_eq!(b.height_at(14.0), 0.0, epsilon = 1e-15);
        // The maximum over a fine grid is h, at the middle.
        let (s_max, z_max) = (0..=40_000)
            .map(|i| {
                let s = 9.0 + i as f64 * 1e-4 * 1.5;
                (s, b.height_at(s))
            })
            .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
        assert_relative_eq!(z_max, 0.02, max_relative = 1e-9);
        assert_relative_eq!(s_max, 12.0, epsilon = 2e-4);
        assert!(b.height_at(f64::NAN).is_nan());
    }

    #[test]
    fn bump_validation() {
        let e = CosineBump::new(0.02, 0.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("`length`"), "{e}");
        let e = CosineBump::new(f64::NAN, 1.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("`height`"), "{e}");
    }

    #[test]
    fn sine_shape_and_maximum() {
        let p = SineProfile::new(0.005, 20.0, 0.0).unwrap();
        assert_relative_eq!(p.height_at(0.0), 0.0, epsilon = 1e-18);
        assert_relative_eq!(p.height_at(5.0), 0.005, epsilon = 1e-15);
        assert_relative_eq!(p.height_at(15.0), -0.005, epsilon = 1e-15);
        assert_relative_eq!(p.height_at(25.0), 0.005, epsilon = 1e-15);
        let max = (0..10_000)
            .map(|i| p.height_at(i as f64 * 0.01))
            .fold(f64::MIN, f64::max);
        assert_relative_eq!(max, 0.005, max_relative = 1e-6);
        let e = SineProfile::new(0.005, 0.0, 0.0).unwrap_err().to_string();
        assert!(e.contains("`wavelength`"), "{e}");
    }

    #[test]
    fn moving_rear_wheels_delayed() {
        let bump = CosineBump::new(0.03, 6.0, 20.0).unwrap();
        let v = 25.0;
        let track =
            MovingTrack::new(TrackProfile::Bump(bump), v, DEFAULT_WHEEL_POSITIONS_M).unwrap();
        let delay = ICF_BOGIE_WHEELBASE_M / v;
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let now = track.rail_heights(t);
            let later = track.rail_heights(t + delay);
            assert_eq!(now[0], now[1]);
            assert_relative_eq!(later[2], now[0], epsilon = 1e-12);
            assert_relative_eq!(later[3], now[1], epsilon = 1e-12);
        }
        // The front wheel reaches the middle of the bump at (20 + 3)/v.
        let t_mid = 23.0 / v;
        assert_relative_eq!(track.rail_heights(t_mid)[0], 0.03, epsilon = 1e-12);
        assert_relative_eq!(track.rail_heights(t_mid + delay)[2], 0.03, epsilon = 1e-12);
        assert!(track.rail_heights(f64::INFINITY).iter().all(|h| h.is_nan()));
    }

    #[test]
    fn moving_validation() {
        let p = TrackProfile::Sine(SineProfile::new(0.01, 10.0, 0.0).unwrap());
        let e = MovingTrack::new(p.clone(), -1.0, DEFAULT_WHEEL_POSITIONS_M).unwrap_err();
        assert!(e.to_string().contains("`speed`"), "{e}");
        let e = MovingTrack::new(p.clone(), f64::NAN, DEFAULT_WHEEL_POSITIONS_M).unwrap_err();
        assert!(e.to_string().contains("`speed`"), "{e}");
        let e = MovingTrack::new(p, 10.0, [0.0, 0.0, -2.0, 2.0]).unwrap_err();
        assert!(e.to_string().contains("wheel_positions[2]"), "{e}");
    }
}

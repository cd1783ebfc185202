//! The divergence guard: the bounds on the bodies' motion beyond which a run is no longer a
//! vehicle but an unstable loop, shared by every front end (the `wagon_plant` node, `wagon
//! simulate`'s loops and the sweeps built on them), so that all of them stop at the same step.
//!
//! A bound is one no real vehicle reaches, nor the paper's test input: 10 m of displacement (no
//! suspension travels that far; the paper's four 1 m steps move the wheels 1.65 m at most) and
//! 10 000 g of acceleration. Not 1000 g: a 1 m step under a wheel, the paper's test input,
//! accelerates the wheel by k_w·1 m/m_w = 35 MN/m · 1 m / 1500 kg = 23 333 m/s² (2379 g) the
//! instant it comes, and its mean over the 1 ms control period is 22 919 m/s² (measured, test
//! `the_paper_run_never_trips_the_default_guard` of wagon_sim); an unstable loop passes 10 000 g
//! within a few steps of passing 1000 g, growing exponentially. A NaN or infinite displacement, velocity or acceleration
//! trips the guard whatever the bounds: once a state is not finite, every later one is garbage.

use std::fmt;

use crate::PlantError;

/// Standard gravity, m/s² (the g of "1000 g").
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// Default bound on every body's |displacement| (or pitch angle, rad, for a rotational degree of
/// freedom), m.
pub const DEFAULT_DISPLACEMENT_BOUND_M: f64 = 10.0;

/// Default bound on every body's |acceleration|, m/s²: 10 000 g (see the module documentation
/// for why not 1000 g).
pub const DEFAULT_ACCELERATION_BOUND_M_S2: f64 = 10_000.0 * STANDARD_GRAVITY;

/// What the guard watches of each body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    Displacement,
    Velocity,
    Acceleration,
}

impl Quantity {
    pub fn name(self) -> &'static str {
        match self {
            Self::Displacement => "displacement",
            Self::Velocity => "velocity",
            Self::Acceleration => "acceleration",
        }
    }

    /// SI unit of a translational degree of freedom.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Displacement => "m",
            Self::Velocity => "m/s",
            Self::Acceleration => "m/s²",
        }
    }
}

/// The first state that left its bound: which body, which quantity, its value and the bound
/// (infinite for a quantity checked for NaN/inf only), at which control step and sim time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Divergence {
    pub body: &'static str,
    pub quantity: Quantity,
    pub value: f64,
    pub bound: f64,
    pub step: u64,
    /// Sim time of the step, s.
    pub time: f64,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Self {
            body,
            quantity,
            value,
            bound,
            step,
            time,
        } = *self;
        let (name, unit) = (quantity.name(), quantity.unit());
        if value.is_finite() {
            write!(
                f,
                "{body} {name} {value:.3e} {unit} beyond the bound ±{bound} {unit} at step {step} (t = {time} s)"
            )
        } else {
            write!(f, "{body} {name} is {value} at step {step} (t = {time} s)")
        }
    }
}

/// The motion of one body at a step, as the guard checks it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    pub body: &'static str,
    pub displacement: f64,
    pub velocity: f64,
    pub acceleration: f64,
}

/// Bounds on every body's |displacement| and |acceleration|, and NaN/inf in any of its states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DivergenceGuard {
    displacement_bound: f64,
    acceleration_bound: f64,
}

impl Default for DivergenceGuard {
    /// [`DEFAULT_DISPLACEMENT_BOUND_M`] and [`DEFAULT_ACCELERATION_BOUND_M_S2`].
    fn default() -> Self {
        Self {
            displacement_bound: DEFAULT_DISPLACEMENT_BOUND_M,
            acceleration_bound: DEFAULT_ACCELERATION_BOUND_M_S2,
        }
    }
}

impl DivergenceGuard {
    /// A guard with these bounds (m, m/s²): each positive, infinite for no bound on that
    /// quantity (NaN/inf are caught still).
    pub fn new(
        displacement_bound_m: f64,
        acceleration_bound_m_s2: f64,
    ) -> Result<Self, PlantError> {
        for (name, value) in [
            ("divergence_displacement_m", displacement_bound_m),
            ("divergence_acceleration_m_s2", acceleration_bound_m_s2),
        ] {
            if value.is_nan() || value <= 0.0 {
                return Err(PlantError::InvalidDivergenceBound {
                    name,
                    reason: "must be a positive number (or infinite for no bound)",
                    value,
                });
            }
        }
        Ok(Self {
            displacement_bound: displacement_bound_m,
            acceleration_bound: acceleration_bound_m_s2,
        })
    }

    /// A guard with no bounds: it trips on NaN/inf only.
    pub fn non_finite_only() -> Self {
        Self {
            displacement_bound: f64::INFINITY,
            acceleration_bound: f64::INFINITY,
        }
    }

    /// Bound on |displacement|, m.
    pub fn displacement_bound(&self) -> f64 {
        self.displacement_bound
    }

    /// Bound on |acceleration|, m/s².
    pub fn acceleration_bound(&self) -> f64 {
        self.acceleration_bound
    }

    /// The first body (in the order given) whose displacement, velocity or acceleration is not
    /// finite or beyond its bound, at control step `step` (sim time `time`, s).
    pub fn check(
        &self,
        bodies: impl IntoIterator<Item = BodyState>,
        step: u64,
        time: f64,
    ) -> Result<(), Divergence> {
        for b in bodies {
            for (quantity, value, bound) in [
                (
                    Quantity::Displacement,
                    b.displacement,
                    self.displacement_bound,
                ),
                (Quantity::Velocity, b.velocity, f64::INFINITY),
                (
                    Quantity::Acceleration,
                    b.acceleration,
                    self.acceleration_bound,
                ),
            ] {
                if !value.is_finite() || value.abs() > bound {
                    return Err(Divergence {
                        body: b.body,
                        quantity,
                        value,
                        bound,
                        step,
                        time,
                    });
                }
            }
        }
        Ok(())
    }

    /// [`DivergenceGuard::check`] of the paper model's bodies ([`crate::BODY_NAMES`]).
    pub fn check_motion(
        &self,
        motion: &crate::BodyMotion,
        step: u64,
        time: f64,
    ) -> Result<(), Divergence> {
        self.check(
            (0..crate::BODY_COUNT).map(|i| BodyState {
                body: crate::BODY_NAMES[i],
                displacement: motion.displacement[i],
                velocity: motion.velocity[i],
                acceleration: motion.acceleration[i],
            }),
            step,
            time,
        )
    }
}

/// What a front end does once the guard has tripped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnDivergence {
    /// Stop the run with an error.
    #[default]
    Stop,
    /// Drop the actuator force to zero for the rest of the run and go on passive.
    Passive,
}

impl OnDivergence {
    /// Every choice's name, in declaration order.
    pub const NAMES: [&'static str; 2] = ["stop", "passive"];

    pub fn name(self) -> &'static str {
        match self {
            Self::Stop => Self::NAMES[0],
            Self::Passive => Self::NAMES[1],
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Stop, Self::Passive]
            .into_iter()
            .find(|c| c.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BodyMotion;

    fn at_rest() -> BodyMotion {
        BodyMotion::default()
    }

    #[test]
    fn the_defaults_are_ten_metres_and_ten_thousand_g() {
        let g = DivergenceGuard::default();
        assert_eq!(g.displacement_bound(), 10.0);
        assert_eq!(g.acceleration_bound(), 98_066.5);
        assert!(g.check_motion(&at_rest(), 0, 0.0).is_ok());
    }

    #[test]
    fn a_displacement_beyond_its_bound_names_the_body_the_value_and_the_step() {
        let mut m = at_rest();
        m.displacement[1] = -10.0; // on the bound: still a vehicle
        assert!(DivergenceGuard::default()
            .check_motion(&m, 7, 0.007)
            .is_ok());
        m.displacement[1] = -10.5;
        let d = DivergenceGuard::default()
            .check_motion(&m, 7, 0.007)
            .unwrap_err();
        assert_eq!(
            d,
            Divergence {
                body: "bogie",
                quantity: Quantity::Displacement,
                value: -10.5,
                bound: 10.0,
                step: 7,
                time: 0.007
            }
        );
        assert_eq!(
            d.to_string(),
            "bogie displacement -1.050e1 m beyond the bound ±10 m at step 7 (t = 0.007 s)"
        );
    }

    #[test]
    fn an_acceleration_beyond_its_bound_trips_it() {
        let mut m = at_rest();
        m.acceleration[5] = 98_066.6;
        let d = DivergenceGuard::default()
            .check_motion(&m, 3, 0.003)
            .unwrap_err();
        assert_eq!(
            (d.body, d.quantity, d.value, d.bound),
            ("wheel_22", Quantity::Acceleration, 98_066.6, 98_066.5)
        );
        m.acceleration[5] = -98_066.5;
        assert!(DivergenceGuard::default()
            .check_motion(&m, 3, 0.003)
            .is_ok());
        let thousand_g = DivergenceGuard::new(10.0, 1000.0 * STANDARD_GRAVITY).unwrap();
        let d = thousand_g.check_motion(&m, 3, 0.003).unwrap_err();
        assert_eq!((d.body, d.bound), ("wheel_22", 9806.65));
    }

    #[test]
    fn nan_and_inf_trip_it_whatever_the_bounds() {
        let none = DivergenceGuard::non_finite_only();
        assert_eq!(
            none,
            DivergenceGuard::new(f64::INFINITY, f64::INFINITY).unwrap()
        );
        let mut m = at_rest();
        m.displacement[0] = 1e300;
        m.acceleration[0] = 1e300;
        assert!(none.check_motion(&m, 0, 0.0).is_ok());
        m.velocity[2] = f64::NAN;
        let d = none.check_motion(&m, 4, 0.004).unwrap_err();
        assert_eq!((d.body, d.quantity), ("wheel_11", Quantity::Velocity));
        assert_eq!(
            d.to_string(),
            "wheel_11 velocity is NaN at step 4 (t = 0.004 s)"
        );
        let mut m = at_rest();
        m.acceleration[0] = f64::NEG_INFINITY;
        let d = none.check_motion(&m, 4, 0.004).unwrap_err();
        assert_eq!((d.body, d.quantity), ("coach", Quantity::Acceleration));
        assert!(d.to_string().contains("coach acceleration is -inf"), "{d}");
        let mut m = at_rest();
        m.displacement[3] = f64::NAN;
        let d = DivergenceGuard::default()
            .check_motion(&m, 1, 0.001)
            .unwrap_err();
        assert_eq!((d.body, d.quantity), ("wheel_12", Quantity::Displacement));
    }

    #[test]
    fn a_bad_bound_is_refused_by_name() {
        for (d, a, name) in [
            (0.0, 1.0, "divergence_displacement_m"),
            (f64::NAN, 1.0, "divergence_displacement_m"),
            (1.0, -1.0, "divergence_acceleration_m_s2"),
        ] {
            let e = DivergenceGuard::new(d, a).unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
    }

    #[test]
    fn on_divergence_names_round_trip() {
        for c in [OnDivergence::Stop, OnDivergence::Passive] {
            assert_eq!(OnDivergence::from_name(c.name()), Some(c));
        }
        assert_eq!(OnDivergence::from_name("continue"), None);
        assert_eq!(OnDivergence::default(), OnDivergence::Stop);
    }
}

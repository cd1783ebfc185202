//! The two-bogie coach's closed loop in one process: the exact-ZOH plant
//! ([`wagon_plant::two_bogie`]), one track profile under its four wheelsets and a controller
//! ([`TwoBogieController`]: none, skyhook, modal skyhook, LQR or LQG) on its two actuators, stepped
//! at the control period.
//!
//! Each control step k follows the lockstep protocol of [`crate::ClosedLoop`]: the floor
//! accelerometers give their sample of the period that ended at t_k, the track the rail heights at
//! t_k, the controller the actuator forces of step k, and the plant integrates to t_{k+1} with
//! both held. An accelerometer sample, on the floor or on a bogie, is the mean acceleration over
//! the period, which is exactly the change of the velocity over the period divided by it: no
//! physics sub-step needs to be watched.
//!
//! ```
//! use wagon_plant::two_bogie::{TwoBogieModel, VehicleParameters, ZohStepper20};
//! use wagon_plant::StepClock;
//! use wagon_sim::{two_bogie_track, TwoBogieClosedLoop, TwoBogieController};
//! use track_input::PsdConfig;
//!
//! let vehicle = VehicleParameters::manchester();
//! let clock = StepClock::new(1e-3, 1e-4)?;
//! let stepper = ZohStepper20::new(TwoBogieModel::new(vehicle)?, clock.physics_step())?;
//! let track = two_bogie_track(&vehicle, PsdConfig::Fra { class: 4 }, 7, 40.0)?;
//! let mut closed_loop =
//!     TwoBogieClosedLoop::new(stepper, TwoBogieController::Passive, track, clock, None)?;
//! let record = closed_loop.run(2.0)?; // Sperling's Wz needs 2 s
//! assert_eq!(record.steps(), 2000);
//! assert!(record.figures()?.floor[1].wb_rms >= 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use pid_controller::{AccelerometerSamples, ControlError, Lqg, Lqr, ModalSkyhook, Skyhook};
pub use ride_comfort::report::{FloorFigures, TwoBogieFigures};
use ride_comfort::ComfortError;
use track_input::{PsdConfig, Track, TrackConfig, TrackError};
use wagon_plant::two_bogie::{
    TwoBogieInputs, VehicleParameters, ZohStepper20, BOGIE_COUNT, RIGID_DOF_NAMES,
};
use wagon_plant::{BodyState, DivergenceGuard, StepClock};

use crate::LoopError;

/// Floor points watched, in [`wagon_plant::two_bogie::FLOOR_POINT_NAMES`] order.
const FLOOR_POINTS: usize = 3;
/// Index of the floor points above the front and rear bogies.
pub(crate) const FLOOR_ABOVE_BOGIE: [usize; BOGIE_COUNT] = [0, 2];

/// Distance of each wheelset behind the leading one, m, for [`track_input::MovingTrack`]: the
/// wheelsets sit at x = +l_c+l_b, +l_c−l_b, −l_c+l_b, −l_c−l_b, so wheelset i sees the profile
/// (x_lead − x_i)/speed after wheelset 1.
pub fn two_bogie_wheel_positions(vehicle: &VehicleParameters) -> [f64; 4] {
    let (lc, lb) = (vehicle.bogie_half_spacing, vehicle.half_wheelbase);
    let lead = lc + lb;
    [lc + lb, lc - lb, -lc + lb, -lc - lb].map(|x| lead - x)
}

/// A random track from `psd` (seed `seed`, every other setting the crate's default: 1 … 100 m
/// wavelengths, 5000 m of profile, the same profile on both rails) passed over at `speed` m/s by
/// the four wheelsets of `vehicle`.
pub fn two_bogie_track(
    vehicle: &VehicleParameters,
    psd: PsdConfig,
    seed: u64,
    speed: f64,
) -> Result<Track, TrackError> {
    let mut config = TrackConfig::random(psd, seed);
    config.set_motion(speed, two_bogie_wheel_positions(vehicle));
    config.build()
}

/// What drives the two actuators.
#[derive(Debug, Clone, PartialEq)]
pub enum TwoBogieController {
    /// No actuator force: the passive coach.
    Passive,
    /// Per-bogie skyhook.
    Skyhook(Skyhook),
    /// Bounce/pitch skyhook.
    ModalSkyhook(ModalSkyhook),
    /// Full-state LQR: the plant's state and the rail heights under the wheelsets (boxed, like
    /// the LQG: their matrices would make every controller as large).
    Lqr(Box<Lqr>),
    /// LQG: the floor and bogie accelerometer samples, and the forces applied over the last period.
    Lqg(Box<Lqg>),
}

/// What a controller may read at step k.
struct Observation<'a> {
    /// Floor accelerometer samples (front, centre, rear), m/s².
    floor_acceleration: [f64; FLOOR_POINTS],
    /// Bogie accelerometer samples (front, rear), m/s².
    bogie_acceleration: [f64; BOGIE_COUNT],
    /// The plant's state at t_k.
    state: &'a [f64],
    /// Rail heights under wheelsets 1..4 from t_k on, m.
    rail_heights: [f64; 4],
    /// Forces the actuators applied over the period that just ended, N.
    applied_forces: [f64; BOGIE_COUNT],
}

impl TwoBogieController {
    pub fn name(&self) -> &'static str {
        match self {
            Self::Passive => "passive",
            Self::Skyhook(_) => "skyhook",
            Self::ModalSkyhook(_) => "modal_skyhook",
            Self::Lqr(_) => "lqr",
            Self::Lqg(_) => "lqg",
        }
    }

    /// The control period a model-based controller was designed for, s.
    fn design_period(&self) -> Option<f64> {
        match self {
            Self::Lqr(c) => Some(c.model().control_period),
            Self::Lqg(c) => Some(c.model().control_period),
            Self::Passive | Self::Skyhook(_) | Self::ModalSkyhook(_) => None,
        }
    }

    fn update(&mut self, seen: &Observation, dt: f64) -> Result<[f64; 2], ControlError> {
        let above_bogies = FLOOR_ABOVE_BOGIE.map(|i| seen.floor_acceleration[i]);
        match self {
            Self::Passive => Ok([0.0; 2]),
            Self::Skyhook(c) => c.update(above_bogies, dt),
            Self::ModalSkyhook(c) => c.update(above_bogies, dt),
            Self::Lqr(c) => c.update(seen.state, seen.rail_heights),
            Self::Lqg(c) => c.update(
                &AccelerometerSamples {
                    floor: seen.floor_acceleration,
                    bogie: seen.bogie_acceleration,
                },
                seen.applied_forces,
            ),
        }
    }
}

/// What the loop observes at one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoBogieStep {
    pub step: u64,
    /// Sim time t_k, s.
    pub time: f64,
    /// Rail height under wheelsets 1..4 from t_k on, m.
    pub rail_heights: [f64; 4],
    /// Accelerometer sample of the floor at front, centre, rear: the mean acceleration over the
    /// period that ended at t_k (0 at step 0: the coach starts at rest), m/s².
    pub floor_acceleration: [f64; FLOOR_POINTS],
    /// Accelerometer sample of the front and rear bogie, likewise, m/s².
    pub bogie_acceleration: [f64; BOGIE_COUNT],
    /// The controller's force commands at t_k (front, rear), N: before the actuator's limit.
    pub force_commands: [f64; BOGIE_COUNT],
    /// Actuator forces applied from t_k on (front, rear), N.
    pub actuator_forces: [f64; BOGIE_COUNT],
}

/// The two-bogie closed loop; see the module documentation.
#[derive(Debug, Clone)]
pub struct TwoBogieClosedLoop {
    stepper: ZohStepper20,
    controller: TwoBogieController,
    track: Track,
    clock: StepClock,
    force_limit: Option<f64>,
    divergence_guard: Option<DivergenceGuard>,
    /// Velocity of every degree of freedom at the last step, for the guard's mean accelerations.
    previous_velocity: [f64; RIGID_DOF_NAMES.len()],
    previous_floor_velocity: [f64; FLOOR_POINTS],
    previous_bogie_velocity: [f64; BOGIE_COUNT],
    previous_actuator_forces: [f64; BOGIE_COUNT],
    next: u64,
}

impl TwoBogieClosedLoop {
    /// A loop at step 0. The stepper's step should be `clock.physics_step()` (normally new: at
    /// rest); the track's wheel positions those of [`two_bogie_wheel_positions`]. `force_limit`
    /// (N, > 0) is the ideal actuator's saturation, applied on top of any controller limit. An LQR
    /// or LQG must have been designed for `clock.period()`. The default [`DivergenceGuard`]
    /// watches every degree of freedom ([`TwoBogieClosedLoop::with_divergence_guard`]).
    pub fn new(
        stepper: ZohStepper20,
        controller: TwoBogieController,
        track: Track,
        clock: StepClock,
        force_limit: Option<f64>,
    ) -> Result<Self, LoopError> {
        if let Some(limit) = force_limit {
            if !(limit.is_finite() && limit > 0.0) {
                return Err(LoopError::Control(ControlError::InvalidSetting {
                    name: "force_limit",
                    expected: "a positive finite number",
                    value: limit,
                }));
            }
        }
        if let Some(period) = controller.design_period() {
            if period != clock.period() {
                return Err(LoopError::Control(ControlError::InvalidSetting {
                    name: "control_period",
                    expected: "the loop's control period (the controller was designed for another)",
                    value: period,
                }));
            }
        }
        Ok(Self {
            divergence_guard: Some(DivergenceGuard::default()),
            previous_velocity: dof_velocities(&stepper),
            previous_floor_velocity: stepper.floor_velocities(),
            previous_bogie_velocity: bogie_velocities(&stepper),
            previous_actuator_forces: [0.0; BOGIE_COUNT],
            stepper,
            controller,
            track,
            clock,
            force_limit,
            next: 0,
        })
    }

    /// The same loop with `guard` (`None`: no check) in place of the default one.
    pub fn with_divergence_guard(self, guard: Option<DivergenceGuard>) -> Self {
        Self {
            divergence_guard: guard,
            ..self
        }
    }

    pub fn stepper(&self) -> &ZohStepper20 {
        &self.stepper
    }

    pub fn controller(&self) -> &TwoBogieController {
        &self.controller
    }

    pub fn clock(&self) -> &StepClock {
        &self.clock
    }

    /// Observes step k, computes its forces and advances the plant to t_{k+1}.
    pub fn step(&mut self) -> Result<TwoBogieStep, LoopError> {
        let k = self.next;
        let time = self.clock.time(k);
        let period = self.clock.period();
        let dof_velocity = dof_velocities(&self.stepper);
        if let Some(guard) = &self.divergence_guard {
            // Pitch and bending are rad and rad/s² (or their modal units): the bounds are still
            // far beyond any vehicle.
            let position = self.stepper.state();
            let bodies = (0..RIGID_DOF_NAMES.len()).map(|i| BodyState {
                body: RIGID_DOF_NAMES[i],
                displacement: position[i],
                velocity: dof_velocity[i],
                acceleration: (dof_velocity[i] - self.previous_velocity[i]) / period,
            });
            guard.check(bodies, k, time).map_err(LoopError::Diverged)?;
        }
        let velocity = self.stepper.floor_velocities();
        let floor_acceleration: [f64; FLOOR_POINTS] =
            std::array::from_fn(|i| (velocity[i] - self.previous_floor_velocity[i]) / period);
        let bogie_velocity = bogie_velocities(&self.stepper);
        let bogie_acceleration: [f64; BOGIE_COUNT] =
            std::array::from_fn(|b| (bogie_velocity[b] - self.previous_bogie_velocity[b]) / period);
        let rail_heights = self.track.rail_heights(time);
        let commands = self.controller.update(
            &Observation {
                floor_acceleration,
                bogie_acceleration,
                state: self.stepper.state(),
                rail_heights,
                applied_forces: self.previous_actuator_forces,
            },
            period,
        )?;
        let actuator_forces = match self.force_limit {
            Some(l) => commands.map(|f| f.clamp(-l, l)),
            None => commands,
        };
        self.stepper.advance(
            &TwoBogieInputs {
                rail_heights,
                actuator_forces,
            },
            self.clock.substeps(),
        )?;
        self.previous_velocity = dof_velocity;
        self.previous_floor_velocity = velocity;
        self.previous_bogie_velocity = bogie_velocity;
        self.previous_actuator_forces = actuator_forces;
        self.next = k + 1;
        Ok(TwoBogieStep {
            step: k,
            time,
            rail_heights,
            floor_acceleration,
            bogie_acceleration,
            force_commands: commands,
            actuator_forces,
        })
    }

    /// Takes `clock.steps_for(duration)` steps and records them.
    pub fn run(&mut self, duration: f64) -> Result<TwoBogieRecord, LoopError> {
        let n = self.clock.steps_for(duration) as usize;
        let mut record = TwoBogieRecord::with_capacity(1.0 / self.clock.period(), n);
        for _ in 0..n {
            record.push(&self.step()?);
        }
        Ok(record)
    }
}

/// Velocity of every degree of freedom ([`RIGID_DOF_NAMES`] order).
fn dof_velocities(stepper: &ZohStepper20) -> [f64; RIGID_DOF_NAMES.len()] {
    let n = RIGID_DOF_NAMES.len();
    std::array::from_fn(|i| stepper.state()[n + i])
}

/// Bounce velocity of each bogie centre (front, rear), m/s.
fn bogie_velocities(stepper: &ZohStepper20) -> [f64; BOGIE_COUNT] {
    let model = stepper.model();
    let n = model.dof_count();
    std::array::from_fn(|b| stepper.state()[n + model.bogie_bounce_index(b)])
}

/// The series a run records, one sample per control step.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoBogieRecord {
    /// The control rate, Hz.
    pub sample_rate_hz: f64,
    /// Sim time t_k of each step, s.
    pub time: Vec<f64>,
    /// Rail height under wheelsets 1..4, m.
    pub rail_heights: [Vec<f64>; 4],
    /// Floor accelerometer samples at front, centre, rear, m/s².
    pub floor_acceleration: [Vec<f64>; FLOOR_POINTS],
    /// Actuator forces (front, rear), N.
    pub actuator_forces: [Vec<f64>; BOGIE_COUNT],
}

impl TwoBogieRecord {
    /// An empty record at `sample_rate_hz`, with room for `steps` steps.
    pub fn with_capacity(sample_rate_hz: f64, steps: usize) -> Self {
        let series = || Vec::with_capacity(steps);
        Self {
            sample_rate_hz,
            time: series(),
            rail_heights: std::array::from_fn(|_| series()),
            floor_acceleration: std::array::from_fn(|_| series()),
            actuator_forces: std::array::from_fn(|_| series()),
        }
    }

    /// Appends one step.
    pub fn push(&mut self, step: &TwoBogieStep) {
        self.time.push(step.time);
        for (series, z) in self.rail_heights.iter_mut().zip(step.rail_heights) {
            series.push(z);
        }
        for (series, a) in self
            .floor_acceleration
            .iter_mut()
            .zip(step.floor_acceleration)
        {
            series.push(a);
        }
        for (series, f) in self.actuator_forces.iter_mut().zip(step.actuator_forces) {
            series.push(f);
        }
    }

    /// Control steps recorded.
    pub fn steps(&self) -> usize {
        self.time.len()
    }

    /// The [`FloorFigures`] of each floor point and the RMS actuator forces.
    pub fn figures(&self) -> Result<TwoBogieFigures, ComfortError> {
        TwoBogieFigures::of(
            self.floor_acceleration.each_ref().map(Vec::as_slice),
            self.actuator_forces.each_ref().map(Vec::as_slice),
            self.sample_rate_hz,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheelsets_lead_front_to_rear() {
        let v = VehicleParameters::manchester();
        let positions = two_bogie_wheel_positions(&v);
        for (p, expected) in positions.into_iter().zip([0.0, 2.56, 19.0, 21.56]) {
            assert!((p - expected).abs() < 1e-12, "{positions:?}");
        }
    }

    #[test]
    fn the_guard_watches_every_degree_of_freedom() {
        let v = VehicleParameters::manchester();
        let clock = StepClock::new(1e-3, 1e-4).unwrap();
        let new_loop = || {
            let stepper = ZohStepper20::new(
                wagon_plant::two_bogie::TwoBogieModel::new(v).unwrap(),
                clock.physics_step(),
            )
            .unwrap();
            let track = two_bogie_track(&v, PsdConfig::Fra { class: 4 }, 7, 40.0).unwrap();
            TwoBogieClosedLoop::new(stepper, TwoBogieController::Passive, track, clock, None)
                .unwrap()
        };
        // The default guard: a passive coach over FRA class 4 track is a vehicle.
        assert_eq!(new_loop().run(1.0).unwrap().steps(), 1000);
        // A 1 µm bound: passed within the first step, and named.
        let tight = DivergenceGuard::new(1e-6, f64::INFINITY).unwrap();
        let err = new_loop()
            .with_divergence_guard(Some(tight))
            .run(1.0)
            .unwrap_err();
        let LoopError::Diverged(d) = err else {
            panic!("{err:?}")
        };
        assert!(RIGID_DOF_NAMES.contains(&d.body), "{d}");
        assert!(d.value.abs() > 1e-6 && d.step == 1 && d.time == 1e-3, "{d}");
        assert!(new_loop().with_divergence_guard(None).run(0.1).is_ok());
    }

    #[test]
    fn a_bad_force_limit_is_refused_by_name() {
        let v = VehicleParameters::manchester();
        let clock = StepClock::new(1e-3, 1e-4).unwrap();
        let stepper = ZohStepper20::new(
            wagon_plant::two_bogie::TwoBogieModel::new(v).unwrap(),
            clock.physics_step(),
        )
        .unwrap();
        let err = TwoBogieClosedLoop::new(
            stepper,
            TwoBogieController::Passive,
            Track::paper(),
            clock,
            Some(0.0),
        )
        .unwrap_err();
        assert!(err.to_string().contains("force_limit"), "{err}");
    }
}

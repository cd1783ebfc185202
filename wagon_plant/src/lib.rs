//! Vertical dynamics of a railway coach on one bogie frame and four wheels.
//!
//! Bodies move vertically about static equilibrium (metres, positive up): the coach `x1`, the bogie
//! frame `x2` and the wheels `x3..x6` (`wheel_11, wheel_12, wheel_21, wheel_22`), each wheel resting on
//! the rail through the wheel–rail contact stiffness. The model is that of Prithvi, Srinidhi and Hebbar,
//! "Vibration Analysis of Railway Wagon Suspension System for Improved Ride Quality using MATLAB
//! Simulink", equations (6.1)–(6.6) passive and (6.11)–(6.16) with a secondary-suspension actuator.
//!
//! The crate is pure numerics: no ROS, no I/O. [`Plant`] is the one stepper every front end uses (the
//! in-process `wagon simulate` and the `wagon_plant` ROS 2 node), so that both give the same samples.
//!
//! [`FrequencyResponse`] gives either model's transfer functions from the rails and actuators to
//! the accelerations, and to one rail profile passed over with the wheels' delays.
//!
//! [`DivergenceGuard`] is the one check, shared by the node and the in-process loops, that a run
//! has left what any vehicle does (an unstable loop): bounds on every body's displacement and
//! acceleration, and NaN/inf in any state.
//!
//! [`two_bogie`] is the larger model of issue 14: a car body (bounce, pitch and optionally its first
//! bending mode) on two bogies (bounce, pitch) and four wheelsets, 20 or 22 states, with the
//! Manchester benchmark coach (Iwnicki 1998) and the paper's Table 6.1 bodies as presets; see its
//! module documentation for the degrees of freedom and where each preset value comes from.

mod actuator;
mod clock;
mod divergence_guard;
mod error;
mod frequency_response;
mod modal;
mod model;
mod parameters;
mod plant;
pub mod two_bogie;

pub use actuator::Actuator;
pub use clock::{seconds, StepClock};
pub use divergence_guard::{
    BodyState, Divergence, DivergenceGuard, OnDivergence, Quantity,
    DEFAULT_ACCELERATION_BOUND_M_S2, DEFAULT_DISPLACEMENT_BOUND_M, STANDARD_GRAVITY,
};
pub use error::PlantError;
pub use frequency_response::{log_frequency_grid, FrequencyResponse, C64};
pub use modal::{ModalAnalysis, Mode};
pub use model::{Coupling, StateSpace, INPUT_COUNT, STATE_COUNT};
pub use parameters::WagonParameters;
pub use plant::{BodyMotion, Integrator, Plant, PlantInputs};

/// Number of rigid bodies: coach, bogie frame and four wheels.
pub const BODY_COUNT: usize = 6;

/// Names of the bodies in state order, as published in `sensor_msgs/JointState`.
pub const BODY_NAMES: [&str; BODY_COUNT] = [
    "coach", "bogie", "wheel_11", "wheel_12", "wheel_21", "wheel_22",
];

/// Names of the wheels, in the order of every per-wheel array (rail heights, the wheels' states).
pub const WHEEL_NAMES: [&str; WHEEL_COUNT] =
    [BODY_NAMES[2], BODY_NAMES[3], BODY_NAMES[4], BODY_NAMES[5]];

/// Index of the coach in [`BODY_NAMES`] and in every per-body array.
pub const COACH: usize = 0;
/// Index of the bogie frame in [`BODY_NAMES`] and in every per-body array.
pub const BOGIE: usize = 1;
/// Number of wheels, each with its own rail height input.
pub const WHEEL_COUNT: usize = 4;

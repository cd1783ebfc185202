//! Rail height under each wheel of the wagon as a function of sim time.
//!
//! A pure library (no ROS, no I/O except reading a measured profile when a track is built, no
//! global state). Heights are in metres, positive up, about the level rail; times in seconds;
//! distances along the track in metres; spatial angular frequencies Ω in rad/m.
//!
//! The wheels are [`WHEEL_NAMES`]: `wheel_11`, `wheel_12` (left and right wheel of the leading
//! axle) and `wheel_21`, `wheel_22` (trailing axle, one ICF bogie wheelbase 2.896 m behind).
//! Every function returning heights per wheel uses this order.
//!
//! Inputs ([`Track`]):
//! * [`StepInput`]: the paper's per-wheel steps in time;
//! * [`MovingTrack`] over a [`TrackProfile`]: a [`CosineBump`], a [`SineProfile`], a
//!   [`MeasuredProfile`] from a CSV file, or a [`RandomProfile`] generated from a standard
//!   PSD ([`TrackPsd`]: FRA classes 1–6, ORE B176 low / high interference), passed over at a
//!   train speed with each wheel seeing the profile delayed by its position along the vehicle.
//!
//! A scenario file describes the track with [`TrackConfig`] (serde, `kind:`-tagged), which
//! [`TrackConfig::build`] validates into a [`Track`]. Building does all the expensive work (file
//! reading, FFT); [`Track::rail_heights`] is then a few floating-point operations per wheel.
//!
//! ```
//! use track_input::{PsdConfig, TrackConfig, WHEEL_NAMES};
//!
//! let paper = TrackConfig::paper().build().unwrap();
//! assert_eq!(paper.rail_heights(5.0), [1.0, 1.0, 0.0, 0.0]);
//!
//! let random = TrackConfig::random(PsdConfig::Fra { class: 4 }, 42).build().unwrap();
//! let z = random.rail_heights(1.0);
//! assert_eq!(z[0], z[1]); // both rails share the centreline profile by default
//! assert_eq!(WHEEL_NAMES.len(), z.len());
//! ```

#![warn(missing_docs)]

mod config;
mod error;
mod measured;
mod profile;
mod psd;
mod random;
mod steps;
mod track;

pub use config::{TrackConfig, DEFAULT_SPEED_M_PER_S};
pub use error::TrackError;
pub use measured::MeasuredProfile;
pub use profile::{
    CosineBump, MovingTrack, Rail, SineProfile, TrackProfile, DEFAULT_WHEEL_POSITIONS_M,
    ICF_BOGIE_WHEELBASE_M,
};
pub use psd::{
    FraClass, OreInterference, PsdConfig, TrackPsd, FRA_A_V_CM2_RAD_PER_M, FRA_K,
    FRA_OMEGA_C_RAD_PER_M, ORE_B176_A_V_HIGH_M_RAD, ORE_B176_A_V_LOW_M_RAD,
    ORE_B176_OMEGA_C_RAD_PER_M, ORE_B176_OMEGA_R_RAD_PER_M,
};
pub use random::{RandomProfile, RandomProfileSpec, MAX_RANDOM_SAMPLES};
pub use steps::{StepInput, PAPER_STEP_AMPLITUDES_M, PAPER_STEP_TIMES_S};
pub use track::Track;

/// Names of the four wheels, in the order of every per-wheel array of this crate (and of the
/// `/track/irregularity` JointState): leading axle left, leading axle right, trailing axle
/// left, trailing axle right.
pub use wagon_plant::WHEEL_NAMES;

//! The `track_input` node: the rail height under each wheel for each simulation step.
//!
//! For every `/clock` message (sim time t, as the plant publishes it at each control step) it
//! publishes `/track/irregularity` stamped exactly t, with the heights
//! [`track_input::Track::rail_heights`] gives at `wagon_plant::seconds(t)`, the same function of
//! the same f64 as in the in-process simulation. It keeps no state: a repeated clock value is
//! answered again, identically.
//!
//! Parameters: `kind` (steps | bump | sine | measured | random) and the keys of
//! [`track_input::TrackConfig`] for every kind, flat (`step_times`, `amplitudes`, `height`,
//! `length`, `start`, `amplitude`, `wavelength`, `phase`, `path`, `height_scale`, `speed`,
//! `wheel_positions`, `seed`, `min_wavelength`, `max_wavelength`, `spacing`, `track_length`,
//! `independent_rails`, `fade_in`), with the crate's defaults, plus the PSD of `random` as
//! `psd_standard` (fra | ore_b176), `fra_class` (1..6) and `ore_interference` (low | high).
//! The track is built by handing `kind` and the keys that kind uses to the crate's own
//! deserializer and validation. A change of any of them (`ros2 param set`) rebuilds the track
//! before the next answer; a track that does not build is reported and the previous one kept.
//!
//! ```text
//! track_input --ros-args -p kind:=random -p psd_standard:=ore_b176 -p ore_interference:=high
//! ```
//!
//! The library holds the node's logic without DDS, so that it is tested without it:
//!
//! * [`params`]: the parameter declarations, in one place, and the track they describe;
//! * [`answer`]: the answer to a clock value, the track rebuilt on a parameter change, and the
//!   thin DDS loop that answers `/clock`.
//!
//! The executable (`src/main.rs`) starts the node with [`wagon_ros::node::start`] and runs
//! [`answer::answer_clock`].

pub mod answer;
pub mod params;

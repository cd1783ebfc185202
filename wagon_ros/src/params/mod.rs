//! ROS 2 parameter values, typed like rcl types them, from `-p name:=value` and from params
//! files in the rcl YAML format.
//!
//! In modules by concept, everything re-exported here (`wagon_ros::params::X`): `value`
//! ([`ParamValue`]), `scalar` (typing as rcl does, [`parse_param_value`]) and `file` (params
//! files, [`ParamsFile`], [`node_pattern_matches`]).

mod file;
mod scalar;
mod value;

pub use file::{node_pattern_matches, NodeParams, ParamsFile};
pub use scalar::parse_param_value;
pub use value::ParamValue;

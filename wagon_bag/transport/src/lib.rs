//! The transport layer of the bags (as rosbag2_transport is for rosbag2): [`record`] and [`play`]
//! over DDS, on `wagon_ros::raw`, built on the format crate [`wagon_bag`]
//! (docs/DESIGN.md section 5).
//!
//! * [`record`]: the ROS 2 node `/wagon_recorder` of `wagon_bag record`
//!   ([`record::RecordOptions`], [`record::run`]).
//! * [`play`]: the ROS 2 node `/wagon_player` of `wagon_bag play` ([`play::PlayOptions`],
//!   [`play::run`]).
//! * [`sample`]: the one path from a received raw sample to a bag write (its log and publish
//!   times, its topic's registration), shared by `wagon_bag record` and `wagon run`'s recording.
//! * [`qos`]: ros2-client's QoS profiles and discovered offers as the bag records them.
//! * [`args`]: the number parsers of the command-line options of `wagon_bag` and `wagon` (plain
//!   functions: the options are plain structs, and the command lines, with clap, are the
//!   executables').

pub mod args;
pub mod play;
pub mod qos;
pub mod record;
pub mod sample;

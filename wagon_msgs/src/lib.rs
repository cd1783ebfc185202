//! The wagon's ROS 2 wire contract, without DDS (docs/DESIGN.md section 4).
//!
//! * [`msg`]: the standard messages (`rosgraph_msgs/Clock`, `std_msgs/Header`,
//!   `sensor_msgs/JointState` and `Imu`, `geometry_msgs/WrenchStamped`,
//!   `diagnostic_msgs/DiagnosticArray` and what they contain) as serde structs, with their
//!   `.msg` texts and complete `ros2msg` definitions for MCAP schemas.
//! * [`topics`]: topic names, types and history depths; body, wheel and node names.
//! * [`wire`]: building and checking the wagon's messages (a step's sensors, rail heights,
//!   `/ride/comfort`), each refusal naming the topic and what is wrong.
//! * [`step`]: the messages the plant publishes for one step, for the node and the simulated bag.
//! * [`two_bogie`]: the topics, frames and step messages of the two-bogie coach.
//! * [`cdr`]: CDR encoding with the encapsulation header, as the nodes put messages on the wire.
//! * [`faults`]: counting refused inputs per topic and reason, for `/diagnostics`.
//!
//! The bag format, the analysis and the in-process simulation use these without linking DDS;
//! `wagon_ros` puts them on the wire.

pub mod cdr;
pub mod faults;
pub mod msg;
pub mod step;
pub mod topics;
pub mod two_bogie;
pub mod wire;

pub use msg::{RosMessage, Time};

//! What every wagon node shares on ROS 2, written once.
//!
//! * [`msg`]: the standard messages (`rosgraph_msgs/Clock`, `std_msgs/Header`,
//!   `sensor_msgs/JointState` and `Imu`, `geometry_msgs/WrenchStamped`,
//!   `diagnostic_msgs/DiagnosticArray` and what they contain) as serde structs, with their
//!   `.msg` texts and complete `ros2msg` definitions for MCAP schemas.
//! * [`topics`]: topic names, types and QoS of DESIGN.md section 4; node names.
//! * [`context`]: a ros2-client `Context` that honours `ROS_DOMAIN_ID` and
//!   `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` / `ROS_LOCALHOST_ONLY=1`.
//! * [`ros_args`] and [`params`]: the standard `--ros-args` command line and rcl params files.
//! * [`node`] and [`param_server`]: a node with declared, validated parameters served to
//!   `ros2 param list/get/set/describe` and remapped topics.
//! * [`clock`]: following `/clock` for `use_sim_time`.
//!
//! A node, in the style of ros2-client's examples (smol executor). It does not run
//! ros2-client's `Node::spinner()`, which would announce `/clock` with the wrong type (see
//! [`param_server`]); [`WagonNode::serve_parameters`] answers `ros2 param` instead:
//!
//! ```no_run
//! use wagon_ros::{context_from_env, node::{ParamDecl, WagonNode}, topics, RosArgs};
//!
//! let args = RosArgs::from_env()?;
//! let context = context_from_env()?;
//! let decls = [ParamDecl::new("kp", 269.4, "proportional gain")];
//! let mut node = WagonNode::new(&context, &args, topics::node_names::PID_CONTROLLER, &decls)?;
//! let command = node.publisher(&topics::ACTUATOR_FORCE_COMMAND)?;
//! let (clock, follow) = node.follow_clock()?;
//! let executor = smol::Executor::new();
//! executor.spawn(node.serve_parameters()?).detach();
//! executor.spawn(follow).detach();
//! smol::block_on(executor.run(async {
//!     let t = clock.changed(None).await;
//!     let header = wagon_ros::msg::Header::new(t, "coach");
//!     let _ = command.async_publish(wagon_ros::msg::WrenchStamped::force_z(header, 0.0)).await;
//! }));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod clock;
pub mod context;
pub mod faults;
pub mod msg;
pub mod node;
pub mod param_server;
pub mod params;
pub mod raw;
pub mod ros_args;
pub mod shutdown;
pub mod testing;
pub mod topics;
pub mod wire;

pub use clock::SimClock;
pub use context::{context_from_env, ContextError, RosEnv};
pub use msg::{RosMessage, Time};
pub use node::{Allowed, ParamDecl, WagonNode};
pub use param_server::ParamServer;
pub use params::{ParamValue, ParamsFile};
/// The ros2-client this crate is built on (DDS backend, `kilted`), for its `Node`,
/// `Publisher`, `Subscription`, `Spinner`, ...
pub use ros2_client;
pub use ros_args::{RosArgs, RosArgsError};

/// Errors of this crate; each message names what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Context(#[from] ContextError),
    #[error(transparent)]
    Args(#[from] RosArgsError),
    #[error("{0}")]
    Param(String),
    #[error("bad name: {0}")]
    Name(String),
    #[error("DDS: {0}")]
    Dds(String),
}

//! The wagon's ROS 2 layer on ros2-client and RustDDS, written once for every node.
//!
//! The messages, topic names and wire checks are DDS-free, in `wagon_msgs`; this crate puts
//! them on DDS:
//!
//! * [`qos`]: the DDS QoS of the wagon topics (docs/DESIGN.md section 4).
//! * [`diagnostics`]: refused-input counts on `/diagnostics`.
//! * [`context`]: a ros2-client `Context` that honours `ROS_DOMAIN_ID` and
//!   `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` / `ROS_LOCALHOST_ONLY=1`.
//! * [`ros_args`] and [`params`]: the standard `--ros-args` command line and rcl params files.
//! * [`node`] and [`param_server`]: a node with declared, validated parameters served to
//!   `ros2 param list/get/set/describe` and remapped topics.
//! * [`ros_log`]: rcl's console format and `/rosout` for the node executables' logs.
//! * [`clock`]: following `/clock` for `use_sim_time`.
//! * [`raw`]: untyped, serialized publishers and subscriptions for the bag recorder and player.
//!
//! A node, in the style of ros2-client's examples (smol executor). It does not run
//! ros2-client's `Node::spinner()`, which would announce `/clock` with the wrong type (see
//! [`param_server`]); [`WagonNode::serve_parameters`] answers `ros2 param` instead:
//!
//! ```no_run
//! use wagon_msgs::{msg, topics};
//! use wagon_ros::{context_from_env, node::{ParamDecl, WagonNode}, RosArgs};
//!
//! let args = RosArgs::from_env()?;
//! let context = context_from_env(&args, topics::node_names::PID_CONTROLLER)?;
//! let decls = [ParamDecl::new("kp", 269.4, "proportional gain")];
//! let mut node = WagonNode::new(&context, &args, topics::node_names::PID_CONTROLLER, &decls)?;
//! let command = node.publisher(&topics::ACTUATOR_FORCE_COMMAND)?;
//! let (clock, follow) = node.follow_clock()?;
//! let executor = smol::Executor::new();
//! executor.spawn(node.serve_parameters()?).detach();
//! executor.spawn(follow).detach();
//! smol::block_on(executor.run(async {
//!     let t = clock.changed(None).await;
//!     let header = msg::Header::new(t, "coach");
//!     let _ = command.async_publish(msg::WrenchStamped::force_z(header, 0.0)).await;
//! }));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod clock;
pub mod context;
pub mod diagnostics;
pub mod node;
pub mod param_server;
pub mod params;
pub mod qos;
pub mod raw;
pub mod ros_args;
pub mod ros_log;
pub mod shutdown;
pub mod testing;
pub mod usage;

pub use clock::SimClock;
pub use context::{context_from_env, ContextError, RosEnv};
pub use node::{Allowed, ParamDecl, WagonNode};
pub use param_server::ParamServer;
pub use params::{ParamValue, ParamsFile};
/// The ros2-client this crate is built on (DDS backend, `kilted`), for its `Node`,
/// `Publisher`, `Subscription`, `Spinner`, ...
pub use ros2_client;
pub use ros_args::{LogLevelRule, RosArgs, RosArgsError};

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

//! Untyped ROS 2 topics: serialized messages in and out, and what the graph offers.
//!
//! What a bag recorder and player need without knowing message types at compile time:
//!
//! * [`RawSubscription`]: every sample of a topic of any type, as the bytes rosbag2 stores (the
//!   4-byte encapsulation header, e.g. `00 01 00 00` for CDR little endian, then the CDR body),
//!   with the publish (source) time, the receive time and the writer's GUID.
//! * [`RawPublisher`]: publishes such bytes again (CDR little or big endian), for stock
//!   subscribers to decode.
//! * [`discover_topics`]: the topics known on the DDS domain, with their types and, per
//!   publisher, the offered QoS ([`OfferedQos`]; `wagon_bag::qos` turns it into rosbag2's
//!   `offered_qos_profiles` YAML) and the type hash (`RIHS01_...`) peers announce in USER_DATA.
//! * Name mangling between ROS and DDS ([`ros_to_dds_topic_name`], [`ros_to_dds_type_name`] and
//!   back).
//!
//! Built directly on RustDDS (as re-exported by ros2-client): ros2-client's `Subscription<M>`
//! and `Publisher<M>` always go through serde, so the readers and writers here are a RustDDS
//! `SimpleDataReader` / `DataWriter` with pass-through adapters, created on the context's
//! `DomainParticipant`.
//!
//! # Bytes
//!
//! A sample's bytes are the RTPS serialized payload as it arrived: the representation
//! identifier, options `00 00` (RustDDS does not hand the options to the adapter; rmw sends
//! `00 00` for CDR) and the body including the writer's trailing padding to 4 bytes. That is
//! what a `ros2 bag record` (an rclpy raw subscription in another process) gets from a Fast DDS
//! publisher, byte for byte (checked in `tests/raw_interop.rs`).
//!
//! # Belonging to a node
//!
//! ros2-client only lists in a node's `ros_discovery_info` entry the readers and writers it
//! created itself (`Node::add_reader` is private). Raw endpoints created with a node
//! (`Some(&node)`) are kept in a registry here, and [`participant_entities_info`] gives the
//! context's `ParticipantEntitiesInfo` with them added to their node: whatever publishes
//! `ros_discovery_info` for the process must publish that for `ros2 node info` to show them
//! (see [`participant_entities_info`]). Without it they still work and show in
//! `ros2 topic info`, only not under the node.
//!
//! ```no_run
//! use wagon_ros::raw::{RawPublisher, RawSubscription};
//! use wagon_ros::ros2_client::QosProfile;
//!
//! let context = wagon_ros::RosEnv::from_env()?.context_for("/echo")?;
//! let qos = QosProfile::subscription_default();
//! let sub = RawSubscription::new(&context, None, "/chatter", "std_msgs/msg/String", &qos)?;
//! let echo = RawPublisher::new(&context, None, "/echo", "std_msgs/msg/String", &qos)?;
//! smol::block_on(async {
//!     use futures::StreamExt;
//!     let mut samples = std::pin::pin!(sub.async_stream());
//!     while let Some(sample) = samples.next().await {
//!         let sample = sample?;
//!         echo.publish(&sample.data)?;
//!     }
//!     Ok::<(), wagon_ros::Error>(())
//! })?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Modules
//!
//! Each concept in its own module, everything re-exported here (`wagon_ros::raw::X`):
//! `names` (ROS ↔ DDS name mangling), `cdr` (the encapsulation header, typed CDR), `time`
//! (RTPS timestamps), `registry` (raw endpoints by node), `subscription` ([`RawSubscription`]),
//! `publisher` ([`RawPublisher`]), `qos` (the offered QoS types, [`OfferedQos`]) and `discovery`
//! ([`discover_topics`]).

mod cdr;
mod discovery;
mod names;
mod publisher;
mod qos;
mod registry;
mod subscription;
mod time;

pub use cdr::{
    cdr_endian, deserialize, representation_name, serialize, CdrEndian, CDR_BE_HEADER,
    CDR_LE_HEADER, HEADER_LEN,
};
pub use discovery::{
    discover_topics, type_hash_from_user_data, DiscoveredPublisher, DiscoveredTopic,
};
pub use names::{
    dds_to_ros_topic_name, dds_to_ros_type_name, ros_to_dds_topic_name, ros_to_dds_type_name,
    ROS_TOPIC_PREFIX,
};
pub use publisher::RawPublisher;
pub use qos::{
    adapt_request_to_offers, OfferedQos, QosDurability, QosHistory, QosLiveliness, QosReliability,
    RmwDuration,
};
pub use registry::{participant_entities_info, with_raw_endpoints};
pub use subscription::{RawMessage, RawSubscription};
pub use time::system_now_ns;

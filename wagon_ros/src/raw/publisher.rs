//! [`RawPublisher`]: publishes serialized bytes (CDR little or big endian).

use std::sync::Mutex;
use std::time::Duration;

use ros2_client::dds::rustdds::{
    self, bytes::Bytes, no_key, QosPolicies, QosPolicyBuilder, RTPSEntity,
    RepresentationIdentifier, GUID,
};
use ros2_client::{Context, Gid, Node, QosProfile};

use super::cdr::{cdr_endian, CdrEndian, HEADER_LEN};
use super::names::dds_topic;
use super::registry::Registration;
use super::time::{ns_timestamp, system_now_ns};
use crate::Error;

/// A message body to write (the writer adds the header from its adapter's encoding).
#[derive(Debug, Clone)]
struct RawBody(Bytes);

/// A RustDDS serializer adapter that writes bytes as they are, labelled CDR little endian
/// (`BIG_ENDIAN = false`) or big endian.
struct RawSerializer<const BIG_ENDIAN: bool>;

impl<const BIG_ENDIAN: bool> no_key::SerializerAdapter<RawBody> for RawSerializer<BIG_ENDIAN> {
    type Error = std::convert::Infallible;

    fn output_encoding() -> RepresentationIdentifier {
        if BIG_ENDIAN {
            RepresentationIdentifier::CDR_BE
        } else {
            RepresentationIdentifier::CDR_LE
        }
    }

    fn to_bytes(value: &RawBody) -> Result<Bytes, Self::Error> {
        Ok(value.0.clone())
    }
}

type LeWriter = no_key::DataWriter<RawBody, RawSerializer<false>>;
type BeWriter = no_key::DataWriter<RawBody, RawSerializer<true>>;

/// A publisher of already-serialized messages (header + CDR body, as rosbag2 stores them).
///
/// RustDDS fixes a writer's representation when the writer is created, so CDR little endian
/// messages go through one DDS writer and CDR big endian ones through a second writer, created
/// on the first big-endian message (peers then see two publishers on the topic).
pub struct RawPublisher {
    context: Context,
    publisher: rustdds::Publisher,
    topic_handle: rustdds::Topic,
    dds_qos: QosPolicies,
    little: LeWriter,
    big: Mutex<Option<(BeWriter, Option<Registration>)>>,
    topic: String,
    type_name: String,
    qos: QosProfile,
    _registration: Option<Registration>,
}

impl std::fmt::Debug for RawPublisher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RawPublisher")
            .field("topic", &self.topic)
            .field("type_name", &self.type_name)
            .field("guid", &self.guid())
            .finish()
    }
}

impl RawPublisher {
    /// A publisher on `topic` (absolute ROS name) of type `type_name` with `qos` (to replay a
    /// bag, what the recorded publishers offered: [`OfferedQos::to_qos_profile`](super::OfferedQos::to_qos_profile)). With `node`,
    /// the writer is listed under that node in [`participant_entities_info`](super::participant_entities_info).
    pub fn new(
        context: &Context,
        node: Option<&Node>,
        topic: &str,
        type_name: &str,
        qos: &QosProfile,
    ) -> Result<RawPublisher, Error> {
        let dds_qos = QosPolicies::from(qos);
        let topic_handle = dds_topic(context, topic, type_name, &dds_qos)?;
        let dds = |e: &dyn std::fmt::Display| Error::Dds(format!("publisher {topic}: {e}"));
        let publisher = context
            .domain_participant()
            .create_publisher(&QosPolicyBuilder::new().build())
            .map_err(|e| dds(&e))?;
        let little = publisher
            .create_datawriter_no_key::<RawBody, RawSerializer<false>>(
                &topic_handle,
                Some(dds_qos.clone()),
            )
            .map_err(|e| dds(&e))?;
        let registration =
            node.map(|n| Registration::new(context, n, Gid::from(little.guid()), false));
        Ok(RawPublisher {
            context: context.clone(),
            publisher,
            topic_handle,
            dds_qos,
            little,
            big: Mutex::new(None),
            topic: topic.to_string(),
            type_name: type_name.to_string(),
            qos: qos.clone(),
            _registration: registration,
        })
    }

    /// Publishes a serialized message (header + body) stamped with the current time.
    pub fn publish(&self, data: &[u8]) -> Result<(), Error> {
        self.publish_at(data, Some(system_now_ns()))
    }

    /// Publishes a serialized message with the given source timestamp (ns since the epoch;
    /// `None`: no timestamp). Refuses anything but CDR_LE and CDR_BE, naming what it got.
    pub fn publish_at(&self, data: &[u8], source_timestamp_ns: Option<i64>) -> Result<(), Error> {
        let endian = cdr_endian(data)?;
        let body = RawBody(Bytes::copy_from_slice(&data[HEADER_LEN..]));
        let ts = source_timestamp_ns.map(ns_timestamp);
        let err = |e: String| Error::Dds(format!("publish on {}: {e}", self.topic));
        match endian {
            CdrEndian::Little => self.little.write(body, ts).map_err(|e| err(e.to_string())),
            CdrEndian::Big => {
                let mut big = self.big.lock().unwrap_or_else(|e| e.into_inner());
                let writer = self.big_writer(&mut big)?;
                writer.write(body, ts).map_err(|e| err(e.to_string()))
            }
        }
    }

    /// As [`RawPublisher::publish_at`], waiting asynchronously when a reliable writer's window
    /// is full.
    pub async fn async_publish_at(
        &self,
        data: &[u8],
        source_timestamp_ns: Option<i64>,
    ) -> Result<(), Error> {
        let endian = cdr_endian(data)?;
        let body = RawBody(Bytes::copy_from_slice(&data[HEADER_LEN..]));
        let ts = source_timestamp_ns.map(ns_timestamp);
        let err = |e: String| Error::Dds(format!("publish on {}: {e}", self.topic));
        match endian {
            CdrEndian::Little => self
                .little
                .async_write(body, ts)
                .await
                .map_err(|e| err(e.to_string())),
            CdrEndian::Big => {
                // Big-endian messages are rare: write them synchronously.
                self.publish_at(data, source_timestamp_ns)
            }
        }
    }

    fn big_writer<'a>(
        &self,
        slot: &'a mut Option<(BeWriter, Option<Registration>)>,
    ) -> Result<&'a BeWriter, Error> {
        if slot.is_none() {
            let w = self
                .publisher
                .create_datawriter_no_key::<RawBody, RawSerializer<true>>(
                    &self.topic_handle,
                    Some(self.dds_qos.clone()),
                )
                .map_err(|e| Error::Dds(format!("big-endian publisher on {}: {e}", self.topic)))?;
            // Listed under the same node as the little-endian writer.
            let registration = self
                ._registration
                .as_ref()
                .and_then(|r| r.same_node(Gid::from(w.guid())));
            *slot = Some((w, registration));
        }
        Ok(&slot.as_ref().expect("just created").0)
    }

    /// Waits up to `max_wait` until every matched reliable reader has acknowledged every sample
    /// written so far (on both writers). `Ok(true)`: all acknowledged; `Ok(false)`: not within
    /// `max_wait`. Best-effort writers return at once. For a player about to exit, so the last
    /// samples are not lost with the writer.
    pub fn wait_for_acknowledgments(&self, max_wait: Duration) -> Result<bool, Error> {
        let deadline = std::time::Instant::now() + max_wait;
        let err =
            |e: String| Error::Dds(format!("{}: waiting for acknowledgments: {e}", self.topic));
        let d = |deadline: std::time::Instant| {
            deadline.saturating_duration_since(std::time::Instant::now())
        };
        let mut all = self
            .little
            .wait_for_acknowledgments(d(deadline))
            .map_err(|e| err(format!("{e:?}")))?;
        let big = self.big.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((w, _)) = big.as_ref() {
            all &= w
                .wait_for_acknowledgments(d(deadline))
                .map_err(|e| err(format!("{e:?}")))?;
        }
        Ok(all)
    }

    /// The (little-endian) DDS writer's GUID.
    pub fn guid(&self) -> GUID {
        self.little.guid()
    }

    /// The writer as a ROS GID.
    pub fn gid(&self) -> Gid {
        Gid::from(self.guid())
    }

    /// The topic (ROS name).
    pub fn topic_name(&self) -> &str {
        &self.topic
    }

    /// The type (ROS name).
    pub fn type_name(&self) -> &str {
        &self.type_name
    }

    /// The QoS the publisher offers.
    pub fn qos(&self) -> &QosProfile {
        &self.qos
    }

    /// The context it was created on.
    pub fn context(&self) -> &Context {
        &self.context
    }
}

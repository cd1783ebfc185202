//! [`RawSubscription`]: every sample of a topic of any type, as serialized bytes ([`RawMessage`]).

use std::time::Duration;

use futures::stream::{FusedStream, StreamExt};
use ros2_client::dds::rustdds::{
    self,
    bytes::{Bytes, BytesMut},
    no_key, QosPolicies, QosPolicyBuilder, RepresentationIdentifier, GUID,
};
use ros2_client::{Context, Gid, Node, QosProfile};
use serde::de::DeserializeOwned;

use super::cdr::{deserialize, ALL_REPRESENTATIONS, HEADER_LEN};
use super::names::dds_topic;
use super::registry::Registration;
use super::time::{system_now_ns, timestamp_ns};
use crate::Error;

/// What the pass-through adapter gives: the representation identifier and the body.
#[derive(Debug, Clone)]
struct RawPayload {
    representation: [u8; 2],
    body: Bytes,
}

/// A RustDDS deserializer adapter that keeps the bytes.
struct RawAdapter;

/// Its decoder.
#[derive(Clone, Copy)]
struct RawDecoder;

impl<'de> no_key::Decode<'de, RawPayload> for RawDecoder {
    type Error = std::convert::Infallible;

    fn decode_bytes(
        self,
        input_bytes: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<RawPayload, Self::Error> {
        Ok(RawPayload {
            representation: encoding.to_bytes(),
            body: Bytes::copy_from_slice(input_bytes),
        })
    }
}

impl no_key::DeserializerAdapter<RawPayload> for RawAdapter {
    type Error = std::convert::Infallible;
    type Decoded = RawPayload;

    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &ALL_REPRESENTATIONS
    }

    fn transform_decoded(decoded: RawPayload) -> RawPayload {
        decoded
    }
}

impl no_key::DefaultDecoder<RawPayload> for RawAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

/// A received sample, serialized.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawMessage {
    /// The encapsulation header (representation identifier, then options `00 00`) and the
    /// body exactly as received, trailing padding included: what rosbag2 stores.
    pub data: Bytes,
    /// Publish time the writer stamped on the sample (ns since the epoch), if it did.
    pub source_timestamp_ns: Option<i64>,
    /// System clock when the sample was taken from the reader (ns since the epoch).
    pub received_ns: i64,
    /// When RustDDS received the sample from the network (ns since the epoch).
    pub dds_received_ns: Option<i64>,
    /// The writer that sent it.
    pub writer_guid: GUID,
    /// The writer's sequence number of the sample.
    pub sequence_number: i64,
}

impl RawMessage {
    /// The representation identifier (first two header bytes).
    pub fn representation(&self) -> [u8; 2] {
        [self.data[0], self.data[1]]
    }

    /// The bytes after the 4-byte header.
    pub fn body(&self) -> &[u8] {
        &self.data[HEADER_LEN..]
    }

    /// The writer as a ROS GID.
    pub fn writer_gid(&self) -> Gid {
        Gid::from(self.writer_guid)
    }

    /// Decodes the message (CDR, either byte order).
    pub fn decode<M: DeserializeOwned>(&self) -> Result<M, Error> {
        deserialize(&self.data)
    }

    fn from_dds(dcc: no_key::DeserializedCacheChange<RawPayload>) -> RawMessage {
        let received_ns = system_now_ns();
        let source_timestamp_ns = dcc.source_timestamp().and_then(timestamp_ns);
        let dds_received_ns = timestamp_ns(dcc.receive_instant);
        let writer_guid = dcc.writer_guid();
        let sequence_number = i64::from(dcc.sequence_number);
        let payload = dcc.into_value();
        let mut data = BytesMut::with_capacity(HEADER_LEN + payload.body.len());
        data.extend_from_slice(&payload.representation);
        // RustDDS does not pass the options bytes on; for CDR they are 00 00.
        data.extend_from_slice(&[0, 0]);
        data.extend_from_slice(&payload.body);
        RawMessage {
            data: data.freeze(),
            source_timestamp_ns,
            received_ns,
            dds_received_ns,
            writer_guid,
            sequence_number,
        }
    }
}

/// A subscription to a topic of any type, giving serialized samples ([`RawMessage`]).
pub struct RawSubscription {
    reader: no_key::SimpleDataReader<RawPayload, RawAdapter>,
    _subscriber: rustdds::Subscriber,
    topic: String,
    type_name: String,
    qos: QosProfile,
    _registration: Option<Registration>,
}

impl std::fmt::Debug for RawSubscription {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RawSubscription")
            .field("topic", &self.topic)
            .field("type_name", &self.type_name)
            .field("guid", &self.guid())
            .finish()
    }
}

impl RawSubscription {
    /// Subscribes to `topic` (absolute ROS name, e.g. `/chatter`) of type `type_name` (e.g.
    /// `std_msgs/msg/String`) with `qos` (to record a topic, request what its publishers offer:
    /// [`adapt_request_to_offers`](super::adapt_request_to_offers)). With `node`, the reader is listed under that node in
    /// [`participant_entities_info`](super::participant_entities_info).
    pub fn new(
        context: &Context,
        node: Option<&Node>,
        topic: &str,
        type_name: &str,
        qos: &QosProfile,
    ) -> Result<RawSubscription, Error> {
        let dds_qos = QosPolicies::from(qos);
        let t = dds_topic(context, topic, type_name, &dds_qos)?;
        let dds = |e: &dyn std::fmt::Display| Error::Dds(format!("subscription {topic}: {e}"));
        let subscriber = context
            .domain_participant()
            .create_subscriber(&QosPolicyBuilder::new().build())
            .map_err(|e| dds(&e))?;
        let reader = subscriber
            .create_simple_datareader_no_key::<RawPayload, RawAdapter>(&t, Some(dds_qos))
            .map_err(|e| dds(&e))?;
        let registration =
            node.map(|n| Registration::new(context, n, Gid::from(reader.guid()), true));
        Ok(RawSubscription {
            reader,
            _subscriber: subscriber,
            topic: topic.to_string(),
            type_name: type_name.to_string(),
            qos: qos.clone(),
            _registration: registration,
        })
    }

    /// Takes the next sample, if one is waiting.
    pub fn take(&self) -> Result<Option<RawMessage>, Error> {
        self.reader.drain_read_notifications();
        self.reader
            .try_take_one()
            .map(|o| o.map(RawMessage::from_dds))
            .map_err(|e| Error::Dds(format!("{}: {e}", self.topic)))
    }

    /// Waits for the next sample.
    pub async fn async_take(&self) -> Result<RawMessage, Error> {
        let mut stream = std::pin::pin!(self.async_stream());
        match stream.next().await {
            Some(r) => r,
            None => Err(Error::Dds(format!("{}: sample stream ended", self.topic))),
        }
    }

    /// The samples as they arrive (the stream does not end).
    pub fn async_stream(&self) -> impl FusedStream<Item = Result<RawMessage, Error>> + '_ {
        self.reader.as_async_stream().map(move |r| {
            r.map(RawMessage::from_dds)
                .map_err(|e| Error::Dds(format!("{}: {e}", self.topic)))
        })
    }

    /// Waits up to `timeout` for a sample (for synchronous callers; from async code use
    /// [`RawSubscription::async_stream`]).
    pub fn take_timeout(&self, timeout: Duration) -> Result<Option<RawMessage>, Error> {
        use futures::FutureExt;
        if let Some(m) = self.take()? {
            return Ok(Some(m));
        }
        smol::block_on(async {
            futures::select! {
                m = self.async_take().fuse() => m.map(Some),
                _ = FutureExt::fuse(smol::Timer::after(timeout)) => Ok(None),
            }
        })
    }

    /// The DDS reader's GUID.
    pub fn guid(&self) -> GUID {
        self.reader.guid()
    }

    /// The reader as a ROS GID.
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

    /// The QoS the subscription requested.
    pub fn qos(&self) -> &QosProfile {
        &self.qos
    }
}

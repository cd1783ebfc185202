//! The encapsulation header in front of every serialized message, and CDR encoding of typed
//! messages: `wagon_msgs::cdr`, with its errors as this crate's, and the representations a raw
//! subscription accepts.

use ros2_client::dds::rustdds::RepresentationIdentifier;
use serde::{de::DeserializeOwned, Serialize};
pub use wagon_msgs::cdr::{
    representation_name, CdrEndian, CDR_BE_HEADER, CDR_LE_HEADER, HEADER_LEN,
};

use crate::Error;

/// Every representation identifier RustDDS names (RTPS 2.5 table 10.3, DDS-XTypes 1.3
/// table 60), which a [`RawSubscription`](super::RawSubscription) accepts and keeps.
pub(super) const ALL_REPRESENTATIONS: [RepresentationIdentifier; 17] = [
    RepresentationIdentifier::CDR_BE,
    RepresentationIdentifier::CDR_LE,
    RepresentationIdentifier::PL_CDR_BE,
    RepresentationIdentifier::PL_CDR_LE,
    RepresentationIdentifier::XML,
    RepresentationIdentifier::XCDR2_BE,
    RepresentationIdentifier::XCDR2_LE,
    RepresentationIdentifier::D_CDR2_BE,
    RepresentationIdentifier::D_CDR2_LE,
    RepresentationIdentifier::PL_XCDR2_BE,
    RepresentationIdentifier::PL_XCDR2_LE,
    RepresentationIdentifier::CDR2_BE,
    RepresentationIdentifier::CDR2_LE,
    RepresentationIdentifier::PL_CDR2_BE,
    RepresentationIdentifier::PL_CDR2_LE,
    RepresentationIdentifier::D_CDR_BE,
    RepresentationIdentifier::D_CDR_LE,
];

/// Checks a serialized message's header ([`wagon_msgs::cdr::cdr_endian`]).
pub fn cdr_endian(data: &[u8]) -> Result<CdrEndian, Error> {
    wagon_msgs::cdr::cdr_endian(data).map_err(|e| Error::Dds(e.to_string()))
}

/// Serializes a message as a ROS peer does: CDR little endian with its header (what
/// [`RawPublisher::publish`](super::RawPublisher::publish) takes and [`RawSubscription`](super::RawSubscription) gives).
pub fn serialize<M: Serialize>(message: &M) -> Result<Vec<u8>, Error> {
    wagon_msgs::cdr::serialize(message).map_err(|e| Error::Dds(e.to_string()))
}

/// Deserializes a serialized message (header + CDR body, either byte order).
pub fn deserialize<M: DeserializeOwned>(data: &[u8]) -> Result<M, Error> {
    wagon_msgs::cdr::deserialize(data).map_err(|e| Error::Dds(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_accepted_representation_has_a_name() {
        for id in ALL_REPRESENTATIONS {
            assert_ne!(representation_name(id.to_bytes()), "unknown");
        }
    }

    #[test]
    fn the_codec_is_the_one_rustdds_uses() {
        use ros2_client::dds::rustdds::{no_key::SerializerAdapter, CDRSerializerAdapter};
        let m = wagon_msgs::wire::rail_heights_message(
            wagon_msgs::Time::from_nanos(1_234_567),
            [0.1, -0.2, 1e-9, 3.5],
        );
        let ours = serialize(&m).unwrap();
        let theirs = CDRSerializerAdapter::<wagon_msgs::msg::JointState>::to_bytes(&m).unwrap();
        assert_eq!(&ours[..HEADER_LEN], &CDR_LE_HEADER);
        assert_eq!(&ours[HEADER_LEN..], &theirs[..]);
        let back: wagon_msgs::msg::JointState = deserialize(&ours).unwrap();
        assert_eq!(back, m);
    }
}

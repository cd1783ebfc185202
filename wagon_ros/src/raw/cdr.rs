//! The encapsulation header in front of every serialized message, and CDR encoding of typed
//! messages (what the bags store).

use ros2_client::dds::rustdds::{self, no_key, RepresentationIdentifier};
use serde::{de::DeserializeOwned, Serialize};

use crate::Error;

/// Length of the encapsulation header in front of every serialized message.
pub const HEADER_LEN: usize = 4;
/// Header of CDR little endian (what every ROS 2 middleware on common hardware sends).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// Header of CDR big endian.
pub const CDR_BE_HEADER: [u8; 4] = [0x00, 0x00, 0x00, 0x00];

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

/// The name of a representation identifier (the first two header bytes), e.g. `CDR_LE`.
pub fn representation_name(id: [u8; 2]) -> &'static str {
    match id {
        [0x00, 0x00] => "CDR_BE",
        [0x00, 0x01] => "CDR_LE",
        [0x00, 0x02] => "PL_CDR_BE",
        [0x00, 0x03] => "PL_CDR_LE",
        [0x00, 0x04] => "XML",
        [0x00, 0x06] => "XCDR2_BE",
        [0x00, 0x07] => "XCDR2_LE",
        [0x00, 0x08] => "D_CDR2_BE",
        [0x00, 0x09] => "D_CDR2_LE",
        [0x00, 0x0a] => "PL_XCDR2_BE",
        [0x00, 0x0b] => "PL_XCDR2_LE",
        [0x00, 0x10] => "CDR2_BE",
        [0x00, 0x11] => "CDR2_LE",
        [0x00, 0x12] => "PL_CDR2_BE",
        [0x00, 0x13] => "PL_CDR2_LE",
        [0x00, 0x14] => "D_CDR_BE",
        [0x00, 0x15] => "D_CDR_LE",
        _ => "unknown",
    }
}

/// Byte order of a plain CDR message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CdrEndian {
    Little,
    Big,
}

/// Checks a serialized message's header: its byte order, or why it cannot be published (too
/// short, or a representation other than plain CDR).
pub fn cdr_endian(data: &[u8]) -> Result<CdrEndian, Error> {
    if data.len() < HEADER_LEN {
        return Err(Error::Dds(format!(
            "a serialized message is at least the 4-byte encapsulation header, got {} byte(s)",
            data.len()
        )));
    }
    match [data[0], data[1]] {
        [0x00, 0x01] => Ok(CdrEndian::Little),
        [0x00, 0x00] => Ok(CdrEndian::Big),
        id => Err(Error::Dds(format!(
            "representation identifier {:02x} {:02x} ({}) is not supported: only CDR_LE \
             (00 01) and CDR_BE (00 00)",
            id[0],
            id[1],
            representation_name(id)
        ))),
    }
}

/// Serializes a message as a ROS peer does: CDR little endian with its header (what
/// [`RawPublisher::publish`](super::RawPublisher::publish) takes and [`RawSubscription`](super::RawSubscription) gives).
pub fn serialize<M: Serialize>(message: &M) -> Result<Vec<u8>, Error> {
    use no_key::SerializerAdapter;
    let body = rustdds::CDRSerializerAdapter::<M>::to_bytes(message)
        .map_err(|e| Error::Dds(format!("CDR serialization: {e}")))?;
    let mut out = Vec::with_capacity(HEADER_LEN + body.len());
    out.extend_from_slice(&CDR_LE_HEADER);
    out.extend_from_slice(&body);
    Ok(out)
}

/// Deserializes a serialized message (header + CDR body, either byte order) with the CDR
/// deserializer ros2-client uses.
pub fn deserialize<M: DeserializeOwned>(data: &[u8]) -> Result<M, Error> {
    use no_key::DeserializerAdapter;
    let endian = cdr_endian(data)?;
    let id = match endian {
        CdrEndian::Little => RepresentationIdentifier::CDR_LE,
        CdrEndian::Big => RepresentationIdentifier::CDR_BE,
    };
    rustdds::CDRDeserializerAdapter::<M>::from_bytes(&data[HEADER_LEN..], id)
        .map_err(|e| Error::Dds(format!("CDR: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct StdString {
        data: String,
    }

    #[test]
    fn headers_and_cdr() {
        let bytes = serialize(&StdString {
            data: "hello 1".into(),
        })
        .unwrap();
        // header, u32 length 8 (with NUL), "hello 1\0"
        let mut want = vec![0, 1, 0, 0, 8, 0, 0, 0];
        want.extend_from_slice(b"hello 1\0");
        assert_eq!(bytes, want);
        assert_eq!(cdr_endian(&bytes).unwrap(), CdrEndian::Little);
        let back: StdString = deserialize(&bytes).unwrap();
        assert_eq!(back.data, "hello 1");
        let mut be = vec![0, 0, 0, 0, 0, 0, 0, 3];
        be.extend_from_slice(b"ab\0");
        assert_eq!(cdr_endian(&be).unwrap(), CdrEndian::Big);
        assert_eq!(deserialize::<StdString>(&be).unwrap().data, "ab");
        let e = cdr_endian(&[0, 7, 0, 0, 1]).unwrap_err().to_string();
        assert!(e.contains("00 07") && e.contains("XCDR2_LE"), "{e}");
        let e = cdr_endian(&[0, 3, 0, 0]).unwrap_err().to_string();
        assert!(e.contains("PL_CDR_LE"), "{e}");
        let e = cdr_endian(&[0, 1]).unwrap_err().to_string();
        assert!(e.contains("2 byte"), "{e}");
        assert_eq!(representation_name([0x12, 0x34]), "unknown");
        for id in ALL_REPRESENTATIONS {
            assert_ne!(representation_name(id.to_bytes()), "unknown");
        }
    }
}

//! CDR encoding of the messages as ROS 2 peers serialize them: the 4-byte encapsulation header,
//! then plain CDR (XCDR1) in the header's byte order.
//!
//! Built on `cdr-encoding`, the codec RustDDS's CDR adapters wrap, so that a message encoded
//! here is byte for byte what the nodes put on the wire, and the bag format, the analysis and
//! the simulated bag need no DDS.

use byteorder::{BigEndian, LittleEndian};
use serde::{de::DeserializeOwned, Serialize};

/// Length of the encapsulation header in front of every serialized message.
pub const HEADER_LEN: usize = 4;
/// Header of CDR little endian (what every ROS 2 middleware on common hardware sends).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// Header of CDR big endian.
pub const CDR_BE_HEADER: [u8; 4] = [0x00, 0x00, 0x00, 0x00];

/// Why a message could not be encoded or decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct CdrError(String);

/// The name of a representation identifier (the first two header bytes), e.g. `CDR_LE` (RTPS
/// 2.5 table 10.3, DDS-XTypes 1.3 table 60).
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

/// Checks a serialized message's header: its byte order, or why it is not plain CDR (too short,
/// or another representation).
pub fn cdr_endian(data: &[u8]) -> Result<CdrEndian, CdrError> {
    if data.len() < HEADER_LEN {
        return Err(CdrError(format!(
            "a serialized message is at least the 4-byte encapsulation header, got {} byte(s)",
            data.len()
        )));
    }
    match [data[0], data[1]] {
        [0x00, 0x01] => Ok(CdrEndian::Little),
        [0x00, 0x00] => Ok(CdrEndian::Big),
        id => Err(CdrError(format!(
            "representation identifier {:02x} {:02x} ({}) is not supported: only CDR_LE \
             (00 01) and CDR_BE (00 00)",
            id[0],
            id[1],
            representation_name(id)
        ))),
    }
}

/// Serializes a message as a ROS peer does: CDR little endian with its header.
pub fn serialize<M: Serialize>(message: &M) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::with_capacity(HEADER_LEN + 2 * std::mem::size_of_val(message));
    out.extend_from_slice(&CDR_LE_HEADER);
    cdr_encoding::to_writer::<M, LittleEndian, _>(&mut out, message)
        .map_err(|e| CdrError(format!("CDR serialization: {e}")))?;
    Ok(out)
}

/// Deserializes a serialized message (header + CDR body, either byte order).
pub fn deserialize<M: DeserializeOwned>(data: &[u8]) -> Result<M, CdrError> {
    let body = &data[HEADER_LEN.min(data.len())..];
    let decoded = match cdr_endian(data)? {
        CdrEndian::Little => cdr_encoding::from_bytes::<M, LittleEndian>(body),
        CdrEndian::Big => cdr_encoding::from_bytes::<M, BigEndian>(body),
    };
    decoded
        .map(|(message, _consumed)| message)
        .map_err(|e| CdrError(format!("CDR: {e}")))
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
        let e = deserialize::<StdString>(&[0, 1, 0, 0, 9])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("CDR: "), "{e}");
    }
}

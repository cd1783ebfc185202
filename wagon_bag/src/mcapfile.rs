//! Low-level reading of one MCAP file: a scan of its top-level records, and chunks read one at a
//! time (decompressed, CRC-checked, split into records).
//!
//! The scan reads only record headers (and the small definition, statistics and metadata records),
//! seeking over chunk data, so it costs a few reads per chunk. It does not need the summary or
//! the footer: it is the same for a complete file and for one whose writer was killed, where it
//! stops at the first record that is cut off and says where.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::ops::Range;
use std::path::{Path, PathBuf};

use mcap::records::op;

use crate::error::{io_err, BagError, Result};

pub(crate) const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// Record opcode and length.
const RECORD_HEAD: u64 = 9;
/// Chunks, schemas and so on larger than this are treated as damaged.
const MAX_RECORD: u64 = 1 << 32;

/// A schema record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct SchemaDef {
    pub name: String,
    pub encoding: String,
    pub data: Vec<u8>,
}

/// A channel record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ChannelDef {
    pub topic: String,
    pub schema_id: u16,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
}

/// A place messages come from: a chunk, or a message record outside chunks.
#[derive(Debug, Clone)]
pub(crate) struct Block {
    /// Offset of the record (its opcode).
    pub offset: u64,
    pub start_time: u64,
    pub end_time: u64,
    pub kind: BlockKind,
}

#[derive(Debug, Clone)]
pub(crate) enum BlockKind {
    Chunk {
        compression: String,
        uncompressed_size: u64,
        uncompressed_crc: u32,
        /// File range of the (compressed) record data.
        data: Range<u64>,
    },
    /// A message record outside chunks; `body` is the file range of the record body.
    Message { channel_id: u16, body: Range<u64> },
}

/// Why the scan stopped early or skipped something.
#[derive(Debug, Clone)]
pub(crate) struct Problem {
    pub offset: u64,
    pub kind: ProblemKind,
    pub detail: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ProblemKind {
    /// The file ends inside a record, or a chunk was never finished: nothing after it is read.
    Truncated,
    /// A record that cannot be parsed; the scan went on after it.
    BadRecord,
    /// A record that makes the rest of the file unreadable (invalid opcode or length).
    Unreadable,
    /// A chunk whose header is inconsistent (skipped).
    BadChunk,
}

/// The top-level structure of one MCAP file.
#[derive(Debug, Clone)]
pub(crate) struct Scan {
    pub path: PathBuf,
    pub file_len: u64,
    pub profile: String,
    pub library: String,
    /// Schemas and channels outside chunks (the data section or the summary's repetition).
    pub schemas: BTreeMap<u16, SchemaDef>,
    pub channels: BTreeMap<u16, ChannelDef>,
    pub blocks: Vec<Block>,
    pub statistics: Option<mcap::records::Statistics>,
    pub metadata: Vec<mcap::records::Metadata>,
    /// A footer and the closing magic were found.
    pub complete: bool,
    pub problems: Vec<Problem>,
}

impl Scan {
    /// The chunk compressions used in the file (`""` is none).
    pub fn chunk_compressions(&self) -> BTreeSet<String> {
        self.blocks
            .iter()
            .filter_map(|b| match &b.kind {
                BlockKind::Chunk { compression, .. } => Some(compression.clone()),
                BlockKind::Message { .. } => None,
            })
            .collect()
    }
}

struct Cursor {
    r: BufReader<File>,
    pos: u64,
}

impl Cursor {
    fn seek_to(&mut self, to: u64) -> std::io::Result<()> {
        let delta = to as i128 - self.pos as i128;
        if delta != 0 {
            if let Ok(d) = i64::try_from(delta) {
                self.r.seek_relative(d)?;
            } else {
                self.r.seek(SeekFrom::Start(to))?;
            }
        }
        self.pos = to;
        Ok(())
    }

    fn read_vec(&mut self, n: u64) -> std::io::Result<Vec<u8>> {
        let mut buf = vec![0u8; n as usize];
        self.r.read_exact(&mut buf)?;
        self.pos += n;
        Ok(buf)
    }
}

fn le_u64(b: &[u8]) -> u64 {
    u64::from_le_bytes(b[..8].try_into().expect("8 bytes"))
}

fn le_u32(b: &[u8]) -> u32 {
    u32::from_le_bytes(b[..4].try_into().expect("4 bytes"))
}

fn opcode_name(opcode: u8) -> String {
    let name = match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        _ => return format!("opcode {opcode:#04x}"),
    };
    format!("{name} record")
}

/// Scans the top-level records of `path`. Fails only when the file cannot be read or is not MCAP
/// at all; damage after the magic is reported in [`Scan::problems`].
pub(crate) fn scan(path: &Path) -> Result<Scan> {
    let file = File::open(path).map_err(io_err(path))?;
    let file_len = file.metadata().map_err(io_err(path))?.len();
    let mut c = Cursor {
        r: BufReader::with_capacity(64 * 1024, file),
        pos: 0,
    };
    let not_mcap = |detail: String| BagError::NotMcap {
        path: path.to_path_buf(),
        detail,
    };
    if file_len == 0 {
        return Err(not_mcap("the file is empty".into()));
    }
    let mut magic = [0u8; 8];
    let n = read_up_to(&mut c.r, &mut magic).map_err(io_err(path))?;
    c.pos = n as u64;
    if n < 8 && MAGIC.starts_with(&magic[..n]) {
        return Err(BagError::Truncated {
            path: path.to_path_buf(),
            detail: format!("the file ends after {n} bytes, inside the MCAP magic"),
        });
    }
    if n < 8 || &magic != MAGIC {
        return Err(not_mcap(format!(
            "it does not start with the MCAP magic bytes (starts with {:02x?})",
            &magic[..n]
        )));
    }
    let mut s = Scan {
        path: path.to_path_buf(),
        file_len,
        profile: String::new(),
        library: String::new(),
        schemas: BTreeMap::new(),
        channels: BTreeMap::new(),
        blocks: Vec::new(),
        statistics: None,
        metadata: Vec::new(),
        complete: false,
        problems: Vec::new(),
    };
    let mut first = true;
    loop {
        let offset = c.pos;
        let remaining = file_len - offset;
        if remaining == 0 {
            s.problems.push(Problem {
                offset,
                kind: ProblemKind::Truncated,
                detail: format!(
                    "the file ends at byte {offset} without a footer (no summary, no closing magic)"
                ),
            });
            break;
        }
        if remaining < RECORD_HEAD {
            s.problems.push(Problem {
                offset,
                kind: ProblemKind::Truncated,
                detail: format!(
                    "the file ends {remaining} bytes into a record header at offset {offset}"
                ),
            });
            break;
        }
        let head = c.read_vec(RECORD_HEAD).map_err(io_err(path))?;
        let opcode = head[0];
        let len = le_u64(&head[1..]);
        let body_start = offset + RECORD_HEAD;
        if opcode == op::CHUNK && len == u64::MAX {
            s.problems.push(Problem {
                offset,
                kind: ProblemKind::Truncated,
                detail: format!(
                    "the chunk at offset {offset} was never finished (its header is still the \
                     writer's placeholder; {} bytes of it are in the file)",
                    remaining
                ),
            });
            break;
        }
        if opcode == 0 || len > MAX_RECORD.max(file_len) {
            s.problems.push(Problem {
                offset,
                kind: ProblemKind::Unreadable,
                detail: format!(
                    "unreadable record at offset {offset} ({}, length {len}); the remaining {} \
                     bytes are not read",
                    opcode_name(opcode),
                    remaining
                ),
            });
            break;
        }
        if len > remaining - RECORD_HEAD {
            s.problems.push(Problem {
                offset,
                kind: ProblemKind::Truncated,
                detail: format!(
                    "the {} at offset {offset} needs {len} bytes but the file ends after {}",
                    opcode_name(opcode),
                    remaining - RECORD_HEAD
                ),
            });
            break;
        }
        let next = body_start + len;
        if first && opcode != op::HEADER {
            s.problems.push(Problem {
                offset,
                kind: ProblemKind::BadRecord,
                detail: format!(
                    "the first record is a {}, not a header",
                    opcode_name(opcode)
                ),
            });
        }
        first = false;
        let bad = |detail: String| Problem {
            offset,
            kind: ProblemKind::BadRecord,
            detail: format!("{} at offset {offset}: {detail}", opcode_name(opcode)),
        };
        match opcode {
            op::HEADER | op::SCHEMA | op::CHANNEL | op::STATISTICS | op::METADATA => {
                let body = c.read_vec(len).map_err(io_err(path))?;
                match mcap::parse_record(opcode, &body) {
                    Ok(mcap::records::Record::Header(h)) => {
                        s.profile = h.profile;
                        s.library = h.library;
                    }
                    Ok(mcap::records::Record::Schema { header, data }) => {
                        s.schemas.entry(header.id).or_insert(SchemaDef {
                            name: header.name,
                            encoding: header.encoding,
                            data: data.into_owned(),
                        });
                    }
                    Ok(mcap::records::Record::Channel(ch)) => {
                        s.channels.entry(ch.id).or_insert(ChannelDef {
                            topic: ch.topic,
                            schema_id: ch.schema_id,
                            message_encoding: ch.message_encoding,
                            metadata: ch.metadata,
                        });
                    }
                    Ok(mcap::records::Record::Statistics(st)) => s.statistics = Some(st),
                    Ok(mcap::records::Record::Metadata(m)) => s.metadata.push(m),
                    Ok(_) => {}
                    Err(e) => s.problems.push(bad(e.to_string())),
                }
            }
            op::MESSAGE => {
                if len < 22 {
                    s.problems.push(bad(format!("{len} bytes is too short")));
                } else {
                    let h = c.read_vec(22).map_err(io_err(path))?;
                    let channel_id = u16::from_le_bytes([h[0], h[1]]);
                    let log_time = le_u64(&h[6..]);
                    s.blocks.push(Block {
                        offset,
                        start_time: log_time,
                        end_time: log_time,
                        kind: BlockKind::Message {
                            channel_id,
                            body: body_start..next,
                        },
                    });
                }
            }
            op::CHUNK => match read_chunk_header(&mut c, len) {
                Ok(Ok(block)) => s.blocks.push(Block { offset, ..block }),
                Ok(Err(detail)) => s.problems.push(Problem {
                    offset,
                    kind: ProblemKind::BadChunk,
                    detail: format!("chunk at offset {offset}: {detail}"),
                }),
                Err(e) => return Err(io_err(path)(e)),
            },
            op::FOOTER => {
                // The closing magic must follow.
                if file_len - next >= 8 {
                    c.seek_to(next).map_err(io_err(path))?;
                    let m = c.read_vec(8).map_err(io_err(path))?;
                    if m.as_slice() == MAGIC {
                        s.complete = true;
                        if file_len > next + 8 {
                            log::warn!(
                                "{}: {} bytes after the closing magic are ignored",
                                path.display(),
                                file_len - next - 8
                            );
                        }
                    } else {
                        s.problems
                            .push(bad("no closing magic after the footer".into()));
                    }
                } else {
                    s.problems.push(Problem {
                        offset,
                        kind: ProblemKind::Truncated,
                        detail: "the file ends inside the closing magic".into(),
                    });
                }
                break;
            }
            _ => {}
        }
        c.seek_to(next).map_err(io_err(path))?;
    }
    Ok(s)
}

fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

/// Reads a chunk record's header (the cursor is at the body). The outer `Err` is an I/O error, the
/// inner one an inconsistent header.
fn read_chunk_header(
    c: &mut Cursor,
    len: u64,
) -> std::io::Result<std::result::Result<Block, String>> {
    let body_start = c.pos;
    // start, end, uncompressed size, crc, compression string length
    if len < 8 + 8 + 8 + 4 + 4 + 8 {
        return Ok(Err(format!("{len} bytes is too short for a chunk")));
    }
    let h = c.read_vec(32)?;
    let start_time = le_u64(&h[0..]);
    let end_time = le_u64(&h[8..]);
    let uncompressed_size = le_u64(&h[16..]);
    let uncompressed_crc = le_u32(&h[24..]);
    let clen = u64::from(le_u32(&h[28..]));
    if 32 + clen + 8 > len || clen > 255 {
        return Ok(Err(format!(
            "compression name length {clen} does not fit the record"
        )));
    }
    let name = c.read_vec(clen)?;
    let compression = match String::from_utf8(name) {
        Ok(n) => n,
        Err(_) => return Ok(Err("compression name is not UTF-8".into())),
    };
    let size = le_u64(&c.read_vec(8)?);
    let data_start = body_start + 32 + clen + 8;
    // Checked: a damaged size field can be anything (found by tests/fuzz_bag.rs).
    if data_start.checked_add(size) != Some(body_start + len) {
        return Ok(Err(format!(
            "its data size {size} does not match its record length {len}"
        )));
    }
    if uncompressed_size > MAX_RECORD {
        return Ok(Err(format!(
            "uncompressed size {uncompressed_size} is implausible"
        )));
    }
    Ok(Ok(Block {
        offset: 0,
        start_time,
        end_time,
        kind: BlockKind::Chunk {
            compression,
            uncompressed_size,
            uncompressed_crc,
            data: data_start..data_start + size,
        },
    }))
}

/// A message inside a decompressed chunk.
#[derive(Debug, Clone)]
pub(crate) struct ChunkMessage {
    pub channel_id: u16,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    /// Range of the message data in [`ChunkContent::buf`].
    pub data: Range<usize>,
}

/// The records of one chunk.
#[derive(Debug, Default)]
pub(crate) struct ChunkContent {
    pub buf: Vec<u8>,
    pub schemas: Vec<(u16, SchemaDef)>,
    pub channels: Vec<(u16, ChannelDef)>,
    pub messages: Vec<ChunkMessage>,
}

/// Reads a block from `file`: a chunk is decompressed, checked against its CRC (when it has one)
/// and split into records; a message outside chunks is read as it is. The error says what is
/// wrong with the chunk (the caller adds the file and offset).
pub(crate) fn load_block(
    file: &mut File,
    block: &Block,
) -> std::io::Result<std::result::Result<ChunkContent, String>> {
    match &block.kind {
        BlockKind::Message { channel_id, body } => {
            file.seek(SeekFrom::Start(body.start))?;
            let mut buf = vec![0u8; (body.end - body.start) as usize];
            file.read_exact(&mut buf)?;
            let sequence = le_u32(&buf[2..]);
            let log_time = le_u64(&buf[6..]);
            let publish_time = le_u64(&buf[14..]);
            let len = buf.len();
            Ok(Ok(ChunkContent {
                buf,
                messages: vec![ChunkMessage {
                    channel_id: *channel_id,
                    sequence,
                    log_time,
                    publish_time,
                    data: 22..len,
                }],
                ..ChunkContent::default()
            }))
        }
        BlockKind::Chunk {
            compression,
            uncompressed_size,
            uncompressed_crc,
            data,
        } => {
            file.seek(SeekFrom::Start(data.start))?;
            let mut compressed = vec![0u8; (data.end - data.start) as usize];
            file.read_exact(&mut compressed)?;
            Ok(decode_chunk(
                compression,
                &compressed,
                *uncompressed_size,
                *uncompressed_crc,
            ))
        }
    }
}

fn decode_chunk(
    compression: &str,
    compressed: &[u8],
    uncompressed_size: u64,
    crc: u32,
) -> std::result::Result<ChunkContent, String> {
    let size = uncompressed_size as usize;
    // The header's size is only believed once the data decompresses to it: reserve at most
    // 64 MiB up front, so a damaged size field cannot ask for gigabytes.
    let reserve = size.min(64 << 20);
    let buf = match compression {
        "" => compressed.to_vec(),
        "zstd" => {
            let mut out = Vec::with_capacity(reserve);
            let mut dec =
                zstd::stream::read::Decoder::new(compressed).map_err(|e| format!("zstd: {e}"))?;
            (&mut dec)
                .take(uncompressed_size + 1)
                .read_to_end(&mut out)
                .map_err(|e| format!("zstd data does not decompress: {e}"))?;
            out
        }
        "lz4" => {
            let mut out = Vec::with_capacity(reserve);
            let mut dec = lz4::Decoder::new(compressed).map_err(|e| format!("lz4: {e}"))?;
            (&mut dec)
                .take(uncompressed_size + 1)
                .read_to_end(&mut out)
                .map_err(|e| format!("lz4 data does not decompress: {e}"))?;
            out
        }
        other => return Err(format!("unsupported chunk compression `{other}`")),
    };
    if buf.len() != size {
        return Err(format!(
            "it decompresses to {} bytes, its header says {size}",
            buf.len()
        ));
    }
    if crc != 0 {
        let got = crc32fast::hash(&buf);
        if got != crc {
            return Err(format!(
                "CRC mismatch: the header says {crc:08x}, the data gives {got:08x}"
            ));
        }
    }
    split_chunk(buf)
}

fn split_chunk(buf: Vec<u8>) -> std::result::Result<ChunkContent, String> {
    let mut content = ChunkContent::default();
    let mut pos = 0usize;
    while pos < buf.len() {
        if buf.len() - pos < RECORD_HEAD as usize {
            return Err(format!(
                "a record header is cut off at byte {pos} of the chunk"
            ));
        }
        let opcode = buf[pos];
        let len = le_u64(&buf[pos + 1..]);
        let start = pos + RECORD_HEAD as usize;
        if len > (buf.len() - start) as u64 {
            return Err(format!(
                "the {} at byte {pos} of the chunk runs past its end",
                opcode_name(opcode)
            ));
        }
        let end = start + len as usize;
        let body = &buf[start..end];
        match opcode {
            op::MESSAGE => {
                if body.len() < 22 {
                    return Err(format!(
                        "message record at byte {pos} of the chunk is too short"
                    ));
                }
                content.messages.push(ChunkMessage {
                    channel_id: u16::from_le_bytes([body[0], body[1]]),
                    sequence: le_u32(&body[2..]),
                    log_time: le_u64(&body[6..]),
                    publish_time: le_u64(&body[14..]),
                    data: start + 22..end,
                });
            }
            op::SCHEMA | op::CHANNEL => match mcap::parse_record(opcode, body) {
                Ok(mcap::records::Record::Schema { header, data }) => content.schemas.push((
                    header.id,
                    SchemaDef {
                        name: header.name,
                        encoding: header.encoding,
                        data: data.into_owned(),
                    },
                )),
                Ok(mcap::records::Record::Channel(ch)) => content.channels.push((
                    ch.id,
                    ChannelDef {
                        topic: ch.topic,
                        schema_id: ch.schema_id,
                        message_encoding: ch.message_encoding,
                        metadata: ch.metadata,
                    },
                )),
                Ok(_) => {}
                Err(e) => {
                    return Err(format!(
                        "the {} at byte {pos} of the chunk: {e}",
                        opcode_name(opcode)
                    ))
                }
            },
            op::CHUNK => return Err("a chunk inside a chunk".into()),
            _ => {}
        }
        pos = end;
    }
    content.buf = buf;
    Ok(content)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunk_split_rejects_cut_records() {
        // A message record claiming more bytes than the chunk holds.
        let mut buf = vec![op::MESSAGE];
        buf.extend_from_slice(&100u64.to_le_bytes());
        buf.extend_from_slice(&[0u8; 30]);
        let e = split_chunk(buf).unwrap_err();
        assert!(e.contains("runs past its end"), "{e}");
        let e = decode_chunk("brotli", &[], 0, 0).unwrap_err();
        assert!(e.contains("brotli"), "{e}");
        let e = decode_chunk("", &[1, 2, 3], 3, 0x1234_5678).unwrap_err();
        assert!(e.contains("CRC mismatch"), "{e}");
        let e = decode_chunk("zstd", &[1, 2, 3], 3, 0).unwrap_err();
        assert!(e.contains("zstd"), "{e}");
    }
}

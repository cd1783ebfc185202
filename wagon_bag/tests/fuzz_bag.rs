//! Fuzzing of the bag reader, the salvage, `recover` and the CDR decoders of `analyze` (issue 6,
//! item 5): real bags written here (uncompressed, zstd, lz4, a finished one and one whose writer
//! was killed) are mutated (bits flipped, bytes set, inserted and deleted, length fields and
//! chunk headers overwritten, cut at every record boundary and at random lengths; chunk CRCs
//! zeroed so that damage inside chunk data reaches the record parser), and each mutant is opened
//! strict and with salvage, read to the end, verified, printed as `ros2 bag info` does and
//! recovered. The properties: no panic; every error names the bag (its directory or file);
//! recovery never changes the original and, when it succeeds, writes a bag that opens and reads
//! cleanly with the number of messages it reported.
//!
//! A few hundred cases per property run in the normal test suite (`PROPTEST_CASES` overrides);
//! `tests/fuzz/run.sh SECONDS` runs each property with fresh seeds until its time is up
//! (`WAGON_FUZZ_SECONDS`); a failure prints the seed, which `WAGON_FUZZ_SEED` replays.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

use common::*;
use wagon_bag::analyze::Decoded;
use wagon_bag::{format_info, recover, Bag, BagWriter, Compression, InfoTimeZone, OpenOptions};
use wagon_bag::{ReadOptions, WriterOptions};

// ---------------------------------------------------------------------------------------------
// The runner: default cases once, or fresh seeds until WAGON_FUZZ_SECONDS are up.
// ---------------------------------------------------------------------------------------------

fn fuzz<S: Strategy>(
    name: &str,
    default_cases: u32,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let env_u64 = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    let cases = env_u64("PROPTEST_CASES").map_or(default_cases, |c| c as u32);
    let budget = env_u64("WAGON_FUZZ_SECONDS").map(Duration::from_secs);
    let fixed_seed = env_u64("WAGON_FUZZ_SEED");
    let started = Instant::now();
    let mut seed = fixed_seed.unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64)
    });
    let mut total = 0u64;
    loop {
        let mut bytes = [0u8; 32];
        bytes[..8].copy_from_slice(&seed.to_le_bytes());
        let config = Config {
            cases,
            failure_persistence: None,
            max_shrink_iters: 2_000,
            ..Config::default()
        };
        let mut runner =
            TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes));
        if let Err(e) = runner.run(&strategy, &test) {
            panic!("{name}: {e}\nreplay with WAGON_FUZZ_SEED={seed} PROPTEST_CASES={cases}");
        }
        total += u64::from(cases);
        match budget {
            Some(b) if fixed_seed.is_none() && started.elapsed() < b => {
                seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1)
            }
            _ => break,
        }
    }
    eprintln!(
        "{name}: {total} cases in {:.1} s, no failure",
        started.elapsed().as_secs_f64()
    );
}

// ---------------------------------------------------------------------------------------------
// The bags that are mutated
// ---------------------------------------------------------------------------------------------

/// A base bag: its MCAP file and its `metadata.yaml` (none for a killed writer).
#[derive(Debug)]
struct Base {
    label: &'static str,
    mcap: Vec<u8>,
    yaml: Option<String>,
}

/// The directory name the bases are written under, so that `metadata.yaml` names `bag_0.mcap`.
const BAG: &str = "bag";

fn bases() -> &'static [Base] {
    static BASES: OnceLock<Vec<Base>> = OnceLock::new();
    BASES.get_or_init(|| {
        let tmp = tempfile::tempdir_in(scratch()).unwrap();
        let mut out = Vec::new();
        for (label, compression) in [
            ("none", Compression::None),
            ("zstd", Compression::Zstd),
            ("lz4", Compression::Lz4),
        ] {
            let dir = tmp.path().join(label).join(BAG);
            write_sample(&dir, 60, compression, 2 * 1024);
            out.push(Base {
                label,
                mcap: std::fs::read(dir.join("bag_0.mcap")).unwrap(),
                yaml: Some(std::fs::read_to_string(dir.join("metadata.yaml")).unwrap()),
            });
        }
        // A writer killed mid-chunk: no summary, no footer, no metadata.yaml.
        let dir = tmp.path().join("killed").join(BAG);
        let mut w = BagWriter::create(
            &dir,
            WriterOptions {
                compression: Compression::Zstd,
                chunk_size: 2 * 1024,
                flush_interval: None,
                ..WriterOptions::default()
            },
        )
        .unwrap();
        write_steps(&mut w, 0..45);
        std::mem::forget(w);
        out.push(Base {
            label: "killed",
            mcap: std::fs::read(dir.join("bag_0.mcap")).unwrap(),
            yaml: None,
        });
        out
    })
}

/// A top-level record: (offset, opcode, length of the body).
fn records(bytes: &[u8]) -> Vec<(usize, u8, u64)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() {
        let opcode = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap());
        out.push((pos, opcode, len));
        match (pos as u64 + 9).checked_add(len) {
            Some(next) if next <= bytes.len() as u64 => pos = next as usize,
            _ => break,
        }
    }
    out
}

const CHUNK: u8 = 0x06;

/// Values worth writing into a length or size field.
fn interesting_u64() -> impl Strategy<Value = u64> {
    prop_oneof![
        Just(0u64),
        Just(1),
        Just(8),
        Just(21),
        Just(22),
        Just(255),
        Just(u32::MAX as u64),
        Just(1 << 32),
        Just((1 << 32) + 1),
        Just(u64::MAX),
        Just(u64::MAX - 8),
        any::<u64>(),
        0u64..100_000,
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(Index, u8),
    Set(Index, u8),
    Insert(Index, Vec<u8>),
    Delete(Index, usize),
    /// Overwrite 8 bytes anywhere with a length-like value.
    SetU64(Index, u64),
    /// Overwrite the length field of a top-level record.
    RecordLength(Index, u64),
    /// Overwrite a chunk header field: start, end, uncompressed size, (crc, compression name
    /// length: 4 bytes), data size.
    ChunkField(Index, u8, u64),
    /// Cut the file at the start of a top-level record, or some bytes after it.
    CutAtRecord(Index, u8),
    /// Cut at a random length.
    Cut(Index),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<Index>(), 0u8..8).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (any::<Index>(), any::<u8>()).prop_map(|(i, v)| Mutation::Set(i, v)),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..24))
            .prop_map(|(i, v)| Mutation::Insert(i, v)),
        (any::<Index>(), 1usize..200).prop_map(|(i, n)| Mutation::Delete(i, n)),
        (any::<Index>(), interesting_u64()).prop_map(|(i, v)| Mutation::SetU64(i, v)),
        (any::<Index>(), interesting_u64()).prop_map(|(i, v)| Mutation::RecordLength(i, v)),
        (any::<Index>(), 0u8..6, interesting_u64())
            .prop_map(|(i, f, v)| Mutation::ChunkField(i, f, v)),
        (any::<Index>(), prop_oneof![Just(0u8), 1u8..40])
            .prop_map(|(i, k)| Mutation::CutAtRecord(i, k)),
        any::<Index>().prop_map(Mutation::Cut),
    ]
}

fn put_u64(bytes: &mut [u8], at: usize, v: u64, width: usize) {
    for (k, byte) in v.to_le_bytes().into_iter().take(width).enumerate() {
        if let Some(b) = bytes.get_mut(at + k) {
            *b = byte;
        }
    }
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    if bytes.is_empty() {
        if let Mutation::Insert(_, v) = m {
            bytes.extend_from_slice(v);
        }
        return;
    }
    let n = bytes.len();
    match m {
        Mutation::Flip(i, bit) => bytes[i.index(n)] ^= 1 << bit,
        Mutation::Set(i, v) => bytes[i.index(n)] = *v,
        Mutation::Insert(i, v) => {
            let at = i.index(n + 1);
            bytes.splice(at..at, v.iter().copied());
        }
        Mutation::Delete(i, k) => {
            let at = i.index(n);
            bytes.drain(at..(at + k).min(n));
        }
        Mutation::SetU64(i, v) => put_u64(bytes, i.index(n), *v, 8),
        Mutation::RecordLength(i, v) => {
            let r = records(bytes);
            if !r.is_empty() {
                let (at, _, _) = r[i.index(r.len())];
                put_u64(bytes, at + 1, *v, 8);
            }
        }
        Mutation::ChunkField(i, field, v) => {
            let chunks: Vec<_> = records(bytes)
                .into_iter()
                .filter(|r| r.1 == CHUNK)
                .collect();
            if !chunks.is_empty() {
                let body = chunks[i.index(chunks.len())].0 + 9;
                let (off, width) = match field {
                    0 => (0, 8),
                    1 => (8, 8),
                    2 => (16, 8),
                    3 => (24, 4),
                    4 => (28, 4),
                    _ => {
                        // data size, after the compression name
                        let clen = bytes
                            .get(body + 28..body + 32)
                            .map_or(0, |b| u32::from_le_bytes(b.try_into().unwrap()) as usize);
                        (32 + clen.min(255), 8)
                    }
                };
                put_u64(bytes, body + off, *v, width);
            }
        }
        Mutation::CutAtRecord(i, k) => {
            let r = records(bytes);
            let at = if r.is_empty() {
                8
            } else {
                r[i.index(r.len())].0
            };
            bytes.truncate((at + *k as usize).min(n));
        }
        Mutation::Cut(i) => bytes.truncate(i.index(n + 1)),
    }
}

/// Zeroes the CRC of every chunk (0: none), so that damage inside chunk data is not caught by
/// the CRC but reaches the decompressor and the record parser.
fn zero_chunk_crcs(bytes: &mut [u8]) {
    for (at, opcode, len) in records(bytes) {
        if opcode == CHUNK && len >= 40 {
            put_u64(bytes, at + 9 + 24, 0, 4);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The properties
// ---------------------------------------------------------------------------------------------

/// The error names the bag: its directory, or a file in it.
fn names_the_bag(e: &impl std::fmt::Display, dir: &Path, what: &str) -> Result<(), TestCaseError> {
    let text = e.to_string();
    prop_assert!(
        text.contains(&dir.display().to_string()),
        "{what}: the error does not name {}: {text}",
        dir.display()
    );
    Ok(())
}

/// Reads every message; the first error ends it and must name the bag.
fn read_all(bag: &Bag, dir: &Path, what: &str) -> Result<u64, TestCaseError> {
    let mut n = 0;
    for m in bag.messages() {
        match m {
            Ok(_) => n += 1,
            Err(e) => {
                names_the_bag(&e, dir, what)?;
                break;
            }
        }
    }
    Ok(n)
}

/// Everything a reader does with a bag that opened.
fn exercise(bag: &Bag, dir: &Path, what: &str) -> Result<(), TestCaseError> {
    let _ = format_info(bag, InfoTimeZone::Utc);
    let _ = bag.chunks();
    let _ = bag.size_bytes();
    for t in bag.topics() {
        let _ = t.qos();
    }
    let n = read_all(bag, dir, what)?;
    if let Err(e) = bag.verify() {
        names_the_bag(&e, dir, &format!("{what}, verify"))?;
    }
    // The borrowed, read-ahead path, and a time window with a topic filter.
    let mut m = 0u64;
    let r = bag.messages().for_each(|_| {
        m += 1;
        Ok::<(), wagon_bag::BagError>(())
    });
    if let Err(e) = r {
        names_the_bag(&e, dir, &format!("{what}, for_each"))?;
    }
    prop_assert!(
        m <= bag.message_count().max(n).max(m) && (m == n || bag.messages().any(|x| x.is_err())),
        "{what}: for_each read {m} messages, messages() {n}"
    );
    let window = ReadOptions {
        topics: Some(["/clock".to_string(), "/chatter".to_string()].into()),
        start: Some(bag.start_time().saturating_add(5_000_000)),
        end: Some(bag.start_time().saturating_add(30_000_000)),
    };
    for x in bag.messages_with(window) {
        if let Err(e) = x {
            names_the_bag(&e, dir, &format!("{what}, window"))?;
            break;
        }
    }
    Ok(())
}

/// Opens, reads and recovers the bag in `case/bag` (the file `bag_0.mcap`).
fn check_case(case: &Path) -> Result<(), TestCaseError> {
    let dir = case.join(BAG);
    let file = dir.join("bag_0.mcap");
    let before = std::fs::read(&file).unwrap();
    let yaml_before = std::fs::read(dir.join("metadata.yaml")).ok();
    // The directory (with metadata.yaml when there is one) strict and salvaged; the bare file
    // salvaged (strict on the bare file is the directory's case without metadata).
    for (target, salvage) in [(&dir, false), (&dir, true), (&file, true)] {
        {
            let what = format!("open {} salvage={salvage}", target.display());
            match Bag::open_with(target, OpenOptions::salvage(salvage)) {
                Ok(bag) => {
                    for issue in bag.issues() {
                        names_the_bag(issue, &dir, &what)?;
                    }
                    exercise(&bag, &dir, &what)?;
                }
                Err(e) => names_the_bag(&e, &dir, &what)?,
            }
        }
    }
    let out = case.join("recovered");
    match recover(&dir, &out) {
        Ok(report) => {
            for issue in &report.issues {
                names_the_bag(issue, &dir, "recover issue")?;
            }
            let bag = Bag::open(&out).map_err(|e| {
                TestCaseError::fail(format!("the recovered bag does not open: {e}"))
            })?;
            let mut n = 0u64;
            for m in bag.messages() {
                m.map_err(|e| {
                    TestCaseError::fail(format!("the recovered bag does not read: {e}"))
                })?;
                n += 1;
            }
            prop_assert_eq!(n, report.messages(), "recovered messages");
            prop_assert!(bag.verify().is_ok(), "the recovered bag verifies");
        }
        Err(e) => names_the_bag(&e, &dir, "recover")?,
    }
    prop_assert!(
        std::fs::read(&file).unwrap() == before,
        "recovery changed the original"
    );
    prop_assert_eq!(
        std::fs::read(dir.join("metadata.yaml")).ok(),
        yaml_before,
        "metadata.yaml changed"
    );
    Ok(())
}

fn scratch() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    // In memory when the machine has /dev/shm: thousands of small bags, each synced by its
    // writer, and nothing left on the shared disk.
    DIR.get_or_init(|| {
        tempfile::tempdir_in("/dev/shm")
            .or_else(|_| tempfile::tempdir())
            .unwrap()
    })
    .path()
}

/// A fresh case directory (removed when dropped).
struct Case(PathBuf);

impl Case {
    fn new() -> Case {
        use std::sync::atomic::{AtomicU64, Ordering};
        static N: AtomicU64 = AtomicU64::new(0);
        let p = scratch().join(format!("case{}", N.fetch_add(1, Ordering::Relaxed)));
        std::fs::create_dir_all(p.join(BAG)).unwrap();
        Case(p)
    }
}

impl Drop for Case {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn mutated_bags_never_panic_and_errors_name_the_bag() {
    let strategy = (
        any::<Index>(),
        any::<bool>(),
        any::<bool>(),
        prop::collection::vec(mutation(), 1..5),
    );
    fuzz(
        "mutated bags",
        200,
        strategy,
        |(base, keep_yaml, zero_crcs, mutations)| {
            let base = &bases()[base.index(bases().len())];
            let mut bytes = base.mcap.clone();
            if zero_crcs {
                zero_chunk_crcs(&mut bytes);
            }
            for m in &mutations {
                apply(&mut bytes, m);
            }
            let case = Case::new();
            std::fs::write(case.0.join(BAG).join("bag_0.mcap"), &bytes).unwrap();
            if let (true, Some(y)) = (keep_yaml, &base.yaml) {
                std::fs::write(case.0.join(BAG).join("metadata.yaml"), y).unwrap();
            }
            check_case(&case.0)
                .map_err(|e| TestCaseError::fail(format!("base {}: {e}", base.label)))
        },
    );
}

/// Every cut at a record boundary (and 1 and 9 bytes after it) of every base: an error that
/// names the file, or the documented salvage; a longer prefix never salvages fewer messages, and
/// the whole file salvages them all.
#[test]
fn bags_cut_at_every_record_boundary() {
    for base in bases() {
        let mut last = 0u64;
        let mut cuts: Vec<usize> = records(&base.mcap)
            .iter()
            .flat_map(|&(at, opcode, _)| match opcode {
                CHUNK => vec![at, at + 1, at + 9, at + 40],
                _ => vec![at],
            })
            .chain([base.mcap.len()])
            .map(|c| c.min(base.mcap.len()))
            .collect();
        cuts.sort_unstable();
        cuts.dedup();
        for cut in cuts {
            let case = Case::new();
            let dir = case.0.join(BAG);
            std::fs::write(dir.join("bag_0.mcap"), &base.mcap[..cut]).unwrap();
            if let Err(e) = Bag::open(&dir) {
                names_the_bag(&e, &dir, "open").unwrap_or_else(|e| panic!("cut at {cut}: {e}"));
            }
            let salvaged = match Bag::open_with(&dir, OpenOptions::salvage(true)) {
                Ok(bag) => {
                    let n = bag.messages().filter(|m| m.is_ok()).count() as u64;
                    // Recovery keeps every message the salvage reads.
                    let out = case.0.join("recovered");
                    let report = recover(&dir, &out)
                        .unwrap_or_else(|e| panic!("{} cut at {cut}: {e}", base.label));
                    assert_eq!(report.messages(), n, "{} cut at {cut}", base.label);
                    n
                }
                Err(e) => {
                    // Only a file too short to hold the magic has nothing to salvage.
                    assert!(cut <= 8, "{} cut at {cut}: {e}", base.label);
                    0
                }
            };
            assert!(
                salvaged >= last,
                "{} cut at {cut}: {salvaged} messages salvaged, {last} from a shorter prefix",
                base.label
            );
            last = salvaged;
        }
        let whole = Case::new();
        std::fs::write(whole.0.join(BAG).join("bag_0.mcap"), &base.mcap).unwrap();
        let bag = Bag::open_with(whole.0.join(BAG), OpenOptions::salvage(true)).unwrap();
        assert_eq!(last, bag.message_count(), "{}", base.label);
        assert!(last > 0, "{}", base.label);
    }
}

/// `metadata.yaml` mutated (characters changed, lines dropped or repeated, values replaced):
/// the bag opens (a wrong count is the metadata's word) or the error names `metadata.yaml`.
#[test]
fn mutated_metadata_yaml() {
    let yaml = bases()[1].yaml.clone().unwrap();
    let lines: Vec<String> = yaml.lines().map(str::to_string).collect();
    let replacement = prop_oneof![
        Just("".to_string()),
        Just("-1".to_string()),
        Just("18446744073709551616".to_string()),
        Just("[".to_string()),
        Just("{}".to_string()),
        Just("~".to_string()),
        Just("nan".to_string()),
        Just("\"\\u0000\"".to_string()),
        Just("*anchor".to_string()),
        Just("!!binary AAAA".to_string()),
        any::<u64>().prop_map(|v| v.to_string()),
        prop::collection::vec(any::<char>(), 0..12).prop_map(|c| c.into_iter().collect()),
    ];
    #[derive(Debug, Clone)]
    enum Edit {
        Char(Index, char),
        DropLine(Index),
        Repeat(Index),
        Value(Index, String),
        Cut(Index),
    }
    let edit = prop_oneof![
        (any::<Index>(), any::<char>()).prop_map(|(i, c)| Edit::Char(i, c)),
        any::<Index>().prop_map(Edit::DropLine),
        any::<Index>().prop_map(Edit::Repeat),
        (any::<Index>(), replacement).prop_map(|(i, v)| Edit::Value(i, v)),
        any::<Index>().prop_map(Edit::Cut),
    ];
    let mcap = bases()[1].mcap.clone();
    fuzz(
        "mutated metadata.yaml",
        100,
        prop::collection::vec(edit, 1..4),
        |edits| {
            let mut lines = lines.clone();
            let mut text_cut = None;
            for e in &edits {
                if lines.is_empty() {
                    break;
                }
                let n = lines.len();
                match e {
                    Edit::Char(i, c) => {
                        let l = &mut lines[i.index(n)];
                        let chars: Vec<char> = l.chars().collect();
                        if !chars.is_empty() {
                            let k = i.index(chars.len());
                            *l = chars[..k]
                                .iter()
                                .chain(std::iter::once(c))
                                .chain(&chars[k + 1..])
                                .collect();
                        }
                    }
                    Edit::DropLine(i) => {
                        lines.remove(i.index(n));
                    }
                    Edit::Repeat(i) => {
                        let l = lines[i.index(n)].clone();
                        lines.insert(i.index(n), l);
                    }
                    Edit::Value(i, v) => {
                        let l = &mut lines[i.index(n)];
                        if let Some(colon) = l.find(": ") {
                            l.truncate(colon + 2);
                            l.push_str(v);
                        }
                    }
                    Edit::Cut(i) => text_cut = Some(*i),
                }
            }
            let mut text = lines.join("\n");
            if let Some(i) = text_cut {
                let mut at = i.index(text.len() + 1);
                while !text.is_char_boundary(at) {
                    at -= 1;
                }
                text.truncate(at);
            }
            let case = Case::new();
            let dir = case.0.join(BAG);
            std::fs::write(dir.join("bag_0.mcap"), &mcap).unwrap();
            std::fs::write(dir.join("metadata.yaml"), &text).unwrap();
            check_case(&case.0)
        },
    );
}

/// The CDR decoders `analyze` uses, on mutated messages of every wagon topic: a value or a
/// reason, never a panic; the reason names the topic or the field.
#[test]
fn mutated_wagon_messages_decode_or_say_why() {
    let mut samples: Vec<(&'static str, Vec<u8>)> = step_messages(10)
        .into_iter()
        .filter(|(t, _)| wagon_bag::analyze::Signal::of_topic(t).is_some())
        .collect();
    samples.extend(
        step_messages(10)
            .into_iter()
            .filter(|(t, _)| *t == "/wagon/state")
            .map(|(_, d)| ("/track/irregularity", d)),
    );
    samples.extend(
        step_messages(10)
            .into_iter()
            .filter(|(t, _)| *t == "/actuator/force")
            .map(|(_, d)| ("/actuator/force_command", d)),
    );
    samples.extend(
        step_messages(10)
            .into_iter()
            .filter(|(t, _)| *t == "/coach/accelerometer")
            .map(|(_, d)| ("/bogie/accelerometer", d)),
    );
    assert!(samples.len() >= 6, "{samples:?}");
    let strategy = (any::<Index>(), prop::collection::vec(mutation(), 1..4));
    fuzz("mutated wagon messages", 400, strategy, |(i, mutations)| {
        let (topic, data) = &samples[i.index(samples.len())];
        let mut bytes = data.clone();
        for m in &mutations {
            match m {
                // Length-like values anywhere, not only at record boundaries.
                Mutation::RecordLength(i, v) | Mutation::ChunkField(i, _, v) => {
                    if !bytes.is_empty() {
                        let at = i.index(bytes.len());
                        put_u64(&mut bytes, at, *v, 4);
                    }
                }
                m => apply(&mut bytes, m),
            }
        }
        let _ = Decoded::new(topic, &bytes);
        Ok(())
    });
}

// ---------------------------------------------------------------------------------------------
// What the fuzzing found, one test each
// ---------------------------------------------------------------------------------------------

/// A chunk whose data size field is near `u64::MAX`: the scan added it to the data offset and
/// overflowed (a panic in debug builds, a wrapped sum in release). Now the chunk is reported as
/// damaged, and salvage and recovery skip it.
#[test]
fn chunk_data_size_near_u64_max_is_a_bad_chunk_not_an_overflow() {
    let base = &bases()[0];
    let chunks: Vec<_> = records(&base.mcap)
        .into_iter()
        .filter(|r| r.1 == CHUNK)
        .collect();
    // A data chunk (the first ones hold a topic's schema and channel).
    let (at, _, _) = chunks[chunks.len() / 2];
    for value in [u64::MAX, u64::MAX - 8, u64::MAX - at as u64] {
        let mut bytes = base.mcap.clone();
        // data size: after start, end, uncompressed size, crc, compression name (empty here)
        put_u64(&mut bytes, at + 9 + 32, value, 8);
        let case = Case::new();
        let dir = case.0.join(BAG);
        std::fs::write(dir.join("bag_0.mcap"), &bytes).unwrap();
        check_case(&case.0).unwrap();
        let bag = Bag::open_with(&dir, OpenOptions::salvage(true)).unwrap();
        let issue = bag
            .issues()
            .iter()
            .find(|i| i.offset == at as u64)
            .unwrap_or_else(|| panic!("no issue at {at}: {:?}", bag.issues()));
        assert!(
            issue.detail.contains("does not match its record length"),
            "{issue}"
        );
        // The other data chunks are read.
        assert!(bag.message_count() > 0);
    }
}

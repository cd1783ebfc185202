//! Fuzzing of the bag reader, the salvage and `recover` (issue 6, item 5; the CDR decoders of
//! `analyze` are fuzzed in `wagon_bag/analysis/tests/fuzz_decode.rs`, with the same mutations,
//! `tests/mutate/mod.rs`): real bags written here (uncompressed, zstd, lz4, a finished one and one whose writer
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
mod mutate;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::TestCaseError;

use common::*;
use mutate::*;
use wagon_bag::{format_info, recover, Bag, BagWriter, Compression, InfoTimeZone, OpenOptions};
use wagon_bag::{ReadOptions, WriterOptions};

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

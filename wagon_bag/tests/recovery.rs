//! Recovery of killed recordings: exactly the messages of the complete chunks come back, into a
//! new complete bag; damaged chunks are skipped with their offsets; the original is never written.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::*;
use wagon_bag::{recover, Bag, BagError, BagWriter, Compression, IssueKind, WriterOptions};

fn writer(dir: &Path, compression: Compression) -> BagWriter {
    BagWriter::create(
        dir,
        WriterOptions {
            compression,
            chunk_size: 8 * 1024,
            flush_interval: None,
            ..WriterOptions::default()
        },
    )
    .unwrap()
}

fn assert_same(bag: &Bag, want: &[(String, u64, u64, Vec<u8>)]) {
    let got: Vec<_> = bag.messages().map(|m| m.unwrap()).collect();
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert_eq!(
            (&*g.topic, g.log_time, g.publish_time, &g.data),
            (w.0.as_str(), w.1, w.2, &w.3)
        );
    }
}

/// `mem::forget` of the writer leaves the file exactly as a SIGKILL would: what the writer had
/// handed to the OS is there, what it still buffered is not.
fn killed_mid_chunk(compression: Compression) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("killed");
    let mut w = writer(&dir, compression);
    let written = write_steps(&mut w, 0..300);
    let safe = w.flushed_message_count() as usize;
    assert!(safe > 0 && safe < written.messages.len());
    std::mem::forget(w);
    assert!(!dir.join("metadata.yaml").exists());
    let e = Bag::open(&dir).unwrap_err();
    assert!(matches!(e, BagError::Truncated { .. }), "{e}");

    let before = std::fs::read(dir.join("killed_0.mcap")).unwrap();
    let out = tmp.path().join("recovered");
    let report = recover(&dir, &out).unwrap();
    assert_eq!(report.messages(), safe as u64);
    assert_eq!(report.issues.len(), 1, "{:?}", report.issues);
    assert_eq!(report.issues[0].kind, IssueKind::Truncated);
    assert!(report.skipped_chunks().is_empty());
    // The original is untouched.
    assert_eq!(std::fs::read(dir.join("killed_0.mcap")).unwrap(), before);

    let bag = Bag::open(&out).unwrap();
    assert_same(&bag, &written.messages[..safe]);
    bag.verify().unwrap();
    assert_eq!(
        bag.chunk_compressions(),
        [compression.mcap_name().to_string()]
    );
    let m = bag.metadata().unwrap();
    assert_eq!(m.message_count, safe as u64);
    assert_eq!(m.starting_time_ns, log_time(0));
    let clock = bag.topic("/clock").unwrap();
    assert_eq!(
        clock.qos().unwrap(),
        [wagon_bag::Qos::reliable_volatile(100)]
    );
    assert_eq!(
        clock.type_description_hash,
        wagon_bag::known_type_hash("rosgraph_msgs/msg/Clock").unwrap()
    );
    assert_eq!(
        clock.definition,
        wagon_msgs::msg::ros2msg_definition("rosgraph_msgs/msg/Clock").unwrap()
    );
}

#[test]
fn recover_killed_writer_uncompressed() {
    killed_mid_chunk(Compression::None);
}

#[test]
fn recover_killed_writer_zstd() {
    killed_mid_chunk(Compression::Zstd);
}

#[test]
fn recover_killed_writer_lz4() {
    killed_mid_chunk(Compression::Lz4);
}

/// A complete file cut at any byte inside a data chunk gives back the chunks before it.
#[test]
fn recover_a_file_cut_anywhere_in_a_chunk() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    let written = write_sample(&src, 150, Compression::Zstd, 8 * 1024);
    let bag = Bag::open(&src).unwrap();
    let chunks: Vec<_> = bag
        .chunks()
        .into_iter()
        .filter(|c| c.end_time != 0)
        .collect();
    let ranges = written.chunk_ranges();
    assert_eq!(chunks.len(), ranges.len());
    let original = std::fs::read(src.join("src_0.mcap")).unwrap();
    for (j, c) in chunks.iter().enumerate().skip(1).step_by(2) {
        for cut in [
            c.offset + 1,
            c.data_offset + 7,
            c.data_offset + c.data_length - 1,
        ] {
            let case = tmp.path().join(format!("cut_{j}_{cut}"));
            std::fs::create_dir(&case).unwrap();
            std::fs::write(case.join("x.mcap"), &original[..cut as usize]).unwrap();
            let out = tmp.path().join(format!("out_{j}_{cut}"));
            let report = recover(case.join("x.mcap"), &out).unwrap();
            assert_eq!(report.messages(), ranges[j].start as u64, "cut at {cut}");
            assert_same(
                &Bag::open(&out).unwrap(),
                &written.messages[..ranges[j].start],
            );
        }
    }
}

#[test]
fn recover_skips_a_corrupted_chunk() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bad");
    let mut w = writer(&dir, Compression::Zstd);
    let written = write_steps(&mut w, 0..300);
    let safe = w.flushed_message_count() as usize;
    std::mem::forget(w);
    let bag = Bag::open_with(&dir, wagon_bag::OpenOptions::salvage(true)).unwrap();
    let chunks: Vec<_> = bag
        .chunks()
        .into_iter()
        .filter(|c| c.end_time != 0)
        .collect();
    drop(bag);
    let c = &chunks[2];
    let file = dir.join("bad_0.mcap");
    let mut bytes = std::fs::read(&file).unwrap();
    for b in &mut bytes[(c.data_offset + 20) as usize..(c.data_offset + 30) as usize] {
        *b = !*b;
    }
    std::fs::write(&file, bytes).unwrap();

    let out = tmp.path().join("fixed");
    let report = recover(&dir, &out).unwrap();
    let skipped = report.skipped_chunks();
    assert_eq!(skipped.len(), 1, "{:?}", report.issues);
    assert_eq!(skipped[0].offset, c.offset);
    assert!(skipped[0].detail.contains(&format!("offset {}", c.offset)));
    let lost = written.chunk_ranges()[2].clone();
    let want: Vec<_> = written.messages[..safe]
        .iter()
        .enumerate()
        .filter(|(i, _)| !lost.contains(i))
        .map(|(_, m)| m.clone())
        .collect();
    assert_eq!(report.messages(), want.len() as u64);
    assert_same(&Bag::open(&out).unwrap(), &want);
}

#[test]
fn recover_never_writes_over_the_original() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("orig");
    write_sample(&dir, 20, Compression::None, 8 * 1024);
    let before = std::fs::read(dir.join("orig_0.mcap")).unwrap();
    for out in [dir.clone(), dir.join("."), dir.join("orig_0.mcap")] {
        let e = recover(&dir, &out).unwrap_err();
        assert!(e.to_string().contains("write over the original"), "{e}");
    }
    let e = recover(dir.join("orig_0.mcap"), &dir).unwrap_err();
    assert!(e.to_string().contains("write over the original"), "{e}");
    // An existing non-empty output is refused too.
    let other = tmp.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("keep"), "x").unwrap();
    let e = recover(&dir, &other).unwrap_err();
    assert!(matches!(e, BagError::NotEmpty { .. }), "{e}");
    assert_eq!(std::fs::read(dir.join("orig_0.mcap")).unwrap(), before);
    // Into a directory inside the original's is allowed (it is another directory).
    let inner = dir.join("recovered");
    assert_eq!(recover(&dir, &inner).unwrap().messages(), 84);
}

const CHILD_ENV: &str = "WAGON_BAG_KILL_TEST_DIR";

/// Run as a child by `sigkill_leaves_a_recoverable_file`: records until it is killed, writing
/// the number of messages flushed so far to `progress` after each chunk.
#[test]
fn child_recorder_for_the_kill_test() {
    let Ok(dir) = std::env::var(CHILD_ENV) else {
        return; // not the child
    };
    let dir = Path::new(&dir);
    let mut w = writer(&dir.join("bag"), Compression::Zstd);
    add_sample_topics(&mut w);
    let start = Instant::now();
    let mut flushed = 0;
    for k in 0.. {
        for (topic, data) in step_messages(k) {
            let id = w.topic_id(topic).unwrap();
            w.write(id, log_time(k), publish_time(k), &data).unwrap();
        }
        if w.flushed_message_count() != flushed {
            flushed = w.flushed_message_count();
            std::fs::write(dir.join("progress.tmp"), flushed.to_string()).unwrap();
            std::fs::rename(dir.join("progress.tmp"), dir.join("progress")).unwrap();
        }
        if flushed > 2_000 {
            std::thread::sleep(Duration::from_micros(200));
        }
        if start.elapsed() > Duration::from_secs(60) {
            break; // never killed: the parent fails
        }
    }
}

/// A real SIGKILL: the child recorder is killed while writing; the complete chunks come back.
#[test]
fn sigkill_leaves_a_recoverable_file() {
    if std::env::var(CHILD_ENV).is_ok() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "child_recorder_for_the_kill_test", "--nocapture"])
        .env(CHILD_ENV, tmp.path())
        .spawn()
        .unwrap();
    let progress = tmp.path().join("progress");
    let deadline = Instant::now() + Duration::from_secs(60);
    let read = || {
        std::fs::read_to_string(&progress)
            .ok()
            .and_then(|s| s.parse::<u64>().ok())
            .unwrap_or(0)
    };
    while read() < 3_000 {
        assert!(
            Instant::now() < deadline,
            "the child recorder made no progress"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the child recorder exited"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let at_least = read();

    let bag_dir = tmp.path().join("bag");
    let e = Bag::open(&bag_dir).unwrap_err();
    assert!(matches!(e, BagError::Truncated { .. }), "{e}");
    let out = tmp.path().join("recovered");
    let report = recover(&bag_dir, &out).unwrap();
    assert!(
        report.messages() >= at_least,
        "{} < {at_least}",
        report.messages()
    );
    assert!(report.skipped_chunks().is_empty(), "{:?}", report.issues);
    // They are the first messages written, in order, intact.
    let bag = Bag::open(&out).unwrap();
    let n = bag.message_count() as usize;
    let steps = n as u64 / 4 + 2;
    let want = expected_messages(0..steps);
    assert_same(&bag, &want[..n]);
}

//! Bags under faults (issue 6, item 5), each injected here and its outcome asserted:
//!
//! * the disk fills while recording: a 256 KiB tmpfs mounted in a private user + mount namespace
//!   (`unshare --map-root-user --mount`; ENOSPC), and a file size limit (RLIMIT_FSIZE with
//!   SIGXFSZ ignored; EFBIG), for `BagWriter` alone and for `wagon_bag record` over DDS: a clear
//!   error naming the bag file and the OS error, no panic, and every complete chunk recoverable;
//! * a read-only output directory (a read-only mount: root ignores permission bits): an error
//!   naming the directory, before DDS is opened;
//! * an existing bag directory, or a file, as the output: refused, untouched, unless `--overwrite`;
//! * damaged files through the command (`info`, `analyze`, `recover`): an error naming the file,
//!   never a panic, and `recover` never writes to the original.
//!
//! The killed recorder (SIGKILL), cut files, corrupted chunks and a missing `metadata.yaml` are in
//! `recovery.rs`, `damage.rs` and `dds_record.rs`; random damage in `fuzz_bag.rs`.
//!
//! "Before DDS" is shown by starting the command with `ROS_DOMAIN_ID=nonsense`: opening DDS would
//! fail on that, so an error about the directory proves it was checked first. The parts that open
//! DDS run only inside the private network namespace (WAGON_NETNS=1); the mount namespaces need
//! unprivileged user namespaces, which `tests/run.sh` needs too: under WAGON_NETNS=1 their absence
//! is a failure, elsewhere a printed skip.

#[path = "../../tests/common/mod.rs"]
mod common;
mod dds_support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use common::*;
use wagon_bag::{recover, Bag, BagError, BagWriter, Compression, OpenOptions, WriterOptions};

/// The size of the small file system, and the file size limit.
const SMALL_FS: u64 = 256 * 1024;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Whether `unshare --map-root-user --mount` works here (else why not, printed).
fn mount_namespaces(test: &str) -> bool {
    let ok = Command::new("unshare")
        .args(["--map-root-user", "--mount", "true"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        let why = "`unshare --map-root-user --mount` does not work here (no user namespaces?)";
        assert!(
            std::env::var("WAGON_NETNS").as_deref() != Ok("1"),
            "{test}: {why}; tests/run.sh's namespace has them"
        );
        eprintln!("skipped {test}: {why}");
    }
    ok
}

/// `sh -c SCRIPT` inside a new user + mount namespace, with `$1` = `mount_point` and the rest of
/// `args` after it.
fn in_mount_namespace(script: &str, mount_point: &Path, args: &[&str]) -> Command {
    let mut cmd = Command::new("unshare");
    cmd.args(["--map-root-user", "--mount", "sh", "-c", script, "sh"])
        .arg(mount_point)
        .args(args);
    cmd
}

/// Mounts a small tmpfs on `$1`, runs the rest, copies `$1/bag` to `$OUT_COPY` (the mount goes
/// with the namespace) and exits with the command's status.
const TMPFS_SCRIPT: &str = r#"
mount -t tmpfs -o size=256k tmpfs "$1" || exit 90
mp=$1; shift
"$@"; rc=$?
if [ -d "$mp/bag" ]; then cp -r "$mp/bag" "$OUT_COPY" || exit 91; fi
exit $rc
"#;

// ---------------------------------------------------------------------------------------------
// Disk full: BagWriter alone
// ---------------------------------------------------------------------------------------------

const CHILD_DIR: &str = "WAGON_BAG_FAULT_DIR";
const CHILD_REPORT: &str = "WAGON_BAG_FAULT_REPORT";

/// Run as a child by the disk-full tests: writes the sample topics into `$WAGON_BAG_FAULT_DIR/bag`
/// until a write fails, then finishes the bag, and writes what happened as JSON to
/// `$WAGON_BAG_FAULT_REPORT`.
#[test]
fn child_writes_until_the_disk_is_full() {
    let (Ok(dir), Ok(report)) = (std::env::var(CHILD_DIR), std::env::var(CHILD_REPORT)) else {
        return; // not the child
    };
    let bag = Path::new(&dir).join("bag");
    let mut w = BagWriter::create(
        &bag,
        WriterOptions {
            compression: Compression::None,
            chunk_size: 2048,
            flush_interval: None,
            ..WriterOptions::default()
        },
    )
    .unwrap();
    add_sample_topics(&mut w);
    let mut flushed_before = 0;
    let mut error = None;
    'steps: for k in 0..1_000_000 {
        for (topic, data) in step_messages(k) {
            flushed_before = w.flushed_message_count();
            let id = w.topic_id(topic).unwrap();
            if let Err(e) = w.write(id, log_time(k), publish_time(k), &data) {
                error = Some(e);
                break 'steps;
            }
        }
    }
    let error = error.expect("the disk never filled");
    let is_io = matches!(error, BagError::Io { .. });
    let written = w.message_count();
    let finish = w.finish().err().map(|e| e.to_string());
    let out = serde_json::json!({
        "error": error.to_string(),
        "io_error": is_io,
        "flushed_before_error": flushed_before,
        "written": written,
        "finish_error": finish,
    });
    std::fs::write(report, out.to_string()).unwrap();
}

/// Runs the child test binary through `wrap` and returns its report.
fn run_writer_child(
    name: &str,
    wrap: impl FnOnce(&Path, &[&str]) -> Command,
    dir: &Path,
) -> serde_json::Value {
    let exe = std::env::current_exe().unwrap();
    let report = dir.join("report.json");
    let exe = exe.to_str().unwrap();
    let args = [
        exe,
        "--exact",
        "child_writes_until_the_disk_is_full",
        "--nocapture",
        "--test-threads",
        "1",
    ];
    let fs = dir.join("fs");
    std::fs::create_dir_all(&fs).unwrap();
    let out = wrap(&fs, &args)
        .env(CHILD_DIR, &fs)
        .env(CHILD_REPORT, &report)
        .env("OUT_COPY", dir.join("copy"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{name}: the writer child failed ({}):\n{}\n{}",
        out.status,
        text(&out.stdout),
        text(&out.stderr)
    );
    assert!(
        !text(&out.stderr).contains("panicked"),
        "{name}: {}",
        text(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap()
}

/// What a full disk must leave: the error names the bag file and says what the OS said; the
/// complete chunks come back, the first messages written, in order, intact.
fn check_full_disk(
    name: &str,
    report: &serde_json::Value,
    bag_in_child: &Path,
    copy: &Path,
    os: &str,
) {
    eprintln!("{name}: {report}");
    let error = report["error"].as_str().unwrap();
    let file = bag_in_child.join("bag_0.mcap");
    assert!(
        error.contains(&file.display().to_string()),
        "{name}: the error names the bag file: {error}"
    );
    assert!(error.contains(os), "{name}: the error says {os:?}: {error}");
    assert_eq!(report["io_error"], true, "{name}: {report}");
    let flushed = report["flushed_before_error"].as_u64().unwrap();
    assert!(
        flushed > 100,
        "{name}: chunks were written before the disk filled"
    );
    // Finishing on a full disk fails too, and says so; it does not pretend the bag is complete.
    if let Some(f) = report["finish_error"].as_str() {
        assert!(
            f.contains(&bag_in_child.display().to_string()),
            "{name}: {f}"
        );
    }

    // The copy: refused as truncated (or complete), salvaged and recovered.
    let copied_file = copy.join("bag_0.mcap");
    let before = std::fs::read(&copied_file).unwrap();
    assert!(
        before.len() as u64 <= SMALL_FS,
        "{name}: {} bytes",
        before.len()
    );
    if let Err(e) = Bag::open(copy) {
        assert!(
            e.to_string().contains(&copied_file.display().to_string()),
            "{name}: {e}"
        );
    }
    let recovered = copy.with_file_name("recovered");
    let r = recover(copy, &recovered).unwrap();
    assert!(
        r.messages() >= flushed,
        "{name}: {} recovered, {flushed} were in finished chunks before the error",
        r.messages()
    );
    assert!(r.skipped_chunks().is_empty(), "{name}: {:?}", r.issues);
    assert_eq!(
        std::fs::read(&copied_file).unwrap(),
        before,
        "{name}: original untouched"
    );
    let bag = Bag::open(&recovered).unwrap();
    bag.verify().unwrap();
    let got: Vec<_> = bag.messages().map(|m| m.unwrap()).collect();
    let steps = got.len() as u64 / 4 + 2;
    let want = expected_messages(0..steps);
    assert_eq!(got.len() as u64, r.messages());
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(
            (&*g.topic, g.log_time, g.publish_time, &g.data),
            (w.0.as_str(), w.1, w.2, &w.3),
            "{name}: message {i}"
        );
    }
}

#[test]
fn bag_writer_on_a_full_tmpfs_stops_with_enospc_and_keeps_its_chunks() {
    if std::env::var(CHILD_DIR).is_ok() || !mount_namespaces(file!()) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let report = run_writer_child(
        "tmpfs",
        |fs, args| in_mount_namespace(TMPFS_SCRIPT, fs, args),
        tmp.path(),
    );
    check_full_disk(
        "tmpfs",
        &report,
        &tmp.path().join("fs/bag"),
        &tmp.path().join("copy"),
        "No space left on device",
    );
}

#[test]
fn bag_writer_over_the_file_size_limit_stops_with_efbig_and_keeps_its_chunks() {
    if std::env::var(CHILD_DIR).is_ok() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    // SIGXFSZ ignored (inherited through exec), so that write() returns EFBIG.
    let script = format!(
        r#"trap '' XFSZ; mp=$1; shift; prlimit --fsize={SMALL_FS}:{SMALL_FS} "$@"; rc=$?; cp -r "$mp/bag" "$OUT_COPY"; exit $rc"#
    );
    let report = run_writer_child(
        "fsize",
        |fs, args| {
            let mut cmd = Command::new("sh");
            cmd.args(["-c", &script, "sh"]).arg(fs).args(args);
            cmd
        },
        tmp.path(),
    );
    check_full_disk(
        "fsize",
        &report,
        &tmp.path().join("fs/bag"),
        &tmp.path().join("copy"),
        "File too large",
    );
}

// ---------------------------------------------------------------------------------------------
// Read-only output directory
// ---------------------------------------------------------------------------------------------

/// Run as a child inside a read-only mount: `BagWriter::create` there.
#[test]
fn child_creates_a_bag_in_a_read_only_directory() {
    let (Ok(dir), Ok(report)) = (std::env::var(CHILD_DIR), std::env::var(CHILD_REPORT)) else {
        return;
    };
    let bag = Path::new(&dir).join("bag");
    let e = BagWriter::create(&bag, WriterOptions::default()).unwrap_err();
    std::fs::write(report, e.to_string()).unwrap();
}

/// `mount -o ro` of a tmpfs on `$1`, then the rest.
const READ_ONLY_SCRIPT: &str = r#"
mount -t tmpfs -o ro,size=64k tmpfs "$1" || exit 90
shift
exec "$@"
"#;

#[test]
fn a_read_only_output_directory_is_refused_naming_it_before_dds() {
    if std::env::var(CHILD_DIR).is_ok() || !mount_namespaces(file!()) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let ro = tmp.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    let report = tmp.path().join("report");
    let exe = std::env::current_exe().unwrap();
    let out = in_mount_namespace(
        READ_ONLY_SCRIPT,
        &ro,
        &[
            exe.to_str().unwrap(),
            "--exact",
            "child_creates_a_bag_in_a_read_only_directory",
            "--test-threads",
            "1",
        ],
    )
    .env(CHILD_DIR, &ro)
    .env(CHILD_REPORT, &report)
    .output()
    .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let e = std::fs::read_to_string(&report).unwrap();
    assert!(e.contains(&ro.join("bag").display().to_string()), "{e}");
    assert!(e.contains("Read-only file system"), "{e}");

    // The recorder: the same error, before DDS (ROS_DOMAIN_ID=nonsense would fail it), exit 1.
    for target in [ro.join("bag"), ro.clone()] {
        let out = in_mount_namespace(
            READ_ONLY_SCRIPT,
            &ro,
            &[
                env!("CARGO_BIN_EXE_wagon_bag"),
                "record",
                "-o",
                target.join("new").to_str().unwrap(),
                "--topics",
                "/x",
            ],
        )
        .env("ROS_DOMAIN_ID", "nonsense")
        .output()
        .unwrap();
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains(&target.join("new").display().to_string())
                && err.contains("Read-only file system"),
            "{err}"
        );
        assert!(
            !err.contains("ROS_DOMAIN_ID") && !err.contains("panicked"),
            "{err}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// An existing bag, or a file, as the output
// ---------------------------------------------------------------------------------------------

fn wagon_bag_cmd(args: &[&str], domain: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wagon_bag"))
        .args(args)
        .env("ROS_DOMAIN_ID", domain)
        .output()
        .unwrap()
}

/// Every file of a directory with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    out.sort();
    out
}

#[test]
fn an_existing_bag_or_file_is_not_overwritten_without_overwrite() {
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("old_bag");
    write_sample(&bag, 50, Compression::Zstd, 4096);
    let before = snapshot(&bag);
    let out = wagon_bag_cmd(
        &["record", "-o", bag.to_str().unwrap(), "--topics", "/x"],
        "nonsense",
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&bag.display().to_string()) && err.contains("give --overwrite"),
        "{err}"
    );
    assert!(!err.contains("ROS_DOMAIN_ID"), "refused before DDS: {err}");
    assert_eq!(snapshot(&bag), before, "the old bag is untouched");
    Bag::open(&bag).unwrap().verify().unwrap();

    // A file where the bag directory should go.
    let file = tmp.path().join("a_file");
    std::fs::write(&file, "mine").unwrap();
    let out = wagon_bag_cmd(
        &["record", "-o", file.to_str().unwrap(), "--all"],
        "nonsense",
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&file.display().to_string()) && err.contains("not a directory"),
        "{err}"
    );
    assert_eq!(std::fs::read(&file).unwrap(), b"mine");
    // Not even with --overwrite: a file is not a bag to replace.
    let out = wagon_bag_cmd(
        &[
            "record",
            "-o",
            file.to_str().unwrap(),
            "--all",
            "--overwrite",
        ],
        "nonsense",
    );
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read(&file).unwrap(), b"mine");

    // recover into the old bag is refused the same way.
    let src = tmp.path().join("src");
    write_sample(&src, 10, Compression::None, 4096);
    let out = wagon_bag_cmd(
        &["recover", src.to_str().unwrap(), bag.to_str().unwrap()],
        "nonsense",
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains(&bag.display().to_string()));
    assert_eq!(snapshot(&bag), before, "the old bag is untouched");
}

/// With `--overwrite`, the old bag is replaced by the new recording (needs DDS).
#[test]
fn overwrite_replaces_an_existing_bag() {
    if dds_support::setup(file!()).is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("old_bag");
    write_sample(&bag, 50, Compression::Zstd, 4096);
    let out = Command::new(env!("CARGO_BIN_EXE_wagon_bag"))
        .args([
            "record",
            "-o",
            bag.to_str().unwrap(),
            "--topics",
            "/faults/none",
        ])
        .args(["--max-duration", "0.5", "--overwrite"])
        .env("ROS_DOMAIN_ID", "71")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let new = Bag::open(&bag).unwrap();
    assert_eq!(new.message_count(), 0);
    assert_eq!(
        std::fs::read_dir(&bag).unwrap().count(),
        2,
        "metadata.yaml and the mcap"
    );
}

// ---------------------------------------------------------------------------------------------
// Disk full: the recorder over DDS
// ---------------------------------------------------------------------------------------------

#[test]
fn recorder_on_a_full_disk_exits_with_the_error_and_leaves_a_recoverable_bag() {
    let Some(python) = dds_support::setup(file!()) else {
        return;
    };
    if !mount_namespaces(file!()) {
        return;
    }
    let domain = 72u16;
    let tmp = tempfile::tempdir().unwrap();
    let fs = tmp.path().join("fs");
    std::fs::create_dir(&fs).unwrap();
    let copy = tmp.path().join("copy");
    let prefix = "/faults_full";
    let topics: Vec<String> = ["joints", "status", "chatter"]
        .iter()
        .map(|t| format!("{prefix}/{t}"))
        .collect();
    let bag_in_child = fs.join("bag");
    let mut args = vec![
        env!("CARGO_BIN_EXE_wagon_bag"),
        "record",
        "-o",
        bag_in_child.to_str().unwrap(),
        "--chunk-size",
        "2048",
        "--flush-interval",
        "0.1",
        "--topics",
    ];
    args.extend(topics.iter().map(String::as_str));
    let mut cmd = in_mount_namespace(TMPFS_SCRIPT, &fs, &args);
    cmd.env("OUT_COPY", &copy);
    let mut rec = dds_support::ChildProcess::spawn(cmd, domain);
    let _publisher = dds_support::peer(
        &python,
        &[
            "publish",
            prefix,
            "--duration",
            "60",
            "--rate-hz",
            "1000",
            "--wait-subscribers",
            "30",
        ],
        domain,
    );
    let started = Instant::now();
    let code = rec.wait(Duration::from_secs(90));
    let err = rec.stderr();
    assert_eq!(code, Some(1), "the recorder exits 1 on a full disk:\n{err}");
    let file = bag_in_child.join("bag_0.mcap");
    assert!(
        err.contains(&format!(
            "wagon_bag: {}: No space left on device",
            file.display()
        )),
        "the error names the bag file and the OS error:\n{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    eprintln!(
        "the recorder stopped after {:.1} s: {}",
        started.elapsed().as_secs_f64(),
        err.lines().last().unwrap_or_default()
    );
    // What reached the small disk is recovered: each topic's first messages, in order.
    let recovered = tmp.path().join("recovered");
    let before = std::fs::read(copy.join("bag_0.mcap")).unwrap();
    let r = recover(&copy, &recovered).unwrap();
    assert_eq!(std::fs::read(copy.join("bag_0.mcap")).unwrap(), before);
    assert!(r.skipped_chunks().is_empty(), "{:?}", r.issues);
    let bag = Bag::open(&recovered).unwrap();
    let by_topic = dds_support::messages_by_topic(&bag);
    let frames: Vec<String> = by_topic[&topics[0]]
        .iter()
        .map(|m| dds_support::joint_state_frame(&m.data))
        .collect();
    assert!(frames.len() > 20, "{} joint states recovered", frames.len());
    let want: Vec<String> = (0..frames.len()).map(|k| format!("tick {k}")).collect();
    assert_eq!(frames, want, "contiguous from the first");
    // Salvage of the copy reads the same.
    let salvaged = Bag::open_with(&copy, OpenOptions::salvage(true)).unwrap();
    assert_eq!(salvaged.message_count(), r.messages());
}

// ---------------------------------------------------------------------------------------------
// Damaged files through the command
// ---------------------------------------------------------------------------------------------

#[test]
fn damaged_bags_through_the_command_say_which_file_and_never_panic() {
    let tmp = tempfile::tempdir().unwrap();
    // A wagon run as analyze wants it: the sample topics and the bogie accelerometer.
    let src = tmp.path().join("src");
    let mut w = BagWriter::create(
        &src,
        WriterOptions {
            compression: Compression::Zstd,
            chunk_size: 4096,
            flush_interval: None,
            ..WriterOptions::default()
        },
    )
    .unwrap();
    add_sample_topics(&mut w);
    let bogie = w
        .add_topic(wagon_bag::TopicSpec::wagon(
            &wagon_msgs::topics::BOGIE_ACCELEROMETER.info(),
        ))
        .unwrap();
    for k in 0..400 {
        for (topic, data) in step_messages(k) {
            let id = w.topic_id(topic).unwrap();
            w.write(id, log_time(k), publish_time(k), &data).unwrap();
            if topic == "/coach/accelerometer" {
                w.write(bogie, log_time(k), publish_time(k), &data).unwrap();
            }
        }
    }
    w.finish().unwrap();
    let out = wagon_bag_cmd(&["analyze", src.to_str().unwrap()], "nonsense");
    assert!(
        out.status.success(),
        "the intact bag: {}",
        text(&out.stderr)
    );
    let mcap = std::fs::read(src.join("src_0.mcap")).unwrap();
    let chunk = Bag::open(&src).unwrap().chunks()[8].clone();
    let mut flipped = mcap.clone();
    for b in &mut flipped[(chunk.data_offset + 10) as usize..(chunk.data_offset + 14) as usize] {
        *b ^= 0x5a;
    }
    let mut garbage = mcap.clone();
    garbage[chunk.offset as usize..chunk.offset as usize + 9].fill(0xff);
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("cut", mcap[..mcap.len() * 2 / 3].to_vec()),
        ("cut_in_header", mcap[..chunk.offset as usize + 4].to_vec()),
        ("flipped", flipped),
        ("garbage", garbage),
        ("empty", Vec::new()),
        ("magic_only", mcap[..8].to_vec()),
    ];
    for (name, bytes) in cases {
        let dir = tmp.path().join(name);
        std::fs::create_dir(&dir).unwrap();
        let file = dir.join(format!("{name}_0.mcap"));
        std::fs::write(&file, &bytes).unwrap();
        for args in [
            vec!["info", dir.to_str().unwrap()],
            vec!["analyze", dir.to_str().unwrap()],
        ] {
            let out = wagon_bag_cmd(&args, "nonsense");
            let err = text(&out.stderr);
            eprintln!("{name} {}: {err}", args[0]);
            if name == "flipped" && args[0] == "info" {
                // info reads the summary and the index, as `ros2 bag info` does, not the chunks:
                // the bag is intact as far as it looks.
                assert!(out.status.success(), "{err}");
                continue;
            }
            assert_eq!(out.status.code(), Some(1), "{name} {args:?}: {err}");
            assert!(
                err.contains(&file.display().to_string()),
                "{name} {args:?}: {err}"
            );
            assert!(!err.contains("panicked"), "{name}: {err}");
        }
        let out_dir = tmp.path().join(format!("{name}_recovered"));
        let out = wagon_bag_cmd(
            &["recover", dir.to_str().unwrap(), out_dir.to_str().unwrap()],
            "nonsense",
        );
        let err = text(&out.stderr);
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert_eq!(
            std::fs::read(&file).unwrap(),
            bytes,
            "{name}: the original is untouched"
        );
        match out.status.code() {
            // Recovered: a complete bag, every damage named.
            Some(0) => {
                let bag = Bag::open(&out_dir).unwrap();
                bag.verify().unwrap();
                assert!(err.contains(&file.display().to_string()), "{name}: {err}");
                if name == "flipped" {
                    assert!(err.contains(&format!("offset {}", chunk.offset)), "{err}");
                }
            }
            // Nothing to recover (no MCAP at all): said so, naming the file.
            Some(1) => {
                assert!(matches!(name, "empty"), "{name}: {err}");
                assert!(err.contains(&file.display().to_string()), "{name}: {err}");
            }
            other => panic!("{name}: exit {other:?}: {err}"),
        }
    }
}

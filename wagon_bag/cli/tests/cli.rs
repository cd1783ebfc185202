//! The `wagon_bag` command without DDS: `info` on the rosbag2 fixtures prints what
//! `ros2 bag info` prints (the counts and types of their `metadata.yaml`), and refused command
//! lines fail with a message before any DDS is opened (so these run anywhere).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use wagon_bag::{format_info, Bag, Compression, InfoTimeZone};

#[path = "../../tests/common/mod.rs"]
mod common;

fn wagon_bag(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wagon_bag"))
        .args(args)
        // Nothing here may open DDS; a domain nobody uses, in case it did.
        .env("ROS_DOMAIN_ID", "99")
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn fixtures() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/fixtures/rosbag2");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipped: the rosbag2 fixtures are not at {} (../shared/fixtures beside the checkout)",
            dir.display()
        );
        None
    }
}

#[test]
fn info_prints_what_ros2_bag_info_prints_for_the_fixtures() {
    let Some(fixtures) = fixtures() else { return };
    for name in ["talker", "cdr_test", "test_bag_for_seek"] {
        let dir = fixtures.join(name);
        let out = wagon_bag(&["info", dir.to_str().unwrap(), "--utc"]);
        assert!(out.status.success(), "{name}: {}", text(&out.stderr));
        let printed = text(&out.stdout);
        let bag = Bag::open(&dir).unwrap();
        assert_eq!(printed, format_info(&bag, InfoTimeZone::Utc), "{name}");
        let metadata = bag.metadata().expect("the fixtures have metadata.yaml");
        assert!(printed.contains("Storage id:        mcap"), "{printed}");
        assert!(
            printed.contains(&format!("Messages:          {}\n", metadata.message_count)),
            "{name}: {printed}"
        );
        for t in &metadata.topics {
            let line = format!(
                "Topic: {} | Type: {} | Count: {} | Serialization Format: cdr",
                t.name, t.type_name, t.message_count
            );
            assert!(printed.contains(&line), "{name}: no {line:?} in\n{printed}");
        }
    }
    // The talker, as its metadata.yaml says.
    let out = wagon_bag(&["info", fixtures.join("talker").to_str().unwrap()]);
    let printed = text(&out.stdout);
    for line in [
        "Files:             talker.mcap",
        "Duration:          4.531096768s",
        "Messages:          20",
        "Topic: /topic | Type: std_msgs/msg/String | Count: 10 | Serialization Format: cdr",
        "Topic: /rosout | Type: rcl_interfaces/msg/Log | Count: 10 | Serialization Format: cdr",
        "Topic: /parameter_events | Type: rcl_interfaces/msg/ParameterEvent | Count: 0 | Serialization Format: cdr",
    ] {
        assert!(printed.contains(line), "no {line:?} in\n{printed}");
    }
}

#[test]
fn refused_command_lines_say_why() {
    let tmp = std::env::temp_dir().join(format!("wagon_bag_cli_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(tmp.join("full")).unwrap();
    std::fs::write(tmp.join("full/keep.txt"), "x").unwrap();
    let full = tmp.join("full");
    let missing = tmp.join("missing");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["record", "-o", "x"], "nothing to record"),
        (
            vec!["record", "-o", full.to_str().unwrap(), "--all"],
            "give --overwrite",
        ),
        (
            vec![
                "record",
                "-o",
                missing.to_str().unwrap(),
                "--topics",
                "/bad-name",
            ],
            "/bad-name",
        ),
        (vec!["record", "--all", "--compression", "gzip"], "gzip"),
        (vec!["record", "--all", "--max-duration", "0"], "positive"),
        (vec!["play", missing.to_str().unwrap()], "missing"),
        (vec!["play", "x", "--rate", "0"], "positive"),
        (vec!["info", missing.to_str().unwrap()], "missing"),
    ];
    for (args, needle) in cases {
        let out = wagon_bag(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = text(&out.stderr);
        assert!(err.contains(needle), "{args:?}: no {needle:?} in {err}");
    }
    assert!(
        full.join("keep.txt").is_file(),
        "the full directory is untouched"
    );
    assert!(
        !missing.exists(),
        "no bag is created for a refused topic name"
    );
    let help = text(&wagon_bag(&["--help"]).stdout);
    for sub in ["record", "play", "info", "analyze"] {
        assert!(help.contains(sub), "{help}");
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn recover_salvages_the_complete_chunks_of_a_cut_file_and_leaves_it_alone() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_recover");
    let _ = std::fs::remove_dir_all(&dir);
    let written = common::write_sample(&dir.join("bag"), 200, Compression::Zstd, 4096);
    let mcap = std::fs::read_dir(dir.join("bag"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .unwrap();
    // Cut the file in the middle, inside a data chunk, as a SIGKILL during a write would.
    let chunks = written.chunk_ranges();
    assert!(chunks.len() >= 3, "{} chunks", chunks.len());
    let bytes = std::fs::read(&mcap).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out = wagon_bag(&[
        "recover",
        cut.to_str().unwrap(),
        dir.join("recovered").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("recovered"),
        "{}",
        text(&out.stdout)
    );
    let recovered = Bag::open(dir.join("recovered")).unwrap();
    let n = recovered.message_count() as usize;
    assert!(
        n > 0 && n < written.messages.len(),
        "{n} of {}",
        written.messages.len()
    );
    assert_eq!(std::fs::read(&cut).unwrap(), &bytes[..bytes.len() / 2]);
    // Writing over the input is refused.
    let out = wagon_bag(&["recover", cut.to_str().unwrap(), dir.to_str().unwrap()]);
    assert!(!out.status.success());
}

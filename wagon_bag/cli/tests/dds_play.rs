//! `wagon_bag play` of bags written by rosbag2 (the fixtures, `../shared/fixtures/rosbag2`):
//! a stock rclpy subscriber gets the talker's strings with the recorded spacing; every fixture
//! replays byte for byte (recorded again by `wagon_bag record`); rate, start offset, topic
//! filter, `/clock` and loop.
//!
//! Opens DDS: runs only inside the private network namespace (WAGON_NETNS=1, loopback only);
//! elsewhere it prints a notice and passes. Skipped, with a notice, without the fixtures.

mod dds_support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use dds_support::*;
use serde_json::Value;
use wagon_bag::Bag;

/// Allowed difference between a received interval and the recorded one (rclpy's executor and
/// DDS delivery on a loaded machine included).
const SPACING_TOLERANCE_MS: f64 = 20.0;

fn talker() -> Option<PathBuf> {
    Some(fixtures()?.join("talker"))
}

/// The talker's `/topic` log times, ns.
fn talker_times(bag: &Path) -> Vec<u64> {
    messages_by_topic(&Bag::open(bag).unwrap())["/topic"]
        .iter()
        .map(|m| m.log_time)
        .collect()
}

/// Starts an rclpy listener on /topic that exits after `want` strings, waits until it is ready.
fn listener(python: &Path, want: usize, domain: u16) -> ChildProcess {
    let l = peer(
        python,
        &[
            "listen",
            "/topic",
            "--want",
            &want.to_string(),
            "--timeout",
            "40",
        ],
        domain,
    );
    wait_json(&l, Duration::from_secs(30), "listener ready", |v| {
        v.get("ready").cloned()
    });
    l
}

/// What the listener received: (string, monotonic ns).
fn received(l: &ChildProcess) -> Vec<(String, i64)> {
    json_lines(l)
        .iter()
        .filter_map(|v: &Value| Some((v["data"].as_str()?.to_string(), v["t_ns"].as_i64()?)))
        .collect()
}

/// Checks received intervals against the recorded ones divided by `rate`; returns the worst
/// difference, ms.
fn check_spacing(got: &[(String, i64)], recorded_ns: &[u64], rate: f64) -> f64 {
    assert_eq!(got.len(), recorded_ns.len());
    let mut worst: f64 = 0.0;
    for i in 1..got.len() {
        let want = (recorded_ns[i] - recorded_ns[i - 1]) as f64 / 1e6 / rate;
        let have = (got[i].1 - got[i - 1].1) as f64 / 1e6;
        let diff = (have - want).abs();
        worst = worst.max(diff);
        assert!(
            diff <= SPACING_TOLERANCE_MS,
            "interval {i}: received {have:.1} ms after the previous, recorded {want:.1} ms (±{SPACING_TOLERANCE_MS} ms)"
        );
    }
    worst
}

#[test]
fn plays_the_rosbag2_talker_to_an_rclpy_subscriber() {
    let Some(python) = setup(file!()) else { return };
    let Some(bag) = talker() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    const DOMAIN: u16 = 63;
    let mut l = listener(&python, 10, DOMAIN);
    // /rosout has no subscriber here: the player waits for it at most 3 s.
    let mut player = wagon_bag(
        &["play", bag.to_str().unwrap(), "--wait-for-subscribers", "3"],
        DOMAIN,
    );
    expect_success(&mut player, Duration::from_secs(30), "player");
    expect_success(&mut l, Duration::from_secs(10), "rclpy listener");
    assert!(
        player.stdout().contains("played 20 messages on 3 topics"),
        "/topic and /rosout, 10 each; /parameter_events has none: {}",
        player.stdout()
    );
    assert!(
        player
            .stderr()
            .contains("starting without subscribers on /rosout"),
        "{}",
        player.stderr()
    );
    let got = received(&l);
    let strings: Vec<&str> = got.iter().map(|(s, _)| s.as_str()).collect();
    let want: Vec<String> = (0..10).map(|i| format!("Hello, world! {i}")).collect();
    assert_eq!(strings, want);
    let worst = check_spacing(&got, &talker_times(&bag), 1.0);
    eprintln!(
        "talker fixture: 10 strings, intervals within {worst:.2} ms of the recorded ones (tolerance ±{SPACING_TOLERANCE_MS} ms)"
    );
}

#[test]
fn rate_start_offset_and_topic_filter() {
    let Some(python) = setup(file!()) else { return };
    let Some(bag) = talker() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    const DOMAIN: u16 = 71;
    // /topic is at 0, 0.50, 1.00, ... s: an offset of 0.9 s skips the first two.
    let mut l = listener(&python, 8, DOMAIN);
    let mut player = wagon_bag(
        &[
            "play",
            bag.to_str().unwrap(),
            "--topics",
            "/topic",
            "--rate",
            "2",
            "--start-offset",
            "0.9",
        ],
        DOMAIN,
    );
    expect_success(&mut player, Duration::from_secs(30), "player");
    expect_success(&mut l, Duration::from_secs(10), "rclpy listener");
    assert!(
        player.stdout().contains("played 8 messages on 1 topics"),
        "{}",
        player.stdout()
    );
    let got = received(&l);
    let strings: Vec<&str> = got.iter().map(|(s, _)| s.as_str()).collect();
    let want: Vec<String> = (2..10).map(|i| format!("Hello, world! {i}")).collect();
    assert_eq!(strings, want);
    let worst = check_spacing(&got, &talker_times(&bag)[2..], 2.0);
    eprintln!(
        "--rate 2 --start-offset 0.9: intervals within {worst:.2} ms of half the recorded ones"
    );
}

#[test]
fn replays_every_rosbag2_fixture_byte_for_byte() {
    let Some(_python) = setup(file!()) else {
        return;
    };
    let Some(fixtures) = fixtures() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("dds_play_fixtures");
    for (k, name) in ["talker", "cdr_test", "test_bag_for_seek"]
        .iter()
        .enumerate()
    {
        let domain = 72 + k as u16;
        let source = fixtures.join(name);
        let out = dir.join(name);
        let mut rec = wagon_bag(
            &[
                "record",
                "-o",
                out.to_str().unwrap(),
                "--all",
                "--include-internal",
            ],
            domain,
        );
        wait_stderr(&rec, "recording into", Duration::from_secs(20));
        let mut player = wagon_bag(
            &[
                "play",
                source.to_str().unwrap(),
                "--wait-for-subscribers",
                "20",
            ],
            domain,
        );
        expect_success(&mut player, Duration::from_secs(60), "player");
        assert!(
            !player.stderr().contains("starting without subscribers"),
            "{name}: {}",
            player.stderr()
        );
        rec.signal("-INT");
        expect_success(&mut rec, Duration::from_secs(20), "recorder");

        let original = Bag::open(&source).unwrap();
        let replayed = Bag::open(&out).unwrap();
        let a = messages_by_topic(&original);
        let b = messages_by_topic(&replayed);
        for t in original.topics() {
            // Old bags name topics relatively (`topic1`): played under the root namespace.
            let played_as = if t.name.starts_with('/') {
                t.name.clone()
            } else {
                format!("/{}", t.name)
            };
            let want = &a[&t.name];
            if want.is_empty() {
                continue;
            }
            let got = b
                .get(&played_as)
                .unwrap_or_else(|| panic!("{name}: {played_as} not recorded: {:?}", b.keys()));
            let got_data: Vec<&[u8]> = got.iter().map(|m| m.data.as_slice()).collect();
            let want_data: Vec<&[u8]> = want.iter().map(|m| m.data.as_slice()).collect();
            assert_eq!(
                got_data, want_data,
                "{name} {}: the same bytes in the same order",
                t.name
            );
            let info = replayed.topic(&played_as).unwrap();
            let type_name = if t.type_name.split('/').count() == 2 {
                t.type_name.replacen('/', "/msg/", 1)
            } else {
                t.type_name.clone()
            };
            assert_eq!(info.type_name, type_name, "{name} {}", t.name);
            // Spacing kept (loosely: several topics, a loaded machine).
            for i in 1..want.len() {
                let w = want[i].log_time as i64 - want[0].log_time as i64;
                let g = got[i].log_time as i64 - got[0].log_time as i64;
                assert!(
                    (g - w).abs() < 20_000_000,
                    "{name} {} message {i}: at {g} ns from the first, recorded at {w} ns",
                    t.name
                );
            }
        }
        eprintln!(
            "{name}: {} messages replayed as recorded",
            original.message_count()
        );
    }
}

#[test]
fn clock_and_loop() {
    let Some(_python) = setup(file!()) else {
        return;
    };
    let Some(bag) = talker() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    const DOMAIN: u16 = 75;
    let dir = temp_dir("dds_play_clock");
    let out = dir.join("clock");
    let mut rec = wagon_bag(
        &[
            "record",
            "-o",
            out.to_str().unwrap(),
            "--topics",
            "/clock",
            "/topic",
        ],
        DOMAIN,
    );
    wait_stderr(&rec, "recording into", Duration::from_secs(20));
    // A pass takes 4.53 s / 4; /clock at 50 Hz of wall time.
    let mut player = wagon_bag(
        &[
            "play",
            bag.to_str().unwrap(),
            "--topics",
            "/topic",
            "--rate",
            "4",
            "--loop",
            "--clock",
            "50",
        ],
        DOMAIN,
    );
    wait_stderr(&rec, "recording /topic", Duration::from_secs(20));
    wait_stderr(&rec, "recording /clock", Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(3000));
    player.signal("-INT");
    expect_success(&mut player, Duration::from_secs(20), "player");
    assert!(
        player.stdout().contains("interrupted"),
        "{}",
        player.stdout()
    );
    rec.signal("-INT");
    expect_success(&mut rec, Duration::from_secs(20), "recorder");

    let original = Bag::open(&bag).unwrap();
    let (start, end) = (original.start_time(), original.end_time());
    let recorded = messages_by_topic(&Bag::open(&out).unwrap());
    let strings: Vec<String> = recorded["/topic"]
        .iter()
        .map(|m| std_string(&m.data))
        .collect();
    assert!(strings.len() > 10, "more than one pass: {strings:?}");
    for (i, s) in strings.iter().enumerate() {
        assert_eq!(*s, format!("Hello, world! {}", i % 10), "loop order");
    }
    #[derive(serde::Deserialize)]
    struct Time {
        sec: i32,
        nanosec: u32,
    }
    let clock: Vec<(u64, u64)> = recorded["/clock"]
        .iter()
        .map(|m| {
            let t: Time = wagon_ros::raw::deserialize(&m.data).unwrap();
            // The player's send time (source timestamp), and the bag time it published.
            (
                m.publish_time,
                t.sec as u64 * 1_000_000_000 + t.nanosec as u64,
            )
        })
        .collect();
    let span = (clock.last().unwrap().0 - clock[0].0) as f64 / 1e9;
    let rate = (clock.len() - 1) as f64 / span;
    assert!((40.0..=60.0).contains(&rate), "/clock at {rate:.1} Hz");
    let mut restarts = 0;
    for w in clock.windows(2) {
        if w[1].1 < w[0].1 {
            restarts += 1;
        } else {
            // Bag time runs at 4× wall time: 50 Hz ticks are 80 ms of bag time apart.
            let step = (w[1].1 - w[0].1) as f64 / 1e6;
            let wall = (w[1].0 - w[0].0) as f64 / 1e6;
            assert!(
                (step - 4.0 * wall).abs() < 20.0,
                "bag step {step} ms over {wall} ms of wall time"
            );
        }
    }
    assert!(restarts >= 1, "the bag time starts over with each pass");
    for &(_, t) in &clock {
        assert!(
            t >= start && t <= end + 100_000_000,
            "clock {t} within the bag's {start}..{end}"
        );
    }
    eprintln!(
        "--clock 50 --loop --rate 4: {} /topic messages, {} /clock ticks at {rate:.1} Hz, {restarts} restart(s)",
        strings.len(),
        clock.len()
    );

    // --clock 0: one /clock before each message, with the message's recorded time.
    let out = dir.join("per_message");
    let mut rec = wagon_bag(
        &[
            "record",
            "-o",
            out.to_str().unwrap(),
            "--topics",
            "/clock",
            "/topic",
        ],
        DOMAIN,
    );
    wait_stderr(&rec, "recording into", Duration::from_secs(20));
    let mut player = wagon_bag(
        &[
            "play",
            bag.to_str().unwrap(),
            "--topics",
            "/topic",
            "--rate",
            "4",
            "--clock",
            "0",
        ],
        DOMAIN,
    );
    // The player waits for /topic's subscriber; /clock's must be there too before it starts.
    wait_stderr(&rec, "recording /clock", Duration::from_secs(20));
    expect_success(&mut player, Duration::from_secs(30), "player");
    rec.signal("-INT");
    expect_success(&mut rec, Duration::from_secs(20), "recorder");
    let recorded = messages_by_topic(&Bag::open(&out).unwrap());
    let stamps: Vec<u64> = recorded["/clock"]
        .iter()
        .map(|m| {
            let t: Time = wagon_ros::raw::deserialize(&m.data).unwrap();
            t.sec as u64 * 1_000_000_000 + t.nanosec as u64
        })
        .collect();
    assert_eq!(
        stamps,
        talker_times(&bag),
        "/clock = each /topic message's log time"
    );
}

//! `wagon_bag record` against a real rclpy publisher: SIGTERM and SIGINT finish the bag
//! (complete, indexed, `metadata.yaml`, readable by `rosbags`) with nothing lost up to the
//! signal; SIGKILL leaves a file from which `wagon_bag::recover` gets every complete chunk;
//! `--max-duration` ends a recording; `--all` picks up topics that appear while recording.
//!
//! Opens DDS: runs only inside the private network namespace (WAGON_NETNS=1, loopback only);
//! elsewhere it prints a notice and passes.

mod dds_support;

use std::path::Path;
use std::time::{Duration, Instant};

use dds_support::*;
use wagon_bag::{Bag, IssueKind, OpenOptions};

/// After SIGINT/SIGTERM, the last message recorded was received at most this long before the
/// signal (the publisher sends every 10 ms; a busy machine delays it).
const STOP_GAP_MS: f64 = 150.0;

/// After SIGKILL with `--flush-interval 0.1`, the last message recovered was received at most
/// this long before the kill (flush interval + polling interval + a busy machine).
const KILL_GAP_MS: f64 = 400.0;

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
}

fn topics(prefix: &str) -> [String; 3] {
    ["joints", "status", "chatter"].map(|t| format!("{prefix}/{t}"))
}

/// `record -o DIR --topics PREFIX/joints PREFIX/status PREFIX/chatter EXTRA...`.
fn recorder(dir: &Path, prefix: &str, extra: &[&str], domain: u16) -> ChildProcess {
    let names = topics(prefix);
    let mut args = vec!["record", "-o", dir.to_str().unwrap(), "--topics"];
    args.extend(names.iter().map(String::as_str));
    args.extend(extra);
    wagon_bag(&args, domain)
}

/// Starts the rclpy publisher and waits until it sees the recorder's three subscriptions.
fn publisher(python: &Path, prefix: &str, duration: &str, domain: u16) -> (ChildProcess, Instant) {
    let p = peer(
        python,
        &[
            "publish",
            prefix,
            "--duration",
            duration,
            "--wait-subscribers",
            "20",
        ],
        domain,
    );
    let subscribers = wait_json(&p, Duration::from_secs(30), "publisher ready", |v| {
        v.get("ready").map(|_| v["subscribers"].clone())
    });
    for t in topics(prefix) {
        assert_eq!(
            subscribers[&t], 1,
            "{t} has the recorder's subscription: {subscribers}"
        );
    }
    (p, Instant::now())
}

/// Checks that the recorded messages of each topic are the publisher's first ones, in order,
/// none missing; returns the joint-state count.
fn check_contiguous(bag: &Bag, prefix: &str) -> usize {
    let m = messages_by_topic(bag);
    let [joints, status, chatter] = topics(prefix);
    let frames: Vec<String> = m[&joints]
        .iter()
        .map(|x| joint_state_frame(&x.data))
        .collect();
    let want: Vec<String> = (0..frames.len()).map(|k| format!("tick {k}")).collect();
    assert_eq!(frames, want, "{joints}: contiguous from the first");
    let s: Vec<String> = m[&status].iter().map(|x| std_string(&x.data)).collect();
    let want: Vec<String> = (0..s.len()).map(|k| format!("status {k}")).collect();
    assert_eq!(s, want, "{status}: contiguous from the first");
    let c: Vec<String> = m[&chatter]
        .iter()
        .map(|x| std_string(&x.data).trim_end_matches('!').to_string())
        .collect();
    let want: Vec<String> = (0..c.len()).map(|k| format!("chatter {k}")).collect();
    assert_eq!(c, want, "{chatter}: contiguous from the first");
    // Ticks k publish joints, status (even k) and chatter (k % 5 == 0) in that order: what was
    // recorded up to the stop is consistent with it (the last tick's messages may straddle it).
    let n = frames.len();
    assert!(
        s.len().abs_diff(n.div_ceil(2)) <= 1,
        "{n} joint states, {} statuses",
        s.len()
    );
    assert!(
        c.len().abs_diff(n.div_ceil(5)) <= 1,
        "{n} joint states, {} chatters",
        c.len()
    );
    n
}

#[test]
fn sigterm_and_sigint_finish_the_bag_with_everything_received() {
    let Some(python) = setup(file!()) else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (signal, domain) in [("-TERM", 65u16), ("-INT", 66u16)] {
        let dir = temp_dir(&format!("dds_record_signal{signal}"));
        let bag_dir = dir.join("bag");
        let prefix = format!("/bag_sig{}", &signal[1..].to_lowercase());
        let mut rec = recorder(&bag_dir, &prefix, &[], domain);
        let (_publisher, _) = publisher(&python, &prefix, "4", domain);
        std::thread::sleep(Duration::from_millis(1500));
        let signalled = Instant::now();
        let signalled_ns = now_ns();
        rec.signal(signal);
        expect_success(&mut rec, Duration::from_secs(20), "recorder");
        let took = signalled.elapsed();
        assert!(
            rec.stdout().contains(bag_dir.to_str().unwrap()),
            "says where the bag is: {}",
            rec.stdout()
        );
        assert!(bag_dir.join("metadata.yaml").is_file());

        let bag = Bag::open(&bag_dir).unwrap();
        bag.verify().unwrap();
        let read = bag.messages().count() as u64;
        assert_eq!(read, bag.message_count());
        assert_eq!(bag.metadata().unwrap().message_count, read);
        let n = check_contiguous(&bag, &prefix);
        // It recorded up to the signal (the publisher ran on, at 100 Hz): the last message was
        // received just before it.
        let gap_ms = signalled_ns.saturating_sub(bag.end_time()) as f64 / 1e6;
        assert!(
            gap_ms < STOP_GAP_MS,
            "{signal}: the last message recorded was received {gap_ms:.0} ms before the signal"
        );
        let v = python_readers(&python, &bag_dir);
        assert_eq!(v["rosbags"]["message_count"], read, "{v}");
        for t in topics(&prefix) {
            assert_eq!(
                v["rosbags"]["read_counts"][&t],
                bag.topic(&t).unwrap().message_count,
                "{t}"
            );
        }
        assert_eq!(v["mcap"]["statistics"]["message_count"], read);
        eprintln!(
            "{signal}: {read} messages, {n} joint states, the last received {gap_ms:.0} ms before the signal; the recorder exited {:.0} ms after it",
            took.as_secs_f64() * 1e3
        );
    }
}

#[test]
fn sigkill_leaves_every_complete_chunk_for_recover() {
    let Some(python) = setup(file!()) else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("dds_record_sigkill");
    let flush = ["--flush-interval", "0.1"];

    // Killed while messages arrive: what was in finished chunks is recovered, a contiguous
    // prefix of what was sent, short of at most the open chunk (0.1 s + a polling interval).
    let killed = dir.join("killed_busy");
    let mut rec = recorder(&killed, "/bag_kill_a", &flush, 67);
    let (_publisher, _) = publisher(&python, "/bag_kill_a", "4", 67);
    std::thread::sleep(Duration::from_millis(1500));
    let kill_ns = now_ns();
    rec.signal("-KILL");
    assert_eq!(rec.wait(Duration::from_secs(10)), Some(-1), "killed");
    assert!(!killed.join("metadata.yaml").exists());
    let e = Bag::open(&killed).unwrap_err().to_string();
    assert!(
        e.contains("killed_busy_0.mcap"),
        "refused, naming the file: {e}"
    );
    let salvaged = Bag::open_with(&killed, OpenOptions::salvage(true)).unwrap();
    let complete_chunks = salvaged.message_count();
    assert!(
        salvaged
            .issues()
            .iter()
            .all(|i| i.kind == IssueKind::Truncated),
        "only the open chunk is cut off: {:?}",
        salvaged.issues()
    );
    let out = dir.join("recovered_busy");
    let report = wagon_bag::recover(&killed, &out).unwrap();
    assert_eq!(report.messages(), complete_chunks, "every complete chunk");
    assert!(report.skipped_chunks().is_empty());
    let bag = Bag::open(&out).unwrap();
    bag.verify().unwrap();
    let n = check_contiguous(&bag, "/bag_kill_a");
    // What is lost is the open chunk: at most the flush interval (0.1 s) and a polling interval
    // (0.1 s) of messages before the kill.
    let lost_ms = kill_ns.saturating_sub(bag.end_time()) as f64 / 1e6;
    assert!(
        lost_ms < KILL_GAP_MS,
        "the last message recovered was received {lost_ms:.0} ms before the kill"
    );
    eprintln!(
        "SIGKILL while recording: {} messages ({n} joint states) in {} complete chunks recovered; the last one received {lost_ms:.0} ms before the kill",
        report.messages(),
        report.chunks_recovered
    );

    // Killed after the publisher is done: the flush timer has finished the last chunk, so
    // everything that was sent is recovered.
    let killed = dir.join("killed_idle");
    let mut rec = recorder(&killed, "/bag_kill_b", &flush, 68);
    let (mut publisher, _) = publisher(&python, "/bag_kill_b", "1", 68);
    let sent = wait_json(&publisher, Duration::from_secs(30), "publisher done", |v| {
        v.get("sent").cloned()
    });
    expect_success(&mut publisher, Duration::from_secs(10), "publisher");
    std::thread::sleep(Duration::from_millis(500));
    rec.signal("-KILL");
    assert_eq!(rec.wait(Duration::from_secs(10)), Some(-1), "killed");
    let out = dir.join("recovered_idle");
    let report = wagon_bag::recover(&killed, &out).unwrap();
    let bag = Bag::open(&out).unwrap();
    for t in topics("/bag_kill_b") {
        assert_eq!(
            bag.topic(&t).map(|t| t.message_count),
            sent[&t].as_u64(),
            "{t}: all sent, recovered ({sent})"
        );
    }
    check_contiguous(&bag, "/bag_kill_b");
    eprintln!(
        "SIGKILL when idle: {} messages recovered, all that was sent",
        report.messages()
    );
}

#[test]
fn max_duration_ends_the_recording() {
    let Some(python) = setup(file!()) else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("dds_record_max_duration");
    let bag_dir = dir.join("bag");
    let started = Instant::now();
    let mut rec = recorder(&bag_dir, "/bag_max", &["--max-duration", "2.5"], 69);
    let (_publisher, _) = publisher(&python, "/bag_max", "6", 69);
    expect_success(&mut rec, Duration::from_secs(20), "recorder");
    let took = started.elapsed();
    assert!(
        took >= Duration::from_millis(2500) && took < Duration::from_secs(6),
        "stopped after {took:?}"
    );
    assert!(
        rec.stdout().contains("--max-duration reached"),
        "{}",
        rec.stdout()
    );
    let bag = Bag::open(&bag_dir).unwrap();
    bag.verify().unwrap();
    let n = check_contiguous(&bag, "/bag_max");
    assert!(n > 50, "{n} joint states");
}

#[test]
fn all_records_topics_that_appear_while_recording() {
    let Some(python) = setup(file!()) else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("dds_record_all");
    let bag_dir = dir.join("bag");
    const DOMAIN: u16 = 70;
    let mut rec = wagon_bag(
        &["record", "-o", bag_dir.to_str().unwrap(), "--all"],
        DOMAIN,
    );
    wait_stderr(&rec, "recording into", Duration::from_secs(20));
    let (mut first, _) = publisher(&python, "/bag_all_a", "3", DOMAIN);
    // The recorder is a node: `ros2 node info` lists its subscriptions, `ros2 param list` its
    // parameters.
    let mut graph = peer(
        &python,
        &[
            "graph",
            "/wagon_recorder",
            "--want-topic",
            "/bag_all_a/joints",
            "--timeout",
            "20",
        ],
        DOMAIN,
    );
    expect_success(&mut graph, Duration::from_secs(30), "rclpy graph query");
    let g = wait_json(&graph, Duration::from_secs(1), "graph", |v| Some(v.clone()));
    for t in topics("/bag_all_a") {
        assert!(
            g["subscriptions"]
                .as_array()
                .unwrap()
                .iter()
                .any(|s| s == &t),
            "{t} under /wagon_recorder: {g}"
        );
    }
    assert!(
        g["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p == "use_sim_time"),
        "{g}"
    );
    // A second node, with new topics, while the first publishes.
    let (mut second, _) = publisher(&python, "/bag_all_b", "1", DOMAIN);
    let mut sent = serde_json::Map::new();
    for p in [&mut first, &mut second] {
        let s = wait_json(p, Duration::from_secs(30), "publisher done", |v| {
            v.get("sent").cloned()
        });
        expect_success(p, Duration::from_secs(10), "publisher");
        sent.extend(s.as_object().unwrap().clone());
    }
    rec.signal("-INT");
    expect_success(&mut rec, Duration::from_secs(20), "recorder");
    let bag = Bag::open(&bag_dir).unwrap();
    let names: Vec<&str> = bag.topics().iter().map(|t| t.name.as_str()).collect();
    let mut want: Vec<String> = topics("/bag_all_a").into_iter().collect();
    want.extend(topics("/bag_all_b"));
    want.sort();
    assert_eq!(
        names, want,
        "the six topics, not /rosout or /parameter_events"
    );
    for (t, n) in &sent {
        assert_eq!(
            bag.topic(t).unwrap().message_count,
            n.as_u64().unwrap(),
            "{t}: everything sent"
        );
    }
    check_contiguous(&bag, "/bag_all_a");
    check_contiguous(&bag, "/bag_all_b");
}

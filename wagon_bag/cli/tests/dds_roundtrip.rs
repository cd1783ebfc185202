//! Record → play → record, with a real rclpy publisher: `wagon_bag record` gets every message
//! rclpy sent, and `wagon_bag play` republishes them so that a second recording has the same
//! bytes, in the same order per topic, with the same timing (between messages) within 1 ms.
//!
//! Opens DDS: runs only inside the private network namespace (WAGON_NETNS=1, loopback only);
//! elsewhere it prints a notice and passes.

mod dds_support;

use std::time::{Duration, Instant};

use dds_support::*;
use wagon_bag::Bag;

/// Allowed difference between the two recordings' offsets (see the test): for 99 % of
/// the player's send times and 90 % of the receive times.
const TIMING_TOLERANCE_NS: i64 = 1_000_000;

/// Bound for every message (scheduling hiccups of a loaded machine included).
const OUTLIER_BOUND_NS: i64 = 25_000_000;

/// Bound for every message on a busy machine.
const BUSY_BOUND_NS: i64 = 200_000_000;
/// On a busy machine, the median error of the receive times, which add the recorder's wake-up
/// to the player's: 1.14 ms was measured once in CI (the send median was 19 µs).
const BUSY_RECEIVE_MEDIAN_NS: i64 = 3_000_000;

/// Above this fraction of time with a task waiting for a CPU, the machine is too busy for the
/// 1 ms bounds.
const MAX_CONTENTION: f64 = 0.05;

#[test]
fn record_play_record_round_trip() {
    let Some(python) = setup(file!()) else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let started = Instant::now();
    let dir = temp_dir("dds_roundtrip");
    let first = dir.join("first");
    let second = dir.join("second");
    let topics = ["/bag_rt/joints", "/bag_rt/status", "/bag_rt/chatter"];

    // 1. rclpy publishes for 2 s; the recorder records the three topics by name.
    const DOMAIN_A: u16 = 61;
    let mut args = vec!["record", "-o", first.to_str().unwrap(), "--topics"];
    args.extend(topics);
    let mut recorder = wagon_bag(&args, DOMAIN_A);
    let mut publisher = peer(
        &python,
        &[
            "publish",
            "/bag_rt",
            "--duration",
            "2",
            "--wait-subscribers",
            "20",
        ],
        DOMAIN_A,
    );
    let subscribers = wait_json(
        &publisher,
        Duration::from_secs(30),
        "publisher ready",
        |v| v.get("ready").map(|_| v["subscribers"].clone()),
    );
    for t in topics {
        assert_eq!(
            subscribers[t], 1,
            "the recorder subscribed to {t}: {subscribers}"
        );
    }
    let sent = wait_json(&publisher, Duration::from_secs(30), "publisher done", |v| {
        v.get("sent").cloned()
    });
    expect_success(&mut publisher, Duration::from_secs(10), "rclpy publisher");
    let (rss, hwm) = memory_kib(recorder.id());
    recorder.signal("-INT");
    expect_success(&mut recorder, Duration::from_secs(20), "first recorder");
    assert!(
        recorder.stdout().contains(first.to_str().unwrap()),
        "the recorder says where the bag is: {}",
        recorder.stdout()
    );
    eprintln!("first recorder: VmRSS {rss} KiB, VmHWM {hwm} KiB before the signal");

    let bag1 = Bag::open(&first).unwrap();
    bag1.verify().unwrap();
    let m1 = messages_by_topic(&bag1);
    for t in topics {
        let n = sent[t].as_u64().unwrap();
        assert!(n > 0, "{t}: rclpy sent nothing: {sent}");
        assert_eq!(
            m1[t].len() as u64,
            n,
            "{t}: the recorder has every message rclpy sent (sent {sent})"
        );
        let info = bag1.topic(t).unwrap();
        assert_eq!(info.message_count, n);
        assert!(
            info.type_description_hash.starts_with("RIHS01_"),
            "{t}: type hash {:?}",
            info.type_description_hash
        );
        let qos = info.qos().unwrap();
        assert_eq!(qos.len(), 1, "{t}: one publisher's offered QoS");
        let want = if t.ends_with("status") {
            wagon_bag::qos::Reliability::BestEffort
        } else {
            wagon_bag::qos::Reliability::Reliable
        };
        assert_eq!(qos[0].reliability, want, "{t}");
    }
    assert_eq!(
        bag1.topic(topics[0]).unwrap().type_name,
        "sensor_msgs/msg/JointState"
    );
    assert!(bag1
        .topic(topics[0])
        .unwrap()
        .definition
        .contains("MSG: std_msgs/Header"));
    assert_eq!(
        bag1.topic(topics[2]).unwrap().type_name,
        "std_msgs/msg/String"
    );
    // In the order rclpy published them, none missing.
    let frames: Vec<String> = m1[topics[0]]
        .iter()
        .map(|m| joint_state_frame(&m.data))
        .collect();
    let want: Vec<String> = (0..frames.len()).map(|k| format!("tick {k}")).collect();
    assert_eq!(frames, want);
    let status: Vec<String> = m1[topics[1]].iter().map(|m| std_string(&m.data)).collect();
    let want: Vec<String> = (0..status.len()).map(|k| format!("status {k}")).collect();
    assert_eq!(status, want);
    for m in &m1[topics[0]] {
        assert!(
            m.publish_time <= m.log_time && m.log_time - m.publish_time < 1_000_000_000,
            "publish time = rclpy's source timestamp, before the receive time: {m:?}"
        );
    }

    // 2. Play it while a second recorder (--all) records, on another domain.
    const DOMAIN_B: u16 = 62;
    let mut recorder2 = wagon_bag(
        &["record", "-o", second.to_str().unwrap(), "--all"],
        DOMAIN_B,
    );
    wait_stderr(&recorder2, "recording into", Duration::from_secs(20));
    let (player, contention) = cpu_contention(|| {
        let mut player = wagon_bag(
            &[
                "play",
                first.to_str().unwrap(),
                "--wait-for-subscribers",
                "20",
            ],
            DOMAIN_B,
        );
        expect_success(&mut player, Duration::from_secs(60), "player");
        player
    });
    assert!(
        !player.stderr().contains("starting without subscribers"),
        "the player found the recorder's subscriptions:\n{}",
        player.stderr()
    );
    let total: u64 = topics.iter().map(|t| m1[*t].len() as u64).sum();
    assert!(
        player
            .stdout()
            .contains(&format!("played {total} messages on 3 topics")),
        "{}",
        player.stdout()
    );
    recorder2.signal("-TERM");
    expect_success(&mut recorder2, Duration::from_secs(20), "second recorder");

    let bag2 = Bag::open(&second).unwrap();
    bag2.verify().unwrap();
    let m2 = messages_by_topic(&bag2);
    assert_eq!(
        m2.keys().collect::<Vec<_>>(),
        m1.keys().collect::<Vec<_>>(),
        "--all recorded the played topics and no ROS internals"
    );
    // Timing: each message's offset from the bag's first message, in the second recording
    // against the first. Two errors are measured: the player's own send time (its source
    // timestamp, the publish time in the second bag; the player's first send is its time zero)
    // and the receive time (log time). Both first receptions carry a latency of their own (a
    // first reliable sample may wait for a repair, 3.8 ms in one CI run), which would shift every
    // receive offset alike; so the receive offsets are compared after removing their median
    // difference, and what is measured is the timing between messages.
    let (t1, t2) = (bag1.start_time() as i64, bag2.start_time() as i64);
    let p2 = m2.values().flatten().map(|m| m.publish_time).min().unwrap() as i64;
    let mut send_err = Vec::new();
    let mut receive_diff = Vec::new();
    for t in topics {
        assert_eq!(m2[t].len(), m1[t].len(), "{t}: message count");
        for (i, (a, b)) in m1[t].iter().zip(&m2[t]).enumerate() {
            assert_eq!(a.data, b.data, "{t} message {i}: bytes");
            let want = a.log_time as i64 - t1;
            send_err.push(((b.publish_time as i64 - p2) - want).abs());
            receive_diff.push((b.log_time as i64 - t2) - want);
        }
        let q1 = bag1.topic(t).unwrap().qos().unwrap()[0].reliability;
        let q2 = bag2.topic(t).unwrap().qos().unwrap()[0].reliability;
        assert_eq!(q1, q2, "{t}: replayed with the recorded reliability");
        assert_eq!(
            bag2.topic(t).unwrap().type_description_hash,
            bag1.topic(t).unwrap().type_description_hash
        );
    }
    let receive_shift = {
        let mut d = receive_diff.clone();
        d.sort_unstable();
        d[d.len() / 2]
    };
    let mut receive_err: Vec<i64> = receive_diff
        .iter()
        .map(|d| (d - receive_shift).abs())
        .collect();
    let stats = |v: &mut Vec<i64>| {
        v.sort_unstable();
        let q = |p: f64| v[((v.len() - 1) as f64 * p) as usize];
        (q(0.5), q(0.9), q(0.99), *v.last().unwrap())
    };
    let within = |v: &[i64]| v.iter().filter(|&&e| e <= TIMING_TOLERANCE_NS).count();
    let (send_within, receive_within) = (within(&send_err), within(&receive_err));
    let send = stats(&mut send_err);
    let receive = stats(&mut receive_err);
    let us = |(a, b, c, d): (i64, i64, i64, i64)| {
        format!(
            "p50 {:.0} µs, p90 {:.0} µs, p99 {:.0} µs, max {:.0} µs",
            a as f64 / 1e3,
            b as f64 / 1e3,
            c as f64 / 1e3,
            d as f64 / 1e3
        )
    };
    let n = send_err.len();
    eprintln!(
        "replay timing of {n} messages against the first recording (offsets from the first message):\n  \
         sent (player's stamps): {}; {send_within}/{n} within 1 ms\n  \
         received (log time):    {}; {receive_within}/{n} within 1 ms (after a common shift of {:.0} µs)\n  test took {:.1} s",
        us(send),
        us(receive),
        receive_shift as f64 / 1e3,
        started.elapsed().as_secs_f64()
    );
    // The player keeps the recorded timing to well within 1 ms; what it cannot help is a thread
    // (player, DDS event loops) waiting for a CPU for milliseconds when other processes keep the
    // two cores busy. So the 1 ms bounds apply when the CPUs were free during the replay (tasks
    // waited for a CPU less than 5 % of the time (a run with 7 % missed the 1 ms p99), /proc/pressure/cpu); under contention only
    // the bound on every message is checked, and the test says so.
    let loaded = contention.is_some_and(|c| c > MAX_CONTENTION);
    eprintln!(
        "  CPU contention during the replay: {}",
        contention.map_or("unknown (no /proc/pressure/cpu)".to_string(), |c| format!(
            "some task waited for a CPU {:.0} % of the time{}",
            c * 100.0,
            if loaded {
                " (busy machine: only the medians are held, 1 ms sent, 3 ms received)"
            } else {
                ""
            }
        ))
    );
    if !loaded {
        assert!(
            send.2 <= TIMING_TOLERANCE_NS,
            "player send times: {}",
            us(send)
        );
        assert!(
            receive.1 <= TIMING_TOLERANCE_NS,
            "receive times: {}",
            us(receive)
        );
        assert!(
            send.3 <= OUTLIER_BOUND_NS && receive.3 <= OUTLIER_BOUND_NS,
            "no message off by more than {} ms: sent {}, received {}",
            OUTLIER_BOUND_NS / 1_000_000,
            us(send),
            us(receive)
        );
    } else {
        // Busy: the typical message still keeps its time; no message is off by a retransmission
        // or a wrong schedule (hundreds of ms).
        assert!(
            send.0 <= TIMING_TOLERANCE_NS && receive.0 <= BUSY_RECEIVE_MEDIAN_NS,
            "median errors: sent {}, received {}",
            us(send),
            us(receive)
        );
        assert!(
            send.3 <= BUSY_BOUND_NS && receive.3 <= BUSY_BOUND_NS,
            "sent {}, received {}",
            us(send),
            us(receive)
        );
    }

    // Both bags open in the Python readers.
    for bag in [&first, &second] {
        let v = python_readers(&python, bag);
        assert_eq!(v["rosbags"]["message_count"], total, "{v}");
        for t in topics {
            assert_eq!(v["rosbags"]["read_counts"][t], m1[t].len(), "{t}");
            assert_eq!(v["mcap"]["counts"][t], m1[t].len(), "{t}");
        }
        assert_eq!(v["rosbags"]["first"][topics[2]]["msg"]["data"], "chatter 0");
        assert_eq!(
            v["mcap"]["first"][topics[0]]["msg"]["header"]["frame_id"],
            "tick 0"
        );
    }
}

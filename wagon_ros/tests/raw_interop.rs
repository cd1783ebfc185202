//! `wagon_ros::raw` against real rclpy (Fast DDS) peers: serialized samples in (byte for byte
//! as rclpy serializes them, with source and receive times), serialized samples out (CDR little
//! and big endian, decoded by a stock rclpy subscriber), discovery of topics with the QoS their
//! publishers offer (compared with what rclpy, and so rosbag2, reports) and raw readers listed
//! under their node.
//!
//! These tests open DDS, which multicasts on every interface, so they only run inside a private
//! network namespace with loopback only, and say so:
//!
//! ```text
//! unshare -rn sh -c 'ip link set lo up; ip link set lo multicast on; \
//!     WAGON_NETNS=1 exec cargo test -p wagon_ros --test raw_interop'
//! ```
//!
//! Without `WAGON_NETNS=1` they pass as skipped; with it, they refuse to run if any interface
//! other than loopback is visible. The rclpy peer is `tests/python/raw_peer.py`, run with
//! `$WAGON_PYTHON`, `$WAGON_VENV/bin/python` or `<workspace>/.venv/bin/python`; when that is
//! missing they skip, unless `WAGON_REQUIRE_RCLPY=1` makes it a failure. Each test uses its own
//! ROS domain.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::Value;
use wagon_msgs::msg::JointState;
use wagon_ros::raw::{
    self, discover_topics, DiscoveredTopic, QosDurability, QosHistory, QosLiveliness,
    QosReliability, RawMessage, RawPublisher, RawSubscription, RmwDuration,
};
use wagon_ros::ros2_client::qos::{Durability, History, WhenFull};
use wagon_ros::ros2_client::{Context, NodeName, QosProfile};
use wagon_ros::RosEnv;

/// One DDS scenario at a time: the two cores.
static SERIAL: Mutex<()> = Mutex::new(());

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The python to run the peer with, or `None` (test skipped) with the reason printed.
fn setup() -> Option<PathBuf> {
    if !wagon_ros::testing::in_private_netns(file!()) {
        return None;
    }
    wagon_ros::testing::rclpy_python(env!("CARGO_MANIFEST_DIR"))
}

/// A running rclpy peer; killed when dropped.
struct Peer {
    child: Child,
    lines: Receiver<String>,
}

impl Peer {
    fn start(python: &Path, domain: u16, args: &[&str]) -> Peer {
        let script = workspace().join("tests/python/raw_peer.py");
        let mut cmd = Command::new(python);
        cmd.arg(script)
            .args(args)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .env_remove("ROS_LOCALHOST_ONLY")
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        let mut child = cmd.spawn().expect("start the rclpy peer");
        let out = child.stdout.take().unwrap();
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Peer { child, lines: rx }
    }

    fn parse(line: &str) -> Value {
        serde_json::from_str(line).unwrap_or_else(|e| panic!("peer line {line:?}: {e}"))
    }

    /// The next JSON line, waiting at most `timeout`.
    fn next_json(&self, timeout: Duration) -> Value {
        let line = self
            .lines
            .recv_timeout(timeout)
            .unwrap_or_else(|e| panic!("rclpy peer said nothing within {timeout:?}: {e}"));
        Self::parse(&line)
    }

    /// Lines already printed, without waiting.
    fn ready_lines(&self) -> Vec<Value> {
        self.lines.try_iter().map(|l| Self::parse(&l)).collect()
    }

    /// Waits for the peer to exit by itself.
    fn wait(&mut self, timeout: Duration) -> i32 {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.code().unwrap_or(-1);
            }
            assert!(
                Instant::now() < deadline,
                "rclpy peer still running after {timeout:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn running(&mut self) -> bool {
        self.child.try_wait().unwrap().is_none()
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn context(domain: u16) -> Context {
    RosEnv {
        domain_id: domain,
        localhost_only: false,
        security: None,
    }
    .context()
    .expect("DDS context")
}

/// rclpy's default: reliable, volatile, keep last 10 (here deeper, to keep every sample).
fn reliable(depth: usize) -> QosProfile {
    QosProfile::subscription_default()
        .reliability_reliable(WhenFull::Wait(Duration::from_millis(500)))
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

#[derive(Debug, serde::Deserialize)]
struct StdString {
    data: String,
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

/// (a) rclpy publishes; the raw subscription gets rclpy's serialized bytes, with times.
#[test]
fn rclpy_samples_arrive_as_rosbag2_stores_them() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    const DOMAIN: u16 = 31;
    let ctx = context(DOMAIN);
    let chatter = RawSubscription::new(
        &ctx,
        None,
        "/raw_a/chatter",
        "std_msgs/msg/String",
        &reliable(100),
    )
    .unwrap();
    let joints = RawSubscription::new(
        &ctx,
        None,
        "/raw_a/joints",
        "sensor_msgs/msg/JointState",
        &reliable(100),
    )
    .unwrap();
    assert_eq!(chatter.topic_name(), "/raw_a/chatter");
    assert_eq!(joints.type_name(), "sensor_msgs/msg/JointState");

    // A separate rclpy process taking the same samples raw, as `ros2 bag record` does: the
    // reference bytes.
    let recorder = Peer::start(&python, DOMAIN, &["--timeout", "40", "rawsub", "/raw_a"]);
    assert_eq!(recorder.next_json(Duration::from_secs(40))["ready"], true);
    let peer = Peer::start(&python, DOMAIN, &["--timeout", "30", "talk", "/raw_a"]);
    assert_eq!(peer.next_json(Duration::from_secs(40))["ready"], true);

    // What the rclpy raw subscriptions took (the bytes rosbag2 stores) and the talker's clock
    // at publish, by (topic, data or frame_id).
    let mut reference: BTreeMap<(String, String), Vec<u8>> = BTreeMap::new();
    let mut stamps: BTreeMap<(String, String), i64> = BTreeMap::new();
    let mut got_chatter: Vec<(String, RawMessage)> = Vec::new();
    let mut got_joints: Vec<(String, RawMessage)> = Vec::new();
    let key = |topic: &str, k: &str| (topic.to_string(), k.to_string());
    // Until 8 samples per topic were also taken by the rclpy recorder (which may match the
    // talker later than we do) and reported by the talker.
    let compared = |got: &[(String, RawMessage)],
                    topic: &str,
                    reference: &BTreeMap<(String, String), Vec<u8>>,
                    stamps: &BTreeMap<(String, String), i64>| {
        got.iter()
            .filter(|(k, _)| {
                reference.contains_key(&key(topic, k)) && stamps.contains_key(&key(topic, k))
            })
            .count()
    };
    let deadline = Instant::now() + Duration::from_secs(30);
    while (compared(&got_chatter, "/raw_a/chatter", &reference, &stamps) < 8
        || compared(&got_joints, "/raw_a/joints", &reference, &stamps) < 8)
        && Instant::now() < deadline
    {
        if let Some(m) = chatter.take_timeout(Duration::from_millis(20)).unwrap() {
            got_chatter.push((m.decode::<StdString>().unwrap().data, m));
        }
        if let Some(m) = joints.take_timeout(Duration::from_millis(20)).unwrap() {
            got_joints.push((m.decode::<JointState>().unwrap().header.frame_id, m));
        }
        for v in peer.ready_lines() {
            if let (Some(t), Some(k)) = (v["topic"].as_str(), v["key"].as_str()) {
                stamps.insert(key(t, k), v["stamp_ns"].as_i64().unwrap());
            }
        }
        for v in recorder.ready_lines() {
            if let (Some(t), Some(k)) = (v["topic"].as_str(), v["key"].as_str()) {
                reference.insert(key(t, k), unhex(v["hex"].as_str().unwrap()));
            }
        }
    }
    let (nc, nj) = (
        compared(&got_chatter, "/raw_a/chatter", &reference, &stamps),
        compared(&got_joints, "/raw_a/joints", &reference, &stamps),
    );
    assert!(
        nc >= 8 && nj >= 8,
        "samples from rclpy also taken by the rclpy recorder: {nc} of {} on chatter, {nj} of \
         {} on joints",
        got_chatter.len(),
        got_joints.len()
    );
    let bangs = |n: u64| "!".repeat((n % 4) as usize);
    let n_of = |s: &str, prefix: &str| -> u64 {
        s.strip_prefix(prefix)
            .unwrap_or_else(|| panic!("unexpected {s:?}"))
            .trim_end_matches('!')
            .parse()
            .unwrap()
    };
    let mut lengths = std::collections::BTreeSet::new();
    let mut previous_seq = i64::MIN;
    for (k, m) in &got_chatter {
        assert_eq!(&m.data[..4], &[0x00, 0x01, 0x00, 0x00], "CDR_LE header");
        assert_eq!(m.representation(), [0x00, 0x01]);
        // Decoded with the CDR deserializer ros2-client uses.
        let s: StdString = ros2_client_cdr(m.body());
        assert_eq!(&s.data, k);
        let n = n_of(&s.data, "hello ");
        assert_eq!(s.data, format!("hello {n}{}", bangs(n)));
        if let Some(bytes) = reference.get(&key("/raw_a/chatter", k)) {
            assert_eq!(
                &m.data[..],
                &bytes[..],
                "{k:?}: the bytes an rclpy raw subscription (so rosbag2) gets"
            );
            lengths.insert(s.data.len() % 4);
        }
        let src = m.source_timestamp_ns.expect("source timestamp");
        if let Some(stamp_ns) = stamps.get(&key("/raw_a/chatter", k)) {
            assert!(
                (src - stamp_ns).abs() < 500_000_000,
                "source time {src} vs rclpy clock {stamp_ns}"
            );
        }
        assert!(m.received_ns >= src - 50_000_000, "received before sent?");
        assert!(m.received_ns - src < 10_000_000_000, "received 10 s late?");
        assert!(m.sequence_number > previous_seq);
        previous_seq = m.sequence_number;
        assert_eq!(m.writer_guid, got_chatter[0].1.writer_guid);
    }
    assert_eq!(lengths.len(), 4, "compared strings end on every alignment");
    for (k, m) in &got_joints {
        assert_eq!(&m.data[..4], &[0x00, 0x01, 0x00, 0x00], "CDR_LE header");
        let js: JointState = ros2_client_cdr(m.body());
        assert_eq!(&js.header.frame_id, k);
        let n = n_of(k, "joint ");
        assert_eq!(js.header.frame_id, format!("joint {n}{}", bangs(n)));
        assert_eq!(js.name, ["coach", "bogie"]);
        assert_eq!(js.position, [0.5 * n as f64, -1.25]);
        assert_eq!(js.velocity, [n as f64]);
        assert!(js.effort.is_empty());
        assert_eq!(m.decode::<JointState>().unwrap(), js);
        let stamp = js.header.stamp.to_nanos();
        let src = m.source_timestamp_ns.expect("source timestamp");
        assert!(
            (src - stamp).abs() < 500_000_000,
            "source time {src} vs header stamp {stamp} (rclpy clock)"
        );
        if let Some(bytes) = reference.get(&key("/raw_a/joints", k)) {
            assert_eq!(&m.data[..], &bytes[..], "{k:?}: rclpy's raw bytes");
        }
        assert_eq!(m.writer_guid, got_joints[0].1.writer_guid);
    }
    assert_ne!(got_chatter[0].1.writer_guid, got_joints[0].1.writer_guid);
    eprintln!(
        "received {} + {} samples ({nc} + {nj} compared with rclpy's); e.g. {:02x?}",
        got_chatter.len(),
        got_joints.len(),
        &got_chatter.last().unwrap().1.data[..]
    );
}

/// Decodes a CDR_LE body with RustDDS's `CDRDeserializerAdapter`, as ros2-client's
/// `Subscription` does.
fn ros2_client_cdr<M: serde::de::DeserializeOwned + 'static>(body: &[u8]) -> M {
    use wagon_ros::ros2_client::dds::rustdds::{
        no_key::DeserializerAdapter, CDRDeserializerAdapter, RepresentationIdentifier,
    };
    CDRDeserializerAdapter::<M>::from_bytes(body, RepresentationIdentifier::CDR_LE)
        .expect("CDR decodes")
}

/// A std_msgs/String by hand: header, u32 length (with the NUL), chars, NUL, padding to 4.
fn hand_built_string(s: &str, big_endian: bool) -> Vec<u8> {
    let mut out = if big_endian {
        vec![0x00, 0x00, 0x00, 0x00]
    } else {
        vec![0x00, 0x01, 0x00, 0x00]
    };
    let len = (s.len() + 1) as u32;
    out.extend_from_slice(&if big_endian {
        len.to_be_bytes()
    } else {
        len.to_le_bytes()
    });
    out.extend_from_slice(s.as_bytes());
    out.push(0);
    while (out.len() - 4) % 4 != 0 {
        out.push(0);
    }
    out
}

/// (b) Serialized bytes published raw reach a stock rclpy subscriber, in both byte orders.
#[test]
fn raw_publisher_reaches_rclpy() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    const DOMAIN: u16 = 32;
    let ctx = context(DOMAIN);
    let publisher = RawPublisher::new(
        &ctx,
        None,
        "/raw_b/chatter",
        "std_msgs/msg/String",
        &reliable(10),
    )
    .unwrap();
    let little = hand_built_string("hello raw", false);
    assert_eq!(little.len(), 4 + 4 + 12);
    let big = hand_built_string("hello big endian", true);

    // Refusals name what is wrong.
    let mut xcdr2 = little.clone();
    xcdr2[1] = 0x07;
    let e = publisher.publish(&xcdr2).unwrap_err().to_string();
    assert!(e.contains("XCDR2_LE") && e.contains("00 07"), "{e}");
    let mut pl = little.clone();
    pl[1] = 0x03;
    let e = publisher.publish(&pl).unwrap_err().to_string();
    assert!(e.contains("PL_CDR_LE"), "{e}");
    assert!(publisher.publish(&[0, 1]).is_err());

    let mut peer = Peer::start(
        &python,
        DOMAIN,
        &["--timeout", "30", "listen", "/raw_b/chatter", "--want", "2"],
    );
    assert_eq!(peer.next_json(Duration::from_secs(40))["ready"], true);
    let deadline = Instant::now() + Duration::from_secs(35);
    while peer.running() && Instant::now() < deadline {
        publisher.publish(&little).unwrap();
        publisher
            .publish_at(&big, Some(raw::system_now_ns()))
            .unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    let code = peer.wait(Duration::from_secs(5));
    let got: Vec<String> = peer
        .ready_lines()
        .iter()
        .filter_map(|v| v["data"].as_str().map(str::to_string))
        .collect();
    assert_eq!(code, 0, "rclpy received only {got:?}");
    assert!(got.contains(&"hello raw".to_string()), "{got:?}");
    assert!(got.contains(&"hello big endian".to_string()), "{got:?}");
}

fn find<'a>(topics: &'a [DiscoveredTopic], name: &str) -> Option<&'a DiscoveredTopic> {
    topics
        .iter()
        .find(|t| t.name == name && !t.publishers.is_empty())
}

/// (c) Discovery lists rclpy's topics with types, offered QoS and type hash, as rclpy (and so
/// rosbag2) reports them.
#[test]
fn discovery_reports_offered_qos() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    const DOMAIN: u16 = 33;
    let ctx = context(DOMAIN);
    let offer = Peer::start(&python, DOMAIN, &["--timeout", "40", "offer", "/raw_c"]);
    assert_eq!(offer.next_json(Duration::from_secs(40))["ready"], true);
    let deadline = Instant::now() + Duration::from_secs(30);
    let topics = loop {
        let topics = discover_topics(&ctx);
        if find(&topics, "/raw_c/best_effort").is_some()
            && find(&topics, "/raw_c/reliable7").is_some()
        {
            break topics;
        }
        assert!(
            Instant::now() < deadline,
            "topics not discovered: {:?}",
            topics.iter().map(|t| &t.name).collect::<Vec<_>>()
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    for t in &topics {
        assert!(t.name.starts_with('/'), "{t:?}");
        assert!(t.dds_name.starts_with("rt/"), "{t:?}");
        assert!(t.type_name.contains("/msg/"), "{t:?}");
    }
    assert!(topics.iter().any(|t| t.name == "/rosout"));
    let be = find(&topics, "/raw_c/best_effort").unwrap();
    let rel = find(&topics, "/raw_c/reliable7").unwrap();
    for t in [be, rel] {
        assert_eq!(t.type_name, "std_msgs/msg/String");
        assert_eq!(t.dds_type_name, "std_msgs::msg::dds_::String_");
        assert_eq!(t.publishers.len(), 1, "{t:?}");
    }
    let q = be.publishers[0].qos;
    assert_eq!(q.reliability, QosReliability::BestEffort);
    assert_eq!(q.durability, QosDurability::Volatile);
    assert_eq!(q.deadline, RmwDuration::INFINITE);
    assert_eq!(q.lifespan, RmwDuration::INFINITE);
    assert_eq!(q.liveliness, QosLiveliness::Automatic);
    assert_eq!(q.liveliness_lease_duration, RmwDuration::INFINITE);
    let q = rel.publishers[0].qos;
    assert_eq!(q.reliability, QosReliability::Reliable);
    assert_eq!(q.durability, QosDurability::TransientLocal);
    assert_eq!(
        q.deadline,
        RmwDuration {
            sec: 1,
            nsec: 500_000_000
        }
    );
    assert_eq!(
        q.lifespan,
        RmwDuration {
            sec: 2,
            nsec: 250_000_000
        }
    );
    assert_eq!(q.liveliness, QosLiveliness::Automatic);
    assert_eq!(q.liveliness_lease_duration, RmwDuration { sec: 3, nsec: 0 });
    // DDS discovery does not carry history: unknown, depth 0 (as rmw reports it to rosbag2).
    assert_eq!(q.history, QosHistory::Unknown);
    assert_eq!(q.depth, 0);
    eprintln!(
        "user data: {:?}",
        String::from_utf8_lossy(&rel.publishers[0].user_data)
    );
    let hash = rel
        .type_hash()
        .expect("Kilted announces typehash= in USER_DATA");
    assert!(
        hash.starts_with("RIHS01_") && hash.len() == 7 + 64,
        "type hash {hash:?}"
    );
    assert_eq!(be.type_hash(), Some(hash));
    eprintln!("reliable7 offers: {:?}", rel.offered_qos());

    // The same publishers as a second rclpy process sees them (what rosbag2 records).
    let mut info = Peer::start(
        &python,
        DOMAIN,
        &[
            "--timeout",
            "30",
            "pubinfo",
            "/raw_c/best_effort",
            "/raw_c/reliable7",
        ],
    );
    let seen = info.next_json(Duration::from_secs(50));
    assert_eq!(info.wait(Duration::from_secs(10)), 0);
    for t in [be, rel] {
        let pubs = seen[&t.name].as_array().unwrap();
        assert_eq!(pubs.len(), 1, "{seen}");
        let r = &pubs[0];
        let q = t.publishers[0].qos;
        assert_eq!(r["type"], "std_msgs/msg/String");
        assert_eq!(
            r["type_hash"],
            t.publishers[0].type_hash.as_deref().unwrap()
        );
        let rq = &r["qos"];
        let ns = |d: RmwDuration| (d.sec * 1_000_000_000 + d.nsec) as i64;
        assert_eq!(
            (
                rq["history"].as_i64().unwrap(),
                rq["depth"].as_u64().unwrap()
            ),
            (q.history.rmw_number(), q.depth),
            "{}: history/depth as rclpy reports them: {rq}",
            t.name
        );
        assert_eq!(rq["reliability"], q.reliability.rmw_number(), "{rq}");
        assert_eq!(rq["durability"], q.durability.rmw_number(), "{rq}");
        assert_eq!(rq["liveliness"], q.liveliness.rmw_number(), "{rq}");
        assert_eq!(rq["deadline_ns"], ns(q.deadline), "{rq}");
        assert_eq!(rq["lifespan_ns"], ns(q.lifespan), "{rq}");
        assert_eq!(rq["lease_ns"], ns(q.liveliness_lease_duration), "{rq}");
    }
}

/// Re-publishes `raw::participant_entities_info` on `ros_discovery_info` (what the node
/// announcer should do) until `stop`.
fn announce(ctx: &Context, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<()> {
    use wagon_ros::ros2_client::builtin_topics::ros_discovery;
    use wagon_ros::ros2_client::dds::rustdds::TopicKind;
    let participant = ctx.domain_participant();
    let topic = participant
        .create_topic(
            ros_discovery::TOPIC_NAME.to_string(),
            ros_discovery::TYPE_NAME.to_string(),
            &ros_discovery::QOS_PUB,
            TopicKind::NoKey,
        )
        .unwrap();
    let writer = participant
        .create_publisher(&ros_discovery::QOS_PUB)
        .unwrap()
        .create_datawriter_no_key_cdr::<wagon_ros::ros2_client::entities_info::ParticipantEntitiesInfo>(
            &topic,
            Some(ros_discovery::QOS_PUB.clone()),
        )
        .unwrap();
    let ctx = ctx.clone();
    std::thread::spawn(move || {
        while !stop.load(Ordering::Relaxed) {
            let _ = writer.write(raw::participant_entities_info(&ctx), None);
            std::thread::sleep(Duration::from_millis(300));
        }
    })
}

/// (e) A raw subscription and publisher created with a node are listed under it (`ros2 node
/// info`) once `participant_entities_info` is what the process announces.
#[test]
fn raw_endpoints_listed_under_their_node() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    const DOMAIN: u16 = 34;
    let ctx = context(DOMAIN);
    let node = ctx
        .new_node(
            NodeName::new("/", "wagon_raw_recorder").unwrap(),
            wagon_ros::node::node_options(),
        )
        .unwrap();
    let sub = RawSubscription::new(
        &ctx,
        Some(&node),
        "/raw_e/chatter",
        "std_msgs/msg/String",
        &reliable(10),
    )
    .unwrap();
    let publisher = RawPublisher::new(
        &ctx,
        Some(&node),
        "/raw_e/echo",
        "std_msgs/msg/String",
        &reliable(10),
    )
    .unwrap();
    let info = raw::participant_entities_info(&ctx);
    let json = serde_json::to_value(info.nodes()).unwrap();
    let me = json
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["node_name"] == "wagon_raw_recorder")
        .expect("node in the entities info");
    assert!(me["reader_gid_seq"]
        .as_array()
        .unwrap()
        .contains(&serde_json::to_value(sub.gid()).unwrap()));
    assert!(me["writer_gid_seq"]
        .as_array()
        .unwrap()
        .contains(&serde_json::to_value(publisher.gid()).unwrap()));

    let stop = Arc::new(AtomicBool::new(false));
    let announcer = announce(&ctx, stop.clone());
    let mut peer = Peer::start(
        &python,
        DOMAIN,
        &[
            "--timeout",
            "30",
            "nodeinfo",
            "/wagon_raw_recorder",
            "/raw_e/chatter",
        ],
    );
    let seen = peer.next_json(Duration::from_secs(50));
    assert_eq!(peer.wait(Duration::from_secs(10)), 0);
    stop.store(true, Ordering::Relaxed);
    announcer.join().unwrap();
    assert_eq!(seen["found"], true, "{seen}");
    assert!(
        seen["publishers"]
            .as_array()
            .unwrap()
            .contains(&Value::from("/raw_e/echo")),
        "{seen}"
    );
    let sub_gid = serde_json::to_value(sub.gid()).unwrap();
    drop(sub);
    let info = raw::participant_entities_info(&ctx);
    let json = serde_json::to_value(info.nodes()).unwrap();
    let me = json
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["node_name"] == "wagon_raw_recorder")
        .unwrap()
        .clone();
    assert!(
        !me["reader_gid_seq"].as_array().unwrap().contains(&sub_gid),
        "dropped reader still listed: {me}"
    );
}

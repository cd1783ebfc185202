//! Writing a bag and reading it back: topics, counts, bytes, times, metadata.yaml.

mod common;

use common::*;
use wagon_bag::{
    format_info, Bag, BagError, BagMetadata, BagWriter, Compression, InfoTimeZone, Qos,
    ReadOptions, TopicSpec, WriterOptions, DEFAULT_CHUNK_SIZE,
};

fn check_round_trip(compression: Compression, chunk_size: u64) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run1");
    let written = write_sample(&dir, 400, compression, chunk_size);

    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["metadata.yaml", "run1_0.mcap"]);

    let bag = Bag::open(&dir).unwrap();
    assert_eq!(bag.message_count(), written.messages.len() as u64);
    assert_eq!(bag.start_time(), log_time(0));
    assert_eq!(bag.end_time(), log_time(399));
    assert_eq!(bag.duration(), 399 * STEP_NS);
    assert_eq!(bag.storage_identifier(), "mcap");
    assert_eq!(bag.ros_distro(), "kilted");
    assert_eq!(bag.compression(), ("", ""));
    assert_eq!(
        bag.chunk_compressions(),
        [compression.mcap_name().to_string()]
    );
    assert!(bag.libraries()[0].starts_with("wagon_bag 0.1.0 (mcap-rust/"));
    let topics: Vec<(&str, &str, u64)> = bag
        .topics()
        .iter()
        .map(|t| (t.name.as_str(), t.type_name.as_str(), t.message_count))
        .collect();
    assert_eq!(
        topics,
        [
            ("/clock", "rosgraph_msgs/msg/Clock", 400),
            ("/wagon/state", "sensor_msgs/msg/JointState", 400),
            ("/coach/accelerometer", "sensor_msgs/msg/Imu", 400),
            ("/actuator/force", "geometry_msgs/msg/WrenchStamped", 400),
            ("/ride/comfort", "diagnostic_msgs/msg/DiagnosticArray", 40),
            ("/chatter", "std_msgs/msg/String", 40),
        ]
    );
    let state = bag.topic("/wagon/state").unwrap();
    assert_eq!(state.serialization_format, "cdr");
    assert_eq!(state.definition_encoding, "ros2msg");
    assert_eq!(
        state.definition,
        wagon_msgs::msg::ros2msg_definition("sensor_msgs/msg/JointState").unwrap()
    );
    assert_eq!(
        state.type_description_hash,
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
    );
    assert_eq!(state.qos().unwrap(), [Qos::reliable_volatile(100)]);
    assert_eq!(
        bag.topic("/chatter").unwrap().type_description_hash,
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
    );

    // Every message, its bytes and both times, in log-time order (= write order here).
    let read: Vec<_> = bag.messages().map(|m| m.unwrap()).collect();
    assert_eq!(read.len(), written.messages.len());
    for (got, want) in read.iter().zip(&written.messages) {
        assert_eq!(&*got.topic, want.0);
        assert_eq!(got.log_time, want.1);
        assert_eq!(got.publish_time, want.2);
        assert_eq!(got.data, want.3);
        assert_eq!(bag.topics()[got.topic_index].name, want.0);
    }
    // Sequence numbers count per channel from 1.
    let seqs: Vec<u32> = read
        .iter()
        .filter(|m| &*m.topic == "/ride/comfort")
        .map(|m| m.sequence)
        .collect();
    assert_eq!(seqs, (1..=40).collect::<Vec<u32>>());
    bag.verify().unwrap();

    // Topic and time filters.
    let some: Vec<_> = bag
        .messages_with(ReadOptions {
            topics: Some(["/clock".to_string()].into()),
            start: Some(log_time(100)),
            end: Some(log_time(200)),
        })
        .map(|m| m.unwrap())
        .collect();
    assert_eq!(some.len(), 100);
    assert!(some.iter().all(|m| &*m.topic == "/clock"));
    assert_eq!(some[0].log_time, log_time(100));

    // metadata.yaml agrees with the file.
    let m = bag.metadata().unwrap();
    assert_eq!(m.version, 9);
    assert_eq!(m.relative_file_paths, ["run1_0.mcap"]);
    assert_eq!(m.files[0].message_count, written.messages.len() as u64);
    assert_eq!(m.files[0].starting_time_ns, log_time(0));
    assert_eq!(m.duration_ns, 399 * STEP_NS);
    let bare = Bag::open(dir.join("run1_0.mcap")).unwrap();
    assert!(bare.metadata().is_none());
    assert_eq!(bare.message_count(), bag.message_count());
    assert_eq!(bare.topics().len(), 6);
    for (a, b) in bare.topics().iter().zip(bag.topics()) {
        assert_eq!(a, b);
    }
}

#[test]
fn round_trip_uncompressed_one_chunk() {
    check_round_trip(Compression::None, DEFAULT_CHUNK_SIZE);
}

#[test]
fn round_trip_zstd_many_chunks() {
    check_round_trip(Compression::Zstd, 8 * 1024);
}

#[test]
fn round_trip_lz4_many_chunks() {
    check_round_trip(Compression::Lz4, 4 * 1024);
}

#[test]
fn chunks_end_at_the_chunk_size() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("chunks");
    write_sample(&dir, 300, Compression::None, 16 * 1024);
    let bag = Bag::open(&dir).unwrap();
    let chunks = bag.chunks();
    // One chunk per topic for the definitions, then message chunks of about 16 KiB.
    let (defs, data): (Vec<_>, Vec<_>) = chunks.iter().partition(|c| c.end_time == 0);
    assert_eq!(defs.len(), 6);
    assert!(data.len() >= 5, "{} chunks", data.len());
    for c in &data[..data.len() - 1] {
        assert!(
            (16 * 1024..16 * 1024 + 2048).contains(&c.uncompressed_size),
            "{c:?}"
        );
    }
    // Chunk time ranges follow each other.
    for w in data.windows(2) {
        assert!(w[0].end_time <= w[1].start_time);
    }
}

#[test]
fn refuses_a_non_empty_directory_unless_told() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("busy");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let e = BagWriter::create(&dir, WriterOptions::default()).unwrap_err();
    assert!(matches!(e, BagError::NotEmpty { .. }), "{e}");
    assert!(e.to_string().contains(&dir.display().to_string()), "{e}");
    assert!(dir.join("notes.txt").exists());
    // An empty existing directory is fine, and so is overwrite.
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    BagWriter::create(&empty, WriterOptions::default())
        .unwrap()
        .finish()
        .unwrap();
    let w = BagWriter::create(
        &dir,
        WriterOptions {
            overwrite: true,
            ..WriterOptions::default()
        },
    )
    .unwrap();
    assert!(!dir.join("notes.txt").exists());
    let m = w.finish().unwrap();
    assert_eq!(m.message_count, 0);
    let bag = Bag::open(&dir).unwrap();
    assert_eq!(bag.message_count(), 0);
    assert!(bag.topics().is_empty());
    assert_eq!(bag.messages().count(), 0);
}

#[test]
fn topics_added_twice() {
    let tmp = tempfile::tempdir().unwrap();
    let mut w = BagWriter::create(tmp.path().join("b"), WriterOptions::default()).unwrap();
    let a = w
        .add_topic(TopicSpec::wagon(&wagon_msgs::topics::CLOCK.info()))
        .unwrap();
    let b = w
        .add_topic(TopicSpec::wagon(&wagon_msgs::topics::CLOCK.info()))
        .unwrap();
    assert_eq!(a, b);
    let e = w
        .add_topic(TopicSpec::new(
            "/clock",
            "std_msgs/msg/String",
            "string data\n",
        ))
        .unwrap_err();
    assert!(e.to_string().contains("already recorded"), "{e}");
    // A type this crate does not know: no hash unless given, no definition is allowed.
    let odd = w
        .add_topic(TopicSpec::new("/odd", "test_msgs/msg/Nothing", ""))
        .unwrap();
    w.write(odd, 5, 4, &[0, 1, 0, 0]).unwrap();
    w.finish().unwrap();
    let bag = Bag::open(tmp.path().join("b")).unwrap();
    let t = bag.topic("/odd").unwrap();
    assert_eq!(t.type_description_hash, "");
    assert_eq!(t.definition_encoding, "");
    assert_eq!(t.qos().unwrap(), []);
}

#[test]
fn dropping_the_writer_finishes_the_bag() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("dropped");
    {
        let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
        write_steps(&mut w, 0..10);
    }
    let bag = Bag::open(&dir).unwrap();
    assert_eq!(bag.topic("/clock").unwrap().message_count, 10);
}

#[test]
fn metadata_yaml_is_what_rosbag2_writes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("meta");
    let mut w = BagWriter::create(
        &dir,
        WriterOptions {
            custom_data: [("controller".to_string(), "pid".to_string())].into(),
            ..WriterOptions::default()
        },
    )
    .unwrap();
    let id = w
        .add_topic(TopicSpec::wagon(&wagon_msgs::topics::CLOCK.info()))
        .unwrap();
    w.write(id, 1_000, 900, &cdr(&wagon_msgs::msg::Clock::default()))
        .unwrap();
    w.write(id, 3_000, 2_900, &cdr(&wagon_msgs::msg::Clock::default()))
        .unwrap();
    w.finish().unwrap();
    let text = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    let expected = "rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 2000
  starting_time:
    nanoseconds_since_epoch: 1000
  message_count: 2
  topics_with_message_count:
    - topic_metadata:
        name: /clock
        type: rosgraph_msgs/msg/Clock
        serialization_format: cdr
        offered_qos_profiles:
          - history: keep_last
            depth: 100
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
      message_count: 2
  compression_format: \"\"
  compression_mode: \"\"
  relative_file_paths:
    - meta_0.mcap
  files:
    - path: meta_0.mcap
      starting_time:
        nanoseconds_since_epoch: 1000
      duration:
        nanoseconds: 2000
      message_count: 2
  custom_data:
    controller: pid
  ros_distro: kilted
";
    assert_eq!(text, expected);
    let m = BagMetadata::from_yaml(&text).unwrap();
    assert_eq!(m.custom_data["controller"], "pid");
}

#[test]
fn info_of_our_bag() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("info");
    write_sample(&dir, 20, Compression::None, DEFAULT_CHUNK_SIZE);
    let bag = Bag::open(&dir).unwrap();
    let text = format_info(&bag, InfoTimeZone::Utc);
    let size = wagon_bag::format_size(bag.size_bytes());
    let expected = format!(
        "
Files:             info_0.mcap
Bag size:          {size}
Storage id:        mcap
ROS Distro:        kilted
Duration:          0.019000000s
Start:             Nov 14 2023 22:13:20.000000000 (1700000000.000000000)
End:               Nov 14 2023 22:13:20.019000000 (1700000000.019000000)
Messages:          84
Topic information: Topic: /actuator/force | Type: geometry_msgs/msg/WrenchStamped | Count: 20 | Serialization Format: cdr
                   Topic: /chatter | Type: std_msgs/msg/String | Count: 2 | Serialization Format: cdr
                   Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 20 | Serialization Format: cdr
                   Topic: /coach/accelerometer | Type: sensor_msgs/msg/Imu | Count: 20 | Serialization Format: cdr
                   Topic: /ride/comfort | Type: diagnostic_msgs/msg/DiagnosticArray | Count: 2 | Serialization Format: cdr
                   Topic: /wagon/state | Type: sensor_msgs/msg/JointState | Count: 20 | Serialization Format: cdr
Service:           0
Service information: 
"
    );
    assert_eq!(text, expected);
    let dir_size: u64 = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum();
    assert_eq!(bag.size_bytes(), dir_size);
}

#[test]
fn slow_topics_reach_the_file_by_time() {
    let tmp = tempfile::tempdir().unwrap();
    let mut w = BagWriter::create(
        tmp.path().join("slow"),
        WriterOptions {
            flush_interval: Some(std::time::Duration::from_millis(30)),
            ..WriterOptions::default()
        },
    )
    .unwrap();
    let id = w
        .add_topic(TopicSpec::wagon(&wagon_msgs::topics::CLOCK.info()))
        .unwrap();
    let data = cdr(&wagon_msgs::msg::Clock::default());
    w.write(id, 1, 1, &data).unwrap();
    assert_eq!(w.flushed_message_count(), 0);
    assert!(!w.flush_if_due().unwrap());
    std::thread::sleep(std::time::Duration::from_millis(40));
    assert!(w.flush_if_due().unwrap());
    assert_eq!(w.flushed_message_count(), 1);
    w.write(id, 2, 2, &data).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(40));
    // The next message finishes the old chunk first.
    w.write(id, 3, 3, &data).unwrap();
    assert_eq!(w.flushed_message_count(), 2);
    w.sync().unwrap();
    assert_eq!(w.flushed_message_count(), 3);
    let m = w.finish().unwrap();
    assert_eq!(m.message_count, 3);
}

/// A directory of several MCAP files (a split bag without metadata.yaml) reads as one bag, its
/// messages merged in log-time order.
#[test]
fn several_files_merge_in_time_order() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    let wa = write_sample(&a, 50, Compression::Zstd, 4 * 1024);
    // The second file has the same topics, at times interleaved with the first's.
    let mut w = BagWriter::create(&b, WriterOptions::default()).unwrap();
    add_sample_topics(&mut w);
    let id = w.topic_id("/clock").unwrap();
    for k in 0..50 {
        w.write(
            id,
            log_time(k) + 500,
            log_time(k),
            &cdr(&wagon_msgs::msg::Clock::default()),
        )
        .unwrap();
    }
    w.finish().unwrap();
    let split = tmp.path().join("split");
    std::fs::create_dir(&split).unwrap();
    std::fs::rename(a.join("a_0.mcap"), split.join("split_0.mcap")).unwrap();
    std::fs::rename(b.join("b_0.mcap"), split.join("split_1.mcap")).unwrap();
    let bag = Bag::open(&split).unwrap();
    assert_eq!(bag.files().len(), 2);
    assert_eq!(bag.message_count(), wa.messages.len() as u64 + 50);
    assert_eq!(bag.topic("/clock").unwrap().message_count, 100);
    let times: Vec<u64> = bag.messages().map(|m| m.unwrap().log_time).collect();
    assert_eq!(times.len(), wa.messages.len() + 50);
    assert!(times.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(bag.end_time(), log_time(49) + 500);
}

//! MCAP writing: `BagWriter::write` of serialized `/wagon/state` messages into a bag directory
//! (uncompressed and zstd chunks, default chunk size), `finish` included, as the recorder does.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use wagon_bag::{BagWriter, Compression, TopicSpec, WriterOptions};
use wagon_msgs::msg::Time;
use wagon_msgs::{topics, wire};

const MESSAGES: u64 = 10_000;

fn bench(c: &mut Criterion) {
    let data = wagon_msgs::cdr::serialize(&wire::wagon_state_message(
        Time::from_nanos(1_000_000),
        [0.01; 6],
        [0.1; 6],
    ))
    .unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let mut group = c.benchmark_group("bag");
    group.throughput(Throughput::Elements(MESSAGES));
    group.sample_size(20);
    for (compression, name) in [
        (Compression::None, "uncompressed"),
        (Compression::Zstd, "zstd"),
    ] {
        group.bench_function(format!("write_10k_wagon_state_{name}"), |b| {
            b.iter_batched(
                || {
                    // The previous iteration's bag is deleted here, outside the timing.
                    let options = WriterOptions {
                        compression,
                        overwrite: true,
                        ..WriterOptions::default()
                    };
                    let mut writer = BagWriter::create(tmp.path().join("bag"), options).unwrap();
                    let id = writer
                        .add_topic(TopicSpec::wagon(&topics::WAGON_STATE.info()))
                        .unwrap();
                    (writer, id)
                },
                |(mut writer, id)| {
                    for k in 0..MESSAGES {
                        let t = k * 1_000_000;
                        writer.write(id, t, t, black_box(&data)).unwrap();
                    }
                    writer.finish().unwrap()
                },
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! CDR encode and decode of the wagon's messages as the nodes do it (`wagon_msgs::wire` builds and
//! parses the standard messages, `wagon_ros::raw` serializes them with the CDR of ros2-client):
//! `/wagon/state` (JointState, 6 bodies) and `/coach/accelerometer` (Imu).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use wagon_msgs::msg::{Imu, JointState, Time};
use wagon_msgs::wire;
use wagon_ros::raw::{deserialize, serialize};

const X: [f64; 6] = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06];
const V: [f64; 6] = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6];

fn bench(c: &mut Criterion) {
    let stamp = Time::from_nanos(12_345_000_000);
    let mut group = c.benchmark_group("cdr");
    group.throughput(Throughput::Elements(1));

    group.bench_function("wagon_state_encode", |b| {
        b.iter(|| {
            serialize(&wire::wagon_state_message(
                stamp,
                black_box(X),
                black_box(V),
            ))
            .unwrap()
        })
    });
    let state = serialize(&wire::wagon_state_message(stamp, X, V)).unwrap();
    group.bench_function("wagon_state_decode", |b| {
        b.iter(|| {
            let msg: JointState = deserialize(black_box(&state)).unwrap();
            wire::parse_wagon_state(&msg).unwrap()
        })
    });

    group.bench_function("accelerometer_encode", |b| {
        b.iter(|| {
            serialize(&wire::accelerometer_message(
                stamp,
                wire::COACH_FRAME,
                black_box(1.5),
            ))
            .unwrap()
        })
    });
    let imu = serialize(&wire::accelerometer_message(stamp, wire::COACH_FRAME, 1.5)).unwrap();
    group.bench_function("accelerometer_decode", |b| {
        b.iter(|| {
            let msg: Imu = deserialize(black_box(&imu)).unwrap();
            wire::parse_accelerometer("/coach/accelerometer", &msg).unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! One control step: the PID alone (`Pid::compute_from`) and the whole controller the plant's
//! accelerometer feeds (`SuspensionController::update`: estimator, PID, actuator gain), with the
//! paper's gains, 1 ms period.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pid_controller::{Pid, PidConfig, SuspensionController, SuspensionControllerConfig};

const UPDATES: u64 = 1_000;
const DT: f64 = 1e-3;

fn paper_pid() -> PidConfig {
    PidConfig {
        gains: pid_controller::PAPER_GAINS,
        ..PidConfig::default()
    }
}

/// A smooth signal so that no branch is always taken the same way by chance.
fn signal(k: u64) -> f64 {
    0.01 * (k as f64 * 0.037).sin()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("pid");
    group.throughput(Throughput::Elements(UPDATES));
    group.bench_function("compute_from_1k", |b| {
        let mut pid = Pid::new(paper_pid()).unwrap();
        b.iter(|| {
            let mut sum = 0.0;
            for k in 0..UPDATES {
                sum += pid.compute_from(0.0, black_box(signal(k)), DT).unwrap();
            }
            sum
        })
    });
    group.bench_function("suspension_controller_update_1k", |b| {
        let config = SuspensionControllerConfig {
            pid: paper_pid(),
            ..SuspensionControllerConfig::default()
        };
        let mut controller = SuspensionController::new(config, 60e3).unwrap();
        b.iter(|| {
            let mut sum = 0.0;
            for k in 0..UPDATES {
                sum += controller.update(black_box(signal(k)), None, DT).unwrap();
            }
            sum
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

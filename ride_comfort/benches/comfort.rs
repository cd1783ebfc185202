//! Comfort on a live stream at 1 kHz: the weighting filters per sample (ISO 2631-1 Wk, EN 12299
//! Wb), and the running-window calculator (`RunningComfort`): one push per sample, and the
//! figures of a full 5 s window as the comfort monitor asks for them.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use ride_comfort::{RunningComfort, Weighting, WeightingFilter};

const FS: f64 = 1000.0;
const SAMPLES: usize = 1_000;
const WINDOW_S: f64 = 5.0;

fn acceleration(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let t = k as f64 / FS;
            (2.0 * std::f64::consts::PI * 2.5 * t).sin()
                + 0.3 * (2.0 * std::f64::consts::PI * 19.4 * t).sin()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let signal = acceleration(SAMPLES);
    let mut group = c.benchmark_group("comfort");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    for weighting in [Weighting::Wk, Weighting::Wb] {
        group.bench_function(format!("{weighting:?}_filter_1k_samples"), |b| {
            let mut filter = WeightingFilter::new(weighting, FS).unwrap();
            b.iter(|| {
                let mut sum = 0.0;
                for &x in &signal {
                    sum += filter.filter_sample(black_box(x));
                }
                sum
            })
        });
    }
    group.bench_function("running_push_1k_samples", |b| {
        let mut running = RunningComfort::new(FS, WINDOW_S).unwrap();
        b.iter(|| {
            for &x in &signal {
                running.push(black_box(x)).unwrap();
            }
        })
    });
    group.finish();

    let mut group = c.benchmark_group("comfort");
    let full = acceleration((WINDOW_S * FS) as usize);
    group.bench_function("running_figures_5s_window", |b| {
        b.iter_batched_ref(
            || {
                let mut running = RunningComfort::new(FS, WINDOW_S).unwrap();
                for &x in &full {
                    running.push(x).unwrap();
                }
                running
            },
            |running| running.figures(),
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

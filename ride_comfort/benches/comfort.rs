//! Comfort on a live stream at 1 kHz: the weighting filters per sample (ISO 2631-1 Wk, EN 12299
//! Wb), and the running-window calculator (`RunningComfort`): one push per sample, and the
//! figures of a full 5 s window as the comfort monitor asks for them. And the figures of a whole
//! record as `wagon comfort` streams it (`StreamingComfort`): one hour at 1 kHz, one axis and
//! three.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use ride_comfort::{Axis, RunningComfort, StreamingComfort, Weighting, WeightingFilter};

const FS: f64 = 1000.0;
const SAMPLES: usize = 1_000;
const WINDOW_S: f64 = 5.0;
/// One hour at 1 kHz (issue 15: in under 2 s).
const HOUR_SAMPLES: usize = 3_600_000;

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

/// Every figure of an hour's record, pushed row by row and finished.
fn bench_hour(c: &mut Criterion) {
    let z = acceleration(HOUR_SAMPLES);
    let mut group = c.benchmark_group("comfort_stream");
    group.sample_size(10);
    group.throughput(Throughput::Elements(HOUR_SAMPLES as u64));
    for axes in [vec![Axis::Vertical], Axis::ALL.to_vec()] {
        let named: Vec<(Axis, String)> = axes
            .iter()
            .map(|a| (*a, format!("a_{}", a.letter())))
            .collect();
        group.bench_function(format!("hour_1khz_{}_axes", axes.len()), |b| {
            b.iter(|| {
                let mut comfort = StreamingComfort::new(FS, &named).unwrap();
                let mut row = vec![0.0; named.len()];
                for (k, &x) in z.iter().enumerate() {
                    // The other axes: the same signal shifted, so that they differ.
                    for (j, r) in row.iter_mut().enumerate() {
                        *r = if j == 0 {
                            x
                        } else {
                            z[(k + 997 * j) % z.len()]
                        };
                    }
                    comfort.push(black_box(&row)).unwrap();
                }
                comfort.finish().unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench, bench_hour);
criterion_main!(benches);

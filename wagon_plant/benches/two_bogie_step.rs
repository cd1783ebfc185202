//! Two-bogie stepping speed: one exact zero-order-hold step of the 20-state rigid model is a 20×20
//! matrix–vector product (400 multiply–adds; B_d·u is formed once per held input), 22×22 with
//! car-body bending. Issue 14's target is 15 M steps/s per core for the rigid model.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use wagon_plant::two_bogie::{
    TwoBogieInputs, TwoBogieModel, VehicleParameters, ZohStepper20, ZohStepper22,
};

const STEPS: u32 = 10_000;

fn bench(c: &mut Criterion) {
    let inputs = TwoBogieInputs {
        rail_heights: [1e-3, 0.0, -1e-3, 0.0],
        actuator_forces: [100.0, -100.0],
    };
    let rigid = TwoBogieModel::new(VehicleParameters::manchester()).unwrap();
    let flexible = TwoBogieModel::new(
        VehicleParameters::manchester()
            .with("bending_frequency_hz", 9.0)
            .unwrap()
            .unwrap(),
    )
    .unwrap();
    let rigid = ZohStepper20::new(rigid, 1e-4).unwrap();
    let flexible = ZohStepper22::new(flexible, 1e-4).unwrap();
    let mut group = c.benchmark_group("two_bogie");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.bench_function("zoh_rigid_20_states_10k_steps", |b| {
        b.iter_batched_ref(
            || rigid.clone(),
            |s| s.advance(black_box(&inputs), STEPS).unwrap(),
            BatchSize::SmallInput,
        )
    });
    group.bench_function("zoh_bending_22_states_10k_steps", |b| {
        b.iter_batched_ref(
            || flexible.clone(),
            |s| s.advance(black_box(&inputs), STEPS).unwrap(),
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

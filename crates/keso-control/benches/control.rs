//! Benchmarks of the control core: one controller sample and the KESO gain (Riccati solve).

use criterion::{criterion_group, criterion_main, Criterion};
use keso_control::observer::keso_gain;
use keso_control::{Controller, ControllerConfig, Measurement, PhysicalParameters, Reference};
use std::hint::black_box;

/// The configuration the KesoAsmc FMU runs by default, so that the FMU's closed-loop doStep is
/// compared with the same control law's sample.
fn fmu_default() -> ControllerConfig {
    ControllerConfig::recommended()
}

fn one_sample(c: &mut Criterion) {
    let mut controller = Controller::new(&fmu_default()).unwrap();
    let mut k = 0u64;
    c.bench_function("controller sample (KESO + ASMC)", |b| {
        b.iter(|| {
            // A slowly moving reference and measurement keep every branch realistic.
            k = k.wrapping_add(1);
            let t = (k % 5000) as f64 * 1e-3;
            let m = Measurement {
                y: 0.1 * t,
                reference: Reference::position(0.1 * t + 1e-4),
                known_state: None,
            };
            black_box(controller.step(black_box(&m)))
        })
    });
}

fn keso_gain_solve(c: &mut Criterion) {
    let plant = PhysicalParameters::TABLE_1.nominal().unwrap();
    c.bench_function("KESO gain (continuous Riccati solve)", |b| {
        b.iter(|| keso_gain(black_box(&plant), black_box(0.46), black_box(1e-9)).unwrap())
    });
    c.bench_function("Controller::new (gain + discretization)", |b| {
        b.iter(|| Controller::new(black_box(&fmu_default())).unwrap())
    });
}

criterion_group!(benches, one_sample, keso_gain_solve);
criterion_main!(benches);

//! Benchmarks of the plant: one 1 ms communication step while following the reference, with
//! the default adaptive integrator and with the 10 us RK4 reference; one right-hand-side
//! evaluation; a full 5 s cycle with each. `scripts/bench.sh` runs them and puts the medians
//! into the docs (docs/src/developer/benchmarks.md).

use criterion::{criterion_group, criterion_main, Criterion};
use eha_plant::{
    evaluate, Integrator, NoiseParameters, Plant, PlantParameters, ReferenceTrajectory,
};
use std::hint::black_box;

fn params(integrator: Integrator) -> PlantParameters {
    PlantParameters {
        integrator,
        noise: NoiseParameters {
            enabled: true,
            ..NoiseParameters::default()
        },
        ..PlantParameters::default()
    }
}

const INTEGRATORS: [(Integrator, &str); 2] = [
    (Integrator::DormandPrince, "DormandPrince45"),
    (Integrator::Rk4, "RK4 10 us"),
];

fn follower_u(p: &PlantParameters, r: &ReferenceTrajectory, plant: &Plant) -> f64 {
    let o = plant.outputs();
    let s = r.sample(o.time);
    p.piston_area * s.velocity / (p.pump_displacement * p.control_gain)
        + 250.0 * (s.position - o.measured_position)
}

fn one_ms_step(c: &mut Criterion) {
    for (integrator, name) in INTEGRATORS {
        let p = params(integrator);
        let r = ReferenceTrajectory::default();
        let mut plant = Plant::new(p).unwrap();
        c.bench_function(&format!("plant advance 1 ms + outputs ({name})"), |b| {
            b.iter(|| {
                if plant.time() > 50.0 {
                    plant.reset();
                }
                let u = follower_u(&p, &r, &plant);
                plant.advance(black_box(1e-3), u).unwrap();
                black_box(plant.outputs())
            })
        });
    }
}

fn rhs(c: &mut Criterion) {
    let p = params(Integrator::default());
    let plant = Plant::new(PlantParameters {
        initial_position: 0.5,
        ..p
    })
    .unwrap();
    let s = *plant.state();
    c.bench_function("plant right-hand side", |b| {
        b.iter(|| evaluate(black_box(&p), black_box(&s), black_box(3.0), 0.0))
    });
}

fn one_cycle(c: &mut Criterion) {
    let r = ReferenceTrajectory::default();
    let mut g = c.benchmark_group("plant cycle");
    g.sample_size(10);
    for (integrator, name) in INTEGRATORS {
        let p = params(integrator);
        g.bench_function(format!("5 s reference cycle at 1 ms ({name})"), |b| {
            b.iter(|| {
                let mut plant = Plant::new(p).unwrap();
                for _ in 0..5000 {
                    let u = follower_u(&p, &r, &plant);
                    plant.advance(1e-3, u).unwrap();
                }
                black_box(plant.outputs())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, one_ms_step, rhs, one_cycle);
criterion_main!(benches);

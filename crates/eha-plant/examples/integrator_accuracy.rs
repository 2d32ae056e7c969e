//! The adaptive integrator against the 10 us RK4 reference over the closed loops of the main
//! experiment job (`python -m keso_asmc.paper all`), in plain Rust: for each run the largest
//! deviation in x, p_A and p_B at the 1 ms communication points, the time spent in the plant
//! and the integrator's work.
//!
//! `cargo run --release -p eha-plant --example integrator_accuracy -- [tolerance ...]`

use eha_plant::reference::ReferenceTrajectory;
use eha_plant::{Integrator, Plant, PlantParameters};
use keso_control::{Controller, ControllerConfig, ControllerKind};
use std::time::{Duration, Instant};

#[path = "../tests/common/mod.rs"]
mod common;

/// The main job's driving loops: (key, controller, known state, noise, seconds).
const RUNS: [(&str, ControllerKind, f64, bool, bool, f64); 7] = [
    (
        "B.clean / C.ASMC",
        ControllerKind::AdaptiveSmc,
        0.0,
        true,
        false,
        20.0,
    ),
    (
        "B.noisy",
        ControllerKind::AdaptiveSmc,
        0.0,
        true,
        true,
        20.0,
    ),
    (
        "C.SMC200",
        ControllerKind::FixedSmc,
        200.0,
        true,
        false,
        20.0,
    ),
    (
        "C.SMC500",
        ControllerKind::FixedSmc,
        500.0,
        true,
        false,
        20.0,
    ),
    (
        "D.ASMC",
        ControllerKind::AdaptiveSmc,
        0.0,
        false,
        true,
        20.0,
    ),
    ("D.SMC", ControllerKind::FixedSmc, 500.0, false, true, 10.0),
    ("D.PID", ControllerKind::Pid, 0.0, false, true, 10.0),
];

struct Trace {
    xs: Vec<[f64; 3]>,
    plant_time: Duration,
    plant: Plant,
}

fn run(
    kind: ControllerKind,
    k_s: f64,
    known: bool,
    noise: bool,
    seconds: f64,
    p: PlantParameters,
) -> Trace {
    let mut config = ControllerConfig {
        controller: kind,
        reference_derivatives: keso_control::ReferenceDerivatives::Supplied,
        ..ControllerConfig::default()
    };
    if k_s > 0.0 {
        config.fixed_switching_gain = k_s;
    }
    let period = config.sample_period;
    let mut controller = Controller::new(&config).unwrap();
    let mut params = p;
    params.noise.enabled = noise;
    let mut plant = Plant::new(params).unwrap();
    let reference = ReferenceTrajectory::default();
    let n = (seconds / period).round() as usize;
    let mut xs = Vec::with_capacity(n);
    let mut plant_time = Duration::ZERO;
    for k in 0..n {
        let t = k as f64 * period;
        let o = plant.outputs();
        xs.push([o.position, o.pressure_a, o.pressure_b]);
        let r = reference.sample(t);
        let u = controller.step(&common::measurement(&o, &r, known));
        let t0 = Instant::now();
        plant.advance(period, u).unwrap();
        plant_time += t0.elapsed();
    }
    Trace {
        xs,
        plant_time,
        plant,
    }
}

fn main() {
    let tols: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let tols = if tols.is_empty() {
        vec![PlantParameters::default().tolerance]
    } else {
        tols
    };
    let rk4 = PlantParameters {
        integrator: Integrator::Rk4,
        ..PlantParameters::default()
    };
    for (key, kind, k_s, known, noise, seconds) in RUNS {
        let reference = run(kind, k_s, known, noise, seconds, rk4);
        println!(
            "{key:<18} RK4 10 us: plant {:7.1} ms for {seconds} s",
            reference.plant_time.as_secs_f64() * 1e3
        );
        for &tol in &tols {
            // A negative "tolerance" -h compares RK4 with max_step = h instead.
            let p = if tol < 0.0 {
                PlantParameters {
                    max_step: -tol,
                    ..rk4
                }
            } else {
                PlantParameters {
                    tolerance: tol,
                    ..PlantParameters::default()
                }
            };
            let tr = run(kind, k_s, known, noise, seconds, p);
            let mut max = [0.0f64; 3];
            let mut first = None;
            for (k, (a, b)) in tr.xs.iter().zip(&reference.xs).enumerate() {
                if first.is_none()
                    && ((a[0] - b[0]).abs() > 1e-6
                        || (a[1] - b[1]).abs() > 1e4
                        || (a[2] - b[2]).abs() > 1e4)
                {
                    first = Some(k as f64 * 1e-3);
                }
                for i in 0..3 {
                    max[i] = max[i].max((a[i] - b[i]).abs());
                }
            }
            let c = tr.plant.integrator_counters();
            println!(
                "  tol {tol:7.1e}: |dx| {:8.2e} m  |dp_A| {:8.2e} Pa  |dp_B| {:8.2e} Pa  plant {:6.1} ms  \
                 steps {} rejected {} events {} evals/ms {:.1} first over the bound at {:?} s",
                max[0],
                max[1],
                max[2],
                tr.plant_time.as_secs_f64() * 1e3,
                c.accepted,
                c.rejected,
                c.events,
                c.evaluations as f64 / (seconds * 1e3),
                first
            );
        }
    }
}

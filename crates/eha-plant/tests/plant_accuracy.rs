//! Specification: the default integrator (adaptive Dormand-Prince 5(4), tolerance 1e-9) stays
//! within 1 um in x and 0.01 MPa in the chamber pressures of the fixed-step 10 us RK4 reference
//! in closed loop with the paper's controller (one 5 s cycle, through both chamber swaps, the
//! rope pick-up and the landing), and does so with far fewer right-hand sides.
//! `fmu-tests/test_plant_accuracy.py` checks every run of the main experiment job through the
//! FMUs; `examples/integrator_accuracy.rs` prints the deviations per run.

use eha_plant::reference::ReferenceTrajectory;
use eha_plant::{Integrator, Plant, PlantParameters};
use keso_control::{Controller, ControllerConfig, ControllerKind};

#[path = "common/mod.rs"]
mod common;

/// One 5 s closed loop (IV.D: noisy measurement, KESO in the loop; or IV.C: known state,
/// clean): x, p_A, p_B at every 1 ms sample, the commands u[k] held over [t_k, t_k+1), and
/// the plant at the end.
fn closed_loop(
    p: PlantParameters,
    kind: ControllerKind,
    k_s: f64,
    known: bool,
) -> (Vec<[f64; 3]>, Vec<f64>, Plant) {
    let config = ControllerConfig {
        controller: kind,
        fixed_switching_gain: k_s,
        reference_derivatives: keso_control::ReferenceDerivatives::Supplied,
        ..ControllerConfig::default()
    };
    let mut controller = Controller::new(&config).unwrap();
    let mut params = p;
    params.noise.enabled = !known;
    let mut plant = Plant::new(params).unwrap();
    let reference = ReferenceTrajectory::default();
    let (mut out, mut commands) = (Vec::new(), Vec::new());
    for k in 0..5000 {
        let o = plant.outputs();
        out.push([o.position, o.pressure_a, o.pressure_b]);
        let r = reference.sample(k as f64 * 1e-3);
        let u = controller.step(&common::measurement(&o, &r, known));
        plant.advance(1e-3, u).unwrap();
        commands.push(u);
    }
    (out, commands, plant)
}

/// The largest deviation of `a` from `b` in x, p_A and p_B.
fn max_deviation(a: &[[f64; 3]], b: &[[f64; 3]]) -> [f64; 3] {
    let mut max = [0.0f64; 3];
    for (a, b) in a.iter().zip(b) {
        for i in 0..3 {
            max[i] = max[i].max((a[i] - b[i]).abs());
        }
    }
    max
}

/// Checks the adaptive integrator against RK4 in one closed loop; returns its right-hand sides
/// per 1 ms step.
fn check(kind: ControllerKind, k_s: f64, known: bool) -> f64 {
    let rk4 = PlantParameters {
        integrator: Integrator::Rk4,
        ..PlantParameters::default()
    };
    let (reference, _, _) = closed_loop(rk4, kind, k_s, known);
    let (adaptive, _, plant) = closed_loop(PlantParameters::default(), kind, k_s, known);
    let max = max_deviation(&adaptive, &reference);
    let c = plant.integrator_counters();
    eprintln!(
        "{kind:?} (k_s {k_s}, known state {known}): |dx| {:.2e} m, |dp_A| {:.2e} Pa, |dp_B| {:.2e} Pa; \
         {} steps, {} rejected, {} events, {:.1} right-hand sides per ms (RK4: 400)",
        max[0], max[1], max[2], c.accepted, c.rejected, c.events, c.evaluations as f64 / 5000.0
    );
    assert!(max[0] <= 1e-6, "x {:e}", max[0]);
    assert!(
        max[1] <= 1e4 && max[2] <= 1e4,
        "p_A {:e}, p_B {:e}",
        max[1],
        max[2]
    );
    // The rope picks the load up and sets it down once each per cycle: located events.
    assert!(c.events >= 2, "{c:?}");
    assert!((c.evaluations as f64) < 40.0 * 5000.0, "{c:?}");
    c.evaluations as f64 / 5000.0
}

#[test]
fn keso_asmc_closed_loop_stays_within_1_um_and_0_01_mpa_of_rk4() {
    let per_ms = check(ControllerKind::AdaptiveSmc, 500.0, false);
    // docs/src/fmus/EhaPlant.md quotes this count for the paper's closed loop.
    let page = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/src/fmus/EhaPlant.md"),
    )
    .unwrap();
    let flat = page.split_whitespace().collect::<Vec<_>>().join(" ");
    let phrase =
        format!("About {per_ms:.0} right-hand sides per 1 ms step in the paper's closed loop");
    assert!(
        flat.contains(&phrase),
        "docs/src/fmus/EhaPlant.md should say: {phrase}"
    );
}

#[test]
fn known_state_smc_closed_loop_stays_within_1_um_and_0_01_mpa_of_rk4() {
    check(ControllerKind::FixedSmc, 200.0, true);
}

fn replay(p: PlantParameters, u: &[f64]) -> Vec<[f64; 3]> {
    let mut plant = Plant::new(p).unwrap();
    u.iter()
        .map(|&uk| {
            let o = plant.outputs();
            plant.advance(1e-3, uk).unwrap();
            [o.position, o.pressure_a, o.pressure_b]
        })
        .collect()
}

#[test]
fn replaying_a_sensitive_loops_commands_the_default_stays_within_1_um_and_0_01_mpa_of_rk4() {
    // The known-state SMC k_s = 500 loop is not converged in closed loop (RK4 at 5 and 10 us
    // differ by tenths of a mm, fmu-tests/test_plant_accuracy.py); with its commands replayed
    // open loop only the integration error is left, and it is held to the bound.
    let rk4_params = PlantParameters {
        integrator: Integrator::Rk4,
        ..PlantParameters::default()
    };
    let (_, u, _) = closed_loop(rk4_params, ControllerKind::FixedSmc, 500.0, true);
    let rk4 = replay(rk4_params, &u);
    let adaptive = replay(PlantParameters::default(), &u);
    let max = max_deviation(&adaptive, &rk4);
    eprintln!(
        "replayed: |dx| {:.2e} m, |dp_A| {:.2e} Pa, |dp_B| {:.2e} Pa",
        max[0], max[1], max[2]
    );
    assert!(max[0] <= 1e-6, "x {:e}", max[0]);
    assert!(
        max[1] <= 1e4 && max[2] <= 1e4,
        "p_A {:e}, p_B {:e}",
        max[1],
        max[2]
    );
}

//! Specification: the integration is accurate (analytic oil column
//! oscillation with the default adaptive integrator, the RK4 reference's
//! convergence against a 10x finer step) and lands exactly on the end of every
//! communication step.

use eha_plant::{idx, Integrator, Plant, PlantError, PlantParameters, ReferenceTrajectory};

/// Locked pump, no friction, no gravity, load lumped into the carriage: the
/// oil column is a linear (to first order) spring-mass-damper.
fn oil_column(leakage: f64) -> PlantParameters {
    let d = PlantParameters::default();
    PlantParameters {
        speed_time_constant: 0.0,
        coulomb_friction: 0.0,
        static_friction: 0.0,
        viscous_friction: 0.0,
        carriage_mass: d.moving_mass(),
        load_mass: 0.0,
        gravity: 0.0,
        leakage_coefficient: leakage,
        initial_position: d.mid_stroke_position,
        initial_low_pressure: 5e6,
        ..d
    }
}

fn start_with_velocity(p: PlantParameters, v0: f64) -> Plant {
    let mut plant = Plant::new(p).unwrap();
    let mut s = *plant.state();
    s[idx::V] = v0;
    plant.set_state(s).unwrap();
    plant
}

#[test]
fn undamped_oil_column_oscillates_at_sqrt_of_minus_a1() {
    let p = oil_column(0.0);
    let n = p.nominal_plant();
    let w = (-n.a1).sqrt(); // sqrt(A^2 beta (1/V_A + 1/V_B) / m) = 104.28 rad/s
    let v0 = 1e-3;
    let amp = v0 / w;
    let mut plant = start_with_velocity(p, v0);
    let x0 = p.mid_stroke_position;
    let mut max_err: f64 = 0.0;
    for _ in 0..300 {
        plant.advance(1e-3, 0.0).unwrap();
        let t = plant.time();
        let o = plant.outputs();
        let x_an = x0 + amp * (w * t).sin();
        let v_an = v0 * (w * t).cos();
        max_err = max_err.max((o.position - x_an).abs() / amp);
        max_err = max_err.max((o.velocity - v_an).abs() / v0);
    }
    eprintln!("oil column: w = {w:.4} rad/s, max relative error {max_err:.2e} over 0.3 s");
    // Residual error is the (tiny) volume nonlinearity, not the integrator.
    assert!(max_err < 1e-4, "{max_err}");
}

#[test]
fn leaky_oil_column_decays_with_a2() {
    // v'' = a2 v' + a1 v, v(0) = v0, v'(0) = 0.
    let p = oil_column(PlantParameters::default().leakage_coefficient);
    let n = p.nominal_plant();
    let sigma = 0.5 * n.a2;
    let wd = (-n.a1 - sigma * sigma).sqrt();
    let v0 = 1e-3;
    let mut plant = start_with_velocity(p, v0);
    let mut max_err: f64 = 0.0;
    for _ in 0..100 {
        plant.advance(1e-3, 0.0).unwrap();
        let t = plant.time();
        let v_an = v0 * (sigma * t).exp() * ((wd * t).cos() - sigma / wd * (wd * t).sin());
        max_err = max_err.max((plant.outputs().velocity - v_an).abs() / v0);
    }
    eprintln!("damped column: max relative velocity error {max_err:.2e}");
    assert!(max_err < 1e-4, "{max_err}");
}

/// The default plant following the reference through the rope pick-up (a
/// snatch load, the hardest event) with a P controller, at a given substep.
fn follow(max_step: f64, seconds: f64) -> Vec<[f64; 4]> {
    let p = PlantParameters {
        integrator: Integrator::Rk4,
        max_step,
        ..PlantParameters::default()
    };
    let r = ReferenceTrajectory::default();
    let mut plant = Plant::new(p).unwrap();
    let k = p.pump_displacement * p.control_gain;
    let mut out = Vec::new();
    for _ in 0..(seconds / 1e-3).round() as usize {
        let o = plant.outputs();
        let s = r.sample(o.time);
        let u = p.piston_area * s.velocity / k + 250.0 * (s.position - o.position);
        plant.advance(1e-3, u).unwrap();
        let o = plant.outputs();
        out.push([o.position, o.velocity, o.load_pressure, o.rope_tension]);
    }
    out
}

#[test]
fn ten_times_finer_step_changes_nothing_that_matters() {
    let coarse = follow(1e-5, 1.2);
    let fine = follow(1e-6, 1.2);
    let mut max = [0.0f64; 4];
    for (c, f) in coarse.iter().zip(&fine) {
        for k in 0..4 {
            max[k] = max[k].max((c[k] - f[k]).abs());
        }
    }
    eprintln!(
        "10 us vs 1 us over the pick-up: |dx| {:.2e} m, |dv| {:.2e} m/s, |dp_L| {:.2e} Pa, |dT| {:.2e} N",
        max[0], max[1], max[2], max[3]
    );
    // Measured: 6e-9 m, 1.8e-6 m/s, 10 Pa, 0.01 N. The residual comes from the
    // kinks (rope slack/taut, floor contact) that RK4 steps across; it is far
    // below the 0.3 mm measurement noise and the paper's 0.04 mm errors.
    assert!(max[0] < 1e-7, "position {:e}", max[0]);
    assert!(max[1] < 1e-5, "velocity {:e}", max[1]);
    assert!(max[2] < 100.0, "load pressure {:e}", max[2]);
    assert!(max[3] < 1.0, "rope tension {:e}", max[3]);
}

#[test]
fn advance_lands_exactly_on_the_end_time() {
    let mut plant = Plant::new(PlantParameters::default()).unwrap();
    plant.advance(0.012_345_67, 1.0).unwrap();
    assert_eq!(plant.time(), 0.012_345_67);
    plant.advance(3.3e-6, 1.0).unwrap(); // shorter than one substep
    assert_eq!(plant.time(), 0.012_345_67 + 3.3e-6);
    // Splitting a step changes the result only at the integrator's accuracy:
    // that of the RK4 reference, and the adaptive integrator's tolerance.
    for (integrator, dx, dp) in [
        (Integrator::Rk4, 1e-12, 1e-3),
        (Integrator::DormandPrince, 1e-9, 10.0),
    ] {
        let mut a = Plant::new(PlantParameters {
            integrator,
            ..PlantParameters::default()
        })
        .unwrap();
        let mut b = a.clone();
        a.advance(0.01, 3.0).unwrap();
        b.advance(0.003_7, 3.0).unwrap();
        b.advance(0.006_3, 3.0).unwrap();
        assert!((a.time() - b.time()).abs() < 1e-15);
        let (oa, ob) = (a.outputs(), b.outputs());
        let (ex, ep) = (
            (oa.position - ob.position).abs(),
            (oa.load_pressure - ob.load_pressure).abs(),
        );
        eprintln!("{integrator:?}: split step moves x by {ex:.1e} m, p_L by {ep:.1e} Pa");
        assert!(ex < dx, "{integrator:?}: {ex:e}");
        assert!(ep < dp, "{integrator:?}: {ep:e}");
    }
}

#[test]
fn zero_step_changes_no_state_and_bad_steps_are_rejected() {
    let mut plant = Plant::new(PlantParameters::default()).unwrap();
    plant.advance(0.05, 2.0).unwrap();
    let before = plant.clone();
    plant.advance(0.0, 2.0).unwrap();
    assert_eq!(plant.state(), before.state());
    assert_eq!(plant.time(), before.time());
    for dt in [-1e-3, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            plant.advance(dt, 0.0),
            Err(PlantError::InvalidStep(_))
        ));
    }
    assert!(matches!(
        plant.advance(1e-3, f64::NAN),
        Err(PlantError::InvalidInput { name: "u", .. })
    ));
    assert_eq!(plant.state(), before.state());
}

//! Specification: the plant linearised at mid-stroke is the paper's nominal
//! model (4): a1 = -A_p^2 beta_e/(m V_c), a2 = -C_t beta_e/V_c,
//! b = beta_e A_p D_p K_a/(m V_c) with Table 1 (a1 = -10874.8, a2 = -91.673,
//! b = 591.52), and eq. (1) holds exactly while the valves are closed.

use eha_plant::{evaluate, idx, PlantParameters, StateVector, NUM_STATES};

/// Table 1 numbers.
const A1: f64 = -10874.8;
const A2: f64 = -91.673;
const B: f64 = 591.52;

/// The long-rope plant (dead volumes 0.4 A_p, so V_c = 0.5 A_p at mid-stroke as
/// in Table 1; the calibrated default's are larger) with the pump lag and friction
/// switched off and the rope load lumped into the carriage (m = 1300 kg rigidly
/// coupled), as the nominal model assumes.
fn lumped() -> PlantParameters {
    let d = PlantParameters::long_rope();
    PlantParameters {
        speed_time_constant: 0.0,
        coulomb_friction: 0.0,
        static_friction: 0.0,
        viscous_friction: 0.0,
        carriage_mass: d.carriage_mass + d.load_mass,
        load_mass: 0.0,
        ..d
    }
}

/// Pump input that feeds the leakage at the operating point.
fn u0(p: &PlantParameters, s: &StateVector) -> f64 {
    p.leakage_coefficient * (s[idx::PA] - s[idx::PB]) / (p.pump_displacement * p.control_gain)
}

fn mid_state(p: &PlantParameters) -> StateVector {
    let mut s = [0.0; NUM_STATES];
    s[idx::X] = p.mid_stroke_position;
    // Both chambers well above charge pressure, p_L holding the carriage weight.
    let pl = p.carriage_mass * p.gravity * -p.carriage_gravity_factor / p.piston_area;
    s[idx::PA] = 5e6 + 0.5 * pl;
    s[idx::PB] = 5e6 - 0.5 * pl;
    s
}

/// Central difference of the whole derivative vector along state `i` (or the
/// input if `i == NUM_STATES`).
fn jac_col(p: &PlantParameters, s: &StateVector, i: usize, h: f64) -> StateVector {
    let (mut sp, mut sm) = (*s, *s);
    let (mut up, mut um) = (u0(p, s), u0(p, s));
    if i < NUM_STATES {
        sp[i] += h;
        sm[i] -= h;
    } else {
        up += h;
        um -= h;
    }
    let fp = evaluate(p, &sp, up, 0.0).0;
    let fm = evaluate(p, &sm, um, 0.0).0;
    let mut c = [0.0; NUM_STATES];
    for k in 0..NUM_STATES {
        c[k] = (fp[k] - fm[k]) / (2.0 * h);
    }
    c
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn table1_defaults_give_the_papers_nominal_model() {
    let p = PlantParameters::long_rope();
    assert!(
        rel(
            p.effective_volume(p.mid_stroke_position),
            0.5 * p.piston_area
        ) < 1e-12
    );
    assert_eq!(p.moving_mass(), 1300.0);
    let n = p.nominal_plant();
    assert!(rel(n.a1, A1) < 1e-5, "a1 = {}", n.a1);
    assert!(rel(n.a2, A2) < 1e-5, "a2 = {}", n.a2);
    assert!(rel(n.b, B) < 1e-5, "b = {}", n.b);
}

#[test]
fn small_signal_linearisation_at_mid_stroke_is_a1_a2_b() {
    let p = lumped();
    let s = mid_state(&p);
    // The operating point is an equilibrium.
    let f0 = evaluate(&p, &s, u0(&p, &s), 0.0).0;
    for (k, v) in f0.iter().enumerate() {
        assert!(
            v.abs() < 1e-9,
            "d/dt state {k} = {v} at the operating point"
        );
    }
    let m = p.carriage_mass;
    let area = p.piston_area;
    // Third-order coordinates: x, v, a = (A p_L - F)/m; a' = (A/m) (p_A' - p_B').
    let jv = jac_col(&p, &s, idx::V, 1e-4);
    let jpa = jac_col(&p, &s, idx::PA, 10.0);
    let jpb = jac_col(&p, &s, idx::PB, 10.0);
    let jx = jac_col(&p, &s, idx::X, 1e-6);
    let ju = jac_col(&p, &s, NUM_STATES, 1e-3);
    let dpl = |c: &StateVector| c[idx::PA] - c[idx::PB];
    let a1 = area / m * dpl(&jv);
    let a2 = dpl(&jpa); // d p_L'/d p_L (p_L' depends on p_A - p_B only)
    let a2_b = -dpl(&jpb);
    let b = area / m * dpl(&ju);
    eprintln!("linearised: a1 = {a1}, a2 = {a2}, b = {b}");
    assert!(rel(a1, A1) < 1e-5, "a1 = {a1}");
    assert!(rel(a2, A2) < 1e-5, "a2 = {a2}");
    assert!(rel(a2_b, A2) < 1e-5, "a2 via p_B = {a2_b}");
    assert!(rel(b, B) < 1e-5, "b = {b}");
    // The rest of the structure of (5): x' = v, v' = (A/m) p_L, no position
    // stiffness, no direct input into the mechanics.
    assert!((jv[idx::X] - 1.0).abs() < 1e-12);
    assert!(rel(jpa[idx::V], area / m) < 1e-9);
    assert!(rel(-jpb[idx::V], area / m) < 1e-9);
    assert!(jx[idx::V].abs() < 1e-6 && (area / m * dpl(&jx)).abs() < 1e-3);
    assert!(ju[idx::V].abs() < 1e-12);
}

#[test]
fn the_pump_lag_is_the_only_extra_pole_in_the_input_path() {
    // With the 3 ms lag on, u drives w, and w drives p_L with D_p per rad/s.
    let p = PlantParameters {
        speed_time_constant: 3e-3,
        ..lumped()
    };
    let s = mid_state(&p);
    let ju = jac_col(&p, &s, NUM_STATES, 1e-3);
    let jw = jac_col(&p, &s, idx::OMEGA, 1e-3);
    assert!(rel(ju[idx::OMEGA], p.control_gain / 3e-3) < 1e-9);
    assert!(rel(jw[idx::OMEGA], -1.0 / 3e-3) < 1e-9);
    let b_via_w = p.piston_area / p.carriage_mass * (jw[idx::PA] - jw[idx::PB]) * p.control_gain;
    assert!(rel(b_via_w, B) < 1e-5);
}

#[test]
fn eq1_holds_exactly_with_closed_valves_at_any_position() {
    // V_c(x)/beta p_L' + C_t p_L + A_p x' = D_p w with V_c = V_A V_B/(V_A+V_B).
    let p = PlantParameters {
        speed_time_constant: 0.0,
        ..PlantParameters::default()
    };
    for &(x, v, pa, pb, u) in &[
        (0.0, 0.3, 3.1e6, 1.9e6, 4.0),
        (0.5, -0.6, 1.5e6, 2.5e6, -10.0),
        (1.0, 0.1, 6.0e6, 2.0e6, 12.0),
        (0.77, 0.0, 2.0e6, 2.0e6, 0.5),
    ] {
        let mut s = [0.0; NUM_STATES];
        s[idx::X] = x;
        s[idx::V] = v;
        s[idx::PA] = pa;
        s[idx::PB] = pb;
        s[idx::Z] = 0.3;
        let d = evaluate(&p, &s, u, 0.0).0;
        let vc = p.effective_volume(x);
        let pl = pa - pb;
        let lhs = vc / p.bulk_modulus * (d[idx::PA] - d[idx::PB])
            + p.leakage_coefficient * pl
            + p.piston_area * v;
        let rhs = p.pump_displacement * p.control_gain * u;
        assert!(
            (lhs - rhs).abs() < 1e-12 + 1e-9 * rhs.abs(),
            "x = {x}: {lhs} vs {rhs}"
        );
    }
}

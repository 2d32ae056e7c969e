//! The PID baseline, term by term: u = k_p e + I + D with D the backward difference of e
//! through a first-order lag T_f, I the Euler integral of k_i e plus the back-calculation
//! anti-windup (u_applied - u_unlimited) / T_t.

use keso_control::pid::Pid;
use keso_control::PidConfig;

const TS: f64 = 1e-3;

fn pid(proportional: f64, integral: f64, derivative: f64) -> (Pid, PidConfig) {
    let cfg = PidConfig {
        proportional,
        integral,
        derivative,
        derivative_filter_time: 5e-3,
        anti_windup_time: 0.05,
    };
    (Pid::new(&cfg, TS).unwrap(), cfg)
}

#[test]
fn the_derivative_term_settles_at_k_d_times_the_slope_of_an_error_ramp() {
    let (mut p, cfg) = pid(0.0, 0.0, 2.0);
    let slope = 0.3; // m/s
                     // The first sample has no previous error: no derivative kick.
    assert_eq!(p.command(0.0), 0.0);
    // The second: one backward difference through the lag.
    let d1 = p.command(slope * TS);
    let expected = cfg.derivative * slope * TS / (cfg.derivative_filter_time + TS);
    assert!((d1 - expected).abs() < 1e-15, "{d1} vs {expected}");
    let mut u = d1;
    for k in 2..200 {
        u = p.command(slope * TS * k as f64);
    }
    // 198 samples = 40 T_f: settled.
    assert!(
        (u - cfg.derivative * slope * TS / TS).abs() < 1e-9,
        "u = {u}"
    );
    // A constant error: the derivative decays back towards zero.
    for _ in 0..200 {
        u = p.command(slope * TS * 200.0);
    }
    assert!(u.abs() < 1e-9, "u = {u}");
}

#[test]
fn the_proportional_and_integral_terms_follow_k_p_e_and_the_euler_integral_of_k_i_e() {
    let (mut p, cfg) = pid(3.0, 40.0, 0.0);
    let e = 0.02;
    for k in 0..100 {
        let u = p.command(e);
        let integral = k as f64 * TS * cfg.integral * e;
        assert!(
            (u - (cfg.proportional * e + integral)).abs() < 1e-12,
            "k = {k}: u = {u}"
        );
        assert!((p.integral() - integral).abs() < 1e-12);
        p.integrate(u, u); // applied as asked: no anti-windup correction
    }
}

#[test]
fn back_calculation_winds_the_integral_down_by_the_clipped_part_over_t_t() {
    let (mut p, cfg) = pid(0.0, 40.0, 0.0);
    let e = 0.5;
    let unlimited = p.command(e);
    let applied = unlimited - 2.0; // the limits took 2 V off
    p.integrate(unlimited, applied);
    let expected = TS * (cfg.integral * e - 2.0 / cfg.anti_windup_time);
    assert!(
        (p.integral() - expected).abs() < 1e-15,
        "{} vs {expected}",
        p.integral()
    );
    // reset clears the integral, the derivative and its memory of the last error.
    p.reset();
    let [integral, derivative, _, has_previous, _] = p.export();
    assert_eq!([integral, derivative, has_previous], [0.0; 3]);
}

#[test]
fn after_an_interruption_the_next_sample_pairs_no_previous_error() {
    let (mut p, cfg) = pid(1.0, 0.0, 2.0);
    p.command(0.0);
    p.interrupt();
    // A jump of the error across the interruption is no derivative kick.
    assert_eq!(p.command(0.1), cfg.proportional * 0.1);
}

#[test]
fn export_and_import_carry_the_integral_and_the_derivative_over() {
    let (mut a, _) = pid(3.0, 40.0, 2.0);
    for k in 0..50 {
        let u = a.command(0.01 * (k as f64 * 0.3).sin());
        a.integrate(u, u.clamp(-0.02, 0.02));
    }
    let (mut b, _) = pid(3.0, 40.0, 2.0);
    b.import(a.export());
    assert_eq!(b.export(), a.export());
    assert_ne!(a.export()[0], 0.0);
    for k in 50..60 {
        let e = 0.01 * (k as f64 * 0.3).sin();
        assert_eq!(a.command(e).to_bits(), b.command(e).to_bits(), "k = {k}");
    }
}

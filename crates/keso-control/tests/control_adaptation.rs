//! The adaptive switching gain (19)-(20) one sample at a time, the switching functions and the
//! order checks of the adaptation's parameters.
//!
//! (20): k_s' = -lambda_ks + lambda_ac (k_s0 - k_s) when k_s > k_s0,
//!       k_s' =  lambda_ks + lambda_ac (k_s0 - k_s + |s|) when k_s < k_s0, 0 when equal;
//! Euler over Ts, then clamped to [k_min, k_max]. k_s0 = |delta| + k_b (19).

use keso_control::smc::{AdaptiveGain, ADAPTIVE_STATE_LEN};
use keso_control::{AdaptationConfig, SwitchingFunction};

const TS: f64 = 1e-3;
const LAYER: SwitchingFunction = SwitchingFunction::BoundaryLayer { width: 0.5 };

/// The next k_s by (20) from k_s, k_s0 and s.
fn eq_20(c: &AdaptationConfig, ks: f64, ks0: f64, s: f64) -> f64 {
    let rate = if ks > ks0 {
        -c.rate_constant + c.rate_proportional * (ks0 - ks)
    } else if ks < ks0 {
        c.rate_constant + c.rate_proportional * (ks0 - ks + s.abs())
    } else {
        0.0
    };
    (ks + TS * rate).clamp(c.min_gain, c.max_gain)
}

/// An adaptive gain at k_s = `gain` whose last sample (s, delivered action) is paired, its
/// differentiator settled on that action.
fn at(c: &AdaptationConfig, gain: f64, sliding: f64, action: f64) -> AdaptiveGain {
    let mut a = AdaptiveGain::new(c, TS).unwrap();
    let mut words = a.export();
    words[0] = gain;
    words[2] = action;
    words[4] = action;
    words[5] = sliding;
    words[6] = action;
    words[ADAPTIVE_STATE_LEN - 1] = 1.0;
    a.import(words);
    a
}

#[test]
fn the_first_sample_has_nothing_to_pair_so_k_s0_is_k_b_and_k_s_stays() {
    // k_min below k_b, so that a fall would show.
    let c = AdaptationConfig {
        min_gain: 100.0,
        ..AdaptationConfig::default()
    };
    let mut a = AdaptiveGain::new(&c, TS).unwrap();
    assert_eq!(a.gain(), c.base_gain);
    a.update(0.3, &LAYER, false);
    assert_eq!(a.desired_gain(), c.base_gain);
    assert_eq!(a.gain(), c.base_gain, "k_s = k_s0: rate 0");
}

#[test]
fn below_k_s0_the_gain_rises_by_eq_20_and_above_it_falls_by_eq_20() {
    let c = AdaptationConfig::default();
    for (gain, s, action) in [
        (200.0, 0.2, 600.0),
        (250.0, -0.3, -900.0),
        (3000.0, 0.01, 5.0),
    ] {
        let mut a = at(&c, gain, 0.0, action);
        a.update(s, &LAYER, false);
        let ks0 = a.desired_gain();
        // delta is the filtered (s_k - s_{k-1}) / Ts + the delivered action: k_s0 > k_b here.
        assert!(ks0 > c.base_gain, "k_s0 = {ks0}");
        assert_eq!(a.gain(), eq_20(&c, gain, ks0, s), "k_s = {gain}, s = {s}");
        assert_eq!(a.gain() > gain, ks0 > gain);
    }
}

#[test]
fn the_gain_is_clamped_to_k_max_and_to_k_min() {
    let c = AdaptationConfig {
        min_gain: 100.0,
        rate_constant: 1e6,
        ..AdaptationConfig::default()
    };
    // Far below k_s0 with a huge rate: stops at k_max.
    let mut a = at(&c, c.max_gain - 1.0, 0.0, 1e5);
    a.update(0.1, &LAYER, false);
    assert_eq!(a.gain(), c.max_gain);
    // Above k_s0 with a huge rate: stops at k_min.
    let mut a = at(&c, 300.0, 0.0, 0.0);
    a.update(0.0, &LAYER, false);
    assert!(a.desired_gain() < 300.0);
    assert_eq!(a.gain(), c.min_gain);
}

#[test]
fn the_literal_eq_19_uses_the_differentiated_s_plus_todays_switching_action() {
    let c = AdaptationConfig::default();
    let mut a = AdaptiveGain::new(&c, TS).unwrap();
    // Starting at rest with s = 0: ds/dt = 0 and sw(0) = 0, k_s0 = k_b.
    a.update(0.0, &SwitchingFunction::Sign, true);
    assert_eq!(a.desired_gain(), c.base_gain);
    // Then s = 0.2 > 0: k_s0 >= k_b + k_s sgn(s) (the derivative has the same sign).
    a.update(0.2, &SwitchingFunction::Sign, true);
    assert!(a.desired_gain() > 2.0 * c.base_gain, "{}", a.desired_gain());
}

#[test]
fn reset_and_interrupt_restart_the_gain_and_unpair_the_last_sample() {
    let c = AdaptationConfig::default();
    let mut a = at(&c, 900.0, 0.1, 700.0);
    a.interrupt();
    a.update(0.5, &LAYER, false);
    // Unpaired: delta is the differentiator's state (the 700 it had settled on), not
    // (0.5 - 0.1) / Ts + 700.
    assert_eq!(a.desired_gain(), 700.0 + c.base_gain);
    let mut a = at(&c, 900.0, 0.1, 700.0);
    a.reset();
    assert_eq!(a.gain(), c.base_gain.clamp(c.min_gain, c.max_gain));
    assert_eq!(a.desired_gain(), a.gain());
    assert_eq!(a.export()[ADAPTIVE_STATE_LEN - 1], 0.0);
    // record_action pairs again.
    a.record_action(700.0);
    a.update(0.1, &LAYER, false);
    assert!(a.desired_gain() > c.base_gain);
}

#[test]
fn sgn_is_zero_at_zero_and_the_boundary_layer_is_s_over_its_width_clamped() {
    let sign = SwitchingFunction::Sign;
    assert_eq!(
        [sign.apply(-0.3), sign.apply(0.0), sign.apply(1e-300)],
        [-1.0, 0.0, 1.0]
    );
    assert_eq!(LAYER.apply(0.2), 0.2 / 0.5);
    assert_eq!([LAYER.apply(-3.0), LAYER.apply(3.0)], [-1.0, 1.0]);
}

#[test]
fn k_max_may_equal_k_b_and_k_min_but_not_be_below_either() {
    let equal = AdaptationConfig {
        min_gain: 200.0,
        base_gain: 200.0,
        max_gain: 200.0,
        ..AdaptationConfig::default()
    };
    assert!(equal.validate().is_ok());
    let below_base = AdaptationConfig {
        min_gain: 100.0,
        max_gain: 150.0,
        ..AdaptationConfig::default()
    };
    assert_eq!(
        below_base
            .validate()
            .unwrap_err()
            .parameters()
            .collect::<Vec<_>>(),
        ["max_gain", "base_gain"]
    );
    let below_min = AdaptationConfig {
        min_gain: 300.0,
        base_gain: 100.0,
        max_gain: 250.0,
        ..AdaptationConfig::default()
    };
    assert_eq!(
        below_min
            .validate()
            .unwrap_err()
            .parameters()
            .collect::<Vec<_>>(),
        ["max_gain", "min_gain"]
    );
}

/// S_c M for a row vector S_c and a 3x3 matrix M.
fn row_times(s: [f64; 3], m: [[f64; 3]; 3]) -> [f64; 3] {
    [0, 1, 2].map(|j| (0..3).map(|i| s[i] * m[i][j]).sum())
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[test]
fn the_law_is_eq_15_with_s_c_equal_to_lambda_squared_two_lambda_one() {
    use keso_control::smc::SlidingSurface;
    let plant = keso_control::PhysicalParameters::TABLE_1.nominal().unwrap();
    let lambda = 40.0;
    let surface = SlidingSurface::new(lambda, plant).unwrap();
    let s_c = [lambda * lambda, 2.0 * lambda, 1.0];
    let a = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, plant.a1, plant.a2]];
    let b = [0.0, 0.0, plant.b];
    let x_hat = [0.31, 0.42, -2.5];
    // X_d' = [x_d', x_d'', x_d'''].
    let xd_dot = [0.5, -3.0, 40.0];
    let error = [0.002, -0.01, 0.3];
    let (d_hat, k_s) = (0.8, 450.0);
    // (14)
    let s = surface.sliding_variable(error);
    assert!((s - dot(s_c, error)).abs() < 1e-12 * s.abs().max(1.0));
    // (15), term by term, then whole.
    let reference_term = surface.reference_term(xd_dot[0], xd_dot[1], xd_dot[2]);
    assert!((reference_term - dot(s_c, xd_dot)).abs() < 1e-9);
    let model_term = surface.model_term(x_hat);
    assert!((model_term - dot(row_times(s_c, a), x_hat)).abs() < 1e-9);
    let s_c_b = dot(s_c, b);
    for action in [k_s * LAYER.apply(s), k_s * SwitchingFunction::Sign.apply(s)] {
        let u_eq = surface.equivalent_command(reference_term, model_term, d_hat);
        let u = surface.command(u_eq, action);
        let eq_15 = (dot(s_c, xd_dot) - dot(row_times(s_c, a), x_hat) - action) / s_c_b - d_hat;
        assert!(
            (u - eq_15).abs() < 1e-9 * eq_15.abs().max(1.0),
            "{u} vs {eq_15}"
        );
        // The switching action a command delivers is the one it was made with.
        let delivered = surface.delivered_switching(u_eq, u);
        assert!((delivered - action).abs() < 1e-9 * action.abs().max(1.0));
    }
}

#[test]
fn paired_k_s0_is_the_change_of_s_over_ts_plus_the_last_delivered_action_plus_k_b() {
    let c = AdaptationConfig::default();
    let (s_prev, s, action) = (0.1, 0.15, -120.0);
    let delta = (s - s_prev) / TS + action;
    // The differentiator settled on delta: its output is delta itself.
    let mut a = at(&c, 200.0, s_prev, action);
    let mut words = a.export();
    words[2] = delta;
    words[4] = delta;
    a.import(words);
    a.update(s, &LAYER, false);
    let expected = delta.abs() + c.base_gain;
    assert!(
        (a.desired_gain() - expected).abs() < 1e-9,
        "{} vs {expected}",
        a.desired_gain()
    );
}

#[test]
fn literal_k_s0_is_the_derivative_of_s_plus_k_s_times_the_switching_function_plus_k_b() {
    let c = AdaptationConfig::default();
    // s ramps at 50 /s; the differentiator (s + w)^2 is in its ramp steady state (lag 2 slope / w,
    // derivative = slope), which its ramp-exact discretization keeps.
    let (slope, s_prev) = (50.0, 0.15);
    let s = s_prev + slope * TS;
    let mut a = AdaptiveGain::new(&c, TS).unwrap();
    let mut words = a.export();
    words[2] = s_prev - 2.0 * slope / c.differentiator_bandwidth;
    words[3] = slope;
    words[4] = s_prev;
    a.import(words);
    let k_s = a.gain();
    a.update(s, &LAYER, true);
    let expected = (slope + k_s * LAYER.apply(s)).abs() + c.base_gain;
    assert!(
        (a.desired_gain() - expected).abs() < 1e-6,
        "{} vs {expected}",
        a.desired_gain()
    );
}

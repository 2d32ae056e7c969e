//! The conventions the docs promise, each tested directly (issue 17): the first-order hold on
//! y in the observer, and the clamps of the adaptive switching gain at k_min and k_max in
//! scenarios built to reach them. (The rate limit's binding is
//! `control_behaviour::limits_bound_magnitude_and_rate_and_raise_the_saturation_flag`.)
use keso_control::smc::AdaptiveGain;
use keso_control::{AdaptationConfig, Controller, ControllerConfig, SwitchingFunction};

const TS: f64 = 1e-3;

/// The observer advances from t_{k-1} to t_k with y moving linearly between y_{k-1} and y_k
/// (a first-order hold). On a ramp y = v t, which the extended model (9) follows exactly with a
/// constant lumped disturbance, the estimate converges to y itself; a zero-order hold would
/// leave x1_hat half a sample behind (or ahead): a bias of v Ts / 2, 0.335 mm at the 0.67 m/s
/// cruise speed. The bound is a tenth of that bias.
#[test]
fn the_first_order_hold_on_y_leaves_no_half_sample_bias_on_a_ramp() {
    let v = 0.67; // [m/s], the reference's cruise speed
    let zoh_bias = v * TS / 2.0;
    let mut c = Controller::new(&ControllerConfig::default()).unwrap();
    c.reset(0.0);
    let mut worst: f64 = 0.0;
    for k in 1..=3000 {
        let y = v * k as f64 * TS;
        c.observe(y, 0.0);
        if k > 2000 {
            // Settled (the observer's slowest pole is far faster than 1/(2 s)).
            let d = c.diagnostics();
            worst = worst.max((d.position_estimate - y).abs());
            assert!(!d.fault);
        }
    }
    assert!(
        worst < 0.1 * zoh_bias,
        "|x1_hat - y| = {worst:e} m on the ramp, a zero-order hold's bias would be {zoh_bias:e} m"
    );
    // And the velocity estimate is the ramp's slope (the hold convention is not a lag).
    let d = c.diagnostics();
    assert!(
        (d.velocity_estimate - v).abs() < 1e-3 * v,
        "{}",
        d.velocity_estimate
    );
}

/// Drives the adaptive gain of (19)-(20) with a sliding variable s_k: returns k_s per sample.
fn gains(config: &AdaptationConfig, sliding: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut gain = AdaptiveGain::new(config, TS).unwrap();
    let switching = SwitchingFunction::BoundaryLayer { width: 0.5 };
    sliding
        .map(|s| {
            gain.update(s, &switching, false);
            gain.record_action(0.0);
            gain.gain()
        })
        .collect()
}

/// A sliding variable rising at 1e5 m/s^3 asks for k_s0 far above k_max (8000): the gain
/// climbs to k_max exactly and is held there, never above.
#[test]
fn the_switching_gain_is_held_at_k_max_when_the_uncertainty_asks_for_more() {
    let config = AdaptationConfig::default();
    let k = gains(&config, (0..2000).map(|k| 1e5 * k as f64 * TS));
    let max = k.iter().cloned().fold(f64::MIN, f64::max);
    assert_eq!(max, config.max_gain, "k_s never reached k_max: {max}");
    assert!(k.iter().all(|&g| g <= config.max_gain));
    assert_eq!(*k.last().unwrap(), config.max_gain, "not held at k_max");
}

/// After the uncertainty has raised the gain, a constant s_hat (no uncertainty left) lets it
/// fall back at lambda_ks; the Euler step of (20) would carry it below k_b = k_min = 200
/// (the defaults) by up to lambda_ks Ts: the clamp holds it at k_min exactly, never below.
#[test]
fn the_switching_gain_falls_back_to_k_min_and_never_below_it() {
    let config = AdaptationConfig::default();
    assert_eq!(config.min_gain, config.base_gain);
    let rise = (0..300).map(|k| 2e3 * k as f64 * TS);
    let hold = std::iter::repeat_n(2e3 * 300.0 * TS, 20_000);
    let k = gains(&config, rise.chain(hold));
    let peak = k.iter().cloned().fold(f64::MIN, f64::max);
    assert!(
        peak > config.min_gain + 100.0,
        "the gain did not rise: {peak}"
    );
    let after = &k[300..];
    assert!(
        after.iter().all(|&g| g >= config.min_gain),
        "k_s went below k_min: {}",
        after.iter().cloned().fold(f64::MAX, f64::min)
    );
    assert!(after.contains(&config.min_gain), "k_s never reached k_min");
    assert!((k.last().unwrap() - config.min_gain).abs() <= config.rate_constant * TS);
}

//! The filters around the observer and the law: the paper's LPF and the tracking differentiators.

use keso_control::filters::{LowPass2, TrackingDifferentiator};
use keso_control::observer::{keso_discrete_gain, keso_gain};
use keso_control::PhysicalParameters;
use std::f64::consts::PI;

const TS: f64 = 1e-3;

/// Steady-state amplitude of the filter's response to a unit sine of `hz`.
fn lowpass_gain(cutoff_hz: f64, hz: f64) -> f64 {
    let mut filter = LowPass2::new(cutoff_hz, TS).unwrap();
    let mut peak: f64 = 0.0;
    for k in 0..20_000 {
        let out = filter.step((2.0 * PI * hz * k as f64 * TS).sin());
        if k > 10_000 {
            peak = peak.max(out.abs());
        }
    }
    peak
}

#[test]
fn second_order_lowpass_passes_dc_and_is_3_db_down_at_its_cutoff() {
    // Damping 0.707 (Section IV.B.2) is the Butterworth filter: |H(j wc)| = 1/sqrt(2).
    for cutoff in [10.0, 25.0] {
        assert!((lowpass_gain(cutoff, 0.1) - 1.0).abs() < 1e-3);
        let at_cutoff = lowpass_gain(cutoff, cutoff);
        assert!(
            (at_cutoff - 0.5f64.sqrt()).abs() < 0.01,
            "{cutoff} Hz: {at_cutoff}"
        );
        // -40 dB/decade above the cut-off.
        assert!(lowpass_gain(cutoff, 10.0 * cutoff) < 0.012);
    }
}

#[test]
fn reference_tracking_differentiator_recovers_the_derivatives_of_a_smooth_reference() {
    // x_d = 0.5 sin(2 pi 0.2 t): a stroke-like motion; r = 500 rad/s as the default.
    let w = 2.0 * PI * 0.2;
    let mut td = TrackingDifferentiator::<4>::new("r", 500.0, TS).unwrap();
    td.seed(0.0);
    let mut worst = [0.0f64; 3];
    for k in 0..10_000 {
        let t = k as f64 * TS;
        let v = *td.step(0.5 * (w * t).sin());
        if t > 1.0 {
            // The chain (s + r)^4 delays by 4 / r = 8 ms; compare with the delayed truth.
            let td_ = t - 4.0 / 500.0;
            let truth = [
                0.5 * w * (w * td_).cos(),
                -0.5 * w * w * (w * td_).sin(),
                -0.5 * w * w * w * (w * td_).cos(),
            ];
            for i in 0..3 {
                worst[i] = worst[i].max((v[i + 1] - truth[i]).abs());
            }
        }
    }
    // Amplitudes: 0.63 m/s, 0.79 m/s^2, 0.99 m/s^3. Velocity and acceleration within 0.03 %;
    // the jerk channel sees the kinks of the linear interpolation between samples and is
    // within 20 % (measured 13 %). It enters S_c X_d' with weight 1 against lambda^2 = 1600 on
    // the velocity, so its share of the law is below 1e-4.
    assert!(
        worst[0] < 2e-4 && worst[1] < 2e-4 && worst[2] < 0.2,
        "{worst:?}"
    );
}

#[test]
fn discrete_kalman_gain_at_1_ms_differs_from_the_continuous_k1_by_a_few_percent() {
    let plant = PhysicalParameters::TABLE_1.nominal().unwrap();
    let continuous = keso_gain(&plant, 0.172, 1e-9).unwrap();
    let discrete = keso_discrete_gain(&plant, 0.172, 1e-9, TS).unwrap() / TS;
    for i in 0..4 {
        let relative = (discrete[i] - continuous[i]).abs() / continuous[i].abs();
        assert!(relative < 0.1, "component {i}: {relative}");
    }
}

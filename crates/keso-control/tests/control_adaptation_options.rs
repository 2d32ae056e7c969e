//! The two options beyond the paper's (19) that the design study (issue 21) measures, each off
//! by default: the uncertainty estimate from KESO's extended state
//! ([`UncertaintyEstimate::DisturbanceLag`]) and the boundary layer whose width follows the
//! gain ([`SwitchingFunction::ScaledBoundaryLayer`]).

use keso_control::observer::extended_system;
use keso_control::smc::AdaptiveGain;
use keso_control::{
    AdaptationConfig, Controller, ControllerConfig, ExtendedStateObserver, ObserverConfig,
    PlantModel, SwitchingFunction, UncertaintyEstimate,
};

const TS: f64 = 1e-3;

fn lag_config() -> AdaptationConfig {
    AdaptationConfig {
        uncertainty_estimate: UncertaintyEstimate::DisturbanceLag,
        ..AdaptationConfig::default()
    }
}

#[test]
fn the_defaults_keep_the_paired_sliding_rate_and_the_fixed_layer() {
    let c = ControllerConfig::default();
    assert_eq!(
        c.adaptation.uncertainty_estimate,
        UncertaintyEstimate::SlidingRate
    );
    assert_eq!(c.switching, SwitchingFunction::BoundaryLayer { width: 0.5 });
}

#[test]
fn with_the_disturbance_lag_k_s0_is_b_tau_d_times_the_rate_of_d_hat_plus_k_b() {
    let c = lag_config();
    let mut a = AdaptiveGain::new(&c, TS).unwrap().with_disturbance_lag(2.0);
    a.update_from_disturbance(0.1, 0.5, 0.0);
    assert_eq!(
        a.desired_gain(),
        c.base_gain,
        "nothing to pair on the first sample"
    );
    a.record_action(123.0); // the delivered action plays no part in this estimate
    a.update_from_disturbance(0.1, 0.49, 0.5);
    // |d_hat'| = 0.01 V / 1 ms = 10 V/s, times b tau_d = 2.
    assert!(
        (a.desired_gain() - (c.base_gain + 20.0)).abs() < 1e-9,
        "{}",
        a.desired_gain()
    );
    a.record_action(-50.0);
    a.update_from_disturbance(0.1, 0.49, 0.49);
    assert_eq!(
        a.desired_gain(),
        c.base_gain,
        "a constant d_hat is no uncertainty"
    );
}

#[test]
fn after_an_interruption_the_disturbance_lag_pairs_nothing() {
    let c = lag_config();
    let mut a = AdaptiveGain::new(&c, TS).unwrap().with_disturbance_lag(2.0);
    a.update_from_disturbance(0.0, 0.0, 0.0);
    a.record_action(0.0);
    a.interrupt();
    a.update_from_disturbance(0.0, 5.0, 0.0);
    assert_eq!(a.desired_gain(), c.base_gain);
}

#[test]
fn the_larger_estimate_takes_whichever_of_the_two_is_larger() {
    let c = AdaptationConfig {
        uncertainty_estimate: UncertaintyEstimate::Larger,
        ..AdaptationConfig::default()
    };
    let start = || {
        let mut a = AdaptiveGain::new(&c, TS).unwrap().with_disturbance_lag(2.0);
        a.update_from_both(0.0, 0.0, 0.0);
        a.record_action(0.0);
        a
    };
    // d_hat moves by 0.1 V in a sample (lag term 200), s_hat does not move (rate term 0).
    let mut a = start();
    a.update_from_both(0.0, 0.1, 0.0);
    assert!(
        (a.desired_gain() - (c.base_gain + 200.0)).abs() < 1e-9,
        "{}",
        a.desired_gain()
    );
    // s_hat jumps by 1 m/s^2 in a sample and d_hat stays: the sliding rate, filtered, decides.
    let mut b = start();
    b.update_from_both(1.0, 0.0, 0.0);
    let mut rate_only = AdaptiveGain::new(&AdaptationConfig::default(), TS).unwrap();
    rate_only.update(0.0, &SwitchingFunction::Sign, false);
    rate_only.record_action(0.0);
    rate_only.update(1.0, &SwitchingFunction::Sign, false);
    assert!(b.desired_gain() > c.base_gain);
    assert_eq!(b.desired_gain(), rate_only.desired_gain());
}

#[test]
fn a_restored_controller_continues_the_disturbance_lag_exactly() {
    let config = ControllerConfig {
        adaptation: lag_config(),
        ..ControllerConfig::default()
    };
    let mut a = Controller::new(&config).unwrap();
    let sample = |k: usize| keso_control::Measurement {
        y: 1e-3 * (k as f64 * TS).powi(2),
        reference: keso_control::Reference::position(0.0),
        known_state: None,
    };
    for k in 0..300 {
        a.step(&sample(k));
    }
    let mut words = [0.0; keso_control::STATE_LEN];
    a.export_state(&mut words);
    let mut b = Controller::new(&config).unwrap();
    b.import_state(&words).unwrap();
    for k in 300..400 {
        assert_eq!(a.step(&sample(k)), b.step(&sample(k)));
        assert_eq!(
            a.diagnostics().desired_switching_gain,
            b.diagnostics().desired_switching_gain
        );
    }
}

#[test]
fn the_disturbance_lag_of_keso_is_its_continuous_steady_error_for_a_ramp() {
    // d~ = -tau_d w for d' = w: continuous tau_d = -[(A - K C)^-1]_(4,4).
    let plant = PlantModel::default().nominal().unwrap();
    let config = ObserverConfig::default();
    let observer = ExtendedStateObserver::new(&config, &plant, TS).unwrap();
    let (a, _, c) = extended_system(&plant);
    let k = nalgebra::Vector4::from(observer.gain());
    let continuous = -(a - k * c).try_inverse().unwrap()[(3, 3)];
    let lag = observer.disturbance_lag(TS);
    assert!(continuous > 0.0);
    assert!(
        (lag / continuous - 1.0).abs() < 0.02,
        "{lag} s against {continuous} s"
    );
    // A slower observer (larger R) lags more.
    let slow = ExtendedStateObserver::new(
        &ObserverConfig {
            measurement_noise_variance: 1e-7,
            ..config
        },
        &plant,
        TS,
    )
    .unwrap();
    assert!(slow.disturbance_lag(TS) > 2.0 * lag);
}

#[test]
fn the_scaled_layer_is_periods_k_s_ts_wide_so_inside_it_the_action_does_not_depend_on_k_s() {
    let scaled = SwitchingFunction::ScaledBoundaryLayer { periods: 2.0 };
    assert_eq!(
        scaled.for_gain(500.0, TS),
        SwitchingFunction::BoundaryLayer { width: 1.0 }
    );
    assert_eq!(scaled.for_gain(0.0, TS), SwitchingFunction::Sign);
    let s = 0.1;
    for gain in [200.0, 500.0, 3000.0] {
        let action = gain * scaled.for_gain(gain, TS).apply(s);
        assert!(
            (action - s / (2.0 * TS)).abs() < 1e-9,
            "k_s {gain}: {action}"
        );
    }
    // Outside the layer the action is the full k_s.
    assert_eq!(200.0 * scaled.for_gain(200.0, TS).apply(1.0), 200.0);
    // The other functions pass through unchanged.
    let fixed = SwitchingFunction::BoundaryLayer { width: 0.5 };
    assert_eq!(fixed.for_gain(500.0, TS), fixed);
    assert!(SwitchingFunction::ScaledBoundaryLayer { periods: 0.0 }
        .validate()
        .is_err());
}

#[test]
fn a_controller_with_both_options_runs_and_its_gain_rises_above_k_b_when_d_hat_moves() {
    let config = ControllerConfig {
        switching: SwitchingFunction::ScaledBoundaryLayer { periods: 2.0 },
        adaptation: lag_config(),
        ..ControllerConfig::default()
    };
    let mut controller = Controller::new(&config).unwrap();
    let mut peak = 0.0f64;
    for k in 0..2000 {
        // A measurement that runs away from the model: d_hat has to move.
        let y = 1e-3 * (k as f64 * TS).powi(2);
        let u = controller.step(&keso_control::Measurement {
            y,
            reference: keso_control::Reference::position(0.0),
            known_state: None,
        });
        assert!(u.is_finite());
        peak = peak.max(controller.diagnostics().switching_gain);
    }
    assert!(peak > config.adaptation.base_gain, "peak k_s {peak}");
}

#[test]
fn scaling_to_the_plant_sets_lambda_from_the_oil_column_and_caps_w_s() {
    let base = ControllerConfig::default();
    let rules = keso_control::PlantScaling {
        surface_per_mode: 0.7,
        differentiator_per_surface: Some(100.0),
    };
    let scaled = base.scaled_to_plant(&rules).unwrap();
    let mode = (-base.plant.nominal().unwrap().a1).sqrt();
    assert!((mode - 104.28).abs() < 0.01, "{mode}");
    assert!((scaled.surface_lambda - 0.7 * mode).abs() < 1e-9);
    // 100 lambda = 7300 rad/s is above 2 / Ts: capped.
    assert_eq!(scaled.adaptation.differentiator_bandwidth, 2000.0);
    Controller::new(&scaled).unwrap();
    // Everything else is kept, and without a factor w_s is too.
    let kept = base
        .scaled_to_plant(&keso_control::PlantScaling {
            differentiator_per_surface: None,
            ..rules
        })
        .unwrap();
    assert_eq!(kept.adaptation, base.adaptation);
    assert_eq!(
        ControllerConfig {
            surface_lambda: base.surface_lambda,
            ..kept
        },
        base
    );
}

#[test]
fn scaling_refuses_a_model_without_an_oil_column_mode() {
    let config = ControllerConfig {
        plant: PlantModel::Coefficients {
            a1: 0.0,
            a2: -10.0,
            b: 500.0,
        },
        ..ControllerConfig::default()
    };
    let rules = keso_control::PlantScaling {
        surface_per_mode: 0.7,
        differentiator_per_surface: None,
    };
    let error = config.scaled_to_plant(&rules).unwrap_err();
    assert!(error.to_string().contains("a1"), "{error}");
    let bad = keso_control::PlantScaling {
        surface_per_mode: -1.0,
        ..rules
    };
    assert!(ControllerConfig::default().scaled_to_plant(&bad).is_err());
}

//! The configuration checks of `ControllerConfig::validate`, at their edges (issue 17: mutants
//! of these checks that the other tests did not catch): each bad value is refused naming its
//! parameter, each good value next to it is accepted.

use keso_control::observer::leso_model_based_gain;
use keso_control::{
    ConfigError, Controller, ControllerConfig, ControllerKind, ObserverKind, PhysicalParameters,
    ReferenceDerivatives, MAX_BANDWIDTH_PERIOD_PRODUCT,
};

fn refused_naming(cfg: &ControllerConfig) -> Vec<&'static str> {
    match cfg.validate() {
        Ok(_) => panic!("accepted: {cfg:?}"),
        Err(e) => e.parameters().collect(),
    }
}

#[test]
fn a_rate_limit_that_is_nan_zero_or_negative_is_refused_and_an_infinite_one_means_none() {
    for bad in [f64::NAN, 0.0, -1.0, -1e4, f64::NEG_INFINITY] {
        let mut cfg = ControllerConfig::default();
        cfg.limits.max_rate = bad;
        assert_eq!(refused_naming(&cfg), ["max_rate"], "max_rate = {bad}");
    }
    let mut cfg = ControllerConfig::default();
    cfg.limits.max_rate = f64::INFINITY;
    assert!(cfg.validate().is_ok());
}

#[test]
fn a_differentiator_bandwidth_is_checked_against_ts_only_when_that_differentiator_runs() {
    let ts = ControllerConfig::default().sample_period;
    let too_high = 10.0 * MAX_BANDWIDTH_PERIOD_PRODUCT / ts;
    // The reference differentiator runs only when the derivatives are not supplied.
    let mut cfg = ControllerConfig {
        reference_differentiator_bandwidth: too_high,
        ..ControllerConfig::default()
    };
    assert_eq!(refused_naming(&cfg), ["reference_differentiator_bandwidth"]);
    cfg.reference_derivatives = ReferenceDerivatives::Supplied;
    assert!(cfg.validate().is_ok());
    assert_eq!(cfg.bandwidths_for(ts)[0], too_high, "kept as configured");
    // The adaptation's differentiator runs only with the adaptive law.
    let mut cfg = ControllerConfig::default();
    cfg.adaptation.differentiator_bandwidth = too_high;
    assert_eq!(refused_naming(&cfg), ["differentiator_bandwidth"]);
    for kind in [ControllerKind::FixedSmc, ControllerKind::Pid] {
        cfg.controller = kind;
        assert!(cfg.validate().is_ok(), "{kind:?}");
        assert_eq!(cfg.bandwidths_for(ts)[1], too_high, "{kind:?}");
    }
}

#[test]
fn the_bandwidth_limit_has_a_relative_rounding_margin_and_no_more() {
    let ts = ControllerConfig::default().sample_period;
    let limit = MAX_BANDWIDTH_PERIOD_PRODUCT / ts;
    // At the limit and within its rounding margin of 1e-12 (relative): accepted.
    for w in [limit, limit * (1.0 + 1e-12)] {
        let cfg = ControllerConfig {
            reference_differentiator_bandwidth: w,
            ..ControllerConfig::default()
        };
        assert!(cfg.validate().is_ok(), "w = {w}");
        assert_eq!(cfg.bandwidths_for(ts)[0], w);
    }
    // Half a rad/s above it (far more than a rounding error): refused, and capped at longer
    // intervals.
    let cfg = ControllerConfig {
        reference_differentiator_bandwidth: limit + 0.5,
        ..ControllerConfig::default()
    };
    assert_eq!(refused_naming(&cfg), ["reference_differentiator_bandwidth"]);
    let ok = ControllerConfig {
        reference_differentiator_bandwidth: limit,
        ..ControllerConfig::default()
    };
    assert_eq!(ok.bandwidths_for(2.0 * ts)[0], limit / 2.0);
    assert!(Controller::new(&ok).is_ok());
}

#[test]
fn an_observer_whose_discretization_has_a_pole_at_one_is_refused_as_unstable() {
    // w0 = 1e-20 rad/s: the continuous poles are stable, but e^{-w0 Ts} rounds to 1.
    for kind in [
        ObserverKind::LesoIntegratorChain,
        ObserverKind::LesoModelBased,
    ] {
        let mut cfg = ControllerConfig::default();
        cfg.observer.kind = kind;
        cfg.observer.bandwidth = 1e-20;
        assert_eq!(
            Controller::new(&cfg).err(),
            Some(ConfigError::Unstable("discretized observer")),
            "{kind:?}"
        );
        // A usable bandwidth is accepted.
        cfg.observer.bandwidth = 100.0;
        assert!(Controller::new(&cfg).is_ok(), "{kind:?}");
    }
}

#[test]
fn a_model_based_leso_gain_that_overflows_is_refused_as_a_non_finite_gain() {
    let plant = PhysicalParameters::TABLE_1.nominal().unwrap();
    assert_eq!(
        leso_model_based_gain(&plant, 1e100).err(),
        Some(ConfigError::Riccati("non-finite gain"))
    );
    assert!(leso_model_based_gain(&plant, 100.0).is_ok());
}

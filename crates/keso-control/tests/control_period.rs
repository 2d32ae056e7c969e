//! The sample interval (issue 11): `Controller::set_period` re-discretizes for another interval
//! and keeps the estimates; the tracking-differentiator bandwidths are checked against Ts and
//! lowered for longer intervals.

mod common;

use common::{trapezoidal_reference, NominalEha};
use keso_control::{
    Controller, ControllerConfig, ControllerKind, Measurement, ObserverKind, PhysicalParameters,
    MAX_BANDWIDTH_PERIOD_PRODUCT,
};

fn nominal() -> keso_control::NominalPlant {
    PhysicalParameters::TABLE_1.nominal().unwrap()
}

/// A closed loop on the nominal plant, `n` samples of `period` from the controller as given;
/// every command's bits.
fn closed_loop(mut c: Controller, period: f64, n: usize) -> Vec<u64> {
    let mut eha = NominalEha::new(nominal(), 0.0);
    let mut out = Vec::new();
    for k in 0..n {
        let u = c.step(&Measurement {
            y: eha.state[0],
            reference: trapezoidal_reference(k as f64 * period),
            known_state: None,
        });
        out.push(u.to_bits());
        eha.advance(period, 20, u, 0.2);
    }
    out
}

#[test]
fn a_controller_re_discretized_for_an_interval_is_bitwise_one_built_for_it() {
    for (kind, observer) in [
        (ControllerKind::AdaptiveSmc, ObserverKind::Keso),
        (ControllerKind::FixedSmc, ObserverKind::LesoModelBased),
        (ControllerKind::Pid, ObserverKind::KesoDiscrete),
        (
            ControllerKind::AdaptiveSmc,
            ObserverKind::LesoIntegratorChain,
        ),
    ] {
        let mut cfg = ControllerConfig {
            controller: kind,
            ..ControllerConfig::default()
        };
        cfg.observer.kind = observer;
        let built = Controller::new(&ControllerConfig {
            sample_period: 2e-3,
            ..cfg
        })
        .unwrap();
        let mut moved = Controller::new(&cfg).unwrap();
        moved.set_period(2e-3).unwrap();
        assert_eq!(moved.period(), 2e-3);
        assert_eq!(
            moved.observer_gain(),
            built.observer_gain(),
            "{kind:?}/{observer:?}"
        );
        assert_eq!(
            closed_loop(moved, 2e-3, 2500),
            closed_loop(built, 2e-3, 2500),
            "{kind:?}/{observer:?}"
        );
    }
}

#[test]
fn set_period_keeps_the_estimates_and_the_same_period_changes_nothing() {
    let mut c = Controller::new(&ControllerConfig::default()).unwrap();
    let mut eha = NominalEha::new(nominal(), 0.0);
    for k in 0..500 {
        let u = c.step(&Measurement {
            y: eha.state[0],
            reference: trapezoidal_reference(k as f64 * 1e-3),
            known_state: None,
        });
        eha.advance(1e-3, 10, u, 0.0);
    }
    let before = c.diagnostics();
    let mut words = [0.0; keso_control::STATE_LEN];
    c.export_state(&mut words);
    c.set_period(1e-3).unwrap();
    let mut again = [0.0; keso_control::STATE_LEN];
    c.export_state(&mut again);
    assert_eq!(words.map(f64::to_bits), again.map(f64::to_bits));
    c.set_period(5e-3).unwrap();
    c.export_state(&mut again);
    assert_eq!(words.map(f64::to_bits), again.map(f64::to_bits));
    assert_eq!(c.diagnostics(), before);
}

#[test]
fn a_differentiator_bandwidth_too_high_for_ts_is_refused_naming_it() {
    let cfg = ControllerConfig {
        reference_differentiator_bandwidth: 5000.0, // x 1 ms = 5
        ..ControllerConfig::default()
    };
    let e = Controller::new(&cfg).unwrap_err();
    assert_eq!(
        e.parameters().collect::<Vec<_>>(),
        ["reference_differentiator_bandwidth"],
        "{e}"
    );
    let mut cfg = ControllerConfig::default();
    cfg.adaptation.differentiator_bandwidth = 2500.0;
    let e = Controller::new(&cfg).unwrap_err();
    assert_eq!(
        e.parameters().collect::<Vec<_>>(),
        ["differentiator_bandwidth"],
        "{e}"
    );
    // At the limit, and where the differentiator does not run, it is accepted.
    let mut cfg = ControllerConfig {
        reference_differentiator_bandwidth: MAX_BANDWIDTH_PERIOD_PRODUCT / 1e-3,
        ..ControllerConfig::default()
    };
    Controller::new(&cfg).unwrap();
    cfg.controller = ControllerKind::FixedSmc;
    cfg.adaptation.differentiator_bandwidth = 1e6;
    Controller::new(&cfg).unwrap();
}

#[test]
fn a_longer_interval_lowers_the_bandwidths_and_a_shorter_one_restores_them() {
    let mut c = Controller::new(&ControllerConfig::default()).unwrap();
    assert_eq!(c.bandwidths(), [500.0, 100.0]);
    c.set_period(10e-3).unwrap();
    assert_eq!(c.bandwidths(), [200.0, 100.0]);
    c.set_period(40e-3).unwrap();
    assert_eq!(c.bandwidths(), [50.0, 50.0]);
    c.set_period(1e-3).unwrap();
    assert_eq!(c.bandwidths(), [500.0, 100.0]);
}

#[test]
fn an_interval_the_low_pass_cannot_take_is_refused_and_changes_nothing() {
    let mut cfg = ControllerConfig::default();
    cfg.observer.prefilter_cutoff_hz = Some(25.0);
    let mut c = Controller::new(&cfg).unwrap();
    let e = c.set_period(0.05).unwrap_err(); // Nyquist 10 Hz
    assert_eq!(e.parameters().collect::<Vec<_>>(), ["prefilter_cutoff_hz"]);
    assert_eq!(c.period(), 1e-3);
    assert!(c.set_period(0.0).is_err() && c.set_period(f64::NAN).is_err());
}

#[test]
fn every_observer_can_be_re_discretized_for_tiny_and_long_intervals() {
    // A jittering master can leave a sample very close to the next communication point, so
    // the interval it closes may be tiny; a long step makes it long.
    for observer in [
        ObserverKind::Keso,
        ObserverKind::KesoDiscrete,
        ObserverKind::LesoModelBased,
        ObserverKind::LesoIntegratorChain,
    ] {
        let mut cfg = ControllerConfig::default();
        cfg.observer.kind = observer;
        let mut c = Controller::new(&cfg).unwrap();
        for dt in [1e-9, 1e-6, 1e-4, 0.05, 1.0] {
            c.set_period(dt)
                .unwrap_or_else(|e| panic!("{observer:?} at {dt} s: {e}"));
            let u = c.step(&Measurement {
                y: 0.01,
                reference: trapezoidal_reference(0.1),
                known_state: None,
            });
            assert!(u.is_finite(), "{observer:?} at {dt} s");
        }
    }
}

#[test]
fn a_bandwidth_lowered_for_a_longer_interval_is_the_one_both_differentiators_use() {
    // Both differentiators at the limit for Ts: a 4 Ts interval lowers them to a quarter.
    let w = MAX_BANDWIDTH_PERIOD_PRODUCT / 1e-3;
    let mut cfg = ControllerConfig {
        reference_differentiator_bandwidth: w,
        ..ControllerConfig::default()
    };
    cfg.adaptation.differentiator_bandwidth = w;
    let mut moved = Controller::new(&cfg).unwrap();
    moved.set_period(4e-3).unwrap();
    let [w_ref, w_s] = moved.bandwidths();
    assert!(w_ref < w / 3.9 && w_s < w / 3.9, "{w_ref} {w_s}");
    // The same as a controller configured with the lowered bandwidths at 4 Ts.
    let mut lowered = ControllerConfig {
        sample_period: 4e-3,
        reference_differentiator_bandwidth: w_ref,
        ..cfg
    };
    lowered.adaptation.differentiator_bandwidth = w_s;
    let built = Controller::new(&lowered).unwrap();
    assert_eq!(
        closed_loop(moved, 4e-3, 2000),
        closed_loop(built, 4e-3, 2000)
    );
}

#[test]
fn reconfiguring_keeps_an_interval_set_by_set_period_unless_the_sample_period_changes() {
    let cfg = ControllerConfig::default();
    let mut c = Controller::new(&cfg).unwrap();
    c.set_period(4e-3).unwrap();
    // A re-tune that leaves Ts alone keeps the 4 Ts interval ...
    let retuned = ControllerConfig {
        surface_lambda: 50.0,
        ..cfg
    };
    c.reconfigure(&retuned).unwrap();
    assert_eq!(c.period(), 4e-3);
    assert_eq!(c.config().surface_lambda, 50.0);
    // ... one that changes Ts discretizes for the new Ts.
    let faster = ControllerConfig {
        sample_period: 0.5e-3,
        ..retuned
    };
    c.reconfigure(&faster).unwrap();
    assert_eq!(c.period(), 0.5e-3);
    // And without set_period, a re-tune at Ts stays at Ts.
    let mut plain = Controller::new(&cfg).unwrap();
    plain.reconfigure(&retuned).unwrap();
    assert_eq!(plain.period(), cfg.sample_period);
}

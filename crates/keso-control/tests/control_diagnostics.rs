//! What a sample reports (`Controller::diagnostics`) and how a bad reference is handled
//! (issue 17: mutants of these paths that the other tests did not catch).

mod common;

use common::{trapezoidal_reference, NominalEha};
use keso_control::{
    Controller, ControllerConfig, ControllerKind, Measurement, PhysicalParameters, PidConfig,
    Reference, ReferenceDerivatives,
};

const TS: f64 = 1e-3;

/// The closed loop on the nominal plant for `n` samples of the paper's trajectory, with a 1 V
/// disturbance; returns the plant.
fn run(c: &mut Controller, n: usize) -> NominalEha {
    let mut eha = NominalEha::new(PhysicalParameters::TABLE_1.nominal().unwrap(), 0.0);
    for k in 0..n {
        let u = c.step(&Measurement {
            y: eha.state[0],
            reference: trapezoidal_reference(k as f64 * TS),
            known_state: None,
        });
        eha.advance(TS, 10, u, 1.0);
    }
    eha
}

#[test]
fn the_tracking_error_is_y_minus_x_d_and_asmc_reports_k_s0_apart_from_k_s() {
    let mut c = Controller::new(&ControllerConfig::default()).unwrap();
    let eha = run(&mut c, 1500);
    let y = eha.state[0];
    let reference = trapezoidal_reference(1.5);
    c.step(&Measurement {
        y,
        reference,
        known_state: None,
    });
    let d = c.diagnostics();
    assert_eq!(d.tracking_error, y - reference.position);
    assert!(y.abs() > 0.1, "the stroke is under way: y = {y}");
    // k_s0 of eq. (19) is its own quantity: k_s only moves towards it at a bounded rate.
    assert_ne!(d.desired_switching_gain, d.switching_gain);
    assert!(d.desired_switching_gain >= ControllerConfig::default().adaptation.base_gain);
    // With a fixed gain both are that gain.
    let fixed = ControllerConfig {
        controller: ControllerKind::FixedSmc,
        ..ControllerConfig::default()
    };
    let mut c = Controller::new(&fixed).unwrap();
    run(&mut c, 100);
    let d = c.diagnostics();
    assert_eq!(d.switching_gain, fixed.fixed_switching_gain);
    assert_eq!(d.desired_switching_gain, fixed.fixed_switching_gain);
}

/// A proportional-only PID: u = k_p (x_d - y), so the unlimited command is set exactly.
fn proportional(max_command: f64) -> Controller {
    let mut cfg = ControllerConfig {
        controller: ControllerKind::Pid,
        reference_derivatives: ReferenceDerivatives::Supplied,
        pid: PidConfig {
            proportional: 1.0,
            integral: 0.0,
            derivative: 0.0,
            ..PidConfig::default()
        },
        ..ControllerConfig::default()
    };
    cfg.limits.max_command = max_command;
    cfg.limits.max_rate = f64::INFINITY;
    Controller::new(&cfg).unwrap()
}

#[test]
fn a_command_clipped_by_a_rounding_error_only_is_not_reported_as_saturated() {
    for max in [0.1, 5.0] {
        // Above u_max by 5e-13 V: less than the tolerance 1e-12 (1 + |u|) ...
        let mut c = proportional(max);
        let u = c.step(&Measurement {
            y: 0.0,
            reference: Reference::position(max + 5e-13),
            known_state: None,
        });
        assert_eq!(u, max);
        assert!(!c.diagnostics().saturated, "u_max = {max}");
        // ... above it by 1e-9 V: saturated.
        let mut c = proportional(max);
        c.step(&Measurement {
            y: 0.0,
            reference: Reference::position(max + 1e-9),
            known_state: None,
        });
        assert!(c.diagnostics().saturated, "u_max = {max}");
    }
}

#[test]
fn a_command_clipped_by_exactly_the_rounding_tolerance_is_not_saturated_and_one_ulp_more_is() {
    // "Saturated" means the limit changed u by more than 1e-12 (1 + |u|). At a u for which
    // the change is that tolerance exactly, in floating point (found by a search: the
    // difference u - u_max is then a multiple of u's ulp), the flag stays down; one ulp
    // further it is up. Both signs.
    let u: f64 = 4.999645225074346;
    let max: f64 = 4.999645225068346;
    assert_eq!(u - max, 1e-12 * (1.0 + u));
    for sign in [1.0, -1.0] {
        let mut c = proportional(max);
        let command = c.step(&Measurement {
            y: 0.0,
            reference: Reference::position(sign * u),
            known_state: None,
        });
        assert_eq!(command, sign * max);
        assert!(!c.diagnostics().saturated, "u = {}", sign * u);
        let beyond = sign * f64::from_bits(u.to_bits() + 1);
        let mut c = proportional(max);
        c.step(&Measurement {
            y: 0.0,
            reference: Reference::position(beyond),
            known_state: None,
        });
        assert!(c.diagnostics().saturated, "u = {beyond}");
    }
}

/// Makes one value of a reference unusable.
type Spoil = fn(&mut Reference);

#[test]
fn a_bad_reference_alone_holds_u_and_the_estimates_keep_following_y() {
    let supplied = ControllerConfig {
        reference_derivatives: ReferenceDerivatives::Supplied,
        ..ControllerConfig::default()
    };
    let bad_references: [(ControllerConfig, Spoil); 5] = [
        (ControllerConfig::default(), |r| r.position = f64::NAN),
        (supplied, |r| r.position = 1e300),
        (supplied, |r| r.velocity = f64::NAN),
        (supplied, |r| r.acceleration = f64::INFINITY),
        (supplied, |r| r.jerk = f64::NAN),
    ];
    for (i, (cfg, spoil)) in bad_references.into_iter().enumerate() {
        let mut c = Controller::new(&cfg).unwrap();
        let eha = run(&mut c, 1500);
        let before = c.diagnostics();
        assert!(before.velocity_estimate > 0.1, "case {i}: moving");
        let mut reference = trapezoidal_reference(1.5);
        spoil(&mut reference);
        let u = c.step(&Measurement {
            y: eha.state[0],
            reference,
            known_state: None,
        });
        let d = c.diagnostics();
        assert!(d.fault, "case {i}");
        assert_eq!(u, before.command, "case {i}: held");
        // The observer took this sample's y like any other: moved on with the stroke, no
        // restart at rest.
        assert_ne!(d.position_estimate, before.position_estimate, "case {i}");
        assert!(
            (d.position_estimate - eha.state[0]).abs() < 1e-3,
            "case {i}"
        );
        let change = (d.velocity_estimate - before.velocity_estimate).abs();
        assert!(
            change < 0.01 * before.velocity_estimate,
            "case {i}: {before:?} -> {d:?}"
        );
    }
}

#[test]
fn a_reference_that_jumped_while_it_was_bad_is_taken_up_at_rest_like_at_a_fresh_start() {
    let at_rest = |c: &mut Controller, position: f64| {
        c.step(&Measurement {
            y: 0.0,
            reference: Reference::position(position),
            known_state: None,
        });
        c.diagnostics()
    };
    // Resting at 0 (everything stays exactly zero), then three bad samples, then x_d = 0.5.
    let mut c = Controller::new(&ControllerConfig::default()).unwrap();
    for _ in 0..200 {
        at_rest(&mut c, 0.0);
    }
    for _ in 0..3 {
        assert!(at_rest(&mut c, f64::NAN).fault);
    }
    let after = at_rest(&mut c, 0.5);
    // A fresh controller starts its differentiator at the first reference, at rest.
    let fresh = at_rest(
        &mut Controller::new(&ControllerConfig::default()).unwrap(),
        0.5,
    );
    assert_eq!(after.sliding_variable, fresh.sliding_variable);
    assert_eq!(after.command, fresh.command);
}

#[test]
fn an_overflow_inside_the_law_holds_the_last_command_and_restarts_the_estimates_at_rest() {
    let cfg = ControllerConfig::default();
    let mut c = Controller::new(&cfg).unwrap();
    let eha = run(&mut c, 1500);
    let before = c.diagnostics();
    assert!(before.command.abs() > 0.1 && before.velocity_estimate > 0.1);
    // lambda = 1e200 is valid, but lambda^2 overflows: the next sample cannot compute a law.
    c.reconfigure(&ControllerConfig {
        surface_lambda: 1e200,
        ..cfg
    })
    .unwrap();
    let u = c.step(&Measurement {
        y: eha.state[0],
        reference: trapezoidal_reference(1.5),
        known_state: None,
    });
    let d = c.diagnostics();
    assert!(d.fault);
    assert_eq!(u, before.command);
    assert_eq!(d.command, before.command);
    // Restarted from the last good measurement at rest (then one hold update of the
    // observer), with the initial gain.
    assert!(
        d.velocity_estimate.abs() < 0.05 * before.velocity_estimate,
        "{d:?}"
    );
    assert_eq!(d.switching_gain, cfg.adaptation.base_gain);
    assert_eq!(d.sliding_variable, 0.0);
}

#[test]
fn observe_only_reports_the_applied_command_the_estimates_and_the_initial_gain() {
    let cfg = ControllerConfig::default();
    let mut driving = Controller::new(&cfg).unwrap();
    let mut observing = Controller::new(&cfg).unwrap();
    let mut eha = NominalEha::new(PhysicalParameters::TABLE_1.nominal().unwrap(), 0.0);
    let mut applied = 0.0;
    for k in 0..1500 {
        let m = Measurement {
            y: eha.state[0],
            reference: trapezoidal_reference(k as f64 * TS),
            known_state: None,
        };
        observing.observe(m.y, applied);
        let o = observing.diagnostics();
        applied = driving.step(&m);
        let d = driving.diagnostics();
        assert_eq!(o.velocity_estimate, d.velocity_estimate, "k = {k}");
        assert_eq!(o.acceleration_estimate, d.acceleration_estimate, "k = {k}");
        assert_eq!(o.switching_gain, cfg.adaptation.base_gain, "k = {k}");
        assert_eq!(
            o.desired_switching_gain, cfg.adaptation.base_gain,
            "k = {k}"
        );
        eha.advance(TS, 10, applied, 0.2);
    }
    observing.observe(eha.state[0], applied);
    assert_eq!(observing.diagnostics().command, applied);
    assert!(applied.abs() > 0.1);
}

#[test]
fn starting_at_rest_on_the_reference_gives_no_kick_with_the_differentiator_and_the_prefilter() {
    let mut with_prefilter = ControllerConfig::default();
    with_prefilter.observer.prefilter_cutoff_hz = Some(50.0);
    for cfg in [ControllerConfig::default(), with_prefilter] {
        // The plant rests at 0.3 m with the reference there: the tracking differentiator and
        // the low-pass must start there at rest (seeded), not ramp up from 0.
        let mut c = Controller::new(&cfg).unwrap();
        for _ in 0..3 {
            let u = c.step(&Measurement {
                y: 0.3,
                reference: Reference::position(0.3),
                known_state: None,
            });
            assert!(u.abs() < 1e-9, "{cfg:?}: u = {u}");
            assert!(c.diagnostics().sliding_variable.abs() < 1e-9);
        }
        // Likewise after a reset at a new resting position.
        c.reset(0.5);
        let u = c.step(&Measurement {
            y: 0.5,
            reference: Reference::position(0.5),
            known_state: None,
        });
        assert!(u.abs() < 1e-9, "{cfg:?}: after reset u = {u}");
    }
}

//! Behaviour of the sampled-data controller against the nominal plant of eq. (4).

mod common;

use common::{mae_and_variation, run_closed_loop, trapezoidal_reference, Noise, NominalEha};
use keso_control::{
    ConfigError, Controller, ControllerConfig, ControllerKind, Measurement, ObserverKind,
    PhysicalParameters, PlantModel, Reference, ReferenceDerivatives, SwitchingFunction,
};
use std::cell::RefCell;

const TS: f64 = 1e-3;

fn config(kind: ControllerKind) -> ControllerConfig {
    ControllerConfig {
        controller: kind,
        reference_derivatives: ReferenceDerivatives::Supplied,
        ..ControllerConfig::default()
    }
}

fn nominal() -> keso_control::NominalPlant {
    PhysicalParameters::TABLE_1.nominal().unwrap()
}

/// Drive the plant open loop with a known u(t) and disturbance, feeding the observer only.
fn observe(kind: ObserverKind, seconds: f64, d: impl Fn(f64) -> f64) -> Vec<(f64, f64, f64)> {
    let mut cfg = config(ControllerKind::FixedSmc);
    cfg.observer.kind = kind;
    let mut controller = Controller::new(&cfg).unwrap();
    let mut eha = NominalEha::new(nominal(), 0.0);
    let mut out = Vec::new();
    for k in 0..(seconds / TS) as usize {
        let t = k as f64 * TS;
        // Closed loop keeps the plant bounded; d_hat is compared with the true d.
        let m = Measurement {
            y: eha.state[0],
            reference: Reference::position(0.0),
            known_state: None,
        };
        let u = controller.step(&m);
        let diagnostics = controller.diagnostics();
        out.push((t, diagnostics.disturbance_estimate, d(t)));
        eha.advance(TS, 10, u, d(t));
    }
    out
}

#[test]
fn keso_disturbance_estimate_converges_to_a_constant_disturbance() {
    // A 1 V lumped disturbance (about 12 % of the stroke's command) from t = 0.
    let log = observe(ObserverKind::Keso, 2.0, |_| 1.0);
    let (_, d_hat, d) = log.last().copied().unwrap();
    assert!((d_hat - d).abs() < 1e-3, "d_hat = {d_hat}, d = {d}");
}

#[test]
fn every_observer_tracks_a_slowly_varying_disturbance() {
    // d = 0.5 sin(2 pi 0.5 t): slow against every observer's bandwidth (>= 10 rad/s).
    for kind in [
        ObserverKind::Keso,
        ObserverKind::KesoDiscrete,
        ObserverKind::LesoModelBased,
        ObserverKind::LesoIntegratorChain,
    ] {
        let log = observe(kind, 4.0, |t| 0.5 * (std::f64::consts::PI * t).sin());
        let worst = log
            .iter()
            .filter(|(t, _, _)| *t > 2.0)
            .map(|(_, d_hat, d)| (d_hat - d).abs())
            .fold(0.0, f64::max);
        // KESO K1's slowest poles are at |s| ~ 27 rad/s: lag pi/27 rad on a 0.5 V sine, < 0.1 V.
        // The integrator-chain LESO also has to estimate a1 x2 + a2 x3, which moves with the
        // hydraulic mode (104 rad/s, right at w0 = 100 rad/s), and d_hat is recovered from it
        // through x2_hat scaled by a1 / b = 18: its bound is looser.
        let bound = if kind == ObserverKind::LesoIntegratorChain {
            0.3
        } else {
            0.1
        };
        assert!(worst < bound, "{kind:?}: worst |d_hat - d| = {worst}");
    }
}

#[test]
fn sliding_mode_reaches_the_surface_from_an_initial_error_and_stays() {
    let mut controller = Controller::new(&config(ControllerKind::FixedSmc)).unwrap();
    let mut eha = NominalEha::new(nominal(), 0.0);
    let mut last_error = 0.0;
    // Hold x_d = 10 mm from a plant at rest at 0.
    for _ in 0..2000 {
        let m = Measurement {
            y: eha.state[0],
            reference: Reference::position(0.01),
            known_state: None,
        };
        let u = controller.step(&m);
        eha.advance(TS, 10, u, 0.2);
        last_error = eha.state[0] - 0.01;
    }
    let s = controller.diagnostics().sliding_variable;
    // On the boundary layer |s| < width; with S_c's double root at -lambda the error is gone.
    assert!(s.abs() < 0.5, "s_hat = {s}");
    assert!(last_error.abs() < 1e-5, "error after 2 s = {last_error}");
}

#[test]
fn closed_loop_tracks_the_papers_trajectory_within_half_a_millimetre() {
    // KESO-ASMC, Table 1 nominal plant, lumped disturbance 0.3 sin t (a slowly varying load of
    // ~180 m/s^3 equivalent), two cycles, noise-free. Bound 0.5 mm: the paper's noise-free KESO
    // x1 error peaks at 0.36 mm (Section IV.B.1) and the tracking error follows the
    // observation error (Section IV.D.1).
    let mut controller = Controller::new(&config(ControllerKind::AdaptiveSmc)).unwrap();
    let log = run_closed_loop(&mut controller, nominal(), 10.0, |t| 0.3 * t.sin(), |_| 0.0);
    let worst = log
        .iter()
        .filter(|(t, _, _)| *t > 0.2)
        .map(|(t, _, x)| (x[0] - trapezoidal_reference(*t).position).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.5e-3, "max |e| = {} mm", worst * 1e3);
    assert!(log.iter().all(|(_, d, _)| !d.saturated && !d.fault));
}

#[test]
fn closed_loop_with_measurement_noise_keso_asmc_beats_pid_and_commands_less_noise() {
    // The paper's measurement noise: white (variance 1e-7 m^2) + 1e-4 sin(4 pi t).
    let run = |kind| {
        let noise = RefCell::new(Noise::new(42));
        let mut controller = Controller::new(&config(kind)).unwrap();
        let log = run_closed_loop(
            &mut controller,
            nominal(),
            10.0,
            |t| 0.3 * t.sin(),
            |k| {
                1e-7f64.sqrt() * noise.borrow_mut().gaussian()
                    + 1e-4 * (4.0 * std::f64::consts::PI * k as f64 * TS).sin()
            },
        );
        mae_and_variation(&log)
    };
    let (asmc_mae, asmc_variation) = run(ControllerKind::AdaptiveSmc);
    let (pid_mae, pid_variation) = run(ControllerKind::Pid);
    // Table 3: PID's MAE is 5.6 times KESO-ASMC's; Fig. 14: PID's command is the noisier.
    assert!(
        pid_mae > 3.0 * asmc_mae,
        "MAE: PID {pid_mae}, ASMC {asmc_mae}"
    );
    assert!(
        pid_variation > 3.0 * asmc_variation,
        "total variation of u: PID {pid_variation}, ASMC {asmc_variation}"
    );
}

/// Hold x_d = 0 at rest and return the switching-gain trace under a disturbance pulse.
fn gain_trace_under_disturbance_step(literal: bool, switching: SwitchingFunction) -> Vec<f64> {
    let mut cfg = config(ControllerKind::AdaptiveSmc);
    cfg.adaptation.literal_desired_gain = literal;
    cfg.switching = switching;
    let mut controller = Controller::new(&cfg).unwrap();
    let mut eha = NominalEha::new(nominal(), 0.0);
    let mut trace = Vec::new();
    for k in 0..3000 {
        let t = k as f64 * TS;
        // A 2 V disturbance pulse from 1.0 s to 1.2 s: a load that hits and goes away.
        let d = if (1.0..1.2).contains(&t) { 2.0 } else { 0.0 };
        let m = Measurement {
            y: eha.state[0],
            reference: Reference::position(0.0),
            known_state: None,
        };
        let u = controller.step(&m);
        trace.push(controller.diagnostics().switching_gain);
        eha.advance(TS, 10, u, d);
    }
    trace
}

#[test]
fn adaptive_gain_rises_when_a_disturbance_hits_and_falls_back_after_it() {
    let trace = gain_trace_under_disturbance_step(false, ControllerConfig::default().switching);
    let before = trace[999];
    let peak = trace[1000..1300].iter().copied().fold(0.0, f64::max);
    let after = trace[2999];
    // k_b = 200 at rest; the pulse must raise k_s clearly (by > 50 %) ...
    assert!(before < 210.0, "before the pulse k_s = {before}");
    assert!(peak > 1.5 * before, "peak k_s = {peak}");
    // ... and lambda_ks = 100, lambda_ac = 30 bring it back near k_b within 1.8 s.
    assert!(after < before + 10.0, "1.8 s after the pulse k_s = {after}");
    assert!(peak < 8000.0, "the gain hit k_max");
}

#[test]
fn literal_eq_19_with_sign_switching_winds_the_gain_up_to_k_max() {
    // The caution of the issue, shown: the paper's formula taken literally at 1 kHz.
    // Once the pulse has started the chattering, k_s climbs to k_max and never comes back.
    let trace = gain_trace_under_disturbance_step(true, SwitchingFunction::Sign);
    assert_eq!(
        trace[2999], 8000.0,
        "literal form 1.8 s after the pulse: k_s = {}",
        trace[2999]
    );
    // The paired discrete form with the same sgn falls back after the pulse.
    let paired = gain_trace_under_disturbance_step(false, SwitchingFunction::Sign);
    assert!(
        paired[2999] < 400.0,
        "paired form after the pulse: k_s = {}",
        paired[2999]
    );
}

#[test]
fn pid_anti_windup_limits_overshoot_after_saturation() {
    // A 0.5 m step saturates u at 10 V for a long time; without anti-windup the integral would
    // grow by k_i * e * t (thousands of volts) and overshoot for seconds.
    let run = |anti_windup_time: f64| {
        let mut cfg = config(ControllerKind::Pid);
        cfg.pid.anti_windup_time = anti_windup_time;
        cfg.limits.max_command = 10.0;
        let mut controller = Controller::new(&cfg).unwrap();
        let mut eha = NominalEha::new(nominal(), 0.0);
        let mut peak: f64 = 0.0;
        let mut saturated = 0;
        for _ in 0..4000 {
            let m = Measurement {
                y: eha.state[0],
                reference: Reference::position(0.5),
                known_state: None,
            };
            let u = controller.step(&m);
            assert!(u.abs() <= 10.0);
            saturated += usize::from(controller.diagnostics().saturated);
            eha.advance(TS, 10, u, 0.0);
            peak = peak.max(eha.state[0]);
        }
        (peak - 0.5, saturated)
    };
    let (overshoot, saturated) = run(0.0125);
    let (windup_overshoot, _) = run(1e9);
    assert!(
        saturated > 500,
        "the step must saturate u (got {saturated} samples)"
    );
    // Measured: 35 mm with back-calculation, 500 mm (100 % of the step) without.
    assert!(overshoot < 0.05, "overshoot with anti-windup {overshoot} m");
    assert!(
        windup_overshoot > 5.0 * overshoot,
        "without anti-windup {windup_overshoot} m"
    );
}

#[test]
fn non_finite_or_absurd_inputs_hold_the_command_raise_the_fault_and_recover() {
    let mut controller = Controller::new(&config(ControllerKind::AdaptiveSmc)).unwrap();
    let mut eha = NominalEha::new(nominal(), 0.0);
    let mut held = 0.0;
    for k in 0..3000 {
        let t = k as f64 * TS;
        let bad = (1000..1100).contains(&k);
        let reference = trapezoidal_reference(t);
        let m = Measurement {
            y: if bad {
                [f64::NAN, f64::INFINITY, 1e300, f64::NEG_INFINITY][k % 4]
            } else {
                eha.state[0]
            },
            reference: if k == 1200 {
                Reference::position(f64::NAN)
            } else {
                reference
            },
            known_state: None,
        };
        let u = controller.step(&m);
        let d = controller.diagnostics();
        assert!(u.is_finite() && u.abs() <= 15.0, "k = {k}: u = {u}");
        assert!(d.position_estimate.is_finite() && d.disturbance_estimate.is_finite());
        if bad || k == 1200 {
            assert!(d.fault, "k = {k}: fault flag not raised");
            if k > 1000 && k != 1200 {
                assert_eq!(u, held, "k = {k}: command not held");
            }
        } else {
            assert!(!d.fault, "k = {k}: fault flag stuck");
            held = u;
        }
        eha.advance(TS, 10, u, 0.0);
    }
    // Recovered: tracking again within 1 mm one second after the last bad sample.
    let e = (eha.state[0] - trapezoidal_reference(3.0).position).abs();
    assert!(e < 1e-3, "error after recovery {e}");
}

#[test]
fn reset_seeds_the_observer_from_the_measurement_so_enabling_mid_run_gives_no_kick() {
    let mut cfg = config(ControllerKind::AdaptiveSmc);
    cfg.reference_derivatives = ReferenceDerivatives::Supplied;
    let mut controller = Controller::new(&cfg).unwrap();
    // The plant is resting at 0.3 m with the reference there too: the first command must be
    // close to what holds the plant still (0 V for the nominal plant without disturbance).
    controller.reset(0.3);
    let u = controller.step(&Measurement {
        y: 0.3,
        reference: Reference::position(0.3),
        known_state: None,
    });
    assert!(u.abs() < 1e-9, "first command after reset {u}");
    // Read after the step: the sample itself found nothing faulty.
    assert!(!controller.diagnostics().fault);
    assert!((controller.diagnostics().position_estimate - 0.3).abs() < 1e-12);
}

#[test]
fn limits_bound_magnitude_and_rate_and_raise_the_saturation_flag() {
    // PID asks k_p * 1 m = 62 V for a 1 m error: far more than the limits allow.
    let mut cfg = config(ControllerKind::Pid);
    cfg.limits.max_command = 5.0;
    cfg.limits.max_rate = 1000.0; // 1 V per 1 ms sample
    let mut controller = Controller::new(&cfg).unwrap();
    let mut previous: f64 = 0.0;
    for k in 0..50 {
        let u = controller.step(&Measurement {
            y: 0.0,
            reference: Reference::position(1.0),
            known_state: None,
        });
        assert!(u.abs() <= 5.0);
        assert!((u - previous).abs() <= 1.0 + 1e-12);
        previous = u;
        if k < 10 {
            // Rate-limited first, then capped.
            assert!(controller.diagnostics().saturated, "k = {k}");
            assert_eq!(u, (k as f64 + 1.0).min(5.0));
        }
    }
}

#[test]
fn state_export_and_import_give_a_bitwise_identical_continuation() {
    let cfg = ControllerConfig::default();
    let mut a = Controller::new(&cfg).unwrap();
    let mut eha = NominalEha::new(nominal(), 0.0);
    for k in 0..1500 {
        let m = Measurement {
            y: eha.state[0],
            reference: trapezoidal_reference(k as f64 * TS),
            known_state: None,
        };
        let u = a.step(&m);
        eha.advance(TS, 10, u, 0.1);
    }
    let mut words = [0.0; Controller::STATE_LEN];
    a.export_state(&mut words);
    let mut b = Controller::new(&cfg).unwrap();
    b.import_state(&words).unwrap();
    for k in 1500..2500 {
        let m = Measurement {
            y: eha.state[0],
            reference: trapezoidal_reference(k as f64 * TS),
            known_state: None,
        };
        let (ua, ub) = (a.step(&m), b.step(&m));
        assert_eq!(ua.to_bits(), ub.to_bits());
        assert_eq!(a.diagnostics(), b.diagnostics());
        eha.advance(TS, 10, ua, 0.1);
    }
    assert!(b.import_state(&words[..10]).is_err());
    words[3] = f64::NAN;
    assert!(b.import_state(&words).is_err());
}

#[test]
fn every_bad_parameter_is_a_typed_error_that_names_it() {
    let base = ControllerConfig::default();
    let cases: Vec<(ControllerConfig, &str)> = vec![
        (
            ControllerConfig {
                sample_period: 0.0,
                ..base
            },
            "sample_period",
        ),
        (
            ControllerConfig {
                surface_lambda: f64::NAN,
                ..base
            },
            "surface_lambda",
        ),
        (
            ControllerConfig {
                plant: PlantModel::Physical(PhysicalParameters {
                    bulk_modulus: -1.0,
                    ..PhysicalParameters::TABLE_1
                }),
                ..base
            },
            "bulk_modulus",
        ),
        (
            ControllerConfig {
                plant: PlantModel::Coefficients {
                    a1: -1.0,
                    a2: 0.0,
                    b: 0.0,
                },
                ..base
            },
            "b",
        ),
        (
            ControllerConfig {
                switching: SwitchingFunction::BoundaryLayer { width: 0.0 },
                ..base
            },
            "boundary_layer_width",
        ),
        (
            {
                let mut c = base;
                c.adaptation.max_gain = 100.0;
                c
            },
            "max_gain",
        ),
        (
            {
                let mut c = base;
                c.observer.measurement_noise_variance = 0.0;
                c
            },
            "measurement_noise_variance",
        ),
        (
            {
                let mut c = base;
                c.observer.process_noise_variance = -1.0;
                c
            },
            "process_noise_variance",
        ),
        (
            {
                let mut c = base;
                c.observer.kind = ObserverKind::LesoModelBased;
                c.observer.bandwidth = -5.0;
                c
            },
            "bandwidth",
        ),
        (
            {
                let mut c = base;
                c.observer.prefilter_cutoff_hz = Some(600.0);
                c
            },
            "prefilter_cutoff_hz",
        ),
        (
            {
                let mut c = base;
                c.limits.max_command = f64::INFINITY;
                c
            },
            "max_command",
        ),
        (
            {
                let mut c = base;
                c.pid.derivative_filter_time = 0.0;
                c
            },
            "pid_derivative_filter_time",
        ),
    ];
    for (cfg, name) in cases {
        let error = Controller::new(&cfg).expect_err(name);
        assert!(
            error.to_string().contains(&format!("`{name}`")),
            "{name}: message was {error}"
        );
    }
    // Q = 0 has no stabilizing Riccati solution: a typed error, not a NaN gain.
    let mut c = base;
    c.observer.process_noise_variance = 0.0;
    assert!(matches!(Controller::new(&c), Err(ConfigError::Riccati(_))));
}

#[test]
fn reconfigure_refuses_a_bad_value_and_keeps_the_old_tuning() {
    let mut controller = Controller::new(&ControllerConfig::default()).unwrap();
    let gain = controller.observer_gain();
    let mut bad = ControllerConfig::default();
    bad.observer.measurement_noise_variance = -1.0;
    assert!(controller.reconfigure(&bad).is_err());
    assert_eq!(controller.observer_gain(), gain);
    let mut good = ControllerConfig::default();
    good.observer.measurement_noise_variance = 1e-7;
    controller.reconfigure(&good).unwrap();
    assert!((controller.observer_gain()[0] - 11.977).abs() < 0.12);
}

/// MAE [m] and total variation of u [V] of two cycles on the nominal plant with d = 0.3 sin t,
/// noise-free, with the given switching function (the docs quote the variations: see
/// `the_docs_quote_the_total_variation_of_u_that_two_strokes_measure`).
fn two_strokes(switching: SwitchingFunction) -> (f64, f64) {
    let mut cfg = config(ControllerKind::AdaptiveSmc);
    cfg.switching = switching;
    let mut controller = Controller::new(&cfg).unwrap();
    let log = run_closed_loop(&mut controller, nominal(), 10.0, |t| 0.3 * t.sin(), |_| 0.0);
    mae_and_variation(&log)
}

#[test]
fn boundary_layer_removes_the_chattering_of_sgn_without_losing_accuracy() {
    let (sign_mae, sign_variation) = two_strokes(SwitchingFunction::Sign);
    let (layer_mae, layer_variation) = two_strokes(ControllerConfig::default().switching);
    assert!(
        sign_variation > 20.0 * layer_variation,
        "variation of u: sgn {sign_variation}, layer {layer_variation}"
    );
    assert!(
        layer_mae < 1.1 * sign_mae,
        "MAE: sgn {sign_mae}, layer {layer_mae}"
    );
}

#[test]
fn the_docs_quote_the_total_variation_of_u_that_two_strokes_measure() {
    // The library page, the tuning guide and the `switching` field's documentation state the
    // total variation of u with sgn and with the layer: they must be what two_strokes measures,
    // to the volt.
    let (_, sign) = two_strokes(SwitchingFunction::Sign);
    let (_, layer) = two_strokes(ControllerConfig::default().switching);
    let phrase = format!(
        "the total variation of u was {sign:.0} V with sgn against {layer:.0} V with the layer"
    );
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for page in [
        "docs/src/library/keso-control.md",
        "docs/src/guide/tuning.md",
        "crates/keso-control/src/config.rs",
    ] {
        let text = std::fs::read_to_string(root.join(page)).unwrap();
        let flat = text
            .replace("///", " ")
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        assert!(flat.contains(&phrase), "{page} should say: {phrase}");
    }
}

#[test]
fn observe_only_gives_the_estimates_of_a_controller_that_applied_the_same_commands() {
    // Section IV.B compares observers fed the same y and u while another law drives the plant:
    // an observe-only controller given the driving controller's applied commands must hold
    // exactly the driving controller's estimates.
    let cfg = config(ControllerKind::AdaptiveSmc);
    let mut driving = Controller::new(&cfg).unwrap();
    let mut observing = Controller::new(&cfg).unwrap();
    let mut eha = NominalEha::new(nominal(), 0.0);
    let mut applied = 0.0;
    for k in 0..3000 {
        let m = Measurement {
            y: eha.state[0],
            reference: trapezoidal_reference(k as f64 * TS),
            known_state: None,
        };
        observing.observe(m.y, applied);
        applied = driving.step(&m);
        let (a, b) = (driving.diagnostics(), observing.diagnostics());
        assert_eq!(a.position_estimate.to_bits(), b.position_estimate.to_bits());
        assert_eq!(
            a.disturbance_estimate.to_bits(),
            b.disturbance_estimate.to_bits()
        );
        eha.advance(TS, 10, applied, 0.2);
    }
    observing.observe(f64::NAN, applied);
    assert!(observing.diagnostics().fault);
}

#[test]
fn absurd_but_valid_tunings_never_put_inf_or_nan_in_an_output() {
    // lambda = 1e200 is finite and positive, but lambda^2 overflows to Inf; lambda = 1e150 keeps
    // the law finite but overflows the adaptation's differentiator; huge rates and gains likewise. Whatever overflows inside, every
    // diagnostic stays finite and u within its limits.
    let mut configs = Vec::new();
    for lambda in [1e100, 1e150, 1e153, 1e200] {
        let mut c = config(ControllerKind::AdaptiveSmc);
        c.surface_lambda = lambda;
        configs.push(c);
    }
    // A differentiator bandwidth of 1e150 rad/s was one of them; bandwidth x Ts above 2 is
    // refused now (issue 11), naming the parameter.
    let mut c = config(ControllerKind::AdaptiveSmc);
    c.adaptation.differentiator_bandwidth = 1e150;
    let e = Controller::new(&c).unwrap_err();
    assert_eq!(
        e.parameters().collect::<Vec<_>>(),
        ["differentiator_bandwidth"]
    );
    let mut c = config(ControllerKind::AdaptiveSmc);
    c.adaptation.rate_proportional = 1e300;
    c.adaptation.max_gain = 1e300;
    configs.push(c);
    let mut c = config(ControllerKind::FixedSmc);
    c.fixed_switching_gain = 1e306;
    configs.push(c);
    for cfg in configs {
        let mut controller = Controller::new(&cfg).unwrap();
        let mut eha = NominalEha::new(nominal(), 0.0);
        for k in 0..2000 {
            let m = Measurement {
                y: eha.state[0] + 1e-4 * (k as f64 * 0.37).sin(),
                reference: trapezoidal_reference(k as f64 * TS),
                known_state: None,
            };
            let u = controller.step(&m);
            let d = controller.diagnostics();
            for (name, v) in [
                ("u", u),
                ("x1_hat", d.position_estimate),
                ("x2_hat", d.velocity_estimate),
                ("x3_hat", d.acceleration_estimate),
                ("d_hat", d.disturbance_estimate),
                ("s_hat", d.sliding_variable),
                ("k_s", d.switching_gain),
                ("k_s0", d.desired_switching_gain),
                ("e", d.tracking_error),
            ] {
                assert!(v.is_finite(), "k = {k}: {name} = {v}");
            }
            assert!(u.abs() <= cfg.limits.max_command);
            eha.advance(TS, 10, u, 0.1);
        }
    }
}

//! KesoAsmc's model as a specification: the mapping, the sampling, the advisor's messages.
use super::*;
use crate::sampling::{MAX_FOLLOWED_STEP, MAX_SAMPLES_PER_STEP, STEP_CHANGES_REPORTED};
use fmi_export::clock::SAMPLE_TOLERANCE;
use fmi_export::instance::Instance;
use fmi_export::model::{Causality, Start, Variability};
use fmi_export::status::Success;
use keso_control::advisor::AdvisorLimits;
use keso_control::{Measurement, Reference};

/// The controller configuration of the declared start values (the `Default` preset).
fn start_config() -> ControllerConfig {
    config_from(&Values::start(&MODEL_INFO)).unwrap()
}

/// The start values are the design study's recommended design D1 (docs/src/developer/
/// design-study.md: `boundary_layer=0 estimate=1 lambda_per_mode=1.0 Q=0.46 lambda_ac=1000
/// lambda_ks=100 k_b=200 w_ref=1000`), which the control core offers its Rust and C users as
/// `ControllerConfig::recommended()`: the FMU's Default preset and the core's recommendation are
/// one configuration (the firmware replay and the C library's default rely on it).
#[test]
fn the_declared_start_values_are_the_design_studys_recommended_design() {
    let d1 = ControllerConfig::recommended();
    assert_eq!(d1.switching, SwitchingFunction::Sign);
    assert_eq!(d1.observer.process_noise_variance, 0.46);
    assert_eq!(d1.observer.measurement_noise_variance, 1e-9);
    assert_eq!(d1.adaptation.base_gain, 200.0);
    assert_eq!(d1.adaptation.rate_constant, 100.0);
    assert_eq!(d1.adaptation.rate_proportional, 1000.0);
    assert_eq!(d1.adaptation.max_gain, 8000.0);
    assert_eq!(
        d1.adaptation.uncertainty_estimate,
        UncertaintyEstimate::DisturbanceLag
    );
    assert_eq!(d1.reference_differentiator_bandwidth, 1000.0);
    assert_eq!(start_config(), d1);
    // lambda = sqrt(-a1) = 104.3 rad/s on Table 1.
    assert!(
        (d1.surface_lambda - 104.3).abs() < 0.1,
        "{}",
        d1.surface_lambda
    );
}

#[test]
fn the_advisor_parameters_start_at_the_advisor_limits_of_the_control_core() {
    let values = Values::start(&MODEL_INFO);
    assert_eq!(
        crate::advice::advisor_limits(&values),
        AdvisorLimits::default()
    );
}

/// The generated types follow KesoAsmc.toml: every enumeration item of the model
/// description is a variant of its generated enum (by name and value), and maps onto a
/// distinct kind of the control core.
#[test]
fn every_enumeration_item_of_the_toml_is_a_generated_variant_mapped_onto_its_own_kind() {
    let items = |name: &str| {
        let e = MODEL_INFO
            .enumerations
            .iter()
            .find(|e| e.name == name)
            .unwrap();
        e.items
            .iter()
            .map(|i| (i.name, i.value))
            .collect::<Vec<_>>()
    };
    let generated = |v: &[(&'static str, i64)]| v.to_vec();
    let observers: Vec<_> = enums::ObserverKind::ITEMS
        .iter()
        .map(|k| (k.name(), k.value()))
        .collect();
    let controllers: Vec<_> = enums::ControllerKind::ITEMS
        .iter()
        .map(|k| (k.name(), k.value()))
        .collect();
    let sources: Vec<_> = enums::ReferenceSource::ITEMS
        .iter()
        .map(|k| (k.name(), k.value()))
        .collect();
    assert_eq!(items("ObserverKind"), generated(&observers));
    assert_eq!(items("ControllerKind"), generated(&controllers));
    assert_eq!(items("ReferenceSource"), generated(&sources));
    let estimates: Vec<_> = enums::UncertaintyEstimate::ITEMS
        .iter()
        .map(|k| (k.name(), k.value()))
        .collect();
    assert_eq!(items("UncertaintyEstimate"), generated(&estimates));
    let start = Parameters::from_values(&Values::start(&MODEL_INFO)).unwrap();
    let mut kinds = Vec::new();
    for &k in enums::ObserverKind::ITEMS {
        let c = config_of(&Parameters {
            observer_kind: k,
            ..start.clone()
        });
        kinds.push(c.observer.kind);
        assert_eq!(enums::ObserverKind::from_value(k.value()), Some(k));
    }
    kinds.dedup();
    assert_eq!(kinds.len(), enums::ObserverKind::ITEMS.len());
    let mut laws = Vec::new();
    for &k in enums::ControllerKind::ITEMS {
        laws.push(
            config_of(&Parameters {
                controller_kind: k,
                ..start.clone()
            })
            .controller,
        );
    }
    laws.dedup();
    assert_eq!(laws.len(), enums::ControllerKind::ITEMS.len());
    let mut estimates = Vec::new();
    for &k in enums::UncertaintyEstimate::ITEMS {
        estimates.push(
            config_of(&Parameters {
                uncertainty_estimate: k,
                ..start.clone()
            })
            .adaptation
            .uncertainty_estimate,
        );
    }
    estimates.dedup();
    assert_eq!(estimates.len(), enums::UncertaintyEstimate::ITEMS.len());
}

/// Every parameter of KesoAsmc.toml with a `field` reaches the controller configuration: a
/// changed value changes the configuration (a parameter the mapping forgot fails here).
#[test]
fn every_mapped_parameter_of_the_toml_changes_the_controller_configuration() {
    use fmi_export::model::{F64Var, VarType};
    let start = Values::start(&MODEL_INFO);
    let base = config_from(&start).unwrap();
    let mut checked = 0;
    for v in MODEL_INFO.variables {
        if v.causality != Causality::Parameter || v.field.is_none() || v.ty != VarType::Float64 {
            continue;
        }
        let mut values = start.clone();
        // surfacePerMode is used only with lambda = 0 (lambda from the nominal model).
        let base = if v.name == "surfacePerMode" {
            values[LAMBDA] = 0.0;
            config_from(&values).unwrap()
        } else {
            base
        };
        let var = F64Var(v.slot);
        values[var] = 1.5 * values[var] + 0.25;
        assert_ne!(
            config_from(&values).unwrap(),
            base,
            "`{}` is not mapped",
            v.name
        );
        checked += 1;
    }
    assert!(checked >= 30, "{checked}");
}

#[test]
fn the_calculated_parameters_are_the_controllers_gains_for_table_1() {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    let mut g = [0.0; 7];
    i.get_float64(
        &[vr::A1, vr::A2, vr::B, vr::L1, vr::L2, vr::L3, vr::L4],
        &mut g,
    )
    .unwrap();
    let c = Controller::new(&start_config()).unwrap();
    let p = c.plant();
    assert_eq!(&g[..3], &[p.a1, p.a2, p.b]);
    assert_eq!(&g[3..], &c.observer_gain());
    // a1 = -A_p^2 beta_e / (m_p V_c) = -(7.854e-3)^2 * 9e8 / (1300 * 3.927e-3) = -10874.
    assert!((p.a1 + 10874.0).abs() < 1.0, "a1 = {}", p.a1);
}

#[test]
fn an_inconsistent_parameter_is_reported_with_its_fmu_name() {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.set_float64(&[vr::K_MAX], &[100.0]).unwrap(); // below k_b = 200
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    let e = i.exit_initialization_mode().unwrap_err();
    assert!(e.message.contains("k_max"), "{}", e.message);
}

#[test]
fn lambda_zero_takes_the_surface_from_the_nominal_model_and_lambda_in_use_shows_it() {
    let mut values = Values::start(&MODEL_INFO);
    values[LAMBDA] = 0.0;
    values[SURFACE_PER_MODE] = 0.7;
    let config = config_from(&values).unwrap();
    // Table 1: a1 = -10874 1/s^2, sqrt(-a1) = 104.3 rad/s.
    let a1 = config.plant.nominal().unwrap().a1;
    assert_eq!(config.surface_lambda, 0.7 * (-a1).sqrt());
    assert!(
        (config.surface_lambda - 73.0).abs() < 0.1,
        "{}",
        config.surface_lambda
    );
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.set_float64(&[vr::LAMBDA, vr::SURFACE_PER_MODE], &[0.0, 0.7])
        .unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let mut used = [0.0];
    i.get_float64(&[vr::LAMBDA_IN_USE], &mut used).unwrap();
    assert_eq!(used[0], config.surface_lambda);
    // An explicit lambda is used as it is.
    values[LAMBDA] = 55.0;
    assert_eq!(config_from(&values).unwrap().surface_lambda, 55.0);
}

#[test]
fn lambda_zero_with_a_zero_surface_per_mode_is_refused_naming_it() {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.set_float64(&[vr::LAMBDA, vr::SURFACE_PER_MODE], &[0.0, 0.0])
        .unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    let e = i.exit_initialization_mode().unwrap_err();
    assert!(e.message.contains("surfacePerMode"), "{}", e.message);
}

#[test]
fn boundary_layer_periods_selects_the_scaled_layer_over_the_fixed_width() {
    let mut values = Values::start(&MODEL_INFO);
    values[BOUNDARY_LAYER] = 0.5;
    values[BOUNDARY_LAYER_PERIODS] = 2.0;
    assert_eq!(
        config_from(&values).unwrap().switching,
        SwitchingFunction::ScaledBoundaryLayer { periods: 2.0 }
    );
    values[BOUNDARY_LAYER_PERIODS] = 0.0;
    assert_eq!(
        config_from(&values).unwrap().switching,
        SwitchingFunction::BoundaryLayer { width: 0.5 }
    );
}

#[test]
fn the_uncertainty_estimate_is_set_by_name_through_the_fmi_layer() {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.set_int64(
        &[vr::UNCERTAINTY_ESTIMATE],
        &[enums::UncertaintyEstimate::DisturbanceLag.value()],
    )
    .unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let mut values = Values::start(&MODEL_INFO);
    values[UNCERTAINTY_ESTIMATE] = enums::UncertaintyEstimate::DisturbanceLag.value();
    assert_eq!(
        config_from(&values)
            .unwrap()
            .adaptation
            .uncertainty_estimate,
        UncertaintyEstimate::DisturbanceLag
    );
    // An item that is not in the enumeration is refused at the set.
    assert!(i.set_int64(&[vr::UNCERTAINTY_ESTIMATE], &[9]).is_err());
}

#[test]
fn zero_selects_sgn_no_prefilter_and_no_rate_limit_and_a_positive_value_uses_it() {
    let mut values = Values::start(&MODEL_INFO);
    values[BOUNDARY_LAYER] = 0.0;
    values[F_C] = 0.0;
    values[DU_MAX] = 0.0;
    let c = config_from(&values).unwrap();
    assert_eq!(c.switching, SwitchingFunction::Sign);
    assert_eq!(c.observer.prefilter_cutoff_hz, None);
    assert_eq!(c.limits.max_rate, f64::INFINITY);
    assert!(Controller::new(&c).is_ok());
    values[BOUNDARY_LAYER] = 0.3;
    values[F_C] = 40.0;
    values[DU_MAX] = 500.0;
    let c = config_from(&values).unwrap();
    assert_eq!(c.switching, SwitchingFunction::BoundaryLayer { width: 0.3 });
    assert_eq!(c.observer.prefilter_cutoff_hz, Some(40.0));
    assert_eq!(c.limits.max_rate, 500.0);
}

#[test]
fn with_ts_0_bandwidths_and_a_cut_off_too_high_for_1_ms_still_build_before_the_first_step() {
    // Above 2 / 1 ms (the differentiators) and 1 / (2 ms) (the low-pass): the provisional
    // period is shortened for each, so the configuration's checks pass.
    for (var, value) in [(W_REF, 5000.0), (W_S, 5000.0), (F_C, 600.0)] {
        let mut values = Values::start(&MODEL_INFO);
        values[TS] = 0.0;
        values[var] = value;
        let c = config_from(&values).unwrap();
        assert!(c.sample_period < 1e-3, "{value}: {}", c.sample_period);
        assert!(Controller::new(&c).is_ok(), "{value}");
    }
}

#[test]
fn steps_shorter_than_ts_sample_once_per_ts_like_the_plain_controller() {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let ts = ControllerConfig::default().sample_period;
    let h = ts / 4.0;
    let mut plain = Controller::new(&start_config()).unwrap();
    i.set_float64(&[vr::X_REF], &[0.01]).unwrap();
    let mut expected = 0.0;
    for k in 0..12 {
        let y = 1e-4 * k as f64;
        i.set_float64(&[vr::Y], &[y]).unwrap();
        i.do_step(k as f64 * h, h).unwrap();
        if k % 4 == 0 {
            expected = plain.step(&Measurement {
                y,
                reference: Reference::position(0.01),
                known_state: None,
            });
        }
        assert_eq!(i.values()[U].to_bits(), expected.to_bits(), "k = {k}");
    }
}

#[test]
fn back_at_ts_after_a_longer_step_the_controller_is_discretized_for_ts_exactly() {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let ts = ControllerConfig::default().sample_period;
    // t accumulates in doubles: the intervals after the 10 Ts step are Ts to rounding only.
    let mut t = 0.0_f64;
    for (k, h) in [ts, 10.0 * ts, ts, ts, ts].into_iter().enumerate() {
        i.set_float64(&[vr::Y], &[1e-4 * k as f64]).unwrap();
        i.do_step(t, h).unwrap();
        t += h;
    }
    let c = i.model().controller.as_deref().unwrap();
    assert_eq!(c.period(), ts);
}

/// After a step of 0.4 Ts (its sample at 0), a step of `h` from 0.4 Ts: when was the next
/// sample taken, and for which interval is the controller discretized?
fn after_a_short_step(h: f64) -> (f64, f64) {
    let ts = ControllerConfig::default().sample_period;
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    i.do_step(0.0, 0.4 * ts).unwrap();
    assert_eq!(i.model().timing.last_sample, 0.0);
    i.do_step(0.4 * ts, h).unwrap();
    let c = i.model().controller.as_deref().unwrap();
    (i.model().timing.last_sample, c.period())
}

#[test]
fn a_step_short_of_ts_by_less_than_the_tolerance_is_whole_and_by_more_samples_on_the_grid() {
    let ts = ControllerConfig::default().sample_period;
    // Ts (1 - tol/2) counts as Ts: one sample at the step's start, 0.4 Ts after the last.
    let (at, period) = after_a_short_step(ts * (1.0 - 0.5 * SAMPLE_TOLERANCE));
    assert_eq!(at, 0.4 * ts);
    assert_eq!(period, 0.4 * ts);
    // So does Ts itself.
    assert_eq!(after_a_short_step(ts), (0.4 * ts, 0.4 * ts));
    // Ts (1 - 2 tol) is a step shorter than Ts: its sample is the grid instant Ts inside it,
    // one Ts after the last.
    let (at, period) = after_a_short_step(ts * (1.0 - 2.0 * SAMPLE_TOLERANCE));
    assert_eq!(at, ts);
    assert_eq!(period, ts);
}

#[test]
fn a_step_of_more_than_1e7_periods_is_discarded_and_short_steps_late_in_a_long_run_are_not() {
    use fmi_export::status::Severity;
    let ts = ControllerConfig::default().sample_period;
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let e = i.do_step(0.0, 2e7 * ts).unwrap_err();
    assert_eq!(e.severity, Severity::Discard, "{}", e.message);
    assert!(e.message.contains("sample periods"), "{}", e.message);
    i.do_step(0.0, 1e6 * ts).unwrap();
    // With Ts = 0 (follow the step) the limit is MAX_FOLLOWED_STEP.
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.set_float64(&[vr::TS], &[0.0]).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let e = i.do_step(0.0, 2.0 * MAX_FOLLOWED_STEP).unwrap_err();
    assert_eq!(e.severity, Severity::Discard, "{}", e.message);
    assert!(e.message.contains("sample periods"), "{}", e.message);
    // The limits themselves are allowed.
    i.do_step(0.0, MAX_FOLLOWED_STEP).unwrap();
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    // Ts = 2^-10 s: h / Ts = 1e7 exactly.
    i.set_float64(&[vr::TS], &[1.0 / 1024.0]).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    i.do_step(0.0, MAX_SAMPLES_PER_STEP / 1024.0).unwrap();
    // Steps of Ts/4 starting at t = 1e5 s: one sample per Ts, none refused.
    let t0 = 1e5;
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, t0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    i.set_float64(&[vr::X_REF], &[0.01]).unwrap();
    let mut us = Vec::new();
    for k in 0..8 {
        i.do_step(t0 + k as f64 * ts / 4.0, ts / 4.0).unwrap();
        us.push(i.values()[U]);
    }
    assert_ne!(us[0], us[4], "sampled again after Ts");
    assert_eq!(us[1], us[0], "no sample inside the first Ts");
}

#[test]
fn a_serialized_state_taken_between_short_steps_continues_bitwise_like_the_original() {
    let ts = ControllerConfig::default().sample_period;
    let mut a = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    a.enter_initialization_mode(None, 0.0, None).unwrap();
    a.exit_initialization_mode().unwrap();
    a.set_float64(&[vr::X_REF], &[0.01]).unwrap();
    // A sample closing a 10 Ts interval, then steps of Ts/4: saved between two samples,
    // with the controller discretized for 10 Ts and the clock at Ts.
    let mut t = 0.0;
    for h in [ts, 10.0 * ts, ts / 4.0, ts / 4.0] {
        a.do_step(t, h).unwrap();
        t += h;
    }
    let bytes = Instance::<KesoAsmcModel>::serialize(&a.snapshot().unwrap());
    let mut b = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    b.restore(&Instance::<KesoAsmcModel>::deserialize(&bytes).unwrap());
    let mut samples = 0;
    for k in 0..12 {
        let y = 1e-4 * k as f64;
        for i in [&mut a, &mut b] {
            i.set_float64(&[vr::Y], &[y]).unwrap();
            i.do_step(t, ts / 4.0).unwrap();
        }
        let (ua, ub) = (a.values()[U], b.values()[U]);
        assert_eq!(ua.to_bits(), ub.to_bits(), "k = {k}");
        samples += usize::from(k > 0 && ua != 0.0);
        t += ts / 4.0;
    }
    assert!(samples > 0);
}

#[test]
fn after_a_step_of_3_ts_steps_of_ts_over_4_sample_on_the_ts_grid_from_its_end() {
    let ts = ControllerConfig::default().sample_period;
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    i.set_float64(&[vr::X_REF], &[0.01]).unwrap();
    i.do_step(0.0, 3.0 * ts).unwrap();
    let mut t = 3.0 * ts;
    let mut sampled = Vec::new();
    for k in 0..9 {
        let before = i.values()[U];
        // y moves at every step, so each sample changes u.
        i.set_float64(&[vr::Y], &[1e-4 * (k + 1) as f64]).unwrap();
        i.do_step(t, ts / 4.0).unwrap();
        t += ts / 4.0;
        sampled.push(i.values()[U] != before);
    }
    let expected: Vec<bool> = (0..9).map(|k| k % 4 == 0).collect();
    assert_eq!(sampled, expected);
}

#[test]
fn each_kind_of_refusal_leads_with_the_fmu_variable_and_says_what_to_set() {
    use keso_control::ConfigError as E;
    let cases = [
        (
            E::NotFinite {
                name: "surface_lambda",
                value: f64::NAN,
            },
            "`lambda`",
            "set `lambda` to a finite value",
        ),
        (
            E::NotPositive {
                name: "surface_lambda",
                value: -1.0,
            },
            "`lambda`",
            "set `lambda` > 0",
        ),
        (
            E::Negative {
                name: "fixed_switching_gain",
                value: -1.0,
            },
            "`k_s_fixed`",
            "set `k_s_fixed` >= 0",
        ),
        (
            E::OutOfOrder {
                name: "max_gain",
                value: 100.0,
                other: "base_gain",
                other_value: 200.0,
            },
            "`k_max`",
            "must be >= `k_b` = 200",
        ),
        (
            E::OutOfRange {
                name: "reference_differentiator_bandwidth",
                value: 5000.0,
                reason: "too high",
            },
            "`w_ref`",
            "is out of range: too high",
        ),
    ];
    for (e, leads, says) in cases {
        let m = config_failure(&e).message;
        assert!(m.starts_with(leads) && m.contains(says), "{e:?}: {m}");
    }
}

/// Runs 300 samples of a sine reference with a lagging y and a true state that differs
/// from what the observer can infer from y; returns the FMU's u and x1_hat per sample
/// next to the plain controller's.
fn known_state_run(use_known: bool) -> Vec<(f64, f64, f64, f64)> {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.set_boolean(&[vr::USE_KNOWN_STATE], &[use_known]).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let mut c = Controller::new(&start_config()).unwrap();
    c.reset(0.0);
    let mut out = Vec::new();
    for k in 0..300 {
        let t = k as f64 * 1e-3;
        let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
        let truth = [
            0.008 * (t * 5.0).sin(),
            0.04 * (t * 5.0).cos(),
            -0.2 * (t * 5.0).sin(),
        ];
        i.set_float64(
            &[vr::X_REF, vr::Y, vr::X1_TRUE, vr::X2_TRUE, vr::X3_TRUE],
            &[xr, y, truth[0], truth[1], truth[2]],
        )
        .unwrap();
        i.do_step(t, 1e-3).unwrap();
        let u = c.step(&Measurement {
            y,
            reference: Reference::position(xr),
            known_state: Some(truth),
        });
        let mut got = [0.0; 2];
        i.get_float64(&[vr::U, vr::X1_HAT], &mut got).unwrap();
        out.push((got[0], u, got[1], c.diagnostics().position_estimate));
    }
    out
}

#[test]
fn with_use_known_state_the_law_uses_the_true_state_inputs_and_the_observer_still_runs() {
    for (k, (u_fmu, u_plain, x1_fmu, x1_plain)) in known_state_run(true).into_iter().enumerate() {
        assert_eq!(u_fmu.to_bits(), u_plain.to_bits(), "u at sample {k}");
        assert_eq!(x1_fmu.to_bits(), x1_plain.to_bits(), "x1_hat at sample {k}");
    }
}

#[test]
fn without_use_known_state_the_true_state_inputs_are_ignored() {
    let run = known_state_run(false);
    // The FMU ignores x*_true: its u differs from the known-state controller's...
    assert!(run.iter().any(|(u_fmu, u_known, _, _)| u_fmu != u_known));
    // ...and equals a run with the inputs left at 0 (the default sample test below).
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    for (k, (u_fmu, ..)) in run.iter().enumerate() {
        let t = k as f64 * 1e-3;
        let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
        i.set_float64(&[vr::X_REF, vr::Y], &[xr, y]).unwrap();
        i.do_step(t, 1e-3).unwrap();
        let mut u = [0.0];
        i.get_float64(&[vr::U], &mut u).unwrap();
        assert_eq!(u[0].to_bits(), u_fmu.to_bits(), "sample {k}");
    }
}

#[test]
fn observe_only_instances_fed_the_driving_command_hold_the_driving_estimates() {
    let start = |observe: bool| {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.set_boolean(&[vr::OBSERVE_ONLY], &[observe]).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        i
    };
    let (mut driving, mut observing) = (start(false), start(true));
    let mut applied = 0.0;
    for k in 0..300 {
        let t = k as f64 * 1e-3;
        let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
        driving.set_float64(&[vr::X_REF, vr::Y], &[xr, y]).unwrap();
        // The observer needs the command of the previous interval, as the driver used it.
        observing
            .set_float64(&[vr::Y, vr::U_APPLIED], &[y, applied])
            .unwrap();
        driving.do_step(t, 1e-3).unwrap();
        observing.do_step(t, 1e-3).unwrap();
        let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
        let outputs = [vr::U, vr::X1_HAT, vr::X2_HAT, vr::X3_HAT, vr::D_HAT];
        driving.get_float64(&outputs, &mut a).unwrap();
        observing.get_float64(&outputs, &mut b).unwrap();
        assert_eq!(
            b[0].to_bits(),
            applied.to_bits(),
            "u repeats u_applied, sample {k}"
        );
        for j in 1..5 {
            assert_eq!(a[j].to_bits(), b[j].to_bits(), "estimate {j} at sample {k}");
        }
        applied = a[0];
    }
}

#[test]
fn use_known_state_is_a_fixed_parameter_off_by_default() {
    let v = MODEL_INFO.variable(vr::USE_KNOWN_STATE).unwrap();
    assert_eq!(v.start, Some(Start::Boolean(false)));
    assert_eq!(v.variability, Variability::Fixed);
    for r in [vr::X1_TRUE, vr::X2_TRUE, vr::X3_TRUE] {
        let v = MODEL_INFO.variable(r).unwrap();
        assert_eq!(v.causality, Causality::Input);
        assert_eq!(v.start, Some(Start::Float64(0.0)));
    }
}

/// A tunable set while running is checked once, by re-tuning the running controller, and
/// that re-tuned controller is the one the next sample uses: nothing is rebuilt at the
/// step, and the result is bitwise what re-tuning a plain controller at that point gives.
#[test]
fn a_tunable_set_while_running_is_retuned_once_at_the_set_and_used_by_the_next_sample() {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let ts = ControllerConfig::default().sample_period;
    let sample = |y: f64| Measurement {
        y,
        reference: Reference {
            position: 0.01,
            velocity: 0.0,
            acceleration: 0.0,
            jerk: 0.0,
        },
        known_state: None,
    };
    i.set_float64(&[vr::X_REF], &[0.01]).unwrap();
    for k in 0..5 {
        i.set_float64(&[vr::Y], &[1e-4 * k as f64]).unwrap();
        i.do_step(k as f64 * ts, ts).unwrap();
    }
    // The set re-tunes at once: the running controller has the new lambda before any step.
    i.set_float64(&[vr::LAMBDA], &[55.0]).unwrap();
    let c = i.model().controller.as_deref().unwrap();
    assert_eq!(c.config().surface_lambda, 55.0);
    // The next sample runs on exactly that controller (no second re-tune at the step).
    let mut expected = c.clone();
    i.set_float64(&[vr::Y], &[6e-4]).unwrap();
    i.do_step(5.0 * ts, ts).unwrap();
    let u = expected.step(&sample(6e-4));
    assert_eq!(i.values()[U].to_bits(), u.to_bits());
    // A refused set leaves the running controller untouched.
    assert!(i.set_float64(&[vr::LAMBDA], &[-1.0]).is_err());
    assert_eq!(
        i.model()
            .controller
            .as_deref()
            .unwrap()
            .config()
            .surface_lambda,
        55.0
    );
}

#[test]
fn the_fmu_samples_equal_the_plain_controller_for_one_sample_per_step() {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let mut c = Controller::new(&start_config()).unwrap();
    c.reset(0.0);
    for k in 0..200 {
        let t = k as f64 * 1e-3;
        let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
        i.set_float64(&[vr::X_REF, vr::Y], &[xr, y]).unwrap();
        i.do_step(t, 1e-3).unwrap();
        let u = c.step(&Measurement {
            y,
            reference: Reference::position(xr),
            known_state: None,
        });
        let mut out = [0.0];
        i.get_float64(&[vr::U], &mut out).unwrap();
        assert_eq!(out[0].to_bits(), u.to_bits(), "sample {k}");
    }
}

/// Runs `n` steps of size `h` with a sine reference and a lagging y (inputs at each
/// communication point); returns u's bits after each step and the warnings logged.
fn stepped(ts: f64, h: impl Fn(usize) -> f64, n: usize) -> (Vec<u64>, Vec<String>) {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.set_float64(&[vr::TS], &[ts]).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let (mut us, mut warnings, mut t) = (Vec::new(), Vec::new(), 0.0_f64);
    for k in 0..n {
        let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
        i.set_float64(&[vr::X_REF, vr::Y], &[xr, y]).unwrap();
        if let Success::Warning(m) | Success::Handled(m) = i.do_step(t, h(k)).unwrap() {
            warnings.push(m.into_owned());
        }
        t += h(k);
        let mut u = [0.0];
        i.get_float64(&[vr::U], &mut u).unwrap();
        us.push(u[0].to_bits());
    }
    (us, warnings)
}

#[test]
fn a_run_at_h_equal_to_ts_logs_no_warning() {
    assert!(stepped(1e-3, |_| 1e-3, 1000).1.is_empty());
    assert!(stepped(0.7e-3, |_| 0.7e-3, 1000).1.is_empty());
}

#[test]
fn a_step_of_10_ts_is_one_sample_discretized_for_10_ts_like_ts_0_and_the_plain_controller() {
    let (u, warnings) = stepped(1e-3, |_| 1e-2, 300);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("h = 10 Ts") && warnings[0].contains("Ts = 0"));
    // w_ref = 1000 rad/s x 10 ms = 10 > 2: lowered, said in the same warning.
    assert!(warnings[0].contains("`w_ref` = 1000"), "{}", warnings[0]);
    let (follow, quiet) = stepped(0.0, |_| 1e-2, 300);
    assert_eq!(u, follow);
    assert_eq!(quiet.len(), 1, "only the lowered w_ref: {quiet:?}");
    let mut c = Controller::new(&start_config()).unwrap();
    c.reset(0.0);
    c.set_period(1e-2).unwrap();
    let mut t = 0.0_f64;
    for (k, &bits) in u.iter().enumerate() {
        let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
        let plain = c.step(&Measurement {
            y,
            reference: Reference::position(xr),
            known_state: None,
        });
        assert_eq!(plain.to_bits(), bits, "sample {k}");
        t += 1e-2;
    }
}

#[test]
fn a_jittering_step_is_reported_a_bounded_number_of_times_not_at_every_step() {
    let h = |k: usize| [1.5e-3, 2.5e-3, 3.5e-3, 0.5e-3][k % 4];
    // The advisor's findings (this jittering loop saturates u) are not about the step.
    let about_the_step = |w: Vec<String>| -> Vec<String> {
        w.into_iter()
            .filter(|m| !m.starts_with("advisor:"))
            .collect()
    };
    let warnings = about_the_step(stepped(1e-3, h, 400).1);
    assert_eq!(
        warnings.len(),
        STEP_CHANGES_REPORTED as usize,
        "{warnings:?}"
    );
    assert!(warnings.last().unwrap().contains("not reported"));
    assert!(warnings.iter().any(|w| w.contains("shorter than Ts")) || h(3) < 1e-3);
    // With Ts = 0 nothing is said about h, but a w_ref lowered and restored at every
    // other step is reported a bounded number of times too.
    let warnings = about_the_step(stepped(0.0, |k| [1e-3, 6e-3][k % 2], 400).1);
    assert_eq!(
        warnings.len(),
        STEP_CHANGES_REPORTED as usize,
        "{warnings:?}"
    );
    assert!(warnings[0].contains("lowered to 333.3"), "{}", warnings[0]);
    assert!(
        warnings[1].contains("back to its configured 1000"),
        "{}",
        warnings[1]
    );
    assert!(warnings[2].contains("not reported"), "{}", warnings[2]);
}

#[test]
fn h_changing_once_is_reported_once_and_back_to_ts_once_more() {
    let (_, warnings) = stepped(
        1e-3,
        |k| {
            if k < 100 {
                1e-3
            } else if k < 200 {
                2e-3
            } else {
                1e-3
            }
        },
        300,
    );
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].contains("h = 2 Ts"), "{}", warnings[0]);
    assert!(warnings[1].contains("equals Ts"), "{}", warnings[1]);
}

#[test]
fn a_differentiator_bandwidth_too_high_for_ts_is_refused_with_its_fmu_name() {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.set_float64(&[vr::W_REF], &[5000.0]).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    let e = i.exit_initialization_mode().unwrap_err();
    assert!(e.message.contains("w_ref"), "{}", e.message);
    // With Ts = 0 it is accepted, and lowered at a step too long for it (handled: OK).
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.set_float64(&[vr::W_REF, vr::TS], &[5000.0, 0.0]).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    match i.do_step(0.0, 1e-3).unwrap() {
        Success::Handled(m) => assert!(m.contains("lowered to 2000"), "{m}"),
        other => panic!("not handled: {other:?}"),
    }
}

/// The closed loop of the three FMUs' models at h = Ts (the coupling order of the docs),
/// `set` applied to the controller before initialization and `plant_sign` times u fed to
/// the plant; `y_scale` times the plant's y fed to the controller. Returns the warnings.
fn advised_loop(
    seconds: f64,
    set: impl FnOnce(&mut Instance<KesoAsmcModel>),
    plant_sign: f64,
    y_scale: f64,
) -> Vec<String> {
    use eha_plant::reference::ReferenceTrajectory;
    use eha_plant::{Plant, PlantParameters};
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    set(&mut i);
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let mut plant = Plant::new(PlantParameters::default()).unwrap();
    let reference = ReferenceTrajectory::default();
    let mut warnings = Vec::new();
    let ts = 1e-3;
    for k in 0..(seconds / ts).round() as usize {
        let t = k as f64 * ts;
        let y = plant.outputs().measured_position;
        let x_ref = reference.sample(t).position;
        i.set_float64(&[vr::X_REF, vr::Y], &[y_scale * x_ref, y_scale * y])
            .unwrap();
        if let Success::Warning(m) = i.do_step(t, ts).unwrap() {
            warnings.push(m.into_owned());
        }
        plant.advance(ts, plant_sign * i.values()[U]).unwrap();
    }
    warnings
}

#[test]
fn the_default_closed_loop_over_10_s_logs_no_advisor_warning() {
    let w = advised_loop(10.0, |_| {}, 1.0, 1.0);
    assert!(w.is_empty(), "{w:?}");
}

#[test]
fn the_advisor_only_observes_the_outputs_are_the_same_with_it_off() {
    let run = |enabled: bool| {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.set_boolean(&[vr::ADVISOR_ENABLED], &[enabled]).unwrap();
        i.set_float64(&[vr::ADVISOR_OBSERVER_ERROR], &[1e-9])
            .unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let mut out = Vec::new();
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let y = if (k / 20) % 2 == 0 { 0.0 } else { 0.005 };
            i.set_float64(&[vr::X_REF, vr::Y], &[2000.0, y]).unwrap();
            let warned = matches!(i.do_step(t, 1e-3).unwrap(), Success::Warning(_));
            out.push((i.values()[U].to_bits(), i.values()[D_HAT].to_bits(), warned));
        }
        out
    };
    let (on, off) = (run(true), run(false));
    assert!(on.iter().any(|r| r.2), "the provoking run warns");
    assert!(off.iter().all(|r| !r.2), "disabled: silent");
    for (k, (a, b)) in on.iter().zip(&off).enumerate() {
        assert_eq!((a.0, a.1), (b.0, b.1), "sample {k}");
    }
}

#[test]
fn a_stroke_in_millimetres_is_reported_once_naming_y_and_x_ref() {
    // The trapezoid in millimetres (y following it): beyond 10 m from 10 mm on, once.
    let reference = eha_plant::reference::ReferenceTrajectory::default();
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let mut w = Vec::new();
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let mm = 1000.0 * reference.sample(t).position;
        i.set_float64(&[vr::X_REF, vr::Y], &[mm, mm]).unwrap();
        if let Success::Warning(m) = i.do_step(t, 1e-3).unwrap() {
            w.push(m.into_owned());
        }
    }
    let stroke: Vec<_> = w.iter().filter(|m| m.contains("advisorStroke")).collect();
    assert_eq!(stroke.len(), 1, "{w:?}");
    let m = stroke[0];
    assert!(
        m.contains("`y` = ") && m.contains("`x_ref` = ") && m.contains("millimetres"),
        "{m}"
    );
}

#[test]
fn a_plant_driven_with_the_opposite_sign_saturates_u_and_is_reported_once() {
    let w = advised_loop(3.0, |_| {}, -1.0, 1.0);
    let sat: Vec<_> = w
        .iter()
        .filter(|m| m.contains("`u` has been saturated"))
        .collect();
    assert_eq!(sat.len(), 1, "{w:?}");
    assert!(
        sat[0].contains("`u_max` = 15 V") && sat[0].contains("sign"),
        "{}",
        sat[0]
    );
}

#[test]
fn a_gain_stuck_at_k_max_is_reported_once_naming_k_s_and_k_max() {
    // k_max = k_b: the gain starts at k_max and the load's disturbance keeps it there.
    let w = advised_loop(
        4.0,
        |i| {
            i.set_float64(&[vr::K_MAX, vr::ADVISOR_GAIN_TIME], &[200.0, 0.2])
                .unwrap();
        },
        1.0,
        1.0,
    );
    let gain: Vec<_> = w
        .iter()
        .filter(|m| m.contains("`k_s` has been at `k_max`"))
        .collect();
    assert_eq!(gain.len(), 1, "{w:?}");
    assert!(gain[0].contains("`advisorGainTime` = 0.2 s"), "{}", gain[0]);
}

#[test]
fn a_disturbance_estimate_at_u_max_is_reported_once_naming_d_hat() {
    let w = advised_loop(3.0, |_| {}, -1.0, 1.0);
    let d: Vec<_> = w.iter().filter(|m| m.contains("`d_hat` =")).collect();
    assert_eq!(d.len(), 1, "{w:?}");
    assert!(d[0].contains("`u_max` = 15 V"), "{}", d[0]);
}

#[test]
fn a_persistently_large_observer_error_is_reported_once_naming_y_and_x1_hat() {
    // y jumps by 5 mm every 20 ms: no plant the observer models does that.
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let mut w = Vec::new();
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let y = if (k / 20) % 2 == 0 { 0.0 } else { 0.005 };
        i.set_float64(&[vr::Y], &[y]).unwrap();
        if let Success::Warning(m) = i.do_step(t, 1e-3).unwrap() {
            w.push(m.into_owned());
        }
    }
    let obs: Vec<_> = w.iter().filter(|m| m.contains("`y` - `x1_hat`")).collect();
    assert_eq!(obs.len(), 1, "{w:?}");
    assert!(
        obs[0].contains("`advisorObserverError` = 0.001 m"),
        "{}",
        obs[0]
    );
}

/// The observer gains L1..L4 an instance reports after the sets `sets` (value reference, value),
/// in Initialization Mode, and what observerBandwidth then reads.
fn gains_after(sets: &[(u32, f64)]) -> ([f64; 4], f64) {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    for &(vr, x) in sets {
        i.set_float64(&[vr], &[x]).unwrap();
    }
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    let mut g = [0.0; 5];
    i.get_float64(
        &[vr::L1, vr::L2, vr::L3, vr::L4, vr::OBSERVER_BANDWIDTH],
        &mut g,
    )
    .unwrap();
    ([g[0], g[1], g[2], g[3]], g[4])
}

fn close(a: [f64; 4], b: [f64; 4]) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x / y - 1.0).abs() < 1e-9)
}

#[test]
fn observer_bandwidth_sets_q_over_r_and_whichever_was_set_last_wins() {
    let plant = ControllerConfig::default().plant.nominal().unwrap();
    let r = 1e-9;
    let ratio = keso_control::bandwidth::kalman_ratio_for_bandwidth(30.0, &plant).unwrap();
    let (by_q, _) = gains_after(&[(vr::Q, ratio * r)]);
    let (defaults, unset) = gains_after(&[]);
    assert_eq!(unset, 0.0, "not in use by default: Q and R decide");
    assert!(!close(by_q, defaults));
    // The bandwidth set last: it wins over the Q set before it.
    let (g, w) = gains_after(&[(vr::Q, 5.0), (vr::OBSERVER_BANDWIDTH, 30.0)]);
    assert!(close(g, by_q), "{g:?} vs {by_q:?}");
    assert_eq!(w, 30.0);
    // Q (or R) set last: back to Q/R, and observerBandwidth reads 0.
    for last in [vr::Q, vr::R] {
        let start = Values::start(&MODEL_INFO);
        let x = if last == vr::Q { start[Q] } else { start[R] };
        let (g, w) = gains_after(&[(vr::OBSERVER_BANDWIDTH, 30.0), (last, x)]);
        assert!(close(g, defaults), "{g:?}");
        assert_eq!(w, 0.0);
    }
    // R kept, Q follows: the same bandwidth with another R gives the same gain (Theorem 1).
    let (g, _) = gains_after(&[(vr::R, 1e-7), (vr::OBSERVER_BANDWIDTH, 30.0)]);
    assert!(close(g, by_q), "{g:?}");
}

#[test]
fn an_observer_bandwidth_whose_q_over_r_overflows_is_refused_naming_it() {
    let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
    i.set_float64(&[vr::OBSERVER_BANDWIDTH], &[1e300]).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    let e = i.exit_initialization_mode().unwrap_err();
    assert!(e.message.contains("observerBandwidth"), "{}", e.message);
}

//! Bad parameters (docs: "Bad input", item 2 of the hardening issue), through the C ABI of
//! both front ends (the generic FMI 3.0 and FMI 2.0 functions the FMU crates export), for
//! KesoAsmc and EhaPlant:
//!
//! - every invalid value of every Float64 parameter, derived from a table of the parameter's
//!   physics ([`Rule`]) and its declared min, is refused naming the parameter: at the set
//!   (non-finite, below the declared min) or else at exitInitializationMode;
//! - every invalid value of every TUNABLE parameter set in Step Mode is refused at the set
//!   (fmi3Error / fmi2Error, a log line naming it), the previous value is kept (a get returns
//!   it) and the next doStep gives bitwise the outputs of an instance that never saw the set.
#![allow(clippy::undocumented_unsafe_blocks)] // test code: every call follows the FMI contract

use eha_plant_fmu::EhaPlantModel;
use fmi_export::model::{Causality, Model, Start, VarType, Variability, Variable};
use keso_asmc_fmu::KesoAsmcModel;

use common_abi::{Abi, Front, DISCARD, ERROR, FRONTS, OK};
use fmu_test_support::abi as common_abi;

/// What the physics (and the control core's definitions) require of a parameter. Each rule
/// names its invalid values; with the declared min and the non-finite values they are the
/// cases tested.
#[derive(Debug, Clone, Copy)]
enum Rule {
    /// > 0 (a mass, an area, a period, a bandwidth, a stiffness, ...).
    Positive,
    /// >= 0 (a leakage, a damping, a gain where 0 means "off").
    NonNegative,
    /// Any finite value (a position, an amplitude).
    Finite,
    /// Within [lo, hi].
    Range(f64, f64),
    /// Not below the parameter named (k_max >= k_b, static >= Coulomb friction).
    AtLeast(&'static str),
    /// Not above the parameter named (k_min <= k_max).
    AtMost(&'static str),
    /// Below this value (a cut-off below the Nyquist frequency 1/(2 Ts)).
    Below(f64),
    /// Within midStrokePosition ± stroke/2 (between the end stops).
    WithinStroke,
}

/// (parameter, rule, enumeration items to set first so that the rule applies).
type Case = (&'static str, Rule, &'static [(&'static str, i64)]);

const LESO: &[(&str, i64)] = &[("observerKind", 3)];

const KESO_ASMC: &[Case] = &[
    ("A_p", Rule::Positive, &[]),
    ("D_p", Rule::Positive, &[]),
    ("m_p", Rule::Positive, &[]),
    ("beta_e", Rule::Positive, &[]),
    ("C_t", Rule::NonNegative, &[]),
    ("V_c", Rule::Positive, &[]),
    ("K_a", Rule::Positive, &[]),
    ("Ts", Rule::NonNegative, &[]), // 0 = follow the communication step (issue 11)
    ("Q", Rule::NonNegative, &[]),
    ("R", Rule::Positive, &[]),
    ("observerBandwidth", Rule::NonNegative, &[]),
    ("w0", Rule::Positive, LESO),
    ("f_c", Rule::Below(500.0), &[]), // 0.5 / Ts at Ts = 1 ms; 0 = no filter
    ("lambda", Rule::NonNegative, &[]), // 0 = surfacePerMode sqrt(-a1), from the nominal model
    ("surfacePerMode", Rule::Positive, &[]),
    ("boundaryLayer", Rule::NonNegative, &[]), // 0 = sgn
    ("boundaryLayerPeriods", Rule::NonNegative, &[]), // 0 = the fixed layer boundaryLayer
    ("k_s_fixed", Rule::NonNegative, &[]),
    ("k_b", Rule::NonNegative, &[]),
    ("lambda_ks", Rule::NonNegative, &[]),
    ("lambda_ac", Rule::NonNegative, &[]),
    ("k_min", Rule::AtMost("k_max"), &[]),
    ("k_max", Rule::AtLeast("k_b"), &[]),
    ("w_s", Rule::Positive, &[]),
    ("k_p", Rule::NonNegative, &[]),
    ("k_i", Rule::NonNegative, &[]),
    ("k_d", Rule::NonNegative, &[]),
    ("T_f", Rule::Positive, &[]),
    ("T_t", Rule::Positive, &[]),
    ("u_max", Rule::Positive, &[]),
    ("du_max", Rule::NonNegative, &[]), // 0 = no rate limit
    ("w_ref", Rule::Positive, &[]),
    ("signalLimit", Rule::Positive, &[]),
    // The advisor's thresholds: only their declared ranges (0 is a threshold that always
    // warns, allowed).
    ("advisorGainTime", Rule::NonNegative, &[]),
    ("advisorFraction", Rule::Range(0.0, 1.0), &[]),
    ("advisorStroke", Rule::NonNegative, &[]),
    ("advisorObserverError", Rule::NonNegative, &[]),
];

const EHA_PLANT: &[Case] = &[
    ("A_p", Rule::Positive, &[]),
    ("D_p", Rule::Positive, &[]),
    ("beta_e", Rule::Positive, &[]),
    ("C_t", Rule::NonNegative, &[]),
    ("K_a", Rule::Positive, &[]),
    ("externalLeakage", Rule::NonNegative, &[]),
    ("stroke", Rule::Positive, &[]),
    ("midStrokePosition", Rule::Finite, &[]),
    ("deadVolume", Rule::Positive, &[]),
    ("chargePressure", Rule::NonNegative, &[]),
    ("checkValveConductance", Rule::Positive, &[]),
    ("reliefPressure", Rule::Positive, &[]),
    ("reliefConductance", Rule::Positive, &[]),
    ("flushingConductance", Rule::NonNegative, &[]),
    ("flushingPressure", Rule::NonNegative, &[]),
    ("flushingShiftPressure", Rule::Positive, &[]),
    ("initialLowPressure", Rule::NonNegative, &[]),
    ("speedTimeConstant", Rule::NonNegative, &[]),
    ("maxPumpSpeed", Rule::Positive, &[]),
    ("carriageMass", Rule::Positive, &[]),
    ("loadMass", Rule::NonNegative, &[]),
    ("gravity", Rule::NonNegative, &[]),
    ("carriageGravityFactor", Rule::Range(-1.0, 1.0), &[]),
    ("coulombFriction", Rule::NonNegative, &[]),
    ("staticFriction", Rule::AtLeast("coulombFriction"), &[]),
    ("stribeckVelocity", Rule::Positive, &[]),
    ("frictionSmoothingVelocity", Rule::Positive, &[]),
    ("viscousFriction", Rule::NonNegative, &[]),
    ("endStopStiffness", Rule::Positive, &[]),
    ("endStopDamping", Rule::NonNegative, &[]),
    ("ropeStiffness", Rule::Positive, &[]),
    ("ropeDamping", Rule::NonNegative, &[]),
    ("ropePickupPosition", Rule::Finite, &[]),
    ("floorStiffness", Rule::Positive, &[]),
    ("floorDamping", Rule::NonNegative, &[]),
    ("initialPosition", Rule::WithinStroke, &[]),
    ("springStiffness", Rule::NonNegative, &[]),
    ("springRestPosition", Rule::Finite, &[]),
    ("maxStep", Rule::Range(1e-9, 1e-3), &[]),
    ("tolerance", Rule::Range(1e-12, 1e-2), &[]),
    ("noiseVariance", Rule::NonNegative, &[]),
    ("noiseAmplitude1", Rule::Finite, &[]),
    ("noiseFrequency1", Rule::NonNegative, &[]),
    ("noiseAmplitude2", Rule::Finite, &[]),
    ("noiseFrequency2", Rule::NonNegative, &[]),
];

fn var<M: Model>(name: &str) -> &'static Variable {
    M::info()
        .variable_by_name(name)
        .unwrap_or_else(|| panic!("{}: no variable `{name}`", M::info().model_name))
}

fn start<M: Model>(name: &str) -> f64 {
    match var::<M>(name).start {
        Some(Start::Float64(x)) => x,
        other => panic!("`{name}`: start {other:?}"),
    }
}

/// The invalid values of one parameter: the non-finite ones, below its declared min, beyond
/// its declared max, and what its rule excludes.
fn invalid_values<M: Model>(name: &str, rule: Rule) -> Vec<f64> {
    let v = var::<M>(name);
    let x0 = start::<M>(name);
    let scale = x0.abs().max(1.0);
    let mut out = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    if let Some(min) = v.min {
        out.push(min - min.abs().max(1.0));
    }
    if let Some(max) = v.max {
        out.push(max + max.abs().max(1.0));
    }
    match rule {
        Rule::Positive => out.extend([0.0, -scale]),
        Rule::NonNegative => out.push(-scale),
        Rule::Finite => {}
        Rule::Range(lo, hi) => out.extend([lo - (hi - lo), hi + (hi - lo)]),
        Rule::AtLeast(other) => out.push(0.5 * start::<M>(other)),
        Rule::AtMost(other) => out.push(2.0 * start::<M>(other)),
        Rule::Below(limit) => out.extend([limit, 2.0 * limit]),
        Rule::WithinStroke => {
            let (mid, half) = (start::<M>("midStrokePosition"), 0.5 * start::<M>("stroke"));
            out.extend([mid - 2.0 * half, mid + 2.0 * half]);
        }
    }
    out
}

/// Every Float64 parameter of the model has a rule (a new parameter cannot go untested).
fn table_covers<M: Model>(table: &[Case]) {
    for v in M::info().variables {
        if v.causality == Causality::Parameter && v.ty == VarType::Float64 {
            assert!(
                table.iter().any(|(n, ..)| *n == v.name),
                "{}: parameter `{}` has no rule",
                M::info().model_name,
                v.name
            );
        }
    }
}

fn names(lines: &[(u32, String)], name: &str) -> bool {
    let quoted = format!("`{name}`");
    lines
        .iter()
        .any(|(s, m)| (*s == ERROR || *s == DISCARD) && m.contains(&quoted))
}

/// Returns (cases, refused at the set, refused at exitInitializationMode).
fn before_the_run<M: Model>(front: Front, table: &[Case]) -> (usize, usize, usize) {
    table_covers::<M>(table);
    let (mut cases, mut at_set, mut at_exit) = (0, 0, 0);
    for &(name, rule, context) in table {
        let vr = var::<M>(name).vr;
        for x in invalid_values::<M>(name, rule) {
            cases += 1;
            let i = Abi::<M>::new(front);
            for &(e, item) in context {
                assert_eq!(i.set_enum(var::<M>(e).vr, item), OK);
            }
            let what = format!("{front:?} {}: `{name}` = {x}", M::info().model_name);
            // A value the parameter cannot take is a Discard (the old value is kept).
            if i.set(vr, x) == DISCARD {
                assert!(
                    names(&i.lines_since(0), name),
                    "{what}: {:?}",
                    i.lines_since(0)
                );
                // FMI 2.0 allows no getter in instantiated: read it in Initialization Mode.
                assert_eq!(i.enter_init(), OK, "{what}");
                assert_eq!(i.get(vr).to_bits(), start::<M>(name).to_bits(), "{what}");
                at_set += 1;
                continue;
            }
            assert_eq!(i.enter_init(), OK, "{what}");
            let n = i.n_lines();
            assert_eq!(
                i.exit_init(),
                ERROR,
                "{what}: exitInitializationMode accepted it"
            );
            assert!(
                names(&i.lines_since(n), name),
                "{what}: {:?}",
                i.lines_since(n)
            );
            at_exit += 1;
        }
    }
    (cases, at_set, at_exit)
}

/// Returns the number of (tunable parameter, invalid value) cases run.
fn during_the_run<M: Model>(front: Front, table: &[Case], input: &str, level: f64) -> usize {
    let mut cases = 0;
    for &(name, rule, context) in table {
        let v = var::<M>(name);
        if v.variability != Variability::Tunable {
            continue;
        }
        for x in invalid_values::<M>(name, rule) {
            cases += 1;
            let what = format!(
                "{front:?} {}: `{name}` = {x} in Step Mode",
                M::info().model_name
            );
            let runs = [Abi::<M>::new(front), Abi::<M>::new(front)];
            let h = 1e-3;
            for r in &runs {
                for &(e, item) in context {
                    assert_eq!(r.set_enum(var::<M>(e).vr, item), OK);
                }
                assert_eq!(r.enter_init(), OK, "{what}");
                assert_eq!(r.exit_init(), OK, "{what}");
                assert_eq!(r.set(var::<M>(input).vr, level), OK);
                for k in 0..3 {
                    assert_eq!(r.step(k as f64 * h, h), OK, "{what}");
                }
            }
            let [x_run, reference] = &runs;
            let n = x_run.n_lines();
            // Discard, not Error: the run goes on with the previous value (an Error would
            // end it, FMI 3.0 §2.3.1).
            assert_eq!(x_run.set(v.vr, x), DISCARD, "{what}: accepted at the set");
            let lines = x_run.lines_since(n);
            assert!(names(&lines, name), "{what}: {lines:?}");
            assert_eq!(
                x_run.get(v.vr).to_bits(),
                start::<M>(name).to_bits(),
                "{what}"
            );
            for k in 3..6 {
                assert_eq!(x_run.step(k as f64 * h, h), OK, "{what}: next doStep");
                assert_eq!(reference.step(k as f64 * h, h), OK);
                assert_eq!(x_run.outputs(), reference.outputs(), "{what}: step {k}");
            }
        }
    }
    cases
}

#[test]
fn every_invalid_parameter_value_is_refused_naming_it_before_the_run() {
    for &front in FRONTS {
        let counts = [
            (
                "KesoAsmc",
                before_the_run::<KesoAsmcModel>(front, KESO_ASMC),
            ),
            (
                "EhaPlant",
                before_the_run::<EhaPlantModel>(front, EHA_PLANT),
            ),
        ];
        for (model, (n, set, exit)) in counts {
            println!("{front:?} {model}: {n} cases, {set} refused at the set, {exit} at exitInitializationMode");
            assert!(exit > 0 && set > 0);
            // The hardening page quotes these counts (the same for both front ends).
            fmu_test_support::assert_the_docs_state(
                "developer/hardening.md",
                &format!("{model} {n} cases ({set} refused at the set, {exit} at exitInitializationMode)"),
            );
        }
    }
}

#[test]
fn an_invalid_tunable_set_in_step_mode_is_refused_at_the_set_and_changes_nothing() {
    for &front in FRONTS {
        let counts = [
            (
                "KesoAsmc",
                during_the_run::<KesoAsmcModel>(front, KESO_ASMC, "x_ref", 0.01),
            ),
            (
                "EhaPlant",
                during_the_run::<EhaPlantModel>(front, EHA_PLANT, "u", 1.0),
            ),
        ];
        for (model, n) in counts {
            println!("{front:?} {model}: {n} tunable cases refused at the set");
            assert!(n > 0);
            // Quoted by the hardening page (the same for both front ends).
            fmu_test_support::assert_the_docs_state(
                "developer/hardening.md",
                &format!("{model} in Step Mode: {n} tunable cases refused at the set"),
            );
        }
    }
}

//! The InitialUnknown dependencies of every FMU, checked by perturbation (issue 16, point 1).
//!
//! FMI 3.0 §2.4.8: an InitialUnknown without `dependencies` "must be assumed" to depend on
//! all knowns; the knowns in Initialization Mode are the inputs, the variables with
//! `initial = exact` (the parameters here) and the independent variable (startTime). Each
//! FMU declares the real dependencies in its TOML (`initial_dependencies`); this test perturbs
//! every known, one at a time, in a fresh instance (set in Instantiated, then
//! fmi3EnterInitializationMode; startTime for the independent variable), reads every
//! InitialUnknown in Initialization Mode and requires that whatever changed is declared.
//! Each known is perturbed twice (a relative and an absolute change), so that a limiter or
//! a dead zone at one value cannot hide a dependency; a perturbation the model refuses (a
//! get in Initialization Mode fails: an inconsistent configuration) shows nothing and is
//! skipped. A declared dependency that no
//! perturbation shows is printed (declaring too much is allowed, too little is not).
#![allow(clippy::undocumented_unsafe_blocks)] // test code: every call follows the FMI contract

use std::collections::BTreeSet;

use eha_plant_fmu::EhaPlantModel;
use fmi_export::fmi3 as f;
use fmi_export::model::{Causality, Initial, Model, Start, VarType, Variable};
use keso_asmc_fmu::KesoAsmcModel;
use trapezoid_reference_fmu::TrapezoidReferenceModel;

use fmu_test_support::abi::{Abi, Front, OK};

/// A known and one way to perturb it.
#[derive(Debug, Clone, Copy)]
enum Change {
    Float(u32, f64),
    Int(u32, i64),
    Bool(u32, bool),
    StartTime(f64),
}

fn is_known(v: &Variable) -> bool {
    match v.causality {
        Causality::Input | Causality::Independent => true,
        Causality::Parameter => v.initial.is_none_or(|i| i == Initial::Exact),
        _ => v.initial == Some(Initial::Exact),
    }
}

/// Two perturbations of `v` (within its min/max).
fn changes<M: Model>(v: &Variable) -> Vec<Change> {
    let fit = |x: f64| v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m);
    match (v.causality, v.ty, v.start) {
        (Causality::Independent, ..) => vec![Change::StartTime(0.25), Change::StartTime(1.5)],
        (_, VarType::Float64, s) => {
            let x0 = match s {
                Some(Start::Float64(x)) => x,
                _ => 0.0,
            };
            let cands = [x0 * 1.37, x0 * 0.61, x0 + 0.1, x0 + 1.0, x0 - 0.1];
            cands
                .into_iter()
                .filter(|&x| x != x0 && fit(x))
                .take(2)
                .map(|x| Change::Float(v.vr, x))
                .collect()
        }
        (_, VarType::Enumeration, s) => {
            let x0 = match s {
                Some(Start::Int64(x)) => x,
                _ => 0,
            };
            let t = M::info()
                .enumeration(v.declared_type.unwrap())
                .expect("enumeration type");
            t.items
                .iter()
                .map(|i| i.value)
                .filter(|&x| x != x0)
                .map(|x| Change::Int(v.vr, x))
                .collect()
        }
        (_, VarType::Int64, s) => {
            let x0 = match s {
                Some(Start::Int64(x)) => x,
                _ => 0,
            };
            vec![
                Change::Int(v.vr, x0.wrapping_add(1)),
                Change::Int(v.vr, x0 / 2 + 7),
            ]
        }
        (_, VarType::Boolean, s) => {
            let b0 = matches!(s, Some(Start::Boolean(true)));
            vec![Change::Bool(v.vr, !b0)]
        }
    }
}

/// The InitialUnknowns (outputs and calculated parameters).
fn unknowns<M: Model>() -> Vec<&'static Variable> {
    M::info()
        .variables
        .iter()
        .filter(|v| v.is_initial_unknown())
        .collect()
}

/// Every InitialUnknown in Initialization Mode after `changes` (none: the start values):
/// the bits of its value, or None if the get failed.
fn probe<M: Model>(changes: &[Change]) -> Vec<Option<u64>> {
    let a = Abi::<M>::new(Front::Fmi3);
    let mut t0 = M::info().default_start_time.unwrap_or(0.0);
    unsafe {
        for &change in changes {
            match change {
                Change::Float(vr, x) => {
                    assert_eq!(f::set_float64::<M>(a.p, &vr, 1, &x, 1), OK, "{change:?}")
                }
                Change::Int(vr, x) => {
                    assert_eq!(f::set_int64::<M>(a.p, &vr, 1, &x, 1), OK, "{change:?}")
                }
                Change::Bool(vr, x) => {
                    assert_eq!(f::set_boolean::<M>(a.p, &vr, 1, &x, 1), OK, "{change:?}")
                }
                Change::StartTime(t) => t0 = t,
            }
        }
        assert_eq!(
            f::enter_initialization_mode::<M>(a.p, false, 0.0, t0, false, 0.0),
            OK
        );
    }
    unknowns::<M>()
        .iter()
        .map(|v| {
            let vr = v.vr;
            unsafe {
                match v.ty {
                    VarType::Float64 => {
                        let mut x = 0.0;
                        (f::get_float64::<M>(a.p, &vr, 1, &mut x, 1) == OK).then(|| x.to_bits())
                    }
                    VarType::Boolean => {
                        let mut x = false;
                        (f::get_boolean::<M>(a.p, &vr, 1, &mut x, 1) == OK).then(|| u64::from(x))
                    }
                    VarType::Int64 | VarType::Enumeration => {
                        let mut x = 0i64;
                        (f::get_int64::<M>(a.p, &vr, 1, &mut x, 1) == OK).then_some(x as u64)
                    }
                }
            }
        })
        .collect()
}

/// The configurations each perturbation is tried in: the start values, and every other item
/// of each enumeration, value of each Boolean and start time (a dependency can show only in
/// another operating point: a trapezoid's position at t0 depends on the stroke only once t0
/// is past the first dwell).
fn contexts<M: Model>() -> Vec<Vec<Change>> {
    let mut out = vec![Vec::new()];
    for v in M::info().variables.iter().filter(|v| is_known(v)) {
        if matches!(v.ty, VarType::Boolean | VarType::Enumeration)
            || v.causality == Causality::Independent
        {
            out.extend(changes::<M>(v).into_iter().map(|c| vec![c]));
        }
    }
    if M::info().model_name == "TrapezoidReference" {
        out.extend([0.7, 2.4, 2.8, 3.3, 4.9].map(|t| vec![Change::StartTime(t)]));
    }
    out
}

/// For each InitialUnknown, the knowns whose perturbation changed it in some context.
fn observed<M: Model>() -> Vec<BTreeSet<u32>> {
    let mut seen = vec![BTreeSet::new(); unknowns::<M>().len()];
    for context in contexts::<M>() {
        let base = probe::<M>(&context);
        if base.iter().any(Option::is_none) {
            continue;
        }
        for k in M::info().variables.iter().filter(|v| is_known(v)) {
            for c in changes::<M>(k) {
                let mut with = context.clone();
                with.push(c);
                let got = probe::<M>(&with);
                if got.iter().any(Option::is_none) {
                    // An invalid configuration (the model refuses it at the get): no evidence.
                    continue;
                }
                for (i, (g, b)) in got.iter().zip(&base).enumerate() {
                    if g != b {
                        seen[i].insert(k.vr);
                    }
                }
            }
        }
    }
    seen
}

fn check<M: Model>() -> usize {
    let info = M::info();
    let name_of = |vr: u32| info.variable(vr).unwrap().name;
    let seen = observed::<M>();
    let mut n = 0;
    for (v, seen) in unknowns::<M>().into_iter().zip(&seen) {
        n += 1;
        let declared: BTreeSet<u32> = match v.initial_dependencies {
            Some(d) => d.iter().copied().collect(),
            None => panic!(
                "{}: InitialUnknown `{}` declares no dependencies (= all knowns); observed: {:?}",
                info.model_name,
                v.name,
                seen.iter().map(|&vr| name_of(vr)).collect::<Vec<_>>()
            ),
        };
        let missing: Vec<&str> = seen.difference(&declared).map(|&vr| name_of(vr)).collect();
        assert!(
            missing.is_empty(),
            "{}: `{}` depends on {missing:?} in Initialization Mode, not declared (declared: {:?})",
            info.model_name,
            v.name,
            declared.iter().map(|&vr| name_of(vr)).collect::<Vec<_>>()
        );
        let unseen: Vec<&str> = declared.difference(seen).map(|&vr| name_of(vr)).collect();
        if !unseen.is_empty() {
            println!(
                "{}: `{}` declares {unseen:?} that no perturbation showed",
                info.model_name, v.name
            );
        }
    }
    n
}

#[test]
fn every_initial_unknown_declares_what_it_depends_on_in_initialization_mode() {
    let n =
        check::<KesoAsmcModel>() + check::<EhaPlantModel>() + check::<TrapezoidReferenceModel>();
    println!("{n} InitialUnknowns checked");
    // KesoAsmc 11 outputs + 8 calculated parameters (lambdaInUse among them), EhaPlant 12 + 5,
    // TrapezoidReference 4 + 2.
    assert_eq!(n, 42);
}

/// Not a test of the FMUs: prints the observed dependencies in TOML form (run with
/// `--ignored --nocapture` to regenerate the lists after a model change, then review them).
#[test]
#[ignore]
fn print_observed_dependencies() {
    fn print<M: Model>() {
        let info = M::info();
        for (v, seen) in unknowns::<M>().into_iter().zip(observed::<M>()) {
            let names: Vec<String> = seen
                .iter()
                .map(|&vr| format!("\"{}\"", info.variable(vr).unwrap().name))
                .collect();
            println!(
                "{} {}: initial_dependencies = [{}]",
                info.model_name,
                v.name,
                names.join(", ")
            );
        }
    }
    print::<KesoAsmcModel>();
    print::<EhaPlantModel>();
    print::<TrapezoidReferenceModel>();
}

/// The Float64 outputs' bits after one step of `h` from start time `t0` with the start
/// values (nothing else set).
fn outputs_after_a_step_from<M: Model>(t0: f64, h: f64) -> Vec<(&'static Variable, u64)> {
    let a = Abi::<M>::new(Front::Fmi3);
    unsafe {
        assert_eq!(
            f::enter_initialization_mode::<M>(a.p, false, 0.0, t0, false, 0.0),
            OK
        );
        assert_eq!(f::exit_initialization_mode::<M>(a.p), OK);
        let (mut e, mut s, mut r, mut last) = (false, false, false, 0.0);
        assert_eq!(
            f::do_step::<M>(a.p, t0, h, false, &mut e, &mut s, &mut r, &mut last),
            OK
        );
    }
    M::info()
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output && v.ty == VarType::Float64)
        .map(|v| (v, a.get(v.vr).to_bits()))
        .collect()
}

/// FMI 3.0 §2.4.8: the knowns of an Output in Step Mode are the inputs, the continuous-time
/// states and the independent variable; `dependencies=""` says "none of them". An output
/// that changes when only the start time changes (same inputs, same parameters) depends on
/// the independent variable and must list it.
fn check_time_dependence<M: Model>() -> usize {
    let info = M::info();
    let h = info.default_step_size.unwrap_or(1e-3);
    let time = info
        .variables
        .iter()
        .find(|v| v.causality == Causality::Independent)
        .map(|v| v.vr);
    let mut n = 0;
    for ((v, a), (_, b)) in outputs_after_a_step_from::<M>(0.75, h)
        .into_iter()
        .zip(outputs_after_a_step_from::<M>(1.5, h))
    {
        if a != b {
            n += 1;
            let declared = v.output_dependencies.unwrap_or(&[]);
            assert!(
                time.is_some_and(|t| declared.contains(&t)),
                "{}: output `{}` changes with the start time alone but does not list the independent variable (declared: {declared:?})",
                info.model_name,
                v.name
            );
        }
    }
    n
}

#[test]
fn every_output_that_changes_with_time_alone_lists_the_independent_variable() {
    assert_eq!(check_time_dependence::<KesoAsmcModel>(), 0);
    assert_eq!(check_time_dependence::<EhaPlantModel>(), 0);
    // x_ref, dx_ref, ddx_ref (a trapezoid of time); dddx_ref is 0 throughout.
    assert_eq!(check_time_dependence::<TrapezoidReferenceModel>(), 3);
}

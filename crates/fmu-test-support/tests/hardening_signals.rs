//! Bad signals during a run (docs: "Bad input", item 3 of the hardening issue): NaN, ±Inf
//! and ±1e300 on the controller's y or x_ref in the closed loop with the plant and the
//! reference, through the FMI instance logic every front end uses.
//!
//! Must hold: u finite and within ±u_max at every sample; `fault` raised at every bad sample;
//! one warning per fault episode (at its first step, naming the input), none at the other
//! samples; `fault` cleared at the first good sample and the tracking back to that of a run
//! without the fault; no Float64 output of any of the three FMUs ever NaN.
use eha_plant_fmu::EhaPlantModel;
use fmi_export::instance::Instance;
use fmi_export::model::{Causality, Model, VarType};
use fmi_export::status::{Outcome, Success};
use keso_asmc_fmu::KesoAsmcModel;
use trapezoid_reference_fmu::TrapezoidReferenceModel;

const TS: f64 = 1e-3;

fn vr<M: Model>(name: &str) -> u32 {
    M::info().variable_by_name(name).expect(name).vr
}

fn get<M: Model>(i: &mut Instance<M>, name: &str) -> f64 {
    let mut out = [0.0];
    i.get_float64(&[vr::<M>(name)], &mut out).expect(name);
    out[0]
}

fn flag(i: &mut Instance<KesoAsmcModel>, name: &str) -> bool {
    let mut out = [false];
    i.get_boolean(&[vr::<KesoAsmcModel>(name)], &mut out)
        .expect(name);
    out[0]
}

fn outputs_not_nan<M: Model>(i: &Instance<M>, t: f64) {
    for v in M::info().variables {
        if v.causality == Causality::Output && v.ty == VarType::Float64 {
            let x = i.values().float64[v.slot];
            assert!(
                !x.is_nan(),
                "{}: output `{}` is NaN at t = {t}",
                M::info().model_name,
                v.name
            );
        }
    }
}

fn start<M: Model>() -> Instance<M> {
    let mut i = Instance::<M>::new("signals", None, false).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

#[derive(Debug, Default)]
struct Record {
    /// Steps whose doStep returned a warning, with the message.
    warnings: Vec<(usize, String)>,
    /// (sample, fault flag, |x - x_ref|)
    samples: Vec<(usize, bool, f64)>,
}

/// The closed loop for `n` samples; at samples in `bad` the controller input `signal` gets
/// `value` instead of the true one.
fn run(n: usize, bad: std::ops::Range<usize>, signal: &str, value: f64) -> Record {
    let mut c = start::<KesoAsmcModel>();
    let mut p = start::<EhaPlantModel>();
    let mut r = start::<TrapezoidReferenceModel>();
    let u_max = get(&mut c, "u_max");
    let mut rec = Record::default();
    for k in 0..n {
        let t = k as f64 * TS;
        let mut x_ref = get(&mut r, "x_ref");
        let mut y = get(&mut p, "y");
        let x = get(&mut p, "x");
        let true_ref = x_ref;
        if bad.contains(&k) {
            match signal {
                "y" => y = value,
                "x_ref" => x_ref = value,
                _ => unreachable!(),
            }
        }
        c.set_float64(
            &[vr::<KesoAsmcModel>("x_ref"), vr::<KesoAsmcModel>("y")],
            &[x_ref, y],
        )
        .unwrap();
        let outcome: Outcome = c.do_step(t, TS);
        match outcome {
            Ok(Success::Ok | Success::Handled(_)) => {}
            Ok(Success::Warning(m)) => rec.warnings.push((k, m.into_owned())),
            Err(f) => panic!("controller doStep failed at t = {t}: {}", f.message),
        }
        let u = get(&mut c, "u");
        assert!(
            u.is_finite() && u.abs() <= u_max,
            "u = {u} at t = {t} ({signal} = {value})"
        );
        rec.samples
            .push((k, flag(&mut c, "fault"), (x - true_ref).abs()));
        p.set_float64(&[vr::<EhaPlantModel>("u")], &[u]).unwrap();
        p.do_step(t, TS).unwrap();
        r.do_step(t, TS).unwrap();
        outputs_not_nan(&c, t);
        outputs_not_nan(&p, t);
        outputs_not_nan(&r, t);
    }
    rec
}

const N: usize = 2500;
const BAD: std::ops::Range<usize> = 1000..1200;

fn max_error(rec: &Record, from: usize) -> f64 {
    rec.samples[from..].iter().map(|s| s.2).fold(0.0, f64::max)
}

#[test]
fn bad_values_on_y_or_x_ref_hold_u_raise_the_fault_warn_once_and_recover() {
    let clean = run(N, 0..0, "y", 0.0);
    assert!(clean.warnings.is_empty(), "{:?}", clean.warnings);
    assert!(clean.samples.iter().all(|s| !s.1));
    let clean_tail = max_error(&clean, N - 500);
    for signal in ["y", "x_ref"] {
        for value in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300] {
            let rec = run(N, BAD, signal, value);
            let what = format!("{signal} = {value}");
            for &(k, fault, _) in &rec.samples {
                assert_eq!(fault, BAD.contains(&k), "{what}: fault flag at sample {k}");
            }
            assert_eq!(
                rec.warnings.len(),
                1,
                "{what}: one warning per episode, got {:?}",
                rec.warnings
            );
            let (k, m) = &rec.warnings[0];
            assert_eq!(
                *k, BAD.start,
                "{what}: the warning comes at the first bad sample"
            );
            assert!(
                m.contains(&format!("`{signal}`")),
                "{what}: the warning names the input: {m}"
            );
            // Recovered: over the last 0.5 s the tracking is that of the run without fault.
            let tail = max_error(&rec, N - 500);
            assert!(
                tail <= clean_tail * 1.5 + 0.2e-3,
                "{what}: max |x - x_ref| over the last 0.5 s = {tail} (without fault {clean_tail})"
            );
        }
    }
}

#[test]
fn two_fault_episodes_give_two_warnings() {
    // A run with two separate bad windows on y: one warning each.
    let mut c = start::<KesoAsmcModel>();
    let y = vr::<KesoAsmcModel>("y");
    let mut warnings = Vec::new();
    for k in 0..300 {
        let bad = (100..110).contains(&k) || (200..205).contains(&k);
        c.set_float64(&[y], &[if bad { f64::NAN } else { 0.0 }])
            .unwrap();
        if let Ok(Success::Warning(_)) = c.do_step(k as f64 * TS, TS) {
            warnings.push(k);
        }
    }
    assert_eq!(warnings, [100, 200]);
}

#[test]
fn a_non_finite_plant_command_is_refused_naming_u_and_the_plant_is_unchanged() {
    for value in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut p = start::<EhaPlantModel>();
        p.do_step(0.0, TS).unwrap();
        let before = p.values().clone();
        p.set_float64(&[vr::<EhaPlantModel>("u")], &[value])
            .unwrap();
        let e = p.do_step(TS, TS).unwrap_err();
        assert!(e.message.contains("`u`"), "{}", e.message);
        assert_eq!(p.time(), TS, "time must not advance");
        for v in EhaPlantModel::info().variables {
            if v.causality == Causality::Output && v.ty == VarType::Float64 {
                assert_eq!(
                    p.values().float64[v.slot].to_bits(),
                    before.float64[v.slot].to_bits(),
                    "u = {value}: output `{}` changed",
                    v.name
                );
            }
        }
        outputs_not_nan(&p, TS);
    }
}

#[test]
fn a_huge_finite_plant_command_keeps_every_output_finite() {
    // A finite command, however large, is a valid input: the motor's speed limit saturates it
    // (eq. (2) with sat(K_a u, +-w_max)), so every step succeeds and the pump runs at its limit.
    for value in [1e300, -1e300, f64::MAX] {
        let mut p = start::<EhaPlantModel>();
        let max_speed = p.values().float64[p.info().variable_by_name("maxPumpSpeed").unwrap().slot];
        for k in 0..200 {
            p.set_float64(&[vr::<EhaPlantModel>("u")], &[value])
                .unwrap();
            if let Err(e) = p.do_step(p.time(), TS) {
                panic!("u = {value:e}, step {k}: {}", e.message);
            }
            outputs_not_nan(&p, k as f64 * TS);
        }
        let omega = p.values().float64[p.info().variable_by_name("omega").unwrap().slot];
        assert!(
            (omega.abs() - max_speed).abs() <= 1e-6 * max_speed && omega.signum() == value.signum(),
            "u = {value:e}: pump speed {omega} rad/s, limit {max_speed}"
        );
    }
}

#[test]
fn a_huge_step_is_discarded_with_the_instance_unchanged_not_run() {
    use fmi_export::status::Severity;
    for h in [1e300, f64::MAX, 1e12] {
        let mut c = start::<KesoAsmcModel>();
        c.do_step(0.0, TS).unwrap();
        let before = c.values().clone();
        let e = c.do_step(TS, h).unwrap_err();
        assert_eq!(e.severity, Severity::Discard, "{}", e.message);
        assert!(e.message.contains("split the step"), "{}", e.message);
        assert_eq!((c.time(), c.values()), (TS, &before));
        c.do_step(TS, TS).unwrap();

        let mut p = start::<EhaPlantModel>();
        let before = p.values().clone();
        let e = p.do_step(0.0, h).unwrap_err();
        assert_eq!(e.severity, Severity::Discard, "{}", e.message);
        assert_eq!((p.time(), p.values()), (0.0, &before));
        p.do_step(0.0, TS).unwrap();

        // The reference is analytic: any finite step is one evaluation.
        let mut r = start::<TrapezoidReferenceModel>();
        let _ = r.do_step(0.0, h);
        outputs_not_nan(&r, 0.0);
    }
}

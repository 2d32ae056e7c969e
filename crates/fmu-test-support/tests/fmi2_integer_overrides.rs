//! The FMI 2.0 Integer override `<name>Integer` of an Enumeration parameter
//! (`fmi_export::xml2::integer_overrides`) through the C functions, on KesoAsmc's
//! `controllerKind` (items 1 = ASMC, 2 = SMC, 3 = PID): both parameters in one
//! fmi2SetInteger call, a refused call that stores neither, and the law in effect (told by
//! the command u of a short run, which differs between the three laws).
use fmi_export::fmi2 as f;
use fmi_export::model::Model;
use fmi_export::xml2::OVERRIDE_VR_OFFSET;
use fmu_test_support::abi::{Abi, Front, OK};
use keso_asmc_fmu::KesoAsmcModel;

const ERROR: u32 = 3;

fn kind() -> u32 {
    KesoAsmcModel::info()
        .variable_by_name("controllerKind")
        .unwrap()
        .vr
}

fn set(a: &Abi<KesoAsmcModel>, vrs: &[u32], xs: &[i32]) -> u32 {
    unsafe { f::set_integer::<KesoAsmcModel>(a.p, vrs.as_ptr(), vrs.len(), xs.as_ptr()) }
}

fn get(a: &Abi<KesoAsmcModel>, vrs: &[u32]) -> Vec<i32> {
    let mut out = vec![-7; vrs.len()];
    let s =
        unsafe { f::get_integer::<KesoAsmcModel>(a.p, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
    assert_eq!(s, OK);
    out
}

fn vr(name: &str) -> u32 {
    KesoAsmcModel::info().variable_by_name(name).unwrap().vr
}

/// The bits of u after 20 steps tracking a 5 mm step from an initialized `a` (the law in
/// effect decides them).
fn u_bits(a: &Abi<KesoAsmcModel>) -> u64 {
    assert_eq!(a.exit_init(), OK);
    for k in 0..20 {
        assert_eq!(a.set(vr("y"), 0.0), OK);
        assert_eq!(a.set(vr("x_ref"), 5e-3), OK);
        assert_eq!(a.step(k as f64 * 1e-3, 1e-3), OK);
    }
    a.get(vr("u")).to_bits()
}

/// The bits of u (as [`u_bits`]) of an instance given `controllerKind` = `item` only.
fn u_of(item: i64) -> u64 {
    let a = Abi::<KesoAsmcModel>::new(Front::Fmi2);
    assert_eq!(a.set_enum(kind(), item), OK);
    assert_eq!(a.enter_init(), OK);
    u_bits(&a)
}

/// The law in effect of an instance in initialization mode: the item whose run it matches.
fn in_effect(a: &Abi<KesoAsmcModel>) -> i64 {
    let u = u_bits(a);
    let matching: Vec<i64> = (1..=3).filter(|&i| u_of(i) == u).collect();
    assert_eq!(
        matching.len(),
        1,
        "the three laws give different u: {matching:?}"
    );
    matching[0]
}

#[test]
fn both_parameters_set_in_one_call_keep_their_own_values_and_the_override_wins() {
    let (e, o) = (kind(), kind() + OVERRIDE_VR_OFFSET);
    let a = Abi::<KesoAsmcModel>::new(Front::Fmi2);
    assert_eq!(set(&a, &[e, o], &[2, 3]), OK);
    assert_eq!(set(&a, &[o, e], &[0, 2]), OK);
    assert_eq!(a.enter_init(), OK);
    assert_eq!(get(&a, &[o, e, o]), [0, 2, 0]);
    assert_eq!(set(&a, &[e, o], &[2, 3]), OK); // fixed: still settable in initialization mode
    assert_eq!(get(&a, &[e, o]), [2, 3]);
    assert_eq!(in_effect(&a), 3);
    let b = Abi::<KesoAsmcModel>::new(Front::Fmi2);
    assert_eq!(set(&b, &[o, e], &[3, 2]), OK);
    assert_eq!(set(&b, &[o], &[0]), OK);
    assert_eq!(b.enter_init(), OK);
    assert_eq!(get(&b, &[e, o]), [2, 0]);
    assert_eq!(in_effect(&b), 2);
}

#[test]
fn a_call_with_a_bad_override_is_an_error_and_stores_neither_parameter() {
    let (e, o) = (kind(), kind() + OVERRIDE_VR_OFFSET);
    let a = Abi::<KesoAsmcModel>::new(Front::Fmi2);
    let n = a.n_lines();
    assert_eq!(set(&a, &[e, o], &[3, 4]), ERROR);
    let lines = a.lines_since(n);
    assert!(
        lines.iter().any(|(s, m)| *s == ERROR
            && m.contains("`controllerKindInteger` = 4 is refused: it takes 0 = use the Enumeration `controllerKind`, or 1 = ASMC, 2 = SMC, 3 = PID")),
        "{lines:?}"
    );
    // neither stored (the error state allows getters for diagnosis)
    assert_eq!(get(&a, &[e, o]), [1, 0]);
    // fmi2Error is the error state: after fmi2Reset both are at their start values.
    assert_eq!(unsafe { f::reset::<KesoAsmcModel>(a.p) }, OK);
    assert_eq!(a.enter_init(), OK);
    assert_eq!(get(&a, &[e, o]), [1, 0]);
}

#[test]
fn an_enumeration_value_that_is_no_item_is_refused_by_the_model_even_under_an_override() {
    let (e, o) = (kind(), kind() + OVERRIDE_VR_OFFSET);
    let a = Abi::<KesoAsmcModel>::new(Front::Fmi2);
    assert_eq!(set(&a, &[o], &[2]), OK);
    let n = a.n_lines();
    assert_ne!(set(&a, &[e], &[9]), OK);
    assert!(a
        .lines_since(n)
        .iter()
        .any(|(_, m)| m.contains("9 is not an item of enumeration ControllerKind")));
    assert_eq!(a.enter_init(), OK);
    assert_eq!(get(&a, &[e, o]), [1, 2]);
    assert_eq!(in_effect(&a), 2);
}

//! A tunable parameter set between two steps changes the very next sample, in each FMU with
//! tunables (KesoAsmc, EhaPlant), through the C functions of both front ends (issue 17): two
//! instances run bitwise alike until one gets the set; the next step's outputs differ (for
//! the plant, as the parameter's meaning says they should).
use fmi_export::model::Model;
use fmu_test_support::abi::{Abi, FRONTS, OK};

use eha_plant_fmu::EhaPlantModel;
use keso_asmc_fmu::KesoAsmcModel;

const H: f64 = 1e-3;

fn vr<M: Model>(name: &str) -> u32 {
    M::info().variable_by_name(name).unwrap().vr
}

fn started<M: Model>(front: fmu_test_support::abi::Front) -> Abi<M> {
    let a = Abi::<M>::new(front);
    assert_eq!(a.enter_init(), OK);
    assert_eq!(a.exit_init(), OK);
    a
}

/// Steps both instances `n` times from step `k0` with `inputs` set before each step.
fn run<M: Model>(pair: [&Abi<M>; 2], k0: usize, n: usize, inputs: &[(u32, f64)]) {
    for k in k0..k0 + n {
        for a in pair {
            for &(vr, x) in inputs {
                assert_eq!(a.set(vr, x), OK);
            }
            assert_eq!(a.step(k as f64 * H, H), OK);
        }
    }
}

#[test]
fn keso_asmc_a_lambda_set_between_steps_changes_the_next_command() {
    for &front in FRONTS {
        let (a, b) = (
            started::<KesoAsmcModel>(front),
            started::<KesoAsmcModel>(front),
        );
        // A 5 mm tracking error: the law's command depends on lambda (S_c = [lambda^2, 2 lambda, 1]).
        let inputs = [
            (vr::<KesoAsmcModel>("y"), 0.0),
            (vr::<KesoAsmcModel>("x_ref"), 5e-3),
        ];
        run([&a, &b], 0, 20, &inputs);
        let u = vr::<KesoAsmcModel>("u");
        assert_eq!(
            a.get(u).to_bits(),
            b.get(u).to_bits(),
            "{front:?}: alike before the set"
        );
        assert_eq!(b.set(vr::<KesoAsmcModel>("lambda"), 80.0), OK, "{front:?}");
        run([&a, &b], 20, 1, &inputs);
        let (ua, ub) = (a.get(u), b.get(u));
        assert_ne!(ua, ub, "{front:?}: the set did not reach the next sample");
        // And the instance with the set keeps the new value (it was not refused or lost).
        assert_eq!(b.get(vr::<KesoAsmcModel>("lambda")), 80.0, "{front:?}");
    }
}

#[test]
fn eha_plant_a_friction_set_between_steps_changes_the_next_state() {
    for &front in FRONTS {
        let (a, b) = (
            started::<EhaPlantModel>(front),
            started::<EhaPlantModel>(front),
        );
        // Drive the pump so the piston moves: viscous friction then acts on the velocity.
        let inputs = [(vr::<EhaPlantModel>("u"), 5.0)];
        run([&a, &b], 0, 200, &inputs);
        let v = vr::<EhaPlantModel>("v");
        assert_eq!(
            a.get(v).to_bits(),
            b.get(v).to_bits(),
            "{front:?}: alike before the set"
        );
        assert!(a.get(v).abs() > 1e-3, "{front:?}: the piston moves");
        let viscous = vr::<EhaPlantModel>("viscousFriction");
        let old = a.get(viscous);
        assert_eq!(b.set(viscous, 10.0 * old + 1e4), OK, "{front:?}");
        run([&a, &b], 200, 1, &inputs);
        let (va, vb) = (a.get(v), b.get(v));
        assert_ne!(va, vb, "{front:?}: the set did not reach the next step");
        // More viscous friction slows the piston.
        assert!(
            vb.abs() < va.abs(),
            "{front:?}: v = {va} before, {vb} with more friction"
        );
    }
}

//! The design family: feasible by the stated rule, resized rather than dropped, a third held out.

use eha_plant::designs::{family, Design, Role, PRESSURE_MARGIN, SPEED_MARGIN};
use eha_plant::reference::ReferenceParameters;
use eha_plant::PlantParameters;

#[test]
fn every_design_of_the_family_holds_and_moves_its_load_within_the_margins() {
    for d in family() {
        let f = d.feasibility();
        assert!(
            f.required_pressure <= PRESSURE_MARGIN * d.plant.relief_pressure,
            "{}: {f:?}",
            d.name
        );
        assert!(
            f.required_speed <= SPEED_MARGIN * d.plant.control_gain * d.nominal().max_command,
            "{}: {f:?}",
            d.name
        );
        d.plant.validate().unwrap();
    }
}

#[test]
fn the_family_has_at_least_twelve_designs_and_a_third_is_held_out() {
    let designs = family();
    let held_out = designs.iter().filter(|d| d.role == Role::HeldOut).count();
    assert!(designs.len() >= 12, "{}", designs.len());
    assert!(
        3 * held_out >= designs.len(),
        "{held_out} of {}",
        designs.len()
    );
    let mut names: Vec<_> = designs.iter().map(|d| d.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), designs.len(), "names are unique");
}

#[test]
fn the_family_spans_the_scales_the_issue_asks_for() {
    let designs = family();
    let calibrated = PlantParameters::default();
    let ratio = |f: &dyn Fn(&Design) -> f64| {
        let v: Vec<f64> = designs.iter().map(f).collect();
        (
            v.iter().cloned().fold(f64::INFINITY, f64::min),
            v.iter().cloned().fold(0.0, f64::max),
        )
    };
    let (lo, hi) = ratio(&|d: &Design| d.plant.piston_area / 7.854e-3);
    assert!(lo <= 0.31 && hi >= 2.99, "area x{lo}-{hi}");
    let (lo, hi) = ratio(&|d: &Design| d.nominal().moving_mass);
    assert!(lo <= 200.0 && hi >= 5000.0, "mass {lo}-{hi}");
    let (lo, hi) =
        ratio(&|d: &Design| d.plant.leakage_coefficient / calibrated.leakage_coefficient);
    assert!(lo <= 0.2 && hi >= 5.0, "leakage x{lo}-{hi}");
    let (lo, hi) = ratio(&|d: &Design| d.plant.bulk_modulus / calibrated.bulk_modulus);
    assert!(lo <= 0.5 && hi >= 1.5, "beta x{lo}-{hi}");
    let (lo, hi) = ratio(&|d: &Design| d.plant.speed_time_constant);
    assert!(lo <= 1e-3 && hi >= 5e-3, "motor lag {lo}-{hi}");
    let (lo, hi) =
        ratio(&|d: &Design| d.plant.noise.white_variance / calibrated.noise.white_variance);
    assert!(lo <= 0.3 && hi >= 10.0, "noise x{lo}-{hi}");
    assert!(
        designs.iter().any(|d| d.spring_stiffness > 0.0),
        "a spring load"
    );
    assert!(
        designs.iter().any(|d| d.plant.load_mass == 0.0),
        "a rigid load"
    );
    assert!(
        designs
            .iter()
            .any(|d| d.plant.load_mass > 0.0 && d.plant.rope_pickup_position >= 0.3),
        "a rope-hung load picked up mid-stroke"
    );
}

#[test]
fn the_nominal_parameters_are_the_plants_own_with_v_c_at_mid_stroke() {
    let d = &family()[0];
    assert_eq!(d.name, "calibrated");
    let n = d.nominal();
    let m = d.plant.nominal_plant();
    assert_eq!(n.moving_mass, 1300.0);
    assert!(
        (n.chamber_volume / 7.854e-3 - 0.542).abs() < 1e-3,
        "{}",
        n.chamber_volume
    );
    assert_eq!(n.max_command, 15.0);
    let b = n.bulk_modulus * n.piston_area * n.pump_displacement * n.control_gain
        / (n.moving_mass * n.chamber_volume);
    assert!((b - m.b).abs() < 1e-9 * b);
}

#[test]
fn an_infeasible_design_is_resized_not_dropped() {
    let base = family().remove(0);
    // Fifteen times the load: the holding pressure exceeds the relief margin.
    let heavy = Design {
        plant: PlantParameters {
            load_mass: 20000.0,
            ..base.plant
        },
        resizing: Vec::new(),
        ..base.clone()
    };
    assert!(!heavy.feasibility().pressure_ok());
    let fixed = heavy.clone().resized();
    assert!(fixed.feasibility().ok());
    assert!(fixed.plant.piston_area > heavy.plant.piston_area);
    assert!(!fixed.resizing.is_empty());
    // Twice the speed: a bigger pump first, then a slower reference.
    let fast = Design {
        reference: ReferenceParameters {
            move_time: 1.0,
            accel_time: 0.25,
            period: 3.0,
            ..base.reference
        },
        resizing: Vec::new(),
        ..base
    };
    assert!(!fast.feasibility().speed_ok());
    let fixed = fast.clone().resized();
    assert!(fixed.feasibility().ok());
    assert!(fixed.plant.pump_displacement > fast.plant.pump_displacement);
}

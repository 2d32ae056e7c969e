//! Specification: every plant parameter is validated and an invalid value is
//! reported with the parameter's name.

use eha_plant::{ParameterError, Plant, PlantError, PlantParameters};

type Setter = fn(&mut PlantParameters, f64);

/// (name, setter, an invalid value besides NaN).
fn cases() -> Vec<(&'static str, Setter, f64)> {
    vec![
        ("piston_area", |p, v| p.piston_area = v, 0.0),
        ("pump_displacement", |p, v| p.pump_displacement = v, -1e-5),
        ("bulk_modulus", |p, v| p.bulk_modulus = v, 0.0),
        (
            "leakage_coefficient",
            |p, v| p.leakage_coefficient = v,
            -1e-12,
        ),
        ("external_leakage", |p, v| p.external_leakage = v, -1e-12),
        ("stroke", |p, v| p.stroke = v, 0.0),
        (
            "mid_stroke_position",
            |p, v| p.mid_stroke_position = v,
            f64::INFINITY,
        ),
        ("dead_volume", |p, v| p.dead_volume = v, 0.0),
        ("charge_pressure", |p, v| p.charge_pressure = v, -1.0),
        (
            "check_valve_conductance",
            |p, v| p.check_valve_conductance = v,
            0.0,
        ),
        ("relief_pressure", |p, v| p.relief_pressure = v, 0.0),
        ("relief_conductance", |p, v| p.relief_conductance = v, 0.0),
        (
            "flushing_conductance",
            |p, v| p.flushing_conductance = v,
            -1.0,
        ),
        ("flushing_pressure", |p, v| p.flushing_pressure = v, -1.0),
        (
            "flushing_shift_pressure",
            |p, v| p.flushing_shift_pressure = v,
            0.0,
        ),
        (
            "initial_low_pressure",
            |p, v| p.initial_low_pressure = v,
            -1.0,
        ),
        ("control_gain", |p, v| p.control_gain = v, 0.0),
        (
            "speed_time_constant",
            |p, v| p.speed_time_constant = v,
            -1e-3,
        ),
        ("max_pump_speed", |p, v| p.max_pump_speed = v, 0.0),
        ("carriage_mass", |p, v| p.carriage_mass = v, 0.0),
        ("load_mass", |p, v| p.load_mass = v, -1.0),
        ("gravity", |p, v| p.gravity = v, -9.81),
        (
            "carriage_gravity_factor",
            |p, v| p.carriage_gravity_factor = v,
            1.5,
        ),
        ("coulomb_friction", |p, v| p.coulomb_friction = v, -1.0),
        ("static_friction", |p, v| p.static_friction = v, 500.0),
        ("stribeck_velocity", |p, v| p.stribeck_velocity = v, 0.0),
        (
            "friction_smoothing_velocity",
            |p, v| p.friction_smoothing_velocity = v,
            0.0,
        ),
        ("viscous_friction", |p, v| p.viscous_friction = v, -1.0),
        ("end_stop_stiffness", |p, v| p.end_stop_stiffness = v, 0.0),
        ("end_stop_damping", |p, v| p.end_stop_damping = v, -1.0),
        ("rope_stiffness", |p, v| p.rope_stiffness = v, 0.0),
        ("rope_damping", |p, v| p.rope_damping = v, -1.0),
        (
            "rope_pickup_position",
            |p, v| p.rope_pickup_position = v,
            f64::NEG_INFINITY,
        ),
        ("floor_stiffness", |p, v| p.floor_stiffness = v, 0.0),
        ("floor_damping", |p, v| p.floor_damping = v, -1.0),
        ("initial_position", |p, v| p.initial_position = v, 2.0),
        ("max_step", |p, v| p.max_step = v, 0.0),
        (
            "noise.white_variance",
            |p, v| p.noise.white_variance = v,
            -1e-7,
        ),
        (
            "noise.harmonic1_amplitude",
            |p, v| p.noise.harmonic1_amplitude = v,
            f64::INFINITY,
        ),
        (
            "noise.harmonic1_frequency",
            |p, v| p.noise.harmonic1_frequency = v,
            -2.0,
        ),
        (
            "noise.harmonic2_amplitude",
            |p, v| p.noise.harmonic2_amplitude = v,
            f64::INFINITY,
        ),
        (
            "noise.harmonic2_frequency",
            |p, v| p.noise.harmonic2_frequency = v,
            -20.0,
        ),
    ]
}

#[test]
fn defaults_are_valid() {
    PlantParameters::default().validate().unwrap();
}

#[test]
fn each_invalid_parameter_gives_its_named_error() {
    for (name, set, bad) in cases() {
        for value in [f64::NAN, bad] {
            let mut p = PlantParameters::default();
            set(&mut p, value);
            let err = p.validate().expect_err(name);
            assert_eq!(err.name(), name, "{value}: {err}");
            assert!(err.to_string().contains(name));
            match Plant::new(p) {
                Err(PlantError::Parameter(e)) => assert_eq!(e.to_string(), err.to_string()),
                other => panic!("{name}: Plant::new gave {other:?}"),
            }
        }
    }
}

#[test]
fn error_kinds_say_what_is_wrong() {
    let p = PlantParameters {
        piston_area: -1.0,
        ..PlantParameters::default()
    };
    assert!(matches!(
        p.validate(),
        Err(ParameterError::NotPositive {
            name: "piston_area",
            ..
        })
    ));
    let p = PlantParameters {
        load_mass: -1.0,
        ..PlantParameters::default()
    };
    assert!(matches!(
        p.validate(),
        Err(ParameterError::Negative {
            name: "load_mass",
            ..
        })
    ));
    let p = PlantParameters {
        bulk_modulus: f64::NAN,
        ..PlantParameters::default()
    };
    assert!(matches!(
        p.validate(),
        Err(ParameterError::NotFinite {
            name: "bulk_modulus",
            ..
        })
    ));
    let p = PlantParameters {
        initial_position: -0.5,
        ..PlantParameters::default()
    };
    assert!(matches!(
        p.validate(),
        Err(ParameterError::OutOfRange {
            name: "initial_position",
            ..
        })
    ));
}

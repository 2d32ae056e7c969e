//! Specification: static and quasi-static sanity of the hydraulics and the
//! load — holding pressures, leak-down through C_t, relief valves, end stops,
//! make-up check valves, rope and floor at rest.

use eha_plant::{idx, Plant, PlantParameters};

fn hanging() -> PlantParameters {
    PlantParameters {
        initial_position: 0.5,
        ..PlantParameters::default()
    }
}

fn run(plant: &mut Plant, seconds: f64, u: f64) {
    let n = (seconds / 1e-3).round() as usize;
    for _ in 0..n {
        plant.advance(1e-3, u).unwrap();
    }
}

#[test]
fn at_reset_the_load_hangs_or_rests_with_the_static_pressures() {
    let p = hanging();
    let g = p.gravity;
    let plant = Plant::new(p).unwrap();
    let o = plant.outputs();
    assert!((o.rope_tension - p.load_mass * g).abs() < 1e-6);
    assert_eq!(o.floor_force, 0.0);
    let pl = (p.load_mass - p.carriage_mass) * g / p.piston_area;
    assert!((o.load_pressure - pl).abs() < 1e-6, "{}", o.load_pressure);
    assert!(o.acceleration.abs() < 1e-9);

    // Long-rope plant at the bottom of the stroke: the load rests on the pad,
    // the rope is slack, and the pressure holds the carriage weight alone
    // (chamber B high).
    let p = PlantParameters::long_rope();
    let plant = Plant::new(p).unwrap();
    let o = plant.outputs();
    assert_eq!(o.rope_tension, 0.0);
    assert!((o.floor_force - p.load_mass * g).abs() < 1e-6);
    assert!((o.load_pressure + p.carriage_mass * g / p.piston_area).abs() < 1e-6);
    assert!(o.pressure_b > o.pressure_a);

    // The calibrated default at the bottom: the soft buffer and the rope share
    // the load, and the pressure holds the carriage weight less the tension.
    let p = PlantParameters::default();
    let plant = Plant::new(p).unwrap();
    let o = plant.outputs();
    assert!(o.rope_tension > 0.0 && o.floor_force > 0.0);
    assert!((o.rope_tension + o.floor_force - p.load_mass * g).abs() < 1e-6);
    let pl = (o.rope_tension - p.carriage_mass * g) / p.piston_area;
    assert!((o.load_pressure - pl).abs() < 1e-6, "{}", o.load_pressure);
}

#[test]
fn a_locked_leak_free_pump_holds_the_load_at_m_g_over_a() {
    // Horizontal carriage, so the pressure carries exactly the hanging load.
    let p = PlantParameters {
        leakage_coefficient: 0.0,
        carriage_gravity_factor: 0.0,
        ..hanging()
    };
    let mut plant = Plant::new(p).unwrap();
    run(&mut plant, 1.0, 0.0);
    let o = plant.outputs();
    let expected = p.load_mass * p.gravity / p.piston_area;
    assert!(
        (o.load_pressure - expected).abs() < 1e-3 * expected,
        "{}",
        o.load_pressure
    );
    assert!(
        (o.position - 0.5).abs() < 1e-6,
        "drift {}",
        o.position - 0.5
    );
    assert!(o.velocity.abs() < 1e-6);
}

#[test]
fn with_the_pump_locked_the_load_sinks_at_ct_pl_over_a() {
    // Mass conservation: leakage C_t p_L is the only flow, so A_p x' = -C_t p_L.
    // (Load lumped into the carriage: the lightly damped rope mode would
    // otherwise superpose a ~1 % velocity ripple for several seconds.)
    let d = hanging();
    let p = PlantParameters {
        coulomb_friction: 0.0,
        static_friction: 0.0,
        viscous_friction: 0.0,
        carriage_mass: d.moving_mass(),
        load_mass: 0.0,
        carriage_gravity_factor: -1.0,
        ..d
    };
    let mut plant = Plant::new(p).unwrap();
    run(&mut plant, 0.5, 0.0);
    for _ in 0..10 {
        run(&mut plant, 0.05, 0.0);
        let o = plant.outputs();
        let v_expected = -p.leakage_coefficient * o.load_pressure / p.piston_area;
        assert!(
            (o.velocity - v_expected).abs() < 1e-3 * v_expected.abs(),
            "v = {}, expected {v_expected}",
            o.velocity
        );
    }
    // And holding needs the pump to supply exactly the leakage: w = C_t p_L / D_p.
    let mut plant = Plant::new(p).unwrap();
    let pl = plant.outputs().load_pressure;
    let u_hold = p.leakage_coefficient * pl / (p.pump_displacement * p.control_gain);
    let mut s = *plant.state();
    s[idx::OMEGA] = p.control_gain * u_hold; // pump already turning at the holding speed
    plant.set_state(s).unwrap();
    run(&mut plant, 1.0, u_hold);
    assert!((plant.outputs().position - 0.5).abs() < 1e-6);
}

#[test]
fn relief_valves_cap_the_load_pressure_and_end_stops_hold() {
    // Without leakage the pump can build any pressure; drive it at full speed
    // against each end stop.
    let base = PlantParameters {
        leakage_coefficient: 0.0,
        ..PlantParameters::default()
    };
    let (lo, hi) = base.end_stops();
    let override_full_flow = base.pump_displacement * base.max_pump_speed / base.relief_conductance;
    for (x0, u) in [(1.0, 20.0), (0.0, -20.0)] {
        let p = PlantParameters {
            initial_position: x0,
            ..base
        };
        let mut plant = Plant::new(p).unwrap();
        let mut max_abs_pl: f64 = 0.0;
        let mut min_chamber = f64::MAX;
        let mut x_range = (f64::MAX, f64::MIN);
        for _ in 0..1500 {
            plant.advance(1e-3, u).unwrap();
            let o = plant.outputs();
            max_abs_pl = max_abs_pl.max(o.load_pressure.abs());
            min_chamber = min_chamber.min(o.pressure_a.min(o.pressure_b));
            x_range = (x_range.0.min(o.position), x_range.1.max(o.position));
        }
        let o = plant.outputs();
        eprintln!(
            "u = {u}: max |p_L| = {:.3} MPa, final p_L = {:.3} MPa, x in [{:.5}, {:.5}], min chamber {:.4} MPa",
            max_abs_pl / 1e6,
            o.load_pressure / 1e6,
            x_range.0,
            x_range.1,
            min_chamber / 1e6
        );
        // Capped at cracking plus the override needed to pass the full pump flow.
        assert!(max_abs_pl < base.relief_pressure + 1.05 * override_full_flow);
        assert!(o.load_pressure.abs() > base.relief_pressure);
        assert!(o.relief_flow.abs() > 0.9 * base.pump_displacement * base.max_pump_speed);
        // End stops hold: about 2 mm penetration under 25 MPa on A_p.
        assert!(x_range.0 > lo - 3e-3 && x_range.1 < hi + 3e-3);
        assert!(o.velocity.abs() < 1e-3);
        // The suction side never falls far below charge pressure: the check
        // valve's static drop at full pump flow is 0.071 MPa; the start-up and
        // the impact on the stop add transients.
        assert!(min_chamber > base.charge_pressure - 0.15e6);
    }
}

#[test]
fn the_pump_speed_follows_ka_u_with_the_lag_and_saturates() {
    let p = hanging();
    let mut plant = Plant::new(p).unwrap();
    // One time constant after a small step: 1 - 1/e of K_a u.
    plant.advance(p.speed_time_constant, 1.0).unwrap();
    let w = plant.outputs().pump_speed;
    let expected = p.control_gain * (1.0 - (-1.0f64).exp());
    assert!((w - expected).abs() < 1e-6 * expected, "{w} vs {expected}");
    plant.advance(0.1, 100.0).unwrap();
    assert!((plant.outputs().pump_speed - p.max_pump_speed).abs() < 1e-6);
}

#[test]
fn a_flushing_bleed_pulls_the_low_side_onto_charge_pressure() {
    let p = PlantParameters {
        flushing_conductance: 2e-10,
        ..hanging()
    };
    let mut plant = Plant::new(p).unwrap();
    let pl = plant.outputs().load_pressure;
    let u_hold = p.leakage_coefficient * pl / (p.pump_displacement * p.control_gain);
    run(&mut plant, 3.0, u_hold);
    let o = plant.outputs();
    assert!(
        (o.pressure_b - p.charge_pressure).abs() < 0.05e6,
        "p_B = {}",
        o.pressure_b
    );
    assert!(o.check_flow > 0.0);
}

/// A horizontal, leak-free carriage with no rope, for the spring's tests.
fn sprung(stiffness: f64, rest: f64) -> PlantParameters {
    PlantParameters {
        leakage_coefficient: 0.0,
        carriage_gravity_factor: 0.0,
        load_mass: 0.0,
        carriage_mass: 800.0,
        spring_stiffness: stiffness,
        spring_rest_position: rest,
        ..PlantParameters::default()
    }
}

#[test]
fn the_spring_is_the_external_force_minus_k_times_x_minus_rest() {
    // The plant's spring and the same force applied through F_ext give the same derivatives,
    // at any state (here mid-move, 0.3 m, 0.2 m/s).
    let with = sprung(2e5, 0.5);
    let without = sprung(0.0, 0.0);
    let mut s = *Plant::new(with).unwrap().state();
    s[idx::X] = 0.3;
    s[idx::V] = 0.2;
    let force = -2e5 * (0.3 - 0.5);
    let (d_with, a_with) = eha_plant::evaluate(&with, &s, 1.0, 0.0);
    let (d_ext, a_ext) = eha_plant::evaluate(&without, &s, 1.0, force);
    assert_eq!(d_with, d_ext);
    assert_eq!(a_with.load_force, a_ext.load_force);
}

#[test]
fn at_reset_the_pressures_hold_the_spring_and_a_locked_pump_keeps_it_there() {
    // Rest position 0.5 m, start at 0: the spring pushes +1e5 N, which the load pressure holds
    // from t = 0 (p_L = -k (x_rest - x0) / A_p), so nothing moves with the pump at rest.
    let p = sprung(2e5, 0.5);
    let mut plant = Plant::new(p).unwrap();
    let o = plant.outputs();
    let expected = -2e5 * 0.5 / p.piston_area;
    assert!(
        (o.load_pressure - expected).abs() < 1e-6 * expected.abs(),
        "{}",
        o.load_pressure
    );
    assert!(o.acceleration.abs() < 1e-9, "{}", o.acceleration);
    run(&mut plant, 0.5, 0.0);
    assert!(
        plant.outputs().position.abs() < 1e-6,
        "{}",
        plant.outputs().position
    );
}

#[test]
fn with_zero_stiffness_the_rest_position_changes_nothing() {
    // springStiffness = 0 (the default): the spring's force is exactly 0.0, so a plant with a
    // rest position set and one without give identical states after a second of motion (the
    // golden fingerprints check the same against the plant before the spring existed).
    let mut a = Plant::new(sprung(0.0, 0.7)).unwrap();
    let mut b = Plant::new(sprung(0.0, 0.0)).unwrap();
    run(&mut a, 1.0, 2.0);
    run(&mut b, 1.0, 2.0);
    assert_eq!(a.state(), b.state());
}

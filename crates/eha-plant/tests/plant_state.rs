//! Specification: export_state/import_state capture the complete dynamic state
//! (including the noise generator), so a restored plant continues bitwise
//! identically; malformed state vectors are rejected without side effects.

use eha_plant::{NoiseParameters, Plant, PlantError, PlantParameters, ReferenceTrajectory};

fn noisy() -> PlantParameters {
    PlantParameters {
        noise: NoiseParameters {
            enabled: true,
            seed: 12345,
            ..NoiseParameters::default()
        },
        ..PlantParameters::default()
    }
}

/// Drives the plant with a P controller on the noisy measurement for `n` ms and
/// returns the bit patterns of the outputs.
fn drive(plant: &mut Plant, n: usize) -> Vec<[u64; 6]> {
    let r = ReferenceTrajectory::default();
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let o = plant.outputs();
        let s = r.sample(o.time);
        let u = 0.46 * s.velocity / 0.0543 + 200.0 * (s.position - o.measured_position);
        plant.advance(1e-3, u).unwrap();
        let o = plant.outputs();
        out.push([
            o.time.to_bits(),
            o.measured_position.to_bits(),
            o.position.to_bits(),
            o.load_pressure.to_bits(),
            o.rope_tension.to_bits(),
            o.pump_speed.to_bits(),
        ]);
    }
    out
}

#[test]
fn restored_state_continues_bitwise_identically() {
    let mut a = Plant::new(noisy()).unwrap();
    a.set_external_force(123.0).unwrap();
    drive(&mut a, 800); // into the rope pick-up
    let mut saved = [0.0; Plant::STATE_LEN];
    a.export_state(&mut saved);
    let cont_a = drive(&mut a, 700);

    // Into a fresh plant ...
    let mut b = Plant::new(noisy()).unwrap();
    b.import_state(&saved).unwrap();
    assert_eq!(drive(&mut b, 700), cont_a);

    // ... and back into the original after it has moved on.
    a.import_state(&saved).unwrap();
    assert_eq!(drive(&mut a, 700), cont_a);

    // The export of a restored plant is the same vector, bit for bit.
    let mut c = Plant::new(noisy()).unwrap();
    c.import_state(&saved).unwrap();
    let mut again = [0.0; Plant::STATE_LEN];
    c.export_state(&mut again);
    assert!(saved
        .iter()
        .zip(&again)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn malformed_states_are_rejected_and_change_nothing() {
    let mut plant = Plant::new(noisy()).unwrap();
    drive(&mut plant, 50);
    let mut good = [0.0; Plant::STATE_LEN];
    plant.export_state(&mut good);
    let before = plant.clone();

    assert!(matches!(
        plant.import_state(&good[..Plant::STATE_LEN - 1]),
        Err(PlantError::StateLength { .. })
    ));
    let mut bad = good;
    bad[0] = 1.0; // the format before the adaptive integrator's memory
    assert!(matches!(
        plant.import_state(&bad),
        Err(PlantError::InvalidState { index: 0, .. })
    ));
    let mut bad = good;
    bad[4] = f64::NAN;
    assert!(matches!(
        plant.import_state(&bad),
        Err(PlantError::InvalidState { index: 4, .. })
    ));
    let mut bad = good;
    bad[1] = -1.0;
    assert!(matches!(
        plant.import_state(&bad),
        Err(PlantError::InvalidState { index: 1, .. })
    ));
    for v in [0.5, -1.0, 4_294_967_296.0] {
        let mut bad = good;
        bad[15] = v;
        assert!(matches!(
            plant.import_state(&bad),
            Err(PlantError::InvalidState { index: 15, .. })
        ));
    }
    let mut bad = good;
    for w in &mut bad[12..20] {
        *w = 0.0;
    }
    assert!(matches!(
        plant.import_state(&bad),
        Err(PlantError::InvalidState { index: 12, .. })
    ));
    // The adaptive integrator's memory: step size and error memory > 0, the
    // switch sides an integer bit mask.
    for (index, v) in [
        (20, 0.0),
        (20, -1e-4),
        (21, 0.0),
        (22, 0.5),
        (22, -1.0),
        (22, 1024.0),
    ] {
        let mut bad = good;
        bad[index] = v;
        assert!(
            matches!(plant.import_state(&bad), Err(PlantError::InvalidState { index: i, .. }) if i == index),
            "{index} = {v}"
        );
    }
    assert_eq!(plant, before);
    plant.import_state(&good).unwrap();
    assert_eq!(plant, before);
}

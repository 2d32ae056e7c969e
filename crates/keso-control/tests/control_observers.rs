//! Each observer's disturbance estimate d_hat while the actuator moves (the integrator-chain
//! LESO recovers d_hat from its total disturbance f_hat = a1 x2 + a2 x3 + b d, so x2 != 0
//! matters), and its estimates through an export and import.

mod common;

use common::NominalEha;
use keso_control::{
    Controller, ControllerConfig, ExtendedStateObserver, ObserverKind, PhysicalParameters,
    STATE_LEN,
};

const TS: f64 = 1e-3;
const KINDS: [ObserverKind; 4] = [
    ObserverKind::Keso,
    ObserverKind::KesoDiscrete,
    ObserverKind::LesoModelBased,
    ObserverKind::LesoIntegratorChain,
];

/// Observe-only on the plant driven open loop by u = 1 V with d = 0.5 V: after the transient it
/// moves at a constant velocity -b (u + d) / a1.
fn observing(kind: ObserverKind, samples: usize) -> (Controller, NominalEha) {
    let mut cfg = ControllerConfig::default();
    cfg.observer.kind = kind;
    let mut c = Controller::new(&cfg).unwrap();
    let mut eha = NominalEha::new(PhysicalParameters::TABLE_1.nominal().unwrap(), 0.0);
    for _ in 0..samples {
        c.observe(eha.state[0], 1.0);
        eha.advance(TS, 10, 1.0, 0.5);
    }
    (c, eha)
}

#[test]
fn every_observer_estimates_the_disturbance_while_the_actuator_moves_at_constant_velocity() {
    for kind in KINDS {
        let (c, eha) = observing(kind, 3000);
        let d = c.diagnostics();
        assert!(
            eha.state[1].abs() > 0.05,
            "{kind:?}: moving, x2 = {}",
            eha.state[1]
        );
        assert!(
            (d.velocity_estimate - eha.state[1]).abs() < 1e-3 * eha.state[1].abs(),
            "{kind:?}: {d:?}"
        );
        assert!(
            (d.disturbance_estimate - 0.5).abs() < 5e-3,
            "{kind:?}: d_hat = {}",
            d.disturbance_estimate
        );
    }
}

#[test]
fn every_observer_exports_and_imports_its_estimates_while_moving() {
    for kind in KINDS {
        let (a, eha) = observing(kind, 1500);
        let mut words = [0.0; STATE_LEN];
        a.export_state(&mut words);
        let mut cfg = ControllerConfig::default();
        cfg.observer.kind = kind;
        let mut b = Controller::new(&cfg).unwrap();
        b.import_state(&words).unwrap();
        let (mut a, mut b) = (a, b);
        a.observe(eha.state[0], 1.0);
        b.observe(eha.state[0], 1.0);
        let (da, db) = (a.diagnostics(), b.diagnostics());
        // The integrator chain converts f_hat to d_hat and back: equal to rounding.
        for (x, y) in [
            (da.position_estimate, db.position_estimate),
            (da.velocity_estimate, db.velocity_estimate),
            (da.acceleration_estimate, db.acceleration_estimate),
            (da.disturbance_estimate, db.disturbance_estimate),
        ] {
            assert!(
                (x - y).abs() <= 1e-9 * (1.0 + x.abs()),
                "{kind:?}: {da:?} {db:?}"
            );
        }
    }
}

#[test]
fn every_observer_takes_and_gives_its_state_as_x1_x2_x3_d_hat_and_y_whatever_its_own_states() {
    let plant = PhysicalParameters::TABLE_1.nominal().unwrap();
    let words = [0.25, -0.4, 3.0, 0.7, 0.249];
    for kind in KINDS {
        let cfg = keso_control::ObserverConfig {
            kind,
            ..ControllerConfig::default().observer
        };
        let mut o = ExtendedStateObserver::new(&cfg, &plant, TS).unwrap();
        o.import(words);
        assert_eq!(o.states(), [words[0], words[1], words[2]], "{kind:?}");
        // The integrator chain keeps f = a1 x2 + a2 x3 + b d and recovers d from it.
        assert!(
            (o.disturbance() - words[3]).abs() < 1e-12,
            "{kind:?}: {}",
            o.disturbance()
        );
        let back = o.export();
        for (x, y) in back.iter().zip(words) {
            assert!((x - y).abs() < 1e-12, "{kind:?}: {back:?}");
        }
    }
}

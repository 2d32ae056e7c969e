//! The controller's dynamic state as f64 words (`export_state` / `import_state`, the FMU
//! state of the glue): every word is written, the flags are where the import checks them.

mod common;

use common::{trapezoidal_reference, NominalEha};
use keso_control::observer::OBSERVER_STATE_LEN;
use keso_control::pid::PID_STATE_LEN;
use keso_control::smc::ADAPTIVE_STATE_LEN;
use keso_control::{Controller, ControllerConfig, Measurement, PhysicalParameters, STATE_LEN};

/// Where the words of each part start (the layout `export_state` documents).
const ADAPTIVE: usize = OBSERVER_STATE_LEN + 3 + 5;
const PREVIOUS_COMMAND: usize = ADAPTIVE + ADAPTIVE_STATE_LEN + PID_STATE_LEN;

fn exported(c: &Controller) -> [f64; STATE_LEN] {
    let mut words = [f64::NAN; STATE_LEN];
    c.export_state(&mut words);
    words
}

#[test]
fn reset_seeds_the_estimates_at_the_measurement_restarts_the_gain_and_keeps_the_last_command() {
    let cfg = ControllerConfig::default();
    let mut c = Controller::new(&cfg).unwrap();
    let mut eha = NominalEha::new(PhysicalParameters::TABLE_1.nominal().unwrap(), 0.0);
    for k in 0..1500 {
        let u = c.step(&Measurement {
            y: eha.state[0],
            reference: trapezoidal_reference(k as f64 * 1e-3),
            known_state: None,
        });
        eha.advance(1e-3, 10, u, 0.1);
    }
    let a = &cfg.adaptation;
    let k_start = a.base_gain.clamp(a.min_gain, a.max_gain);
    let before = exported(&c);
    assert_ne!(before[ADAPTIVE], k_start, "the run moved the gain");
    assert_ne!(before[PREVIOUS_COMMAND], 0.0);
    c.reset(0.3);
    let after = exported(&c);
    assert_eq!(after[..OBSERVER_STATE_LEN], [0.3, 0.0, 0.0, 0.0, 0.3]);
    assert_eq!(after[ADAPTIVE..ADAPTIVE + 2], [k_start, k_start]);
    assert_eq!(
        after[ADAPTIVE + ADAPTIVE_STATE_LEN - 1],
        0.0,
        "nothing to pair"
    );
    assert_eq!(after[PREVIOUS_COMMAND], before[PREVIOUS_COMMAND]);
}

#[test]
fn export_writes_every_word_of_the_state_and_the_last_two_are_the_saturated_and_fault_flags() {
    let mut c = Controller::new(&ControllerConfig::default()).unwrap();
    for k in 0..50 {
        c.step(&Measurement {
            y: 0.0,
            reference: trapezoidal_reference(k as f64 * 1e-3),
            known_state: None,
        });
    }
    // A NaN measurement: the sample is a fault, u held.
    c.step(&Measurement {
        y: f64::NAN,
        reference: trapezoidal_reference(0.05),
        known_state: None,
    });
    assert!(c.diagnostics().fault);
    let mut words = [f64::NAN; STATE_LEN];
    c.export_state(&mut words);
    let unwritten: Vec<usize> = (0..STATE_LEN).filter(|&i| words[i].is_nan()).collect();
    assert!(unwritten.is_empty(), "words never written: {unwritten:?}");
    assert_eq!(words[STATE_LEN - 1], 1.0, "fault");
    assert_eq!(
        words[STATE_LEN - 2],
        f64::from(u8::from(c.diagnostics().saturated))
    );
    // A flag that is neither 0 nor 1 is refused.
    let mut b = Controller::new(&ControllerConfig::default()).unwrap();
    for i in [STATE_LEN - 1, STATE_LEN - 2] {
        let mut bad = words;
        bad[i] = 0.5;
        assert!(b.import_state(&bad).is_err(), "word {i}");
    }
    b.import_state(&words).unwrap();
    assert_eq!(b.diagnostics(), c.diagnostics());
}

#[test]
fn import_refuses_a_flag_that_is_neither_0_nor_1_and_takes_any_finite_word_next_to_it() {
    const PID: usize = ADAPTIVE + ADAPTIVE_STATE_LEN;
    // The flags: the adaptation's and the PID's "has a previous sample", needs_seed and
    // needs_reference_seed, saturated and fault.
    let flags = [
        PID - 1,
        PID + 3,
        PREVIOUS_COMMAND + 2,
        PREVIOUS_COMMAND + 3,
        STATE_LEN - 2,
        STATE_LEN - 1,
    ];
    let mut c = Controller::new(&ControllerConfig::default()).unwrap();
    c.step(&Measurement {
        y: 0.01,
        reference: trapezoidal_reference(0.0),
        known_state: None,
    });
    let words = exported(&c);
    for i in flags {
        assert!(
            words[i] == 0.0 || words[i] == 1.0,
            "word {i} = {}",
            words[i]
        );
        let mut bad = words;
        bad[i] = 0.5;
        assert!(
            c.import_state(&bad).is_err(),
            "flag word {i} = 0.5 accepted"
        );
    }
    for i in (0..STATE_LEN).filter(|i| !flags.contains(i)) {
        let mut other = words;
        other[i] = 0.37;
        assert!(c.import_state(&other).is_ok(), "word {i} = 0.37 refused");
    }
}

#[test]
fn export_and_import_with_the_prefilter_give_a_bitwise_identical_continuation() {
    let mut cfg = ControllerConfig::default();
    cfg.observer.prefilter_cutoff_hz = Some(50.0);
    let mut a = Controller::new(&cfg).unwrap();
    let mut eha = NominalEha::new(PhysicalParameters::TABLE_1.nominal().unwrap(), 0.0);
    let step = |c: &mut Controller, eha: &NominalEha, k: usize| {
        c.step(&Measurement {
            y: eha.state[0] + 1e-5 * (k as f64 * 0.37).sin(),
            reference: trapezoidal_reference(k as f64 * 1e-3),
            known_state: None,
        })
    };
    for k in 0..1200 {
        let u = step(&mut a, &eha, k);
        eha.advance(1e-3, 10, u, 0.1);
    }
    let mut b = Controller::new(&cfg).unwrap();
    b.import_state(&exported(&a)).unwrap();
    assert_eq!(exported(&b), exported(&a));
    for k in 1200..1400 {
        let (ua, ub) = (step(&mut a, &eha, k), step(&mut b, &eha, k));
        assert_eq!(ua.to_bits(), ub.to_bits(), "k = {k}");
        eha.advance(1e-3, 10, ua, 0.1);
    }
}

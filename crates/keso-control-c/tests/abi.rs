//! The C functions called as C would: statuses for bad pointers, configurations and storage,
//! and the same commands as keso_control itself.

use std::ptr::{null, null_mut};

use keso_control::{Controller, ControllerConfig, Measurement, Reference};
use keso_control_c::*;

fn defaults() -> KesoConfig {
    let mut config = KesoConfig::default();
    // SAFETY: a valid pointer.
    assert_eq!(unsafe { keso_config_default(&mut config) }, KesoStatus::Ok);
    config
}

#[test]
fn the_heap_controller_gives_the_commands_of_keso_control_bit_for_bit() {
    let config = defaults();
    let mut status = KesoStatus::InternalError;
    // SAFETY: valid pointers; freed at the end.
    let c = unsafe { keso_controller_new(&config, &mut status) };
    assert_eq!(status, KesoStatus::Ok);
    let mut rust = Controller::new(&ControllerConfig::recommended()).unwrap();
    for k in 0..2000 {
        let (y, x_ref) = (
            1e-3 * (k as f64 * 0.01).sin(),
            1e-3 * (k as f64 >= 100.0) as u8 as f64,
        );
        let m = KesoMeasurement {
            y,
            x_ref,
            ..Default::default()
        };
        let mut u = f64::NAN;
        // SAFETY: a live controller and valid pointers.
        assert_eq!(
            unsafe { keso_controller_step(c, &m, &mut u) },
            KesoStatus::Ok
        );
        let want = rust.step(&Measurement {
            y,
            reference: Reference::position(x_ref),
            known_state: None,
        });
        assert_eq!(u.to_bits(), want.to_bits(), "k = {k}");
    }
    let mut d = KesoDiagnostics::default();
    // SAFETY: as above.
    assert_eq!(
        unsafe { keso_controller_diagnostics(c, &mut d) },
        KesoStatus::Ok
    );
    assert_eq!(d.switching_gain, rust.diagnostics().switching_gain);
    assert_eq!(
        d.disturbance_estimate,
        rust.diagnostics().disturbance_estimate
    );
    // SAFETY: from keso_controller_new, not used again.
    unsafe { keso_controller_free(c) };
}

#[test]
fn null_pointers_are_a_status_never_a_crash() {
    let config = defaults();
    let m = KesoMeasurement::default();
    let mut u = 0.0;
    // SAFETY: each call is given NULL where the function checks for it.
    unsafe {
        assert_eq!(keso_config_default(null_mut()), KesoStatus::NullPointer);
        assert_eq!(
            keso_config_check(null(), null_mut(), 0),
            KesoStatus::NullPointer
        );
        let mut status = KesoStatus::Ok;
        assert!(keso_controller_new(null(), &mut status).is_null());
        assert_eq!(status, KesoStatus::NullPointer);
        assert_eq!(
            keso_controller_step(null_mut(), &m, &mut u),
            KesoStatus::NullPointer
        );
        assert_eq!(
            keso_controller_diagnostics(null(), null_mut()),
            KesoStatus::NullPointer
        );
        assert_eq!(
            keso_controller_reconfigure(null_mut(), &config),
            KesoStatus::NullPointer
        );
        keso_controller_free(null_mut());
    }
}

#[test]
fn a_refused_configuration_is_named_in_the_message_and_changes_nothing() {
    let mut bad = defaults();
    bad.piston_area = 0.0;
    let mut message = [0 as std::ffi::c_char; 128];
    // SAFETY: a valid config and a buffer of 128 bytes.
    let status = unsafe { keso_config_check(&bad, message.as_mut_ptr(), message.len()) };
    assert_eq!(status, KesoStatus::InvalidConfig);
    // SAFETY: keso_config_check NUL-terminates within the buffer.
    let text = unsafe { std::ffi::CStr::from_ptr(message.as_ptr()) }
        .to_str()
        .unwrap();
    assert!(text.contains("piston_area"), "{text}");
    // A message longer than the buffer is cut, still NUL-terminated.
    let mut short = [1 as std::ffi::c_char; 8];
    // SAFETY: a buffer of 8 bytes.
    unsafe { keso_config_check(&bad, short.as_mut_ptr(), short.len()) };
    assert_eq!(short[7], 0);

    let mut wrong_enum = defaults();
    wrong_enum.law = 7;
    let mut status = KesoStatus::Ok;
    // SAFETY: valid pointers.
    assert!(unsafe { keso_controller_new(&wrong_enum, &mut status) }.is_null());
    assert_eq!(status, KesoStatus::InvalidEnum);

    let good = defaults();
    // SAFETY: valid pointers; freed below.
    let c = unsafe { keso_controller_new(&good, null_mut()) };
    assert!(!c.is_null());
    // SAFETY: a live controller.
    unsafe {
        assert_eq!(
            keso_controller_reconfigure(c, &bad),
            KesoStatus::InvalidConfig
        );
        assert_eq!(keso_controller_reconfigure(c, &good), KesoStatus::Ok);
        keso_controller_free(c);
    }
}

#[test]
fn the_caller_storage_variant_checks_size_and_alignment_and_needs_no_free() {
    let config = defaults();
    let align = keso_controller_align();
    let size = keso_controller_size();
    assert!(size > 0 && align.is_power_of_two());
    // Storage of u64 words (8-byte aligned, enough for f64 fields), one word extra so that a
    // misaligned pointer into it still has `size` bytes.
    let mut words = vec![0u64; size / 8 + 2];
    let base = words.as_mut_ptr().cast::<u8>();
    let mut c = null_mut();
    // SAFETY: `base` points to at least size + 8 writable bytes, aligned to 8 >= align.
    unsafe {
        assert_eq!(
            keso_controller_init(base, size - 1, &config, &mut c),
            KesoStatus::StorageTooSmall
        );
        if align > 1 {
            assert_eq!(
                keso_controller_init(base.add(1), size, &config, &mut c),
                KesoStatus::StorageMisaligned
            );
        }
        assert_eq!(
            keso_controller_init(base, size, &config, &mut c),
            KesoStatus::Ok
        );
        assert_eq!(c.cast::<u8>(), base);
        let m = KesoMeasurement {
            y: 0.0,
            x_ref: 1e-3,
            ..Default::default()
        };
        let mut u = f64::NAN;
        assert_eq!(keso_controller_step(c, &m, &mut u), KesoStatus::Ok);
        assert!(u.is_finite());
    }
}

#[test]
fn a_bad_measurement_holds_the_command_and_sets_the_fault() {
    let c = {
        let config = defaults();
        // SAFETY: valid pointers.
        unsafe { keso_controller_new(&config, null_mut()) }
    };
    let mut u = 0.0;
    let mut held = 0.0;
    let mut d = KesoDiagnostics::default();
    // SAFETY: a live controller, valid pointers; freed at the end.
    unsafe {
        let good = KesoMeasurement {
            y: 0.0,
            x_ref: 1e-3,
            ..Default::default()
        };
        keso_controller_step(c, &good, &mut held);
        let bad = KesoMeasurement {
            y: f64::NAN,
            x_ref: 1e-3,
            ..Default::default()
        };
        assert_eq!(keso_controller_step(c, &bad, &mut u), KesoStatus::Ok);
        keso_controller_diagnostics(c, &mut d);
        keso_controller_free(c);
    }
    assert_eq!(u, held);
    assert!(d.fault);
}

//! Specification: the reciprocating trapezoidal-velocity reference (1 m, 5 s).

use eha_plant::{ReferenceError, ReferenceParameters, ReferenceTrajectory};

#[test]
fn default_shape_is_documented() {
    let r = ReferenceTrajectory::default();
    assert!((r.max_velocity() - 1.0 / 1.5).abs() < 1e-15);
    assert!((r.max_acceleration() - 1.0 / 0.75).abs() < 1e-12);
    assert_eq!(r.phase_starts(), [0.5, 2.5, 3.0, 5.0]);
    let at = |t: f64| r.sample(t);
    assert_eq!(at(0.0).position, 0.0);
    assert_eq!(at(0.25).velocity, 0.0);
    assert!((at(1.5).position - 0.5).abs() < 1e-15); // mid-rise is mid-stroke
    assert_eq!(at(2.75).position, 1.0);
    assert!((at(4.0).position - 0.5).abs() < 1e-15);
    assert!((at(1.5).velocity - r.max_velocity()).abs() < 1e-15);
    assert!((at(4.0).velocity + r.max_velocity()).abs() < 1e-15);
    assert_eq!(at(0.6).acceleration, r.max_acceleration());
    assert_eq!(at(2.4).acceleration, -r.max_acceleration());
    assert_eq!(at(-1.0).position, 0.0);
}

#[test]
fn periodic_bounded_continuous_and_consistent_derivatives() {
    let r = ReferenceTrajectory::default();
    let h = 1e-6;
    let mut t = 0.0;
    while t < 10.0 {
        let s = r.sample(t);
        assert!((0.0..=1.0).contains(&s.position));
        assert!(s.velocity.abs() <= r.max_velocity() + 1e-12);
        assert!(s.acceleration.abs() <= r.max_acceleration() + 1e-12);
        assert_eq!(s.jerk, 0.0);
        let p = r.sample(t + 5.0);
        assert!((p.position - s.position).abs() < 1e-9 && (p.velocity - s.velocity).abs() < 1e-9);
        // Position and velocity are continuous; derivatives match differences.
        let n = r.sample(t + h);
        assert!(
            (n.position - s.position - h * s.velocity).abs() < 1e-11 + h * h * r.max_acceleration()
        );
        assert!((n.velocity - s.velocity).abs() <= h * r.max_acceleration() + 1e-12);
        t += 1.37e-3;
    }
}

#[test]
fn jerk_impulses_are_the_acceleration_jumps() {
    let r = ReferenceTrajectory::default();
    let imp = r.jerk_impulses();
    assert_eq!(imp.iter().map(|(_, w)| w).sum::<f64>(), 0.0);
    for (t, w) in imp {
        let jump = r.sample(t + 1e-9).acceleration - r.sample(t - 1e-9).acceleration;
        assert!((jump - w).abs() < 1e-9, "at {t}: jump {jump}, impulse {w}");
    }
}

#[test]
fn invalid_shapes_are_named() {
    let d = ReferenceParameters::default();
    let bad = |p: ReferenceParameters| ReferenceTrajectory::new(p).unwrap_err();
    assert!(matches!(
        bad(ReferenceParameters { stroke: 0.0, ..d }),
        ReferenceError::NotPositive { name: "stroke", .. }
    ));
    assert!(matches!(
        bad(ReferenceParameters {
            period: f64::NAN,
            ..d
        }),
        ReferenceError::NotFinite { name: "period" }
    ));
    assert!(matches!(
        bad(ReferenceParameters {
            top_dwell: -0.1,
            ..d
        }),
        ReferenceError::Negative {
            name: "top_dwell",
            ..
        }
    ));
    assert!(matches!(
        bad(ReferenceParameters {
            accel_time: 1.5,
            ..d
        }),
        ReferenceError::AccelTooLong { .. }
    ));
    assert!(matches!(
        bad(ReferenceParameters {
            move_time: 2.5,
            ..d
        }),
        ReferenceError::PhasesExceedPeriod { .. }
    ));
    // A triangular profile (no cruise) is allowed.
    let tri = ReferenceTrajectory::new(ReferenceParameters {
        accel_time: 1.0,
        ..d
    })
    .unwrap();
    assert!((tri.sample(1.5).position - 0.5).abs() < 1e-15);
}

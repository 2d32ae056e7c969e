//! The observer gains of Section III.A and IV.B against the paper's printed values.

use keso_control::linalg::{
    continuous_kalman_covariance, continuous_riccati_residual, spectral_abscissa, spectral_radius,
    zero_order_hold,
};
use keso_control::observer::{
    extended_system, integrator_chain, keso_discrete_gain, keso_gain, leso_integrator_chain_gain,
    leso_model_based_gain,
};
use keso_control::{
    ConfigError, ExtendedStateObserver, NominalPlant, ObserverConfig, ObserverKind,
    PhysicalParameters,
};
use nalgebra::{Matrix4, Vector4};

/// Q that reproduces both printed gains (the paper prints it rounded to 0.17).
const Q: f64 = 0.172;
/// Section IV.B.1: R for noise-free measurements, giving K1.
const R_K1: f64 = 1e-9;
/// Section IV.B.2: R for noisy measurements, giving K2.
const R_K2: f64 = 1e-7;
const K1: [f64; 4] = [38.356, 735.60, 325.10, 13115.0];
const K2: [f64; 4] = [11.977, 71.726, -3.0109, 1311.5];

fn table_1() -> NominalPlant {
    PhysicalParameters::TABLE_1.nominal().unwrap()
}

fn assert_within_percent(got: Vector4<f64>, want: [f64; 4], percent: f64) {
    for i in 0..4 {
        let relative = (got[i] - want[i]).abs() / want[i].abs();
        assert!(
            relative <= percent / 100.0,
            "gain[{i}] = {} differs from the paper's {} by {:.3} %",
            got[i],
            want[i],
            100.0 * relative
        );
    }
}

#[test]
fn table_1_gives_the_coefficients_of_eq_4() {
    let p = table_1();
    // a1 = -A_p^2 beta_e / (m V_c), a2 = -C_t beta_e / V_c, b = beta_e A_p D_p K_a / (m V_c).
    assert!((p.a1 - -10874.769).abs() < 1e-2, "a1 = {}", p.a1);
    assert!((p.a2 - -91.673).abs() < 1e-3, "a2 = {}", p.a2);
    assert!((p.b - 591.5215).abs() < 1e-3, "b = {}", p.b);
}

#[test]
fn keso_gain_with_r_1e_9_is_the_papers_k1_within_1_percent() {
    assert_within_percent(keso_gain(&table_1(), Q, R_K1).unwrap(), K1, 1.0);
}

#[test]
fn keso_gain_with_r_1e_7_is_the_papers_k2_within_1_percent() {
    assert_within_percent(keso_gain(&table_1(), Q, R_K2).unwrap(), K2, 1.0);
}

#[test]
fn theorem_1_scaling_q_and_r_together_leaves_the_gain_unchanged() {
    let plant = table_1();
    let reference = keso_gain(&plant, Q, R_K1).unwrap();
    for beta in [1e-6, 1e-3, 10.0, 1e4] {
        let scaled = keso_gain(&plant, beta * Q, beta * R_K1).unwrap();
        let difference = (scaled - reference).norm() / reference.norm();
        assert!(
            difference < 1e-9,
            "beta = {beta}: relative change {difference}"
        );
    }
    // ... while changing the ratio does change it (K2 is not K1).
    let other = keso_gain(&plant, Q, R_K2).unwrap();
    assert!((other - reference).norm() > 0.5 * reference.norm());
}

#[test]
fn keso_covariance_satisfies_the_riccati_equation_and_the_observer_is_hurwitz() {
    let plant = table_1();
    let (a, _, c) = extended_system(&plant);
    for r in [R_K1, R_K2, 1e-5] {
        let mut w = Matrix4::zeros();
        w[(3, 3)] = Q;
        let p = continuous_kalman_covariance(&a, &c, &w, r).unwrap();
        assert!(continuous_riccati_residual(&a, &c, &w, r, &p) < 1e-10);
        // P is a covariance: symmetric positive definite.
        assert!(p.symmetric_eigenvalues().iter().all(|&e| e > 0.0));
        let k = p * c.transpose() / r;
        assert!(spectral_abscissa(&(a - k * c)).unwrap() < 0.0);
    }
}

#[test]
fn bad_noise_variances_are_typed_errors_never_nan_gains() {
    let plant = table_1();
    assert!(matches!(
        keso_gain(&plant, Q, 0.0),
        Err(ConfigError::NotPositive {
            name: "measurement_noise_variance",
            ..
        })
    ));
    assert!(matches!(
        keso_gain(&plant, Q, -1e-9),
        Err(ConfigError::NotPositive {
            name: "measurement_noise_variance",
            ..
        })
    ));
    assert!(matches!(
        keso_gain(&plant, -0.1, R_K1),
        Err(ConfigError::Negative {
            name: "process_noise_variance",
            ..
        })
    ));
    assert!(matches!(
        keso_gain(&plant, f64::NAN, R_K1),
        Err(ConfigError::NotFinite {
            name: "process_noise_variance",
            ..
        })
    ));
    assert!(matches!(
        keso_gain(&plant, Q, f64::INFINITY),
        Err(ConfigError::NotFinite {
            name: "measurement_noise_variance",
            ..
        })
    ));
    // Q = 0 leaves the disturbance integrator unexcited: no stabilizing solution.
    assert!(matches!(
        keso_gain(&plant, 0.0, R_K1),
        Err(ConfigError::Riccati(_))
    ));
    // A plant whose coefficients are non-finite never reaches the solver.
    assert!(matches!(
        NominalPlant::new(f64::NAN, 0.0, 1.0),
        Err(ConfigError::NotFinite { name: "a1", .. })
    ));
}

#[test]
fn discrete_kalman_gain_over_ts_approaches_the_continuous_gain_as_ts_shrinks() {
    let plant = table_1();
    let continuous = keso_gain(&plant, Q, R_K1).unwrap();
    let mut previous = f64::INFINITY;
    for ts in [1e-3, 1e-4, 1e-5] {
        let discrete = keso_discrete_gain(&plant, Q, R_K1, ts).unwrap();
        let difference = (discrete / ts - continuous).norm() / continuous.norm();
        assert!(
            difference < previous,
            "Ts = {ts}: {difference} did not shrink"
        );
        previous = difference;
    }
    assert!(previous < 1e-2, "at Ts = 1e-5 still {previous} apart");
}

#[test]
fn printed_leso_gains_destabilize_the_model_based_system_but_suit_the_integrator_chain() {
    let plant = table_1();
    let gain = leso_integrator_chain_gain(100.0).unwrap();
    let (a, _, c) = extended_system(&plant);
    assert!(spectral_abscissa(&(a - gain * c)).unwrap() > 0.0);
    let (chain, _, c) = integrator_chain(&plant);
    // (s + w0)^4 on the chain: every pole at -100.
    let abscissa = spectral_abscissa(&(chain - gain * c)).unwrap();
    assert!((abscissa + 100.0).abs() < 1.0, "abscissa {abscissa}");
}

#[test]
fn model_based_leso_places_all_four_poles_at_minus_w0() {
    let plant = table_1();
    let (a, _, c) = extended_system(&plant);
    for w0 in [50.0, 100.0, 400.0] {
        let gain = leso_model_based_gain(&plant, w0).unwrap();
        let closed = a - gain * c;
        // Characteristic polynomial (s + w0)^4 means (A - LC + w0 I)^4 = 0 (Cayley-Hamilton).
        let shifted = closed + Matrix4::identity() * w0;
        let fourth = shifted * shifted * shifted * shifted;
        assert!(
            fourth.norm() < 1e-6 * w0.powi(4) * closed.norm(),
            "w0 = {w0}"
        );
        assert!(spectral_abscissa(&closed).unwrap() < 0.0);
    }
}

#[test]
fn every_observer_kind_is_stable_once_discretized_at_1_ms() {
    let plant = table_1();
    for kind in [
        ObserverKind::Keso,
        ObserverKind::KesoDiscrete,
        ObserverKind::LesoModelBased,
        ObserverKind::LesoIntegratorChain,
    ] {
        let config = ObserverConfig {
            kind,
            ..ObserverConfig::default()
        };
        assert!(
            ExtendedStateObserver::new(&config, &plant, 1e-3).is_ok(),
            "{kind:?}"
        );
    }
}

#[test]
fn zero_order_hold_of_a_double_integrator_is_exact() {
    // x'' = u: Phi = [[1, T], [0, 1]], Gamma = [T^2/2, T].
    let a = nalgebra::Matrix2::new(0.0, 1.0, 0.0, 0.0);
    let b = nalgebra::Vector2::new(0.0, 1.0);
    let (phi, gamma) = zero_order_hold(&a, &b, 0.1);
    assert!((phi - nalgebra::Matrix2::new(1.0, 0.1, 0.0, 1.0)).norm() < 1e-15);
    assert!((gamma - nalgebra::Vector2::new(0.005, 0.1)).norm() < 1e-15);
    assert!(spectral_radius(&Matrix4::identity()).unwrap() == 1.0);
}

//! The pieces of the no-std build that a std build can check against what it uses itself:
//! the fixed-size matrix exponential (Al-Mohy & Higham 2009) against nalgebra's.

use keso_control::linalg::exponential;
use keso_control::observer::extended_system;
use keso_control::ControllerConfig;
use nalgebra::{Matrix4, SMatrix};

/// Relative Frobenius distance.
fn distance<const S: usize>(a: &SMatrix<f64, S, S>, b: &SMatrix<f64, S, S>) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn the_fixed_size_exponential_agrees_with_nalgebras_to_rounding_on_random_matrices() {
    // A small LCG: reproducible entries in [-0.5, 0.5) times a scale from 1e-3 to 100, so
    // every Pade degree and the scaling and squaring are exercised.
    let mut seed = 12345u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for scale in [1e-3, 1e-2, 0.1, 0.5, 1.0, 3.0, 10.0, 100.0] {
        let m = SMatrix::<f64, 7, 7>::from_fn(|_, _| next() * scale);
        let d = distance(&exponential(&m), &m.exp());
        // Both are backward stable to 2^-53; the norm of e^M grows with the scale.
        assert!(d < 1e-13, "scale {scale}: relative distance {d:e}");
    }
}

#[test]
fn the_fixed_size_exponential_agrees_with_nalgebras_on_the_observers_van_loan_matrix() {
    // The badly scaled 8x8 matrix of the discrete KESO's process noise (Table 1 plant), at
    // 1 ms, 50 ms and 1 s: the case that needs the overscaling guard.
    let plant = ControllerConfig::default().plant.nominal().unwrap();
    let (a, _, _) = extended_system(&plant);
    let mut intensity = Matrix4::zeros();
    intensity[(3, 3)] = 0.172;
    for period in [1e-3, 0.05, 1.0] {
        let mut m = SMatrix::<f64, 8, 8>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(-a * period));
        m.fixed_view_mut::<4, 4>(0, 4)
            .copy_from(&(intensity * period));
        m.fixed_view_mut::<4, 4>(4, 4)
            .copy_from(&(a.transpose() * period));
        let d = distance(&exponential(&m), &m.exp());
        assert!(d < 1e-14, "T = {period} s: relative distance {d:e}");
    }
}

#[test]
fn the_exponential_of_zero_is_the_identity_and_of_a_diagonal_the_scalar_exponentials() {
    assert_eq!(exponential(&Matrix4::zeros()), Matrix4::identity());
    let d = Matrix4::from_diagonal(&nalgebra::Vector4::new(-1.0, 0.5, 2.0, -3.0));
    let e = exponential(&d);
    // Accurate relative to the norm of the result (e^2), as a backward-stable method is.
    for i in 0..4 {
        let want = d[(i, i)].exp();
        let error = (e[(i, i)] - want).abs();
        assert!(
            error <= 8.0 * f64::EPSILON * 2.0_f64.exp(),
            "{i}: {error:e}"
        );
    }
    assert!(e.iter().enumerate().all(|(n, v)| n % 5 == 0 || *v == 0.0));
}

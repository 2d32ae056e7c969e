//! The construction-time numerics (`linalg`) against closed forms: the exact discretizations
//! against the matrix exponential's series and integrals done by hand, the Riccati and Lyapunov
//! solutions against their equations (residuals computed here, not by the library), the
//! Kalman filter of an integrator chain against its Butterworth poles, pole placement against
//! the requested poles, and the spectral bounds against matrices whose eigenvalues are known.
//! (Issue 17: the mutants of linalg.rs that the gain tests did not catch.)

use keso_control::linalg::{
    continuous_kalman_covariance, continuous_riccati_residual, discrete_kalman_covariance,
    discrete_riccati_residual, discretize_process_noise, held_and_ramp_hold, lyapunov,
    place_observer_poles, spectral_abscissa, spectral_radius, zero_order_hold,
};
use keso_control::ConfigError;
use nalgebra::{Matrix1, Matrix2, Matrix3, Matrix3x2, Matrix4, RowVector4, Vector1, Vector4};

/// x1' = x2, x2' = x3, x3' = x4 (the integrator chain of the LESO, eq. (12)).
fn chain() -> Matrix4<f64> {
    let mut a = Matrix4::zeros();
    a[(0, 1)] = 1.0;
    a[(1, 2)] = 1.0;
    a[(2, 3)] = 1.0;
    a
}

/// y = x1.
fn first() -> RowVector4<f64> {
    RowVector4::new(1.0, 0.0, 0.0, 0.0)
}

/// White noise of intensity `q` on the last integrator only.
fn last(q: f64) -> Matrix4<f64> {
    let mut w = Matrix4::zeros();
    w[(3, 3)] = q;
    w
}

fn factorial(n: usize) -> f64 {
    (1..=n).map(|k| k as f64).product()
}

/// e^{A T} of the chain: T^(j-i) / (j-i)! above the diagonal (the series ends at A^3).
fn chain_exponential(t: f64) -> Matrix4<f64> {
    Matrix4::from_fn(|i, j| {
        if j >= i {
            t.powi((j - i) as i32) / factorial(j - i)
        } else {
            0.0
        }
    })
}

fn relative(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

#[test]
fn zero_order_hold_with_two_inputs_gives_each_input_its_own_column_of_gamma() {
    // x1' = x2 + w1, x2' = w2 (the first input drives x1 directly, the second the rate):
    // Phi = [[1, T], [0, 1]], Gamma = [[T, T^2/2], [0, T]].
    let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
    let b = Matrix2::identity();
    let t = 0.25;
    let (phi, gamma) = zero_order_hold(&a, &b, t);
    assert!((phi - Matrix2::new(1.0, t, 0.0, 1.0)).norm() < 1e-15);
    assert!(
        (gamma - Matrix2::new(t, t * t / 2.0, 0.0, t)).norm() < 1e-15,
        "{gamma}"
    );
    // Three states, two inputs: the chain x1' = x2, x2' = x3 + w2, x3' = w1. The columns are
    // int_0^T e^{As} b_j ds: of [s^2/2, s, 1] for w1, of [s, 1, 0] for w2.
    let a = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let b = Matrix3x2::new(0.0, 0.0, 0.0, 1.0, 1.0, 0.0);
    let (_, gamma) = zero_order_hold(&a, &b, t);
    let want = Matrix3x2::new(t.powi(3) / 6.0, t * t / 2.0, t * t / 2.0, t, t, 0.0);
    assert!((gamma - want).norm() < 1e-15, "{gamma}");
}

#[test]
fn held_and_ramp_hold_of_a_first_order_lag_is_its_closed_form() {
    // x' = -l x + beta u + rho y(t), u held, y a ramp from y0 to y1 over T:
    // x(T) = e^{-lT} x0 + beta (1 - e^{-lT}) / l u
    //        + rho [ (1 - e^{-lT}) / l y0 + (1/l - (1 - e^{-lT}) / (l^2 T)) (y1 - y0) ].
    let (l, beta, rho, t) = (3.0_f64, 2.0, 5.0, 0.2);
    let e = (-l * t).exp();
    let (phi, inputs) = held_and_ramp_hold(
        &Matrix1::new(-l),
        &Vector1::new(beta),
        &Vector1::new(rho),
        t,
    );
    let current = rho * (1.0 / l - (1.0 - e) / (l * l * t));
    let previous = rho * (1.0 - e) / l - current;
    assert!(relative(phi[(0, 0)], e) < 1e-14);
    assert!(
        relative(inputs[(0, 0)], beta * (1.0 - e) / l) < 1e-14,
        "{inputs}"
    );
    assert!(relative(inputs[(0, 1)], previous) < 1e-13, "{inputs}");
    assert!(relative(inputs[(0, 2)], current) < 1e-13, "{inputs}");
    // The double integrator x1' = x2 + u, x2' = y (the ramp): Gamma_u = [T, 0];
    // x2(T) = int_0^T y = T (y0 + y1) / 2, x1(T) = int_0^T int_0^s y = T^2 (2 y0 + y1) / 6.
    let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
    let (phi, inputs) = held_and_ramp_hold(
        &a,
        &nalgebra::Vector2::new(1.0, 0.0),
        &nalgebra::Vector2::new(0.0, 1.0),
        t,
    );
    assert!((phi - Matrix2::new(1.0, t, 0.0, 1.0)).norm() < 1e-15);
    let want = nalgebra::Matrix2x3::new(t, t * t / 3.0, t * t / 6.0, 0.0, t / 2.0, t / 2.0);
    assert!((inputs - want).norm() < 1e-15, "{inputs}");
}

/// The CARE A P + P A^T + W - P C^T C P / r, computed here.
fn care(a: &Matrix4<f64>, c: &RowVector4<f64>, w: &Matrix4<f64>, r: f64, p: &Matrix4<f64>) -> f64 {
    let terms = [a * p, p * a.transpose(), *w, p * c.transpose() * c * p / r];
    let residual = terms[0] + terms[1] + terms[2] - terms[3];
    residual.norm() / terms.iter().map(|m| m.norm()).sum::<f64>()
}

#[test]
fn the_kalman_filter_of_an_integrator_chain_has_butterworth_poles() {
    // For y = x1 on the chain with noise q on x4, the filter's poles are the left half of the
    // roots of s^8 = q / r: a Butterworth pattern of radius w = (q / r)^(1/8), so
    // L = P C^T / r = [a1 w, a2 w^2, a1 w^3, w^4], a1 = 2 (cos pi/8 + cos 3pi/8), a2 = 2 + sqrt 2.
    let a1 = 2.0 * ((std::f64::consts::PI / 8.0).cos() + (3.0 * std::f64::consts::PI / 8.0).cos());
    let a2 = 2.0 + 2.0_f64.sqrt();
    for (q, r) in [(1.0_f64, 1.0), (1e8, 1.0), (0.172, 1e-9)] {
        let w = (q / r).powf(0.125);
        let p = continuous_kalman_covariance(&chain(), &first(), &last(q), r)
            .unwrap_or_else(|e| panic!("q = {q}, r = {r}: {e}"));
        let gain = p * first().transpose() / r;
        let want = [a1 * w, a2 * w * w, a1 * w.powi(3), w.powi(4)];
        for i in 0..4 {
            assert!(
                relative(gain[i], want[i]) < 1e-9,
                "q = {q}, r = {r}: L = {gain}"
            );
        }
        assert!(
            care(&chain(), &first(), &last(q), r, &p) < 1e-12,
            "q = {q}, r = {r}"
        );
        assert_eq!(p, p.transpose());
    }
}

#[test]
fn the_kalman_covariance_is_unchanged_when_time_is_rescaled_by_1e_minus_45_to_1e60() {
    // t -> t / alpha: A -> alpha A, W -> alpha W, R -> R / alpha multiplies the CARE by alpha,
    // so P is the same. The Hamiltonian's eigenvalues scale by alpha: from 1e-45 to 1e60 the
    // sign iteration converges only thanks to its determinant scaling (unscaled, halving
    // from 1e30 takes 100 iterations, its limit); at 1e60 the determinant overflows, at 1e-45
    // it underflows to 0, and the first steps run unscaled until it is finite and positive.
    let mut a = Matrix4::from_diagonal(&Vector4::new(-1.0, -2.0, -3.0, -4.0));
    a[(0, 1)] = 0.5;
    let c = RowVector4::new(1.0, 1.0, 1.0, 1.0);
    let w = Matrix4::identity();
    let p = continuous_kalman_covariance(&a, &c, &w, 1.0).unwrap();
    assert!(care(&a, &c, &w, 1.0, &p) < 1e-14);
    for alpha in [1e-45, 1e-30, 1e-10, 1e10, 1e30, 1e60] {
        let scaled = continuous_kalman_covariance(&(a * alpha), &c, &(w * alpha), 1.0 / alpha)
            .unwrap_or_else(|e| panic!("alpha = {alpha}: {e}"));
        assert!(
            (scaled - p).norm() < 1e-14 * p.norm(),
            "alpha = {alpha}: {scaled}"
        );
    }
}

#[test]
fn the_riccati_residual_is_the_equations_norm_over_the_sum_of_its_terms_norms() {
    // A = 2 I, P = I, W = 2 e4 e4^T, r = 1, C = e1: A P + P A^T + W - P C^T C P / r
    // = diag(3, 4, 4, 6) (norm sqrt 77), over 2 |A P| + |W| + |C^T C| = 8 + 2 + 1.
    let i = Matrix4::identity();
    let got = continuous_riccati_residual(&(i * 2.0), &first(), &last(2.0), 1.0, &i);
    assert!((got - 77.0_f64.sqrt() / 11.0).abs() < 1e-15, "{got}");
    // With r = 2 the last term halves: diag(3.5, 4, 4, 6), over 8 + 2 + 0.5.
    let got = continuous_riccati_residual(&(i * 2.0), &first(), &last(2.0), 2.0, &i);
    assert!((got - 80.25_f64.sqrt() / 10.5).abs() < 1e-15, "{got}");
    // All terms zero: 0, not 0 / 0.
    let z = Matrix4::zeros();
    assert_eq!(continuous_riccati_residual(&z, &first(), &z, 1.0, &z), 0.0);
    // The discrete one, Phi = 2 I, X = I, Qd = e4 e4^T, r = 1: Phi X Phi^T = 4 I (norm 8),
    // the correction Phi X C^T C X Phi^T / (C X C^T + r) = 2 e1 e1^T (norm 2), so the residual
    // 4 I - 2 e1 e1^T + Qd - X = diag(1, 3, 3, 4) (norm sqrt 35) over 8 + 2 + 1 + 2.
    let got = discrete_riccati_residual(&(i * 2.0), &first(), &last(1.0), 1.0, &i);
    assert!((got - 35.0_f64.sqrt() / 13.0).abs() < 1e-15, "{got}");
    // r = 3: the correction is 4 I / 4 on e1: diag(2, 3, 3, 4), over 8 + 1 + 1 + 2.
    let got = discrete_riccati_residual(&(i * 2.0), &first(), &last(1.0), 3.0, &i);
    assert!((got - 38.0_f64.sqrt() / 12.0).abs() < 1e-15, "{got}");
    assert_eq!(discrete_riccati_residual(&z, &first(), &z, 1.0, &z), 0.0);
}

#[test]
fn the_lyapunov_solution_satisfies_a_x_plus_x_a_t_plus_q_equal_zero() {
    // A non-symmetric, non-normal A and a non-symmetric Q: each term's orientation matters.
    let a = chain() * 3.0 - Matrix4::identity() * 2.0
        + Matrix4::from_fn(|i, j| {
            if i == j + 1 {
                0.5 * (i + 1) as f64
            } else {
                0.0
            }
        });
    let q = Matrix4::from_fn(|i, j| (1 + i + 4 * j) as f64);
    let x = lyapunov(&a, &q).unwrap();
    let residual = a * x + x * a.transpose() + q;
    assert!(residual.norm() < 1e-12 * q.norm(), "{residual}");
    // Diagonal A: X_ij = -Q_ij / (a_i + a_j).
    let d = Vector4::new(-1.0, -2.0, -3.0, -5.0);
    let x = lyapunov(&Matrix4::from_diagonal(&d), &q).unwrap();
    for i in 0..4 {
        for j in 0..4 {
            assert!(relative(x[(i, j)], -q[(i, j)] / (d[i] + d[j])) < 1e-14);
        }
    }
    // Eigenvalues summing to zero (A = 0): no solution.
    assert!(lyapunov(&Matrix4::zeros(), &q).is_none());
}

/// The DARE X = Phi X Phi^T - Phi X C^T (C X C^T + r)^-1 C X Phi^T + Qd, computed here.
fn dare(
    phi: &Matrix4<f64>,
    c: &RowVector4<f64>,
    qd: &Matrix4<f64>,
    r: f64,
    x: &Matrix4<f64>,
) -> f64 {
    let xc = x * c.transpose();
    let correction = phi * xc * xc.transpose() * phi.transpose() / ((c * xc)[(0, 0)] + r);
    let residual = phi * x * phi.transpose() - correction + qd - x;
    residual.norm() / x.norm()
}

#[test]
fn van_loan_gives_e_at_and_the_integrated_noise_covariance_of_the_chain() {
    // Noise q on x4: e^{As} e4 = [s^3/6, s^2/2, s, 1] = g(s), Qd = q int_0^T g g^T ds,
    // Qd_ij = q T^(m+n+1) / (m! n! (m+n+1)) with m = 3 - i, n = 3 - j.
    let (q, t) = (7.0, 0.3);
    let (phi, qd) = discretize_process_noise(&chain(), &last(q), t);
    assert!((phi - chain_exponential(t)).norm() < 1e-15, "{phi}");
    for i in 0..4 {
        for j in 0..4 {
            let (m, n) = (3 - i, 3 - j);
            let want =
                q * t.powi((m + n + 1) as i32) / (factorial(m) * factorial(n) * (m + n + 1) as f64);
            assert!(
                relative(qd[(i, j)], want) < 1e-13,
                "Qd[{i},{j}] = {}",
                qd[(i, j)]
            );
        }
    }
    // A stable diagonal A = -l I with W = I: Phi = e^{-lT} I, Qd = (1 - e^{-2lT}) / (2l) I.
    let (l, t) = (4.0_f64, 0.1);
    let (phi, qd) = discretize_process_noise(&(Matrix4::identity() * -l), &Matrix4::identity(), t);
    assert!((phi - Matrix4::identity() * (-l * t).exp()).norm() < 1e-15);
    let want = (1.0 - (-2.0 * l * t).exp()) / (2.0 * l);
    assert!((qd - Matrix4::identity() * want).norm() < 1e-15, "{qd}");
}

#[test]
fn the_discrete_kalman_covariance_satisfies_its_riccati_equation() {
    // The chain sampled at 1 ms with noise 0.172 on x4 and r / Ts: the setting of the discrete
    // KESO; X symmetric positive definite, the DARE to rounding, the filter Schur-stable.
    let t = 1e-3;
    let (phi, qd) = discretize_process_noise(&chain(), &last(0.172), t);
    for r in [1e-9 / t, 1e-7 / t, 1.0] {
        let x = discrete_kalman_covariance(&phi, &first(), &qd, r).unwrap();
        assert!(dare(&phi, &first(), &qd, r, &x) < 1e-10, "r = {r}");
        assert_eq!(x, x.transpose());
        assert!(
            x.symmetric_eigenvalues().iter().all(|&e| e > 0.0),
            "r = {r}"
        );
        let xc = x * first().transpose();
        let gain = xc / ((first() * xc)[(0, 0)] + r);
        let filter = (Matrix4::identity() - gain * first()) * phi;
        assert!(spectral_radius(&filter).unwrap() < 1.0);
    }
    // A scalar case in the corner x1 (the other states noise-free, decoupled, stable):
    // x = phi^2 x r / (x + r) + q, the positive root of x^2 + (r - phi^2 r - q) x - q r = 0.
    let (f, q, r) = (0.9_f64, 0.5, 2.0);
    let phi = Matrix4::from_diagonal(&Vector4::new(f, 0.5, 0.3, 0.2));
    let mut qd = Matrix4::zeros();
    qd[(0, 0)] = q;
    let x = discrete_kalman_covariance(&phi, &first(), &qd, r).unwrap();
    let b = r - f * f * r - q;
    let want = (-b + (b * b + 4.0 * q * r).sqrt()) / 2.0;
    assert!(relative(x[(0, 0)], want) < 1e-12, "{x}");
    assert!(x.norm() - x[(0, 0)].abs() < 1e-12 * want);
    // C -> k C with R -> k^2 R is the same filter: X unchanged. At Q = 1e150 with k = 1e10
    // the equation's terms (X C^T C X ~ 1e320) overflow, so the solution cannot be checked:
    // refused, never returned unchecked (at k = 1 it is Q times the solution for Q = I).
    let phi = Matrix4::from_diagonal(&Vector4::new(0.9, 0.5, 0.3, 0.2));
    let c = RowVector4::new(1.0, 1.0, 1.0, 1.0);
    let i = Matrix4::identity();
    let x = discrete_kalman_covariance(&phi, &c, &i, 1.0).unwrap();
    let scaled = discrete_kalman_covariance(&phi, &(c * 1e10), &i, 1e20).unwrap();
    assert!((scaled - x).norm() < 1e-14 * x.norm());
    let large = discrete_kalman_covariance(&phi, &c, &(i * 1e150), 1e150).unwrap();
    assert!((large / 1e150 - x).norm() < 1e-14 * x.norm());
    assert!(matches!(
        discrete_kalman_covariance(&phi, &(c * 1e10), &(i * 1e150), 1e170),
        Err(ConfigError::Riccati(_))
    ));
}

#[test]
fn a_riccati_equation_without_a_stabilizing_solution_is_a_typed_error() {
    // The chain without noise: its Hamiltonian has all eigenvalues at 0, on the imaginary
    // axis, so there is no stabilizing solution.
    assert!(matches!(
        continuous_kalman_covariance(&chain(), &first(), &Matrix4::zeros(), 1.0),
        Err(ConfigError::Riccati(_))
    ));
    // An unstable mode (+1) that the output sees only through a coefficient of 1e-12 and no
    // noise drives: the solution the iteration finds does not satisfy the equation to the
    // tolerance, so it is refused rather than returned. Seen through 1e-6 it is accepted and
    // satisfies it.
    let a = Matrix4::from_diagonal(&Vector4::new(1.0, -1.0, -2.0, -3.0));
    let w = Matrix4::from_diagonal(&Vector4::new(0.0, 1.0, 1.0, 1.0));
    let faint = RowVector4::new(1e-12, 1.0, 1.0, 1.0);
    assert!(matches!(
        continuous_kalman_covariance(&a, &faint, &w, 1.0),
        Err(ConfigError::Riccati(_))
    ));
    let seen = RowVector4::new(1e-6, 1.0, 1.0, 1.0);
    let p = continuous_kalman_covariance(&a, &seen, &w, 1.0).unwrap();
    assert!(care(&a, &seen, &w, 1.0, &p) < 1e-12);
}

#[test]
fn pole_placement_puts_all_four_poles_at_minus_the_requested_value() {
    // On the chain the characteristic polynomial of A - L C is s^4 + l1 s^3 + ... + l4:
    // (s + p)^4 gives L = [4p, 6p^2, 4p^3, p^4].
    for p in [1.0_f64, 30.0, 500.0] {
        let l = place_observer_poles(&chain(), &first(), p).unwrap();
        let want = [4.0 * p, 6.0 * p * p, 4.0 * p.powi(3), p.powi(4)];
        for i in 0..4 {
            assert!(relative(l[i], want[i]) < 1e-12, "p = {p}: L = {l}");
        }
    }
    // On a chain with feedback (A + diagonal damping) the poles are still all at -p:
    // (A - L C + p I)^4 = 0.
    let a = chain() - Matrix4::from_diagonal(&Vector4::new(0.0, 2.0, 1.0, 0.0));
    let p = 20.0;
    let l = place_observer_poles(&a, &first(), p).unwrap();
    let shifted = a - l * first() + Matrix4::identity() * p;
    let fourth = shifted * shifted * shifted * shifted;
    assert!(fourth.norm() < 1e-9 * p.powi(4), "{fourth}");
    // Measuring x4 of the chain does not observe x1: refused.
    assert!(matches!(
        place_observer_poles(&chain(), &RowVector4::new(0.0, 0.0, 0.0, 1.0), p),
        Err(ConfigError::Unstable(_))
    ));
}

#[test]
fn the_spectral_abscissa_and_radius_are_the_largest_real_part_and_modulus() {
    // A rotation-and-decay block (eigenvalues -1 +- 2j) beside -3 and -0.5.
    let m = Matrix4::new(
        -1.0, -2.0, 0.0, 0.0, //
        2.0, -1.0, 0.0, 0.0, //
        0.0, 0.0, -3.0, 0.0, //
        0.0, 0.0, 1.0, -0.5,
    );
    assert!((spectral_abscissa(&m).unwrap() - -0.5).abs() < 1e-14);
    assert!((spectral_radius(&m).unwrap() - 3.0).abs() < 1e-14);
    // All eigenvalues inside the unit circle and in the left half plane, the largest a complex
    // pair -1/4 +- j/2: the radius is its modulus sqrt(5) / 4, below 1.
    let m = Matrix4::new(
        -0.25, -0.5, 0.0, 0.0, //
        0.5, -0.25, 0.0, 0.0, //
        0.0, 0.0, -0.5, 0.0, //
        0.0, 0.0, 1.0, -0.125,
    );
    assert!((spectral_radius(&m).unwrap() - 5.0_f64.sqrt() / 4.0).abs() < 1e-14);
    assert!((spectral_abscissa(&m).unwrap() - -0.125).abs() < 1e-14);
    // One unstable real eigenvalue 2: abscissa 2, radius 3 (the -3).
    let mut m = Matrix4::from_diagonal(&Vector4::new(-1.0, 2.0, -3.0, 0.5));
    assert_eq!(spectral_abscissa(&m).unwrap(), 2.0);
    assert_eq!(spectral_radius(&m).unwrap(), 3.0);
    m[(0, 0)] = -0.25;
    m[(1, 1)] = 0.125;
    m[(2, 2)] = -0.5;
    assert_eq!(spectral_radius(&m).unwrap(), 0.5);
}

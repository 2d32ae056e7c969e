//! Small dense linear algebra the controller needs at configuration time:
//! zero-order-hold discretization, the continuous and discrete algebraic
//! Riccati equations of the Kalman filter, pole placement and stability tests.
//!
//! Everything here runs when a controller is built or re-tuned, never per sample,
//! so it may allocate (dynamic matrices for the augmented systems).

use nalgebra::{DMatrix, Matrix4, RowVector4, SMatrix, SVector, Vector4};

use super::error::ConfigError;

/// Exact zero-order-hold discretization of x' = A x + B w over `period`:
/// returns (Phi, Gamma) with Phi = e^{A T} and Gamma = (int_0^T e^{A s} ds) B,
/// both read off the exponential of the augmented matrix [[A, B], [0, 0]] T.
pub fn zero_order_hold<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    period: f64,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, M>) {
    let mut augmented = DMatrix::<f64>::zeros(N + M, N + M);
    augmented.view_mut((0, 0), (N, N)).copy_from(&(a * period));
    augmented.view_mut((0, N), (N, M)).copy_from(&(b * period));
    let exponential = augmented.exp();
    let phi = SMatrix::<f64, N, N>::from_fn(|i, j| exponential[(i, j)]);
    let gamma = SMatrix::<f64, N, M>::from_fn(|i, j| exponential[(i, N + j)]);
    (phi, gamma)
}

/// Exact discretization over `period` of x' = A x + b_held u + b_ramp y(t), where u is held
/// constant (zero-order hold) and y moves linearly from y_{k-1} to y_k (first-order hold):
/// x_k = Phi x_{k-1} + Gamma_u u + Gamma_previous y_{k-1} + Gamma_current y_k.
/// Read off the exponential of [[A T, b_held T, b_ramp T, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0; 4]],
/// whose last state is the increment y_k - y_{k-1} entering the ramp at rate 1/T.
pub fn held_and_ramp_hold<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b_held: &SVector<f64, N>,
    b_ramp: &SVector<f64, N>,
    period: f64,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, 3>) {
    let size = N + 3;
    let mut augmented = DMatrix::<f64>::zeros(size, size);
    augmented.view_mut((0, 0), (N, N)).copy_from(&(a * period));
    augmented
        .view_mut((0, N), (N, 1))
        .copy_from(&(b_held * period));
    augmented
        .view_mut((0, N + 1), (N, 1))
        .copy_from(&(b_ramp * period));
    augmented[(N + 1, N + 2)] = 1.0;
    let e = augmented.exp();
    let phi = SMatrix::<f64, N, N>::from_fn(|i, j| e[(i, j)]);
    // Columns: u, y_{k-1}, y_k. The y-part is Gamma_1 y_{k-1} + Gamma_2 (y_k - y_{k-1}).
    let inputs = SMatrix::<f64, N, 3>::from_fn(|i, j| match j {
        0 => e[(i, N)],
        1 => e[(i, N + 1)] - e[(i, N + 2)],
        _ => e[(i, N + 2)],
    });
    (phi, inputs)
}

/// Relative residual below which a Riccati solution is accepted.
const RICCATI_TOLERANCE: f64 = 1e-9;

/// Steady-state covariance P of the continuous Kalman filter, eq. (10):
/// A P + P A^T + W - P C^T R^-1 C P = 0, with W = F Q F^T.
///
/// Solved by the matrix-sign-function iteration on the Hamiltonian matrix
/// (Newton's iteration with determinant scaling): it needs only inverses of
/// an 8x8 matrix, converges quadratically, and its result is checked by the
/// relative Riccati residual and by the stability of A - K C.
pub fn continuous_kalman_covariance(
    a: &Matrix4<f64>,
    c: &RowVector4<f64>,
    process: &Matrix4<f64>,
    measurement: f64,
) -> Result<Matrix4<f64>, ConfigError> {
    const N: usize = 4;
    let g = c.transpose() * c / measurement;
    // Hamiltonian of the dual (control-form) problem with A^T.
    let mut z = DMatrix::<f64>::zeros(2 * N, 2 * N);
    z.view_mut((0, 0), (N, N)).copy_from(&a.transpose());
    z.view_mut((0, N), (N, N)).copy_from(&(-g));
    z.view_mut((N, 0), (N, N)).copy_from(&(-process));
    z.view_mut((N, N), (N, N)).copy_from(&(-a));
    let mut converged = false;
    for _ in 0..100 {
        let lu = z.clone().lu();
        let determinant = lu.determinant().abs();
        let inverse = lu.try_inverse().ok_or(ConfigError::Riccati(
            "Hamiltonian has eigenvalues on the imaginary axis",
        ))?;
        // Determinant scaling |det Z|^(-1/2N) speeds up the first iterations.
        let scale = if determinant.is_finite() && determinant > 0.0 {
            determinant.powf(-1.0 / (2.0 * N as f64))
        } else {
            1.0
        };
        let next = (&z * scale + inverse / scale) * 0.5;
        let change = (&next - &z).abs().sum();
        let size = z.abs().sum();
        z = next;
        if !change.is_finite() {
            return Err(ConfigError::Riccati("sign iteration diverged"));
        }
        if change <= 1e-13 * size {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(ConfigError::Riccati("sign iteration did not converge"));
    }
    // P solves [W12; W22 + I] P = -[W11 + I; W21] (least squares on a 8x4 system).
    let identity = DMatrix::<f64>::identity(N, N);
    let mut lhs = DMatrix::<f64>::zeros(2 * N, N);
    lhs.view_mut((0, 0), (N, N))
        .copy_from(&z.view((0, N), (N, N)));
    lhs.view_mut((N, 0), (N, N))
        .copy_from(&(z.view((N, N), (N, N)) + &identity));
    let mut rhs = DMatrix::<f64>::zeros(2 * N, N);
    rhs.view_mut((0, 0), (N, N))
        .copy_from(&(-(z.view((0, 0), (N, N)) + &identity)));
    rhs.view_mut((N, 0), (N, N))
        .copy_from(&(-z.view((N, 0), (N, N))));
    let normal = lhs.transpose() * &lhs;
    let solution = normal
        .lu()
        .solve(&(lhs.transpose() * rhs))
        .ok_or(ConfigError::Riccati("no stabilizing solution"))?;
    let mut p = Matrix4::from_fn(|i, j| 0.5 * (solution[(i, j)] + solution[(j, i)]));
    // Newton (Kleinman) refinement: the sign iteration is accurate to ~1e-7 in the residual
    // for this badly scaled plant; two Lyapunov solves take it to rounding level.
    for _ in 0..2 {
        let gain = p * c.transpose() / measurement;
        let closed = a - gain * c;
        let forcing = process + gain * gain.transpose() * measurement;
        match lyapunov(&closed, &forcing) {
            Some(next) => p = (next + next.transpose()) * 0.5,
            None => break,
        }
    }
    let residual = continuous_riccati_residual(a, c, process, measurement, &p);
    if !residual.is_finite() || residual > RICCATI_TOLERANCE {
        return Err(ConfigError::Riccati("residual too large"));
    }
    Ok(p)
}

/// Solve the Lyapunov equation A X + X A^T + Q = 0 through its Kronecker form
/// (I (x) A + A (x) I) vec X = -vec Q (a 16x16 system).
pub fn lyapunov(a: &Matrix4<f64>, q: &Matrix4<f64>) -> Option<Matrix4<f64>> {
    let identity = Matrix4::<f64>::identity();
    let system = identity.kronecker(a) + a.kronecker(&identity);
    let rhs = nalgebra::SVector::<f64, 16>::from_column_slice(q.as_slice()) * -1.0;
    let solution = system.lu().solve(&rhs)?;
    let x = Matrix4::from_column_slice(solution.as_slice());
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Relative residual of the filter CARE: |A P + P A^T + W - P C^T R^-1 C P| over the sum
/// of the terms' norms (Frobenius), so that it is independent of the scale of Q and R.
pub fn continuous_riccati_residual(
    a: &Matrix4<f64>,
    c: &RowVector4<f64>,
    process: &Matrix4<f64>,
    measurement: f64,
    p: &Matrix4<f64>,
) -> f64 {
    let ap = a * p;
    let pcrcp = p * c.transpose() * c * p / measurement;
    let residual = ap + ap.transpose() + process - pcrcp;
    let scale = 2.0 * ap.norm() + process.norm() + pcrcp.norm();
    if scale == 0.0 {
        0.0
    } else {
        residual.norm() / scale
    }
}

/// Steady-state a-priori covariance of the discrete Kalman filter:
/// X = Phi X Phi^T - Phi X C^T (C X C^T + R)^-1 C X Phi^T + Qd.
///
/// Solved by the structure-preserving doubling algorithm (Chu, Fan, Lin 2005) on the
/// dual control-form equation: only 4x4 inverses, quadratic convergence.
pub fn discrete_kalman_covariance(
    phi: &Matrix4<f64>,
    c: &RowVector4<f64>,
    process: &Matrix4<f64>,
    measurement: f64,
) -> Result<Matrix4<f64>, ConfigError> {
    let mut a = phi.transpose();
    let mut g = c.transpose() * c / measurement;
    let mut h = *process;
    for _ in 0..200 {
        let w = Matrix4::identity() + g * h;
        let w_inverse = w
            .try_inverse()
            .ok_or(ConfigError::Riccati("doubling step is singular"))?;
        let a_next = a * w_inverse * a;
        let g_next = g + a * w_inverse * g * a.transpose();
        let h_next = h + a.transpose() * h * w_inverse * a;
        let change = (h_next - h).norm();
        a = a_next;
        g = g_next;
        h = h_next;
        if !change.is_finite() {
            return Err(ConfigError::Riccati("doubling iteration diverged"));
        }
        if change <= 1e-14 * h.norm() {
            let x = (h + h.transpose()) * 0.5;
            let residual = discrete_riccati_residual(phi, c, process, measurement, &x);
            if !residual.is_finite() || residual > RICCATI_TOLERANCE {
                return Err(ConfigError::Riccati("residual too large"));
            }
            return Ok(x);
        }
    }
    Err(ConfigError::Riccati("doubling iteration did not converge"))
}

/// Relative residual of the filter DARE (Frobenius norms, scale-free).
pub fn discrete_riccati_residual(
    phi: &Matrix4<f64>,
    c: &RowVector4<f64>,
    process: &Matrix4<f64>,
    measurement: f64,
    x: &Matrix4<f64>,
) -> f64 {
    let pxp = phi * x * phi.transpose();
    let xc = x * c.transpose();
    let innovation = (c * xc)[(0, 0)] + measurement;
    let correction = phi * xc * xc.transpose() * phi.transpose() / innovation;
    let residual = pxp - correction + process - x;
    let scale = pxp.norm() + correction.norm() + process.norm() + x.norm();
    if scale == 0.0 {
        0.0
    } else {
        residual.norm() / scale
    }
}

/// Van Loan's method: the transition matrix Phi = e^{A T} and the discrete process-noise
/// covariance Qd = int_0^T e^{A s} W e^{A^T s} ds of continuous white noise with intensity W.
pub fn discretize_process_noise(
    a: &Matrix4<f64>,
    intensity: &Matrix4<f64>,
    period: f64,
) -> (Matrix4<f64>, Matrix4<f64>) {
    let mut m = DMatrix::<f64>::zeros(8, 8);
    m.view_mut((0, 0), (4, 4)).copy_from(&(-a * period));
    m.view_mut((0, 4), (4, 4)).copy_from(&(intensity * period));
    m.view_mut((4, 4), (4, 4))
        .copy_from(&(a.transpose() * period));
    let e = m.exp();
    let g12 = Matrix4::from_fn(|i, j| e[(i, 4 + j)]);
    let g22 = Matrix4::from_fn(|i, j| e[(4 + i, 4 + j)]);
    let phi = g22.transpose();
    let q = phi * g12;
    (phi, (q + q.transpose()) * 0.5)
}

/// Ackermann's formula for the observer gain L that places every eigenvalue of A - L C
/// at -`pole` (characteristic polynomial (s + pole)^4).
pub fn place_observer_poles(
    a: &Matrix4<f64>,
    c: &RowVector4<f64>,
    pole: f64,
) -> Result<Vector4<f64>, ConfigError> {
    let observability = Matrix4::from_rows(&[*c, c * a, c * a * a, c * a * a * a]);
    let inverse = observability.try_inverse().ok_or(ConfigError::Unstable(
        "observer (the extended system is not observable)",
    ))?;
    let identity = Matrix4::<f64>::identity();
    let shifted = a + identity * pole;
    let characteristic = shifted * shifted * shifted * shifted;
    Ok(characteristic * inverse * Vector4::new(0.0, 0.0, 0.0, 1.0))
}

/// Largest real part of the eigenvalues of `m` (None if the Schur iteration fails).
pub fn spectral_abscissa(m: &Matrix4<f64>) -> Option<f64> {
    let schur = nalgebra::linalg::Schur::try_new(*m, 1e-14, 10_000)?;
    let eigenvalues = schur.complex_eigenvalues();
    Some(
        eigenvalues
            .iter()
            .map(|e| e.re)
            .fold(f64::NEG_INFINITY, f64::max),
    )
}

/// Largest modulus of the eigenvalues of `m` (None if the Schur iteration fails).
pub fn spectral_radius(m: &Matrix4<f64>) -> Option<f64> {
    let schur = nalgebra::linalg::Schur::try_new(*m, 1e-14, 10_000)?;
    let eigenvalues = schur.complex_eigenvalues();
    Some(eigenvalues.iter().map(|e| e.norm()).fold(0.0, f64::max))
}

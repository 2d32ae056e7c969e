//! Small dense linear algebra the controller needs at configuration time:
//! zero-order-hold discretization, the continuous and discrete algebraic
//! Riccati equations of the Kalman filter, pole placement and stability tests.
//!
//! Everything here runs when a controller is built or re-tuned, never per sample. It needs no
//! heap: the augmented systems are fixed-size matrices too (up to [`MAX_AUGMENTED`] square), so
//! the set-up also runs on firmware without an allocator.

use nalgebra::{Const, DimMin, Matrix4, RowVector4, SMatrix, SVector, Vector4};

use super::error::ConfigError;
use super::math;

/// The largest augmented matrix the discretizations build: Van Loan's 8x8, and N + M (N + 3)
/// for the zero-order (and the held-and-ramp) hold; a larger system fails to compile.
pub const MAX_AUGMENTED: usize = 8;

/// The matrix exponential e^M by scaling and squaring with a diagonal Pade approximant, as
/// Al-Mohy and Higham, "A new scaling and squaring algorithm for the matrix exponential"
/// (SIAM J. Matrix Anal. Appl. 31(3), 2009, Algorithm 3.1) choose it: the degree m in
/// {3, 5, 7, 9, 13} and the number of squarings s from d_k = ||A^k||_1^(1/k) (exact norms
/// here, the matrices are small), with the correction ell that guards against overscaling
/// (the observer's and differentiator's augmented matrices are badly scaled). Only the
/// arithmetic, an LU solve and libm's pow/log2/ceil, so it needs neither std nor a heap and
/// gives the same bits on every platform (nalgebra's own `exp` needs std).
pub fn exponential<const S: usize>(m: &SMatrix<f64, S, S>) -> SMatrix<f64, S, S>
where
    Const<S>: DimMin<Const<S>, Output = Const<S>>,
{
    // theta_m (the paper's Table 3.1): the bound on d_k up to which degree m has a backward
    // error below 2^-53.
    const THETA_3: f64 = 1.495_585_217_958_292e-2;
    const THETA_5: f64 = 2.539_398_330_063_23e-1;
    const THETA_7: f64 = 9.504_178_996_162_932e-1;
    const THETA_9: f64 = 2.097_847_961_257_068e0;
    const THETA_13: f64 = 4.25;
    let identity = SMatrix::<f64, S, S>::identity();
    if one_norm(m) == 0.0 {
        return identity;
    }
    let root = |power: &SMatrix<f64, S, S>, k: f64| math::powf(one_norm(power), 1.0 / k);
    let a2 = m * m;
    let a4 = a2 * a2;
    let a6 = a4 * a2;
    let (d4, d6) = (root(&a4, 4.0), root(&a6, 6.0));
    let eta_1 = d4.max(d6);
    if eta_1 <= THETA_3 && ell(m, 3) == 0 {
        return low_degree_pade(m, &a2, 3);
    }
    if eta_1 <= THETA_5 && ell(m, 5) == 0 {
        return low_degree_pade(m, &a2, 5);
    }
    let a8 = a4 * a4;
    let d8 = root(&a8, 8.0);
    let eta_3 = d6.max(d8);
    if eta_3 <= THETA_7 && ell(m, 7) == 0 {
        return low_degree_pade(m, &a2, 7);
    }
    if eta_3 <= THETA_9 && ell(m, 9) == 0 {
        return low_degree_pade(m, &a2, 9);
    }
    let d10 = root(&(a4 * a6), 10.0);
    let eta_5 = eta_3.min(d8.max(d10));
    let mut squarings = math::ceil(math::log2(eta_5 / THETA_13)).max(0.0) as i32;
    squarings += ell(&(m * math::powi(2.0, -squarings)), 13);
    // Powers of two: the scaling is exact.
    let scale = math::powi(2.0, -squarings);
    let a = m * scale;
    let (a2, a4, a6) = (
        a2 * (scale * scale),
        a4 * math::powi(scale, 4),
        a6 * math::powi(scale, 6),
    );
    let c = pade_coefficients(13);
    let u = a
        * (a6 * (a6 * c[13] + a4 * c[11] + a2 * c[9])
            + a6 * c[7]
            + a4 * c[5]
            + a2 * c[3]
            + identity * c[1]);
    let v = a6 * (a6 * c[12] + a4 * c[10] + a2 * c[8])
        + a6 * c[6]
        + a4 * c[4]
        + a2 * c[2]
        + identity * c[0];
    let mut result = pade_quotient(&u, &v);
    for _ in 0..squarings {
        result = result * result;
    }
    result
}

/// The Pade approximant r_m(A) of degree m in {3, 5, 7, 9}: U = A sum_{odd j} c_j A^(j-1),
/// V = sum_{even j} c_j A^j, both by Horner's rule in A^2.
fn low_degree_pade<const S: usize>(
    a: &SMatrix<f64, S, S>,
    a2: &SMatrix<f64, S, S>,
    degree: usize,
) -> SMatrix<f64, S, S>
where
    Const<S>: DimMin<Const<S>, Output = Const<S>>,
{
    let identity = SMatrix::<f64, S, S>::identity();
    let c = pade_coefficients(degree);
    let mut odd = identity * c[degree];
    let mut even = identity * c[degree - 1];
    let mut j = degree;
    while j >= 3 {
        odd = odd * a2 + identity * c[j - 2];
        even = even * a2 + identity * c[j - 3];
        j -= 2;
    }
    pade_quotient(&(a * odd), &even)
}

/// The paper's ell(A, m) (eq. 3.7 with the exact norm): the extra squarings that keep the
/// relative backward error of degree m below 2^-53 when |A| is far from normal,
/// max(ceil(log2(alpha / u) / (2m)), 0) with alpha = |c_{2m+1}| ||(|A|)^(2m+1)||_1 / ||A||_1.
fn ell<const S: usize>(a: &SMatrix<f64, S, S>, degree: usize) -> i32 {
    let absolute = a.map(f64::abs);
    let mut power = absolute;
    for _ in 0..2 * degree {
        power *= absolute;
    }
    let norm = one_norm(a);
    if norm == 0.0 {
        return 0;
    }
    // 1 / |c_{2m+1}| = (2m choose m) (2m + 1)!, the leading coefficient of the error series.
    let factorial = |n: usize| (1..=n as u128).product::<u128>();
    let reciprocal = (factorial(2 * degree) / (factorial(degree) * factorial(degree))) as f64
        * factorial(2 * degree + 1) as f64;
    let alpha = one_norm(&power) / norm / reciprocal;
    let unit_roundoff = math::powi(2.0, -53);
    let value = math::ceil(math::log2(alpha / unit_roundoff) / (2 * degree) as f64);
    if value > 0.0 {
        value as i32
    } else {
        0
    }
}

/// The largest column sum of |m|.
fn one_norm<const S: usize>(m: &SMatrix<f64, S, S>) -> f64 {
    m.column_iter()
        .map(|column| column.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The coefficients c_0..c_m of the diagonal Pade approximant of degree m to e^x, scaled to
/// integers: c_j = (2m - j)! / (j! (m - j)!), exact in u128 up to m = 13 and rounded once.
fn pade_coefficients(degree: usize) -> [f64; 14] {
    let factorial = |n: usize| (1..=n as u128).product::<u128>();
    let mut c = [0.0; 14];
    for (j, value) in c.iter_mut().enumerate().take(degree + 1) {
        *value = (factorial(2 * degree - j) / (factorial(j) * factorial(degree - j))) as f64;
    }
    c
}

/// r_m = (V - U)^-1 (V + U); V - U is well conditioned for the degrees' bounds.
fn pade_quotient<const S: usize>(
    u: &SMatrix<f64, S, S>,
    v: &SMatrix<f64, S, S>,
) -> SMatrix<f64, S, S>
where
    Const<S>: DimMin<Const<S>, Output = Const<S>>,
{
    let q = v - u;
    let p = v + u;
    // Singular only if A's norm exceeded the bounds, which the choice of degree rules out;
    // NaN entries then make the callers' stability checks fail instead of a panic here.
    q.lu()
        .solve(&p)
        .unwrap_or_else(|| SMatrix::repeat(f64::NAN))
}

/// e^M of the `size` x `size` matrix M whose entries are `entry(i, j)`, handed to `read` as a
/// function of (i, j): [`exponential`] of a fixed-size matrix, one instance per size, so that
/// no heap is needed and a std build computes the same bits as a firmware build.
fn with_exponential<R>(
    size: usize,
    entry: impl Fn(usize, usize) -> f64,
    read: impl FnOnce(&dyn Fn(usize, usize) -> f64) -> R,
) -> R {
    macro_rules! by_size {
        ($($s:literal)*) => {
            match size {
                $($s => {
                    let e = exponential(&SMatrix::<f64, $s, $s>::from_fn(|i, j| entry(i, j)));
                    read(&|i, j| e[(i, j)])
                })*
                _ => unreachable!("augmented matrices are 2x2 to {MAX_AUGMENTED}x{MAX_AUGMENTED}"),
            }
        };
    }
    by_size!(2 3 4 5 6 7 8)
}

/// Exact zero-order-hold discretization of x' = A x + B w over `period`:
/// returns (Phi, Gamma) with Phi = e^{A T} and Gamma = (int_0^T e^{A s} ds) B,
/// both read off the exponential of the augmented matrix [[A, B], [0, 0]] T.
pub fn zero_order_hold<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    period: f64,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, M>) {
    const { assert!(N + M >= 2 && N + M <= MAX_AUGMENTED) };
    let (a, b) = (a * period, b * period);
    let entry = |i: usize, j: usize| match (i < N, j < N) {
        (true, true) => a[(i, j)],
        (true, false) => b[(i, j - N)],
        _ => 0.0,
    };
    with_exponential(N + M, entry, |exponential| {
        let phi = SMatrix::<f64, N, N>::from_fn(exponential);
        let gamma = SMatrix::<f64, N, M>::from_fn(|i, j| exponential(i, N + j));
        (phi, gamma)
    })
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
    const { assert!(N + 3 <= MAX_AUGMENTED) };
    let (a, b_held, b_ramp) = (a * period, b_held * period, b_ramp * period);
    let entry = |i: usize, j: usize| {
        if i < N && j < N {
            a[(i, j)]
        } else if i < N && j == N {
            b_held[i]
        } else if i < N && j == N + 1 {
            b_ramp[i]
        } else if i == N + 1 && j == N + 2 {
            1.0
        } else {
            0.0
        }
    };
    with_exponential(N + 3, entry, |e| {
        let phi = SMatrix::<f64, N, N>::from_fn(e);
        // Columns: u, y_{k-1}, y_k. The y-part is Gamma_1 y_{k-1} + Gamma_2 (y_k - y_{k-1}).
        let inputs = SMatrix::<f64, N, 3>::from_fn(|i, j| match j {
            0 => e(i, N),
            1 => e(i, N + 1) - e(i, N + 2),
            _ => e(i, N + 2),
        });
        (phi, inputs)
    })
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
    let mut z = SMatrix::<f64, 8, 8>::zeros();
    z.fixed_view_mut::<N, N>(0, 0).copy_from(&a.transpose());
    z.fixed_view_mut::<N, N>(0, N).copy_from(&(-g));
    z.fixed_view_mut::<N, N>(N, 0).copy_from(&(-process));
    z.fixed_view_mut::<N, N>(N, N).copy_from(&(-a));
    let mut converged = false;
    for _ in 0..100 {
        let lu = z.lu();
        let determinant = lu.determinant().abs();
        let inverse = lu.try_inverse().ok_or(ConfigError::Riccati(
            "Hamiltonian has eigenvalues on the imaginary axis",
        ))?;
        // Determinant scaling |det Z|^(-1/2N) speeds up the first iterations.
        let scale = if determinant.is_finite() && determinant > 0.0 {
            math::powf(determinant, -1.0 / (2.0 * N as f64))
        } else {
            1.0
        };
        let next = (z * scale + inverse / scale) * 0.5;
        let change = (next - z).abs().sum();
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
    let identity = Matrix4::<f64>::identity();
    let mut lhs = SMatrix::<f64, 8, 4>::zeros();
    lhs.fixed_view_mut::<N, N>(0, 0)
        .copy_from(&z.fixed_view::<N, N>(0, N));
    lhs.fixed_view_mut::<N, N>(N, 0)
        .copy_from(&(z.fixed_view::<N, N>(N, N) + identity));
    let mut rhs = SMatrix::<f64, 8, 4>::zeros();
    rhs.fixed_view_mut::<N, N>(0, 0)
        .copy_from(&(-(z.fixed_view::<N, N>(0, 0) + identity)));
    rhs.fixed_view_mut::<N, N>(N, 0)
        .copy_from(&(-z.fixed_view::<N, N>(N, 0)));
    let normal = lhs.transpose() * lhs;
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
    // Van Loan's matrix holds e^{-A T}, which grows without bound with T; past ||A T||_1 = 16
    // its cancellation would leave nothing of Qd, so it is taken over T / 2^k and doubled k
    // times: Phi(2t) = Phi(t)^2, Qd(2t) = Qd(t) + Phi(t) Qd(t) Phi(t)^T (exact identities).
    let norm = (0..4)
        .map(|j| (0..4).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut halvings = 0;
    let mut step = period;
    while norm * step > 16.0 && halvings < 64 {
        step *= 0.5;
        halvings += 1;
    }
    let mut m = SMatrix::<f64, 8, 8>::zeros();
    m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(-a * step));
    m.fixed_view_mut::<4, 4>(0, 4)
        .copy_from(&(intensity * step));
    m.fixed_view_mut::<4, 4>(4, 4)
        .copy_from(&(a.transpose() * step));
    let (g12, g22) = with_exponential(
        8,
        |i, j| m[(i, j)],
        |e| {
            (
                Matrix4::from_fn(|i, j| e(i, 4 + j)),
                Matrix4::from_fn(|i, j| e(4 + i, 4 + j)),
            )
        },
    );
    let mut phi = g22.transpose();
    let q = phi * g12;
    let mut q = (q + q.transpose()) * 0.5;
    for _ in 0..halvings {
        let next = q + phi * q * phi.transpose();
        q = (next + next.transpose()) * 0.5;
        phi = phi * phi;
    }
    (phi, q)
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
    Some(
        eigenvalues
            .iter()
            .map(|e| math::hypot(e.re, e.im))
            .fold(0.0, f64::max),
    )
}

//! Linear filters discretized exactly with a zero-order hold: the optional
//! low-pass in front of the observer (Section IV.B.2) and the tracking
//! differentiators that give reference derivatives and d(s_hat)/dt (eq. (19)).

use nalgebra::{SMatrix, SVector};

use super::error::{positive, ConfigError};
use super::linalg::zero_order_hold;

/// A single-input LTI filter x_{k+1} = Phi x_k + Gamma w_k, exact for an input held over Ts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldInputFilter<const N: usize> {
    phi: SMatrix<f64, N, N>,
    gamma: SVector<f64, N>,
    state: SVector<f64, N>,
}

impl<const N: usize> HeldInputFilter<N> {
    /// Discretize x' = A x + B w over `period`.
    pub fn new(a: SMatrix<f64, N, N>, b: SVector<f64, N>, period: f64) -> Self {
        let (phi, gamma) = zero_order_hold(&a, &b, period);
        Self {
            phi,
            gamma,
            state: SVector::zeros(),
        }
    }

    /// Advance one sample with input `w` held over it; returns the new state.
    #[inline]
    pub fn step(&mut self, w: f64) -> &SVector<f64, N> {
        self.state = self.phi * self.state + self.gamma * w;
        &self.state
    }

    /// The current state.
    #[inline]
    pub fn state(&self) -> &SVector<f64, N> {
        &self.state
    }

    /// Overwrite the state (reset, restore).
    #[inline]
    pub fn set_state(&mut self, state: SVector<f64, N>) {
        self.state = state;
    }
}

/// Damping ratio of the low-pass filter in front of the observer (Section IV.B.2: 0.707).
pub const PREFILTER_DAMPING: f64 = 0.707;

/// Second-order low-pass y'' + 2 zeta wc y' + wc^2 y = wc^2 x with zeta = 0.707, the paper's
/// "LPF" in front of the LESO. State [filtered value, its rate].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass2 {
    filter: HeldInputFilter<2>,
}

impl LowPass2 {
    /// A filter with cut-off `cutoff_hz` [Hz] sampled every `period` [s].
    pub fn new(cutoff_hz: f64, period: f64) -> Result<Self, ConfigError> {
        positive("prefilter_cutoff_hz", cutoff_hz)?;
        if cutoff_hz >= 0.5 / period {
            return Err(ConfigError::OutOfRange {
                name: "prefilter_cutoff_hz",
                value: cutoff_hz,
                reason: "must be below the Nyquist frequency 1/(2 Ts)",
            });
        }
        let wc = 2.0 * std::f64::consts::PI * cutoff_hz;
        let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -wc * wc, -2.0 * PREFILTER_DAMPING * wc);
        let b = SVector::<f64, 2>::new(0.0, wc * wc);
        Ok(Self {
            filter: HeldInputFilter::new(a, b, period),
        })
    }

    /// Filter one sample.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        self.filter.step(x)[0]
    }

    /// Settle the filter at `x` (no transient on enable).
    pub fn seed(&mut self, x: f64) {
        self.filter.set_state(SVector::<f64, 2>::new(x, 0.0));
    }

    pub fn state(&self) -> [f64; 2] {
        let s = self.filter.state();
        [s[0], s[1]]
    }

    pub fn set_state(&mut self, state: [f64; 2]) {
        self.filter.set_state(SVector::<f64, 2>::from(state));
    }
}

/// Linear tracking differentiator of order N: the chain v1' = v2, ..., vN' = -sum c_i r^i (v - x)
/// with characteristic polynomial (s + r)^N, so v1 tracks x through r^N/(s + r)^N and v2..vN are
/// its first N-1 derivatives, free of the noise amplification of finite differences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingDifferentiator<const N: usize> {
    filter: HeldInputFilter<N>,
}

impl<const N: usize> TrackingDifferentiator<N> {
    /// `bandwidth` r [rad/s]; `name` is the parameter name used in errors.
    pub fn new(name: &'static str, bandwidth: f64, period: f64) -> Result<Self, ConfigError> {
        positive(name, bandwidth)?;
        let mut a = SMatrix::<f64, N, N>::zeros();
        for i in 0..N - 1 {
            a[(i, i + 1)] = 1.0;
        }
        // Last row: -binomial(N, i) r^(N-i) for the i-th derivative, from (s + r)^N.
        let mut binomial = 1.0;
        for i in 0..N {
            a[(N - 1, i)] = -binomial * bandwidth.powi((N - i) as i32);
            binomial = binomial * (N - i) as f64 / (i + 1) as f64;
        }
        let mut b = SVector::<f64, N>::zeros();
        b[N - 1] = bandwidth.powi(N as i32);
        Ok(Self {
            filter: HeldInputFilter::new(a, b, period),
        })
    }

    /// Track one sample; returns [v, v', v'', ...].
    #[inline]
    pub fn step(&mut self, x: f64) -> &SVector<f64, N> {
        self.filter.step(x)
    }

    /// Settle at `x` with zero derivatives.
    pub fn seed(&mut self, x: f64) {
        let mut s = SVector::<f64, N>::zeros();
        s[0] = x;
        self.filter.set_state(s);
    }

    pub fn state(&self) -> &SVector<f64, N> {
        self.filter.state()
    }

    pub fn set_state(&mut self, state: SVector<f64, N>) {
        self.filter.set_state(state);
    }
}

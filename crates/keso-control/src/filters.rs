//! Linear filters of sampled signals: the optional low-pass in front of the observer
//! (Section IV.B.2) and the tracking differentiators that give reference derivatives and
//! the rate in eq. (19).
//!
//! Each is discretized exactly for an input that moves linearly between samples (a
//! first-order hold). A zero-order hold would feed the filter a staircase whose steps, seen
//! through a differentiator's last channel, are impulses: at 1 kHz the third derivative of a
//! 0.5 m stroke came out with errors of thousands of m/s^3.

use nalgebra::{SMatrix, SVector};

use super::error::{positive, ConfigError};
use super::linalg::held_and_ramp_hold;
use super::math;

/// A single-input LTI filter x_k = Phi x_{k-1} + Gamma_0 w_{k-1} + Gamma_1 w_k, exact for an
/// input that moves linearly from w_{k-1} to w_k over the sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledFilter<const N: usize> {
    phi: SMatrix<f64, N, N>,
    previous_gain: SVector<f64, N>,
    current_gain: SVector<f64, N>,
    state: SVector<f64, N>,
    previous_input: f64,
}

impl<const N: usize> SampledFilter<N> {
    /// Discretize x' = A x + B w over `period`.
    pub fn new(a: SMatrix<f64, N, N>, b: SVector<f64, N>, period: f64) -> Self {
        let (phi, inputs) = held_and_ramp_hold(&a, &SVector::zeros(), &b, period);
        Self {
            phi,
            previous_gain: inputs.column(1).into_owned(),
            current_gain: inputs.column(2).into_owned(),
            state: SVector::zeros(),
            previous_input: 0.0,
        }
    }

    /// Advance one sample to the input `w`; returns the new state.
    #[inline]
    pub fn step(&mut self, w: f64) -> &SVector<f64, N> {
        self.state = self.phi * self.state
            + self.previous_gain * self.previous_input
            + self.current_gain * w;
        self.previous_input = w;
        &self.state
    }

    /// The current state.
    #[inline]
    pub fn state(&self) -> &SVector<f64, N> {
        &self.state
    }

    /// The last input.
    #[inline]
    pub fn previous_input(&self) -> f64 {
        self.previous_input
    }

    /// Overwrite the state and the last input (reset, restore).
    #[inline]
    pub fn set_state(&mut self, state: SVector<f64, N>, previous_input: f64) {
        self.state = state;
        self.previous_input = previous_input;
    }
}

/// Damping ratio of the low-pass filter in front of the observer (Section IV.B.2: 0.707).
pub const PREFILTER_DAMPING: f64 = 0.707;

/// Second-order low-pass y'' + 2 zeta wc y' + wc^2 y = wc^2 x with zeta = 0.707, the paper's
/// "LPF" in front of the LESO. State [filtered value, its rate].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass2 {
    filter: SampledFilter<2>,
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
        let wc = 2.0 * core::f64::consts::PI * cutoff_hz;
        let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -wc * wc, -2.0 * PREFILTER_DAMPING * wc);
        let b = SVector::<f64, 2>::new(0.0, wc * wc);
        Ok(Self {
            filter: SampledFilter::new(a, b, period),
        })
    }

    /// Filter one sample.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        self.filter.step(x)[0]
    }

    /// Settle the filter at `x` (no transient on enable).
    pub fn seed(&mut self, x: f64) {
        self.filter.set_state(SVector::<f64, 2>::new(x, 0.0), x);
    }

    /// [value, rate, last input].
    pub fn state(&self) -> [f64; 3] {
        let s = self.filter.state();
        [s[0], s[1], self.filter.previous_input()]
    }

    pub fn set_state(&mut self, state: [f64; 3]) {
        self.filter
            .set_state(SVector::<f64, 2>::new(state[0], state[1]), state[2]);
    }
}

/// Linear tracking differentiator of order N: the chain v1' = v2, ..., vN' = -sum c_i r^i (v - x)
/// with characteristic polynomial (s + r)^N, so v1 tracks x through r^N/(s + r)^N and v2..vN are
/// its first N-1 derivatives, free of the noise amplification of finite differences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingDifferentiator<const N: usize> {
    filter: SampledFilter<N>,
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
            a[(N - 1, i)] = -binomial * math::powi(bandwidth, (N - i) as i32);
            binomial = binomial * (N - i) as f64 / (i + 1) as f64;
        }
        let mut b = SVector::<f64, N>::zeros();
        b[N - 1] = math::powi(bandwidth, N as i32);
        Ok(Self {
            filter: SampledFilter::new(a, b, period),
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
        self.filter.set_state(s, x);
    }

    pub fn state(&self) -> &SVector<f64, N> {
        self.filter.state()
    }

    /// The last input.
    pub fn previous_input(&self) -> f64 {
        self.filter.previous_input()
    }

    pub fn set_state(&mut self, state: SVector<f64, N>, previous_input: f64) {
        self.filter.set_state(state, previous_input);
    }
}

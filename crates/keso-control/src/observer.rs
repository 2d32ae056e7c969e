//! Extended state observers of Section III.A: KESO (eqs. (9)-(10)) and the LESO baselines.
//!
//! # Timing convention
//! The observer runs once per sample instant t_k. At t_k it receives y_k (just measured)
//! and u_{k-1}, the command that was *applied* (after the magnitude and rate limits) over
//! [t_{k-1}, t_k). It propagates the estimate from t_{k-1} to t_k with the exact
//! discretization of the continuous observer (10) for these inputs:
//!
//! x_hat_k = Phi x_hat_{k-1} + Gamma_u u_{k-1} + Gamma_0 y_{k-1} + Gamma_1 y_k.
//!
//! u_{k-1} really is piecewise constant (the controller's own held output): a zero-order hold,
//! exact. The measurement is taken as moving linearly from y_{k-1} to y_k over the interval
//! (a first-order hold): holding y at either end value instead would bias x1_hat by
//! x2 Ts / 2 (0.25 mm at 0.5 m/s and 1 ms, as large as the paper's whole KESO error), while
//! the ramp is exact for a constant-velocity stroke. The control law at t_k then uses
//! x_hat_k to compute u_k.
//!
//! The interval is the controller's sample period: Ts, or the interval
//! [`crate::Controller::set_period`] discretized it for (an FMU communication step longer
//! than Ts: one sample per step, u held over it, y ramped between its two measurements).
//! [`ExtendedStateObserver::rediscretized`] recomputes Phi and Gamma for another interval
//! from the same continuous gain.
//!
//! [`ObserverKind::KesoDiscrete`] uses the same update shape with the discrete Kalman
//! filter in current-estimator form (predict with u_{k-1}, correct with y_k):
//! Phi = (I - L C) Phi_d, Gamma_u = (I - L C) Gamma_d, Gamma_0 = 0, Gamma_1 = L.

use nalgebra::{Matrix4, RowVector4, SMatrix, Vector4};

use super::config::{ObserverConfig, ObserverKind};
use super::error::{non_negative, positive, ConfigError};
use super::linalg::{
    continuous_kalman_covariance, discrete_kalman_covariance, discretize_process_noise,
    held_and_ramp_hold, place_observer_poles, spectral_abscissa, spectral_radius, zero_order_hold,
};
use super::plant::NominalPlant;

/// Number of f64 words of an observer's dynamic state.
pub const OBSERVER_STATE_LEN: usize = 5;

/// The extended system (9): states [x1, x2, x3, d], input u, output y = x1.
pub fn extended_system(plant: &NominalPlant) -> (Matrix4<f64>, Vector4<f64>, RowVector4<f64>) {
    let a = Matrix4::new(
        0.0, 1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0, 0.0, //
        0.0, plant.a1, plant.a2, plant.b, //
        0.0, 0.0, 0.0, 0.0,
    );
    let b = Vector4::new(0.0, 0.0, plant.b, 0.0);
    let c = RowVector4::new(1.0, 0.0, 0.0, 0.0);
    (a, b, c)
}

/// The integrator chain x1' = x2, x2' = x3, x3' = f + b u, f' = w on which the printed LESO
/// gains [4 w0, 6 w0^2, 4 w0^3, w0^4] place all poles at -w0. Its fourth state is the total
/// disturbance f = a1 x2 + a2 x3 + b d [m/s^3].
pub fn integrator_chain(plant: &NominalPlant) -> (Matrix4<f64>, Vector4<f64>, RowVector4<f64>) {
    let a = Matrix4::new(
        0.0, 1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0, 0.0, //
        0.0, 0.0, 0.0, 1.0, //
        0.0, 0.0, 0.0, 0.0,
    );
    let b = Vector4::new(0.0, 0.0, plant.b, 0.0);
    let c = RowVector4::new(1.0, 0.0, 0.0, 0.0);
    (a, b, c)
}

/// Steady-state Kalman gain K = P C^T R^-1 of eq. (10) for the extended system (9) with
/// process noise w of variance Q on d' (F = [0 0 0 1]^T) and measurement noise of variance R.
/// By Theorem 1 only the ratio Q/R matters.
pub fn keso_gain(plant: &NominalPlant, q: f64, r: f64) -> Result<Vector4<f64>, ConfigError> {
    check_noise(q, r)?;
    let (a, _, c) = extended_system(plant);
    let mut process = Matrix4::zeros();
    process[(3, 3)] = q;
    let p = continuous_kalman_covariance(&a, &c, &process, r)?;
    let gain = p * c.transpose() / r;
    check_gain(&gain)?;
    let abscissa = spectral_abscissa(&(a - gain * c)).ok_or(ConfigError::Unstable("KESO"))?;
    if abscissa >= 0.0 {
        return Err(ConfigError::Unstable("KESO"));
    }
    Ok(gain)
}

/// Discrete-time steady-state Kalman gain L for the sample period Ts (current-estimator form,
/// x_k|k = x_k|k-1 + L (y_k - C x_k|k-1)).
///
/// How it differs from eq. (10): the process noise is the exact sampled version of the
/// continuous white noise (Van Loan, Qd = int e^{A s} F Q F^T e^{A^T s} ds over Ts), and the
/// measurement noise of spectral density R seen through an averaging sampler has the discrete
/// variance R / Ts. For Ts -> 0, L / Ts tends to the continuous K; at Ts = 1 ms with the paper's
/// K1 (observer poles up to ~100 rad/s, 0.1 rad per sample) the two differ by a few percent.
pub fn keso_discrete_gain(
    plant: &NominalPlant,
    q: f64,
    r: f64,
    period: f64,
) -> Result<Vector4<f64>, ConfigError> {
    check_noise(q, r)?;
    positive("sample_period", period)?;
    let (a, _, c) = extended_system(plant);
    let mut intensity = Matrix4::zeros();
    intensity[(3, 3)] = q;
    let (phi, process) = discretize_process_noise(&a, &intensity, period);
    let measurement = r / period;
    let x = discrete_kalman_covariance(&phi, &c, &process, measurement)?;
    let xc = x * c.transpose();
    let gain = xc / ((c * xc)[(0, 0)] + measurement);
    check_gain(&gain)?;
    Ok(gain)
}

/// LESO gain with all four poles of A - L C at -w0 on the model-based extended system (9)
/// (Ackermann). With a1, a2 != 0 this differs from the printed [4w0, 6w0^2, 4w0^3, w0^4].
pub fn leso_model_based_gain(plant: &NominalPlant, w0: f64) -> Result<Vector4<f64>, ConfigError> {
    positive("bandwidth", w0)?;
    let (a, _, c) = extended_system(plant);
    let gain = place_observer_poles(&a, &c, w0)?;
    check_gain(&gain)?;
    Ok(gain)
}

/// The printed LESO gain [4 w0, 6 w0^2, 4 w0^3, w0^4] of the integrator chain. On the
/// model-based system (9) it is unstable for the Table 1 plant: use it only with
/// [`integrator_chain`], as [`ObserverKind::LesoIntegratorChain`] does.
pub fn leso_integrator_chain_gain(w0: f64) -> Result<Vector4<f64>, ConfigError> {
    positive("bandwidth", w0)?;
    Ok(Vector4::new(
        4.0 * w0,
        6.0 * w0 * w0,
        4.0 * w0 * w0 * w0,
        w0 * w0 * w0 * w0,
    ))
}

fn check_noise(q: f64, r: f64) -> Result<(), ConfigError> {
    non_negative("process_noise_variance", q)?;
    positive("measurement_noise_variance", r)?;
    if q == 0.0 {
        // With Q = 0 the disturbance state is not excited: the Riccati equation has no
        // stabilizing solution (the integrator at s = 0 stays unobserved in the gain).
        return Err(ConfigError::Riccati(
            "process_noise_variance = 0 leaves the disturbance integrator marginal",
        ));
    }
    Ok(())
}

fn check_gain(gain: &Vector4<f64>) -> Result<(), ConfigError> {
    if gain.iter().all(|g| g.is_finite()) {
        Ok(())
    } else {
        Err(ConfigError::Riccati("non-finite gain"))
    }
}

/// A discrete extended state observer
/// x_hat_k = Phi x_hat_{k-1} + Gamma_u u_{k-1} + Gamma_0 y_{k-1} + Gamma_1 y_k
/// (see the module documentation for the timing convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtendedStateObserver {
    kind: ObserverKind,
    plant: NominalPlant,
    gain: Vector4<f64>,
    phi: Matrix4<f64>,
    input: SMatrix<f64, 4, 3>,
    state: Vector4<f64>,
    previous_measurement: f64,
}

impl ExtendedStateObserver {
    /// Build the observer the configuration asks for, for the sample period `period`.
    pub fn new(
        config: &ObserverConfig,
        plant: &NominalPlant,
        period: f64,
    ) -> Result<Self, ConfigError> {
        Self::build(config, plant, period, None)
    }

    /// The same observer discretized for another interval `period`, with its estimates.
    /// The continuous gain (K of eq. (10), the LESO gains) does not depend on the period and is
    /// reused, not solved again; the discrete Kalman gain of [`ObserverKind::KesoDiscrete`] is
    /// recomputed for the new period.
    pub fn rediscretized(&self, config: &ObserverConfig, period: f64) -> Result<Self, ConfigError> {
        let reuse = (config.kind != ObserverKind::KesoDiscrete).then_some(self.gain);
        let mut next = Self::build(config, &self.plant, period, reuse)?;
        next.state = self.state;
        next.previous_measurement = self.previous_measurement;
        Ok(next)
    }

    fn build(
        config: &ObserverConfig,
        plant: &NominalPlant,
        period: f64,
        continuous_gain: Option<Vector4<f64>>,
    ) -> Result<Self, ConfigError> {
        positive("sample_period", period)?;
        let q = config.process_noise_variance;
        let r = config.measurement_noise_variance;
        let (phi, input, gain) = match config.kind {
            ObserverKind::Keso => {
                let gain = match continuous_gain {
                    Some(g) => g,
                    None => keso_gain(plant, q, r)?,
                };
                let (a, b, c) = extended_system(plant);
                let (phi, input) = continuous_observer_zoh(&a, &b, &c, &gain, period);
                (phi, input, gain)
            }
            ObserverKind::KesoDiscrete => {
                let gain = keso_discrete_gain(plant, q, r, period)?;
                let (a, b, c) = extended_system(plant);
                let (phi_d, gamma_d) = zero_order_hold(&a, &b, period);
                let correction = Matrix4::identity() - gain * c;
                let mut input = SMatrix::<f64, 4, 3>::zeros();
                input.set_column(0, &(correction * gamma_d));
                input.set_column(2, &gain);
                (correction * phi_d, input, gain)
            }
            ObserverKind::LesoModelBased => {
                let gain = match continuous_gain {
                    Some(g) => g,
                    None => leso_model_based_gain(plant, config.bandwidth)?,
                };
                let (a, b, c) = extended_system(plant);
                let (phi, input) = continuous_observer_zoh(&a, &b, &c, &gain, period);
                (phi, input, gain)
            }
            ObserverKind::LesoIntegratorChain => {
                let gain = match continuous_gain {
                    Some(g) => g,
                    None => leso_integrator_chain_gain(config.bandwidth)?,
                };
                let (a, b, c) = integrator_chain(plant);
                let (phi, input) = continuous_observer_zoh(&a, &b, &c, &gain, period);
                (phi, input, gain)
            }
        };
        let radius = spectral_radius(&phi).ok_or(ConfigError::Unstable("observer"))?;
        if radius.is_nan() || radius >= 1.0 || !phi.iter().all(|v| v.is_finite()) {
            return Err(ConfigError::Unstable("discretized observer"));
        }
        Ok(Self {
            kind: config.kind,
            plant: *plant,
            gain,
            phi,
            input,
            state: Vector4::zeros(),
            previous_measurement: 0.0,
        })
    }

    /// One sample: propagate to t_k with the applied u_{k-1} and the measurement y_k.
    #[inline]
    pub fn update(&mut self, applied_command: f64, measurement: f64) {
        self.state = self.phi * self.state
            + self.input.column(0) * applied_command
            + self.input.column(1) * self.previous_measurement
            + self.input.column(2) * measurement;
        self.previous_measurement = measurement;
    }

    /// The lag tau_d [s] of the disturbance estimate behind a disturbance that ramps: for
    /// d' = w constant (and the plant equal to the nominal model), the estimation error settles
    /// at e = (I - Phi)^-1 (-w Ts e_4) (the fourth state integrates w over each sample and the
    /// observer's error obeys e_k = Phi e_(k-1) + that increment), so d~ = -tau_d w with
    /// tau_d = Ts [(I - Phi)^-1]_(4,4). Computed from the discretization for `period`, so it
    /// holds for every observer kind; for the integrator-chain LESO it is the lag of f_hat.
    pub fn disturbance_lag(&self, period: f64) -> f64 {
        (Matrix4::identity() - self.phi)
            .try_inverse()
            .map_or(0.0, |m| (m[(3, 3)] * period).abs())
    }

    /// The observer gain (K of eq. (10), L of a LESO, or the discrete filter gain).
    pub fn gain(&self) -> [f64; 4] {
        [self.gain[0], self.gain[1], self.gain[2], self.gain[3]]
    }

    pub fn kind(&self) -> ObserverKind {
        self.kind
    }

    /// Estimates [x1_hat, x2_hat, x3_hat].
    #[inline]
    pub fn states(&self) -> [f64; 3] {
        [self.state[0], self.state[1], self.state[2]]
    }

    /// The lumped disturbance estimate d_hat [V] of eq. (6), in the input's units. For the
    /// integrator-chain LESO it is recovered from the total disturbance f_hat as
    /// (f_hat - a1 x2_hat - a2 x3_hat) / b, so the control law (15) is the same for all.
    #[inline]
    pub fn disturbance(&self) -> f64 {
        match self.kind {
            ObserverKind::LesoIntegratorChain => {
                (self.state[3] - self.plant.a1 * self.state[1] - self.plant.a2 * self.state[2])
                    / self.plant.b
            }
            _ => self.state[3],
        }
    }

    /// Seed from a measurement: x1_hat = y, the rest zero (bumpless enable).
    pub fn seed(&mut self, measurement: f64) {
        self.state = Vector4::new(measurement, 0.0, 0.0, 0.0);
        self.previous_measurement = measurement;
    }

    /// The state in a kind-independent form [x1, x2, x3, d_hat, y_{k-1}].
    pub fn export(&self) -> [f64; OBSERVER_STATE_LEN] {
        [
            self.state[0],
            self.state[1],
            self.state[2],
            self.disturbance(),
            self.previous_measurement,
        ]
    }

    /// Restore from the kind-independent form of [`Self::export`].
    pub fn import(&mut self, words: [f64; OBSERVER_STATE_LEN]) {
        let fourth = match self.kind {
            ObserverKind::LesoIntegratorChain => {
                self.plant.a1 * words[1] + self.plant.a2 * words[2] + self.plant.b * words[3]
            }
            _ => words[3],
        };
        self.state = Vector4::new(words[0], words[1], words[2], fourth);
        self.previous_measurement = words[4];
    }
}

/// Discretization of x' = (A - K C) x + B u + K y over `period`, u held, y ramped.
fn continuous_observer_zoh(
    a: &Matrix4<f64>,
    b: &Vector4<f64>,
    c: &RowVector4<f64>,
    gain: &Vector4<f64>,
    period: f64,
) -> (Matrix4<f64>, SMatrix<f64, 4, 3>) {
    held_and_ramp_hold(&(a - gain * c), b, gain, period)
}

//! Controller configuration: every tunable number of the paper, with the
//! paper's values as defaults where it gives them.

use super::error::ConfigError;
use super::math;
use super::plant::PlantModel;

/// Which observer estimates x1, x2, x3 and the lumped disturbance d (Section III.A, IV.B).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObserverKind {
    /// KESO: continuous steady-state Kalman gain of the extended system, eq. (10),
    /// propagated by an exact zero-order-hold discretization of (10) over Ts.
    Keso,
    /// KESO with the discrete-time steady-state Kalman gain for the sample period Ts
    /// (beyond the paper: the gain a digital implementation should really use).
    KesoDiscrete,
    /// LESO on the model-based extended system (9): all four observer poles at -w0.
    LesoModelBased,
    /// LESO on a pure integrator chain with the printed gains [4w0, 6w0^2, 4w0^3, w0^4];
    /// the a1, a2 terms are then part of the estimated total disturbance.
    LesoIntegratorChain,
}

/// Which control law computes u (Section III.B, IV.C, IV.D).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerKind {
    /// Sliding-mode law (15) with the adaptive switching gain of (19)-(20).
    AdaptiveSmc,
    /// Sliding-mode law (15) with a fixed switching gain k_s.
    FixedSmc,
    /// PID on the measured displacement (the paper's industrial baseline, Table 3).
    Pid,
}

/// Switching function used in place of sgn(s_hat) in (15) and (19).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SwitchingFunction {
    /// sgn(s_hat), as printed in the paper.
    Sign,
    /// sat(s_hat / width): a boundary layer of the given width [m/s^2] for chattering-free use.
    BoundaryLayer { width: f64 },
    /// A boundary layer whose width follows the gain: width = `periods` k_s Ts [m/s^2], the
    /// distance s_hat moves in `periods` samples under the full switching action (beyond the
    /// paper). Inside it the law is the linear feedback s_hat / (`periods` Ts), whatever k_s:
    /// with sgn a discrete law chatters in a band of about k_s Ts anyway, and a fixed width
    /// makes the loop gain k_s / width grow with k_s (past 2 / Ts it is unstable); here k_s
    /// only sets how large an uncertainty the layer can hold, which is what (16) asks of it.
    ScaledBoundaryLayer { periods: f64 },
}

/// Where the reference derivatives x_d', x_d'', x_d''' come from (Section III.B, eq. (15)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceDerivatives {
    /// Supplied by the caller with every sample.
    Supplied,
    /// Estimated from x_d alone by a fourth-order linear tracking differentiator.
    TrackingDifferentiator,
}

/// Observer settings (Section III.A and IV.B).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverConfig {
    pub kind: ObserverKind,
    /// Process-noise variance Q of the disturbance derivative w in (9). Paper: 0.17 (printed rounded; 0.172 reproduces K1, K2).
    pub process_noise_variance: f64,
    /// Measurement-noise variance R of v in (9) [m^2]. Paper: 1e-9 (K1) and 1e-7 (K2).
    pub measurement_noise_variance: f64,
    /// LESO bandwidth w0 [rad/s]. Paper: 100.
    pub bandwidth: f64,
    /// Cut-off of the optional second-order low-pass filter (damping 0.707) in front of the
    /// observer [Hz]; `None` feeds the raw measurement. Paper: 10 Hz and 25 Hz.
    pub prefilter_cutoff_hz: Option<f64>,
}

/// Where the adaptive law takes its estimate of the uncertainty |S_c A X~ + S_c B d~| in the
/// desired gain k_s0 of eq. (19).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UncertaintyEstimate {
    /// Eq. (19) in the paired discrete form: the rate of s_hat over each sample plus the
    /// switching action delivered over it, filtered by a tracking differentiator of bandwidth
    /// [`AdaptationConfig::differentiator_bandwidth`] (see [`crate::smc::AdaptiveGain`]).
    #[default]
    SlidingRate,
    /// From KESO's extended state instead of s_hat: the disturbance estimate lags a changing
    /// disturbance by the observer's lag tau_d (steady error of d_hat for a ramp in d, from the
    /// observer's own matrices), so b tau_d |d_hat'| estimates the S_c B d~ term of (16) without
    /// differentiating s_hat and without a bandwidth of its own (beyond the paper; see
    /// [`crate::smc::AdaptiveGain::update_from_disturbance`]).
    DisturbanceLag,
    /// The larger of the two above (beyond the paper): the sliding rate sees what d_hat does
    /// not (a reference corner, an unmodelled jump within a sample), the lag what the filtered
    /// rate smooths away.
    Larger,
}

/// Adaptive switching-gain settings, eqs. (19)-(20).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptationConfig {
    /// Base switching gain k_b of (19). Paper: 200.
    pub base_gain: f64,
    /// Constant adaptation rate lambda_ks of (20) [1/s]. Paper: 100.
    pub rate_constant: f64,
    /// Proportional adaptation rate lambda_ac of (20) [1/s]. Paper: 30.
    pub rate_proportional: f64,
    /// Lower bound k_min of the switching gain.
    pub min_gain: f64,
    /// Upper bound k_max of the switching gain. Paper: 8000.
    pub max_gain: f64,
    /// Bandwidth [rad/s] of the tracking differentiator that gives d(s_hat)/dt in (19).
    pub differentiator_bandwidth: f64,
    /// Use eq. (19) literally (today's k_s sgn(s_hat) with a differentiated s_hat) instead of
    /// the paired discrete form; for comparison only: it winds k_s up to k_max (see
    /// [`crate::smc::AdaptiveGain`]).
    pub literal_desired_gain: bool,
    /// The uncertainty estimate of k_s0 (default: the paired sliding rate of eq. (19)).
    pub uncertainty_estimate: UncertaintyEstimate,
}

/// PID baseline settings (Section IV.D.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidConfig {
    /// Proportional gain k_p [V/m]. Paper: 62.
    pub proportional: f64,
    /// Integral gain k_i [V/(m s)]. Paper: 3900.
    pub integral: f64,
    /// Derivative gain k_d [V s/m]. Paper: 0.61.
    pub derivative: f64,
    /// Time constant of the first-order filter on the derivative term [s].
    pub derivative_filter_time: f64,
    /// Back-calculation anti-windup tracking time T_t [s].
    pub anti_windup_time: f64,
}

/// Actuator limits applied to u before it leaves the controller (and before the observer sees it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorLimits {
    /// Magnitude limit u_max [V].
    pub max_command: f64,
    /// Rate limit on u [V/s]; `f64::INFINITY` for none.
    pub max_rate: f64,
}

/// Everything the controller needs. `Default` is the paper's KESO-ASMC with Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// Nominal plant of eq. (4).
    pub plant: PlantModel,
    /// Sample period Ts [s].
    pub sample_period: f64,
    pub observer: ObserverConfig,
    pub controller: ControllerKind,
    /// Sliding-surface parameter lambda of S_c = [lambda^2, 2 lambda, 1], eq. (14) [1/s].
    /// The paper does not print it; the default 40 rad/s was chosen by closed-loop simulation
    /// on the nominal plant (80 tracks somewhat tighter but passes more noise to u).
    pub surface_lambda: f64,
    /// Switching function of (15) and (19). Default: a boundary layer of width 0.5 m/s^2.
    /// With sgn at 1 kHz the command toggles by +-k_s / b (0.85 V at k_s = 500) every sample:
    /// on the nominal plant over two strokes the total variation of u was 6714 V with sgn
    /// against 109 V with the layer, for the same tracking error. At lambda = 40 the layer is
    /// |e| < 0.3 mm of position error (s = lambda^2 e), inside the observer's own error band
    /// (Remark 2), so it costs no accuracy. [`SwitchingFunction::Sign`] reproduces the paper.
    pub switching: SwitchingFunction,
    /// Fixed switching gain k_s for [`ControllerKind::FixedSmc`] [m/s^3]. Paper: 200 and 500.
    pub fixed_switching_gain: f64,
    pub adaptation: AdaptationConfig,
    pub pid: PidConfig,
    pub limits: ActuatorLimits,
    pub reference_derivatives: ReferenceDerivatives,
    /// Bandwidth [rad/s] of the reference tracking differentiator.
    pub reference_differentiator_bandwidth: f64,
    /// Any |y| or |x_d| (or derivative) above this is treated as a faulty signal, like NaN.
    pub signal_limit: f64,
}

/// Rules that set the sliding surface (and the filter of the paired sliding-rate estimate) from
/// the nominal model instead of fixed numbers (beyond the paper). Fixed numbers suit one plant:
/// lambda = 40 rad/s is 0.38 of the oil column's natural frequency sqrt(-a1) on Table 1 but 0.56
/// on a plant with half the stiffness over mass; the design study (eha-plant example
/// `design_study`) measured the noisy-loop MAE on eight training designs (a1 from -5017 to
/// -19566 1/s^2) best near lambda = 0.7 sqrt(-a1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantScaling {
    /// lambda = `surface_per_mode` sqrt(-a1) [1/s].
    pub surface_per_mode: f64,
    /// w_s = `differentiator_per_surface` lambda, at most
    /// [`crate::MAX_BANDWIDTH_PERIOD_PRODUCT`] / Ts; `None` keeps w_s.
    pub differentiator_per_surface: Option<f64>,
}

impl ControllerConfig {
    /// This configuration with lambda (and w_s) from `rules` and its own nominal model and Ts.
    /// Refuses a model without an oil-column mode (a1 >= 0) and non-positive factors.
    pub fn scaled_to_plant(&self, rules: &PlantScaling) -> Result<Self, ConfigError> {
        let plant = self.plant.nominal()?;
        super::error::positive("surface_per_mode", rules.surface_per_mode)?;
        if plant.a1 >= 0.0 {
            return Err(ConfigError::OutOfRange {
                name: "a1",
                value: plant.a1,
                reason: "scaling to the plant needs a1 < 0 (an oil-column mode sqrt(-a1))",
            });
        }
        let surface_lambda = rules.surface_per_mode * math::sqrt(-plant.a1);
        let mut adaptation = self.adaptation;
        if let Some(factor) = rules.differentiator_per_surface {
            super::error::positive("differentiator_per_surface", factor)?;
            let limit = crate::MAX_BANDWIDTH_PERIOD_PRODUCT / self.sample_period;
            adaptation.differentiator_bandwidth = (factor * surface_lambda).min(limit);
        }
        Ok(Self {
            surface_lambda,
            adaptation,
            ..*self
        })
    }
}

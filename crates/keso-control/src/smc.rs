//! Sliding-mode law (15) and the adaptive switching gain (19)-(20) of Section III.B.

use super::config::{AdaptationConfig, SwitchingFunction};
use super::error::{non_negative, positive, ConfigError};
use super::filters::TrackingDifferentiator;
use super::plant::NominalPlant;

impl SwitchingFunction {
    /// Check the boundary-layer width.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match *self {
            Self::Sign => Ok(()),
            Self::BoundaryLayer { width } => positive("boundary_layer_width", width).map(|_| ()),
            Self::ScaledBoundaryLayer { periods } => {
                positive("boundary_layer_periods", periods).map(|_| ())
            }
        }
    }

    /// The switching function in force with gain k_s at the sample interval `period`: a
    /// [`Self::ScaledBoundaryLayer`] becomes the layer of width `periods` k_s Ts (sgn for
    /// k_s = 0); the others are returned unchanged.
    #[inline]
    pub fn for_gain(&self, gain: f64, period: f64) -> Self {
        match *self {
            Self::ScaledBoundaryLayer { periods } => {
                let width = periods * gain * period;
                if width > 0.0 {
                    Self::BoundaryLayer { width }
                } else {
                    Self::Sign
                }
            }
            other => other,
        }
    }

    /// sgn(s), or sat(s / width) inside the boundary layer.
    #[inline]
    pub fn apply(&self, s: f64) -> f64 {
        match *self {
            Self::Sign => {
                if s > 0.0 {
                    1.0
                } else if s < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Self::BoundaryLayer { width } => (s / width).clamp(-1.0, 1.0),
            // Without a gain the width is unknown: the sign (see `for_gain`).
            Self::ScaledBoundaryLayer { .. } => Self::Sign.apply(s),
        }
    }
}

/// The sliding surface S_c = [lambda^2, 2 lambda, 1] of eq. (14) and the law (15).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlidingSurface {
    lambda: f64,
    plant: NominalPlant,
}

impl SlidingSurface {
    pub fn new(lambda: f64, plant: NominalPlant) -> Result<Self, ConfigError> {
        positive("surface_lambda", lambda)?;
        Ok(Self { lambda, plant })
    }

    /// s = S_c E with E = [e, e', e''], eq. (14).
    #[inline]
    pub fn sliding_variable(&self, error: [f64; 3]) -> f64 {
        self.lambda * self.lambda * error[0] + 2.0 * self.lambda * error[1] + error[2]
    }

    /// S_c X_d' = lambda^2 x_d' + 2 lambda x_d'' + x_d'''.
    #[inline]
    pub fn reference_term(&self, velocity: f64, acceleration: f64, jerk: f64) -> f64 {
        self.lambda * self.lambda * velocity + 2.0 * self.lambda * acceleration + jerk
    }

    /// S_c A X = lambda^2 x2 + 2 lambda x3 + (a1 x2 + a2 x3).
    #[inline]
    pub fn model_term(&self, state: [f64; 3]) -> f64 {
        self.lambda * self.lambda * state[1]
            + 2.0 * self.lambda * state[2]
            + self.plant.a1 * state[1]
            + self.plant.a2 * state[2]
    }

    /// The equivalent part of (15): u_eq = (S_c B)^-1 [S_c X_d' - S_c A X] - d, with S_c B = b.
    #[inline]
    pub fn equivalent_command(
        &self,
        reference_term: f64,
        model_term: f64,
        disturbance: f64,
    ) -> f64 {
        (reference_term - model_term) / self.plant.b - disturbance
    }

    /// The switching action b (u_eq - u) [m/s^3] that a command u actually delivers; equal to
    /// k_s sgn(s_hat) when u is not limited.
    #[inline]
    pub fn delivered_switching(&self, equivalent_command: f64, command: f64) -> f64 {
        self.plant.b * (equivalent_command - command)
    }

    /// Command for a switching action: u = u_eq - k_s sw(s_hat) / b, eq. (15).
    #[inline]
    pub fn command(&self, equivalent_command: f64, switching_action: f64) -> f64 {
        equivalent_command - switching_action / self.plant.b
    }
}

impl AdaptationConfig {
    /// Check every adaptation parameter and their order k_min <= k_b, k_min <= k_max.
    pub fn validate(&self) -> Result<(), ConfigError> {
        non_negative("base_gain", self.base_gain)?;
        non_negative("rate_constant", self.rate_constant)?;
        non_negative("rate_proportional", self.rate_proportional)?;
        non_negative("min_gain", self.min_gain)?;
        positive("max_gain", self.max_gain)?;
        positive("differentiator_bandwidth", self.differentiator_bandwidth)?;
        if self.max_gain < self.base_gain {
            return Err(ConfigError::OutOfOrder {
                name: "max_gain",
                value: self.max_gain,
                other: "base_gain",
                other_value: self.base_gain,
            });
        }
        if self.max_gain < self.min_gain {
            return Err(ConfigError::OutOfOrder {
                name: "max_gain",
                value: self.max_gain,
                other: "min_gain",
                other_value: self.min_gain,
            });
        }
        Ok(())
    }
}

/// Adaptive switching gain, eqs. (19)-(20), in a discrete-time form.
///
/// Eq. (19) estimates the uncertainty as |d(s_hat)/dt + k_s sgn(s_hat)|: by (17) the rate of
/// s_hat is the uncertainty minus the switching action, so adding the action back recovers it.
/// Taken literally at a sample rate, the derivative from a tracking differentiator is a
/// low-passed rate over past samples while k_s sgn(s_hat) is today's action; in quasi-sliding
/// mode sgn(s_hat) flips every sample, the differentiator averages the flips to ~0, and
/// k_s0 = k_s + k_b > k_s for ever: k_s climbs to k_max and stays there.
///
/// The discrete form keeps the meaning by pairing each rate with the action that caused it:
/// over [t_{k-1}, t_k] the applied command delivered the switching action w_{k-1}
/// (b (u_eq - u), which includes any magnitude or rate limiting), so
/// delta_k = (s_hat_k - s_hat_{k-1}) / Ts + w_{k-1}
/// is the uncertainty of that interval (Remark 3: the previous step's disturbance estimates the
/// current one). The tracking differentiator (second order, bandwidth r) is applied to this
/// combined signal, so rate and action pass through the same filter and stay in phase, and
/// k_s0 = |delta_filtered| + k_b. Eq. (20) is then integrated with explicit Euler over Ts and k_s
/// is clamped to [k_min, k_max]. The gain rises when a disturbance makes s_hat move against the
/// switching action and falls back at rate lambda_ks + lambda_ac (k_s - k_s0) after it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveGain {
    config: AdaptationConfig,
    period: f64,
    differentiator: TrackingDifferentiator<2>,
    gain: f64,
    desired_gain: f64,
    previous_sliding: f64,
    previous_action: f64,
    has_previous: bool,
    /// b tau_d [m/s^3 per V/s] of [`UncertaintyEstimate::DisturbanceLag`].
    disturbance_lag_gain: f64,
}

/// Number of f64 words of [`AdaptiveGain`]'s dynamic state.
pub const ADAPTIVE_STATE_LEN: usize = 8;

impl AdaptiveGain {
    pub fn new(config: &AdaptationConfig, period: f64) -> Result<Self, ConfigError> {
        config.validate()?;
        let differentiator = TrackingDifferentiator::new(
            "differentiator_bandwidth",
            config.differentiator_bandwidth,
            period,
        )?;
        let gain = config.base_gain.clamp(config.min_gain, config.max_gain);
        Ok(Self {
            config: *config,
            period,
            differentiator,
            gain,
            desired_gain: gain,
            previous_sliding: 0.0,
            previous_action: 0.0,
            has_previous: false,
            disturbance_lag_gain: 0.0,
        })
    }

    /// Set b tau_d, the uncertainty per unit rate of d_hat, for
    /// [`UncertaintyEstimate::DisturbanceLag`] (the controller computes it from its observer:
    /// [`crate::ExtendedStateObserver::disturbance_lag`]).
    pub fn with_disturbance_lag(mut self, gain: f64) -> Self {
        self.disturbance_lag_gain = if gain.is_finite() { gain.abs() } else { 0.0 };
        self
    }

    /// Update with this sample's s_hat and d_hat and the previous sample's d_hat,
    /// [`UncertaintyEstimate::DisturbanceLag`]: k_s0 = b tau_d |d_hat_k - d_hat_(k-1)| / Ts + k_b,
    /// then eq. (20) as in [`Self::update`]. (The controller passes the d_hat of its last
    /// diagnostics, which its state export already carries.)
    ///
    /// Why: (16) asks k_s to exceed |S_c A X~ + S_c B d~|. While the disturbance moves at rate
    /// d', a linear observer's d_hat trails it by tau_d d' (its steady error for a ramp), so
    /// b tau_d |d_hat'| is the S_c B d~ part of that bound, read from the extended state of
    /// (9) instead of the rate of s_hat. It needs no differentiator of s_hat and no filter
    /// bandwidth: the observer already is the filter, and tau_d comes from its gain (Q/R).
    #[inline]
    pub fn update_from_disturbance(
        &mut self,
        sliding: f64,
        disturbance: f64,
        previous_disturbance: f64,
    ) {
        let lag = self.lag_term(disturbance, previous_disturbance);
        self.adapt(lag, sliding);
    }

    /// [`UncertaintyEstimate::Larger`]: the larger of the paired sliding rate of
    /// [`Self::update`] and the disturbance lag of [`Self::update_from_disturbance`].
    #[inline]
    pub fn update_from_both(&mut self, sliding: f64, disturbance: f64, previous_disturbance: f64) {
        let rate = self.paired_rate(sliding).abs();
        let lag = self.lag_term(disturbance, previous_disturbance);
        self.adapt(rate.max(lag), sliding);
    }

    #[inline]
    fn lag_term(&self, disturbance: f64, previous_disturbance: f64) -> f64 {
        if self.has_previous {
            self.disturbance_lag_gain * ((disturbance - previous_disturbance) / self.period).abs()
        } else {
            0.0
        }
    }

    /// The paired discrete form of (19)'s uncertainty, filtered (see the type's docs).
    #[inline]
    fn paired_rate(&mut self, sliding: f64) -> f64 {
        if self.has_previous {
            let raw = (sliding - self.previous_sliding) / self.period + self.previous_action;
            self.differentiator.step(raw)[0]
        } else {
            self.differentiator.state()[0]
        }
    }

    /// The switching gain k_s to use at this sample [m/s^3].
    #[inline]
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// The desired gain k_s0 of eq. (19) at the last update.
    #[inline]
    pub fn desired_gain(&self) -> f64 {
        self.desired_gain
    }

    /// Update with this sample's s_hat (before the law uses k_s); `literal` selects the
    /// paper's form (19) with today's action, kept only to show why it is not the default.
    #[inline]
    pub fn update(&mut self, sliding: f64, switching: &SwitchingFunction, literal: bool) {
        let delta = if literal {
            let rate = self.differentiator.step(sliding)[1];
            rate + self.gain * switching.for_gain(self.gain, self.period).apply(sliding)
        } else {
            self.paired_rate(sliding)
        };
        self.adapt(delta.abs(), sliding);
    }

    /// k_s0 = uncertainty + k_b (19), then one explicit Euler step of (20) over Ts, clamped.
    #[inline]
    fn adapt(&mut self, uncertainty: f64, sliding: f64) {
        let c = &self.config;
        self.desired_gain = uncertainty + c.base_gain;
        let difference = self.desired_gain - self.gain;
        let rate = if difference < 0.0 {
            -c.rate_constant + c.rate_proportional * difference
        } else if difference > 0.0 {
            c.rate_constant + c.rate_proportional * (difference + sliding.abs())
        } else {
            0.0
        };
        self.gain = (self.gain + self.period * rate).clamp(c.min_gain, c.max_gain);
        self.previous_sliding = sliding;
    }

    /// Record the switching action the applied command delivered this sample.
    #[inline]
    pub fn record_action(&mut self, delivered: f64) {
        self.previous_action = delivered;
        self.has_previous = true;
    }

    /// Forget the last sample (after a fault or reset): the next update pairs nothing.
    pub fn interrupt(&mut self) {
        self.has_previous = false;
    }

    /// Back to the initial gain (reset).
    pub fn reset(&mut self) {
        self.gain = self
            .config
            .base_gain
            .clamp(self.config.min_gain, self.config.max_gain);
        self.desired_gain = self.gain;
        self.differentiator.seed(0.0);
        self.has_previous = false;
    }

    pub fn export(&self) -> [f64; ADAPTIVE_STATE_LEN] {
        let d = self.differentiator.state();
        [
            self.gain,
            self.desired_gain,
            d[0],
            d[1],
            self.differentiator.previous_input(),
            self.previous_sliding,
            self.previous_action,
            f64::from(u8::from(self.has_previous)),
        ]
    }

    pub fn import(&mut self, w: [f64; ADAPTIVE_STATE_LEN]) {
        self.gain = w[0].clamp(self.config.min_gain, self.config.max_gain);
        self.desired_gain = w[1];
        self.differentiator
            .set_state(nalgebra::SVector::<f64, 2>::new(w[2], w[3]), w[4]);
        self.previous_sliding = w[5];
        self.previous_action = w[6];
        self.has_previous = w[7] != 0.0;
    }
}

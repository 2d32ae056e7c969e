//! The control core: KESO (eqs. (9)-(10)), the LESO baselines, the sliding-mode law (15) with
//! the adaptive switching gain (19)-(20), fixed-gain SMC and PID, for a sampled-data loop.
//!
//! Plain Rust: no FMI types, no unsafe, no heap allocation per sample ([`Controller::step`]
//! works on fixed-size nalgebra matrices). Gains are computed when a controller is built or
//! re-tuned ([`Controller::new`], [`Controller::reconfigure`]).
//!
//! ```
//! use keso_control::{Controller, ControllerConfig, Measurement, Reference};
//!
//! // KESO-ASMC with the paper's Table 1 plant, sampled at Ts = 1 ms.
//! let mut controller = Controller::new(&ControllerConfig::default()).unwrap();
//! let u = controller.step(&Measurement {
//!     y: 0.0012,                              // measured displacement [m]
//!     reference: Reference::position(0.0015), // x_d [m]; derivatives from a differentiator
//!     known_state: None,
//! });
//! // u [V] is held until the next sample; the estimates are in the diagnostics.
//! let d = controller.diagnostics();
//! assert!(u.is_finite() && d.position_estimate.is_finite());
//! ```
//!
//! # One sample
//! At each sample instant t_k, [`Controller::step`] takes the measurement y_k and the reference
//! at t_k and returns u_k, to be held until t_{k+1}:
//! 1. inputs are checked (finite, within [`ControllerConfig::signal_limit`]); a bad one holds
//!    u_{k-1} and raises the fault flag; the observer runs on (the measurement, or when y is bad
//!    its own extrapolated position, i.e. on its model), nothing else adapts;
//! 2. the optional low-pass filters y_k; the observer advances to t_k with the applied u_{k-1}
//!    and the (filtered) y_k (see [`observer`] for the exact convention);
//! 3. the reference derivatives are taken from the caller or from a tracking differentiator;
//! 4. the switching gain adapts with this sample's s_hat (ASMC only);
//! 5. the law gives u_k, which is limited in magnitude and rate; the limited value is what the
//!    observer, the adaptation and the PID anti-windup see.
//!
//! The sample period is `ControllerConfig::sample_period` unless [`Controller::set_period`]
//! re-discretized the controller for another interval (an FMU communication step longer than
//! Ts); every step above then spans that interval.
//!
//! # Without std
//! With `default-features = false` the crate is `no_std` and needs no heap either (the set-up
//! works on fixed-size matrices too), for firmware on a drive controller; the scalar functions
//! come from [`math`] (libm) in both builds, so they compute the same bits.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

pub mod advisor;
pub mod bandwidth;
pub mod config;
pub mod error;
pub mod filters;
pub mod linalg;
pub mod math;
pub mod observer;
pub mod pid;
pub mod plant;
pub mod smc;

use nalgebra::SVector;

pub use config::{
    ActuatorLimits, AdaptationConfig, ControllerConfig, ControllerKind, ObserverConfig,
    ObserverKind, PidConfig, PlantScaling, ReferenceDerivatives, SwitchingFunction,
    UncertaintyEstimate,
};
pub use error::{ConfigError, StateError};
pub use observer::ExtendedStateObserver;
pub use plant::{NominalPlant, PhysicalParameters, PlantModel};

use error::positive;
use filters::{LowPass2, TrackingDifferentiator};
use observer::OBSERVER_STATE_LEN;
use pid::{Pid, PID_STATE_LEN};
use smc::{AdaptiveGain, SlidingSurface, ADAPTIVE_STATE_LEN};

impl Default for ObserverConfig {
    fn default() -> Self {
        Self {
            kind: ObserverKind::Keso,
            process_noise_variance: 0.172,
            measurement_noise_variance: 1e-9,
            bandwidth: 100.0,
            prefilter_cutoff_hz: None,
        }
    }
}

impl Default for AdaptationConfig {
    fn default() -> Self {
        Self {
            base_gain: 200.0,
            rate_constant: 100.0,
            rate_proportional: 30.0,
            min_gain: 200.0,
            max_gain: 8000.0,
            differentiator_bandwidth: 100.0,
            literal_desired_gain: false,
            uncertainty_estimate: UncertaintyEstimate::SlidingRate,
        }
    }
}

impl Default for PidConfig {
    fn default() -> Self {
        Self {
            proportional: 62.0,
            integral: 3900.0,
            derivative: 0.61,
            derivative_filter_time: 1e-3,
            // sqrt(T_i T_d) with T_i = k_p / k_i and T_d = k_d / k_p, a common choice.
            anti_windup_time: 0.0125,
        }
    }
}

impl Default for ActuatorLimits {
    /// +-15 V: with K_a = 25.13 rad/(s V) a 3600 rpm pump-speed command, enough for a 0.67 m/s
    /// stroke (~340 rad/s with leakage). 1e4 V/s: a full-scale reversal takes 3 ms, a servo
    /// drive's speed-loop slew, while a 1 ms sample may still move 10 V.
    fn default() -> Self {
        Self {
            max_command: 15.0,
            max_rate: 1e4,
        }
    }
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            plant: PlantModel::default(),
            sample_period: 1e-3,
            observer: ObserverConfig::default(),
            controller: ControllerKind::AdaptiveSmc,
            surface_lambda: 40.0,
            switching: SwitchingFunction::BoundaryLayer { width: 0.5 },
            fixed_switching_gain: 500.0,
            adaptation: AdaptationConfig::default(),
            pid: PidConfig::default(),
            limits: ActuatorLimits::default(),
            reference_derivatives: ReferenceDerivatives::TrackingDifferentiator,
            reference_differentiator_bandwidth: 500.0,
            signal_limit: 1e6,
        }
    }
}

impl ControllerConfig {
    /// The recommended configuration, the `Default` preset of the KesoAsmc FMU: the design
    /// chosen across a family of EHA designs (the docs' design study). Beyond
    /// [`ControllerConfig::default`] (the earlier defaults, kept so that existing code keeps
    /// its numbers): sgn as printed in (15), k_s0 of (19) from KESO's extended state
    /// ([`UncertaintyEstimate::DisturbanceLag`]), lambda = sqrt(-a1) of the nominal model
    /// (104.3 rad/s on Table 1; [`ControllerConfig::scaled_to_plant`]), Q = 0.46 with R = 1e-9,
    /// lambda_ac = 1000 1/s in (20) and a reference differentiator of 1000 rad/s. For another
    /// plant, set `plant` and call [`ControllerConfig::scaled_to_plant`] again.
    ///
    /// ```
    /// use keso_control::{Controller, ControllerConfig, SwitchingFunction};
    ///
    /// let config = ControllerConfig::recommended();
    /// assert_eq!(config.switching, SwitchingFunction::Sign);
    /// assert!((config.surface_lambda - 104.3).abs() < 0.1);
    /// assert!(Controller::new(&config).is_ok());
    /// ```
    pub fn recommended() -> Self {
        let earlier = Self::default();
        let design = Self {
            switching: SwitchingFunction::Sign,
            observer: ObserverConfig {
                process_noise_variance: 0.46,
                measurement_noise_variance: 1e-9,
                ..earlier.observer
            },
            adaptation: AdaptationConfig {
                rate_proportional: 1000.0,
                uncertainty_estimate: UncertaintyEstimate::DisturbanceLag,
                ..earlier.adaptation
            },
            reference_differentiator_bandwidth: 1000.0,
            ..earlier
        };
        // Table 1's model has its oil-column mode (a1 < 0), so the scaling cannot fail; the
        // fallback (lambda 40) only keeps this function free of a panic.
        design
            .scaled_to_plant(&PlantScaling {
                surface_per_mode: 1.0,
                differentiator_per_surface: None,
            })
            .unwrap_or(design)
    }

    /// Check every parameter; the error names the first bad one.
    pub fn validate(&self) -> Result<NominalPlant, ConfigError> {
        let plant = self.plant.nominal()?;
        positive("sample_period", self.sample_period)?;
        positive("surface_lambda", self.surface_lambda)?;
        self.switching.validate()?;
        error::non_negative("fixed_switching_gain", self.fixed_switching_gain)?;
        self.adaptation.validate()?;
        self.pid.validate()?;
        positive("max_command", self.limits.max_command)?;
        // +inf is allowed (no rate limit); NaN and <= 0 are not.
        if self.limits.max_rate.is_nan() || self.limits.max_rate <= 0.0 {
            return Err(ConfigError::NotPositive {
                name: "max_rate",
                value: self.limits.max_rate,
            });
        }
        positive(
            "reference_differentiator_bandwidth",
            self.reference_differentiator_bandwidth,
        )?;
        positive("signal_limit", self.signal_limit)?;
        let limit = MAX_BANDWIDTH_PERIOD_PRODUCT / self.sample_period;
        if self.uses_reference_differentiator()
            && exceeds(self.reference_differentiator_bandwidth, limit)
        {
            return Err(ConfigError::OutOfRange {
                name: "reference_differentiator_bandwidth",
                value: self.reference_differentiator_bandwidth,
                reason: BANDWIDTH_REASON,
            });
        }
        if self.uses_adaptation_differentiator()
            && exceeds(self.adaptation.differentiator_bandwidth, limit)
        {
            return Err(ConfigError::OutOfRange {
                name: "differentiator_bandwidth",
                value: self.adaptation.differentiator_bandwidth,
                reason: BANDWIDTH_REASON,
            });
        }
        let o = &self.observer;
        error::finite("process_noise_variance", o.process_noise_variance)?;
        error::finite("measurement_noise_variance", o.measurement_noise_variance)?;
        error::finite("bandwidth", o.bandwidth)?;
        Ok(plant)
    }

    /// The reference tracking differentiator runs (the derivatives are not supplied and a
    /// sliding-mode law uses them).
    pub fn uses_reference_differentiator(&self) -> bool {
        self.reference_derivatives == ReferenceDerivatives::TrackingDifferentiator
    }

    /// The differentiator of the adaptive gain runs (ASMC).
    pub fn uses_adaptation_differentiator(&self) -> bool {
        self.controller == ControllerKind::AdaptiveSmc
    }

    /// The tracking-differentiator bandwidths [w_ref, w_s] usable at the sample interval
    /// `period`: each bandwidth in use is lowered to [`MAX_BANDWIDTH_PERIOD_PRODUCT`] / period
    /// when it is above that; otherwise (and when not in use) it is kept as configured.
    pub fn bandwidths_for(&self, period: f64) -> [f64; 2] {
        let limit = MAX_BANDWIDTH_PERIOD_PRODUCT / period;
        let cap = |w: f64, used: bool| if used && exceeds(w, limit) { limit } else { w };
        [
            cap(
                self.reference_differentiator_bandwidth,
                self.uses_reference_differentiator(),
            ),
            cap(
                self.adaptation.differentiator_bandwidth,
                self.uses_adaptation_differentiator(),
            ),
        ]
    }
}

/// Largest bandwidth x sample interval (w_ref Ts, w_s Ts) of a tracking differentiator.
///
/// The differentiators are discretized exactly for a ramp between samples, so they stay
/// stable at any product; but above about 2 rad the fourth-order reference differentiator
/// rings after every corner of a piecewise-polynomial reference and its derivatives feed
/// that ringing into the law (w_ref = 5000 rad/s at 1 ms: 26-34 mm errors after each
/// acceleration corner, issue 11). A configuration above it is refused at its own Ts; a
/// communication step longer than Ts lowers the bandwidth to this limit instead.
pub const MAX_BANDWIDTH_PERIOD_PRODUCT: f64 = 2.0;

const BANDWIDTH_REASON: &str =
    "bandwidth x sample period must be <= 2 (the tracking differentiator rings above it): \
     lower it or shorten the sample period";

/// `w` above `limit`, with a margin for the rounding of `limit` itself.
fn exceeds(w: f64, limit: f64) -> bool {
    w > limit * (1.0 + 1e-12)
}

/// The reference x_d and its derivatives at a sample instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    /// x_d [m].
    pub position: f64,
    /// x_d' [m/s] (used with [`ReferenceDerivatives::Supplied`]).
    pub velocity: f64,
    /// x_d'' [m/s^2] (likewise).
    pub acceleration: f64,
    /// x_d''' [m/s^3] (likewise).
    pub jerk: f64,
}

impl Reference {
    /// A reference given by its position only.
    pub fn position(position: f64) -> Self {
        Self {
            position,
            ..Self::default()
        }
    }
}

/// What the controller receives at a sample instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement {
    /// Measured displacement y [m] (noisy).
    pub y: f64,
    pub reference: Reference,
    /// True [x1, x2, x3] for the paper's known-state experiments (IV.B, IV.C): when given, the
    /// control law uses them instead of the estimates; the observer still runs on y.
    pub known_state: Option<[f64; 3]>,
}

/// What a caller can read after each sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Diagnostics {
    /// Applied command u [V].
    pub command: f64,
    /// x1_hat [m].
    pub position_estimate: f64,
    /// x2_hat [m/s].
    pub velocity_estimate: f64,
    /// x3_hat [m/s^2].
    pub acceleration_estimate: f64,
    /// d_hat [V].
    pub disturbance_estimate: f64,
    /// s_hat [m/s^2], eq. (14) on the states the law used.
    pub sliding_variable: f64,
    /// k_s [m/s^3] in use.
    pub switching_gain: f64,
    /// k_s0 of eq. (19) [m/s^3] (equal to k_s for a fixed gain).
    pub desired_switching_gain: f64,
    /// y - x_d [m] at this sample.
    pub tracking_error: f64,
    /// The command was limited in magnitude or rate.
    pub saturated: bool,
    /// An input was non-finite or out of range; u was held.
    pub fault: bool,
}

impl Diagnostics {
    /// The real-valued diagnostics in declaration order: u, x1_hat, x2_hat, x3_hat, d_hat,
    /// s_hat, k_s, k_s0, e.
    #[inline]
    pub fn reals(&self) -> [f64; 9] {
        [
            self.command,
            self.position_estimate,
            self.velocity_estimate,
            self.acceleration_estimate,
            self.disturbance_estimate,
            self.sliding_variable,
            self.switching_gain,
            self.desired_switching_gain,
            self.tracking_error,
        ]
    }
}

/// Number of f64 words of the controller's dynamic state ([`Controller::export_state`]).
pub const STATE_LEN: usize =
    OBSERVER_STATE_LEN + 3 + 5 + ADAPTIVE_STATE_LEN + PID_STATE_LEN + 4 + DIAGNOSTIC_LEN;
const DIAGNOSTIC_LEN: usize = 11;

/// The sampled-data KESO-ASMC controller (or one of the paper's baselines).
#[derive(Debug, Clone)]
pub struct Controller {
    config: ControllerConfig,
    /// The sample interval the discretizations are for: `config.sample_period` unless
    /// [`Controller::set_period`] changed it.
    period: f64,
    plant: NominalPlant,
    observer: ExtendedStateObserver,
    prefilter: Option<LowPass2>,
    reference_differentiator: TrackingDifferentiator<4>,
    surface: SlidingSurface,
    adaptive: AdaptiveGain,
    pid: Pid,
    previous_command: f64,
    last_good_measurement: f64,
    needs_seed: bool,
    needs_reference_seed: bool,
    diagnostics: Diagnostics,
}

impl Controller {
    /// Number of f64 words of the dynamic state.
    pub const STATE_LEN: usize = STATE_LEN;

    /// Build a controller: checks the configuration and solves for the observer gain.
    pub fn new(config: &ControllerConfig) -> Result<Self, ConfigError> {
        let plant = config.validate()?;
        let period = config.sample_period;
        let observer = ExtendedStateObserver::new(&config.observer, &plant, period)?;
        Self::assemble(config, plant, period, observer)
    }

    /// Everything but the observer, discretized for `period`, with the bandwidths usable there.
    fn assemble(
        config: &ControllerConfig,
        plant: NominalPlant,
        period: f64,
        observer: ExtendedStateObserver,
    ) -> Result<Self, ConfigError> {
        let [w_ref, w_s] = config.bandwidths_for(period);
        let prefilter = match config.observer.prefilter_cutoff_hz {
            Some(cutoff) => Some(LowPass2::new(cutoff, period)?),
            None => None,
        };
        let reference_differentiator =
            TrackingDifferentiator::new("reference_differentiator_bandwidth", w_ref, period)?;
        let surface = SlidingSurface::new(config.surface_lambda, plant)?;
        let adaptation = AdaptationConfig {
            differentiator_bandwidth: w_s,
            ..config.adaptation
        };
        let adaptive = AdaptiveGain::new(&adaptation, period)?
            .with_disturbance_lag(plant.b * observer.disturbance_lag(period));
        let pid = Pid::new(&config.pid, period)?;
        let mut controller = Self {
            config: *config,
            period,
            plant,
            observer,
            prefilter,
            reference_differentiator,
            surface,
            adaptive,
            pid,
            previous_command: 0.0,
            last_good_measurement: 0.0,
            needs_seed: true,
            needs_reference_seed: true,
            diagnostics: Diagnostics::default(),
        };
        controller.diagnostics.switching_gain = controller.current_gain();
        controller.diagnostics.desired_switching_gain = controller.diagnostics.switching_gain;
        Ok(controller)
    }

    /// Re-tune: rebuild gains from `config` and keep the dynamic state (estimates, adaptive
    /// gain, integrator, last command), so the change takes effect at the next sample without
    /// a jump. On error nothing changes.
    ///
    /// A controller whose interval was changed by [`Self::set_period`] keeps that interval
    /// unless `config` changes the sample period itself.
    pub fn reconfigure(&mut self, config: &ControllerConfig) -> Result<(), ConfigError> {
        let mut next = Self::new(config)?;
        if config.sample_period == self.config.sample_period && self.period != next.period {
            next.set_period(self.period)?;
        }
        let mut words = [0.0; STATE_LEN];
        self.export_state(&mut words);
        next.import_state(&words)
            .map_err(|_| ConfigError::Unstable("controller state after re-tuning"))?;
        *self = next;
        Ok(())
    }

    /// Discretize for another sample interval `period` [s] (the time from the previous sample
    /// to the next one), keeping every estimate and the adaptive gain, the integral and the
    /// last command: the observer (its continuous gain reused, only the discretization
    /// recomputed), the low-pass, the tracking differentiators, the Euler steps of the
    /// adaptation and the PID and the rate limit all follow. A tracking-differentiator
    /// bandwidth above [`MAX_BANDWIDTH_PERIOD_PRODUCT`] / period is lowered to it (see
    /// [`Self::bandwidths`]); the configured values come back at a shorter interval.
    ///
    /// Not for every sample: it solves matrix exponentials and allocates (about the cost of
    /// [`Self::new`] less the Riccati solve). The same period again is free. On error (a
    /// low-pass cut-off above the new Nyquist frequency, an unstable discretization) nothing
    /// changes.
    pub fn set_period(&mut self, period: f64) -> Result<(), ConfigError> {
        positive("sample_period", period)?;
        if period == self.period {
            return Ok(());
        }
        let observer = self.observer.rediscretized(&self.config.observer, period)?;
        let mut next = Self::assemble(&self.config, self.plant, period, observer)?;
        let mut words = [0.0; STATE_LEN];
        self.export_state(&mut words);
        next.import_state(&words)
            .map_err(|_| ConfigError::Unstable("controller state after re-discretizing"))?;
        next.observer = observer; // exactly the old estimates (import converts LESO-chain words)
        *self = next;
        Ok(())
    }

    /// The sample interval the controller is discretized for [s].
    pub fn period(&self) -> f64 {
        self.period
    }

    /// The tracking-differentiator bandwidths [w_ref, w_s] in use at [`Self::period`] (lower
    /// than configured when the interval made them unworkable).
    pub fn bandwidths(&self) -> [f64; 2] {
        self.config.bandwidths_for(self.period)
    }

    /// The configuration in force.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// a1, a2, b of eq. (4) in use.
    pub fn plant(&self) -> NominalPlant {
        self.plant
    }

    /// The observer gain computed for this configuration (K of eq. (10) for KESO).
    pub fn observer_gain(&self) -> [f64; 4] {
        self.observer.gain()
    }

    /// The diagnostics of the last sample.
    pub fn diagnostics(&self) -> Diagnostics {
        self.diagnostics
    }

    /// Bumpless reset: estimates seeded from `measurement` (x1_hat = y, the rest zero), the
    /// adaptive gain and the PID integral back to their start, the last command kept so the
    /// rate limit continues from the actual output.
    pub fn reset(&mut self, measurement: f64) {
        self.adaptive.reset();
        self.pid.reset();
        self.needs_reference_seed = true;
        if self.usable(measurement) {
            self.seed(measurement);
            self.needs_seed = false;
        } else {
            self.needs_seed = true;
        }
    }

    #[cold]
    #[inline(never)]
    fn seed(&mut self, measurement: f64) {
        self.observer.seed(measurement);
        if let Some(prefilter) = &mut self.prefilter {
            prefilter.seed(measurement);
        }
        self.last_good_measurement = measurement;
    }

    /// The reference differentiator started at the reference at rest (after a reset or a fault).
    #[cold]
    #[inline(never)]
    fn seed_reference(&mut self, position: f64) {
        self.reference_differentiator.seed(position);
        self.needs_reference_seed = false;
    }

    /// The baselines and variants of [`Self::step`] out of line: the per-sample code of the
    /// product's law (KESO-ASMC with the sliding-rate estimate) stays compact in the
    /// instruction cache, which a closed loop's other FMUs evict between two samples.
    #[inline(never)]
    fn pid_command(&mut self, error: f64) -> f64 {
        self.pid.command(error)
    }

    /// See [`Self::pid_command`].
    #[inline(never)]
    fn pid_integrate(&mut self, unlimited: f64, applied: f64) {
        self.pid.integrate(unlimited, applied);
    }

    /// The adaptation of the gain from the disturbance estimate, [`UncertaintyEstimate::Larger`]
    /// with the sliding rate as well (see [`Self::pid_command`]): the previous sample's d_hat is
    /// the last diagnostics' (exported with the state); after a fault or reset the gain pairs
    /// nothing anyway.
    #[inline(never)]
    fn update_gain_from_disturbance(&mut self, larger: bool, sliding: f64, disturbance: f64) {
        let previous = self.diagnostics.disturbance_estimate;
        if larger {
            self.adaptive
                .update_from_both(sliding, disturbance, previous);
        } else {
            self.adaptive
                .update_from_disturbance(sliding, disturbance, previous);
        }
    }

    fn current_gain(&self) -> f64 {
        match self.config.controller {
            ControllerKind::AdaptiveSmc => self.adaptive.gain(),
            ControllerKind::FixedSmc => self.config.fixed_switching_gain,
            ControllerKind::Pid => 0.0,
        }
    }

    #[inline]
    fn usable(&self, value: f64) -> bool {
        // signal_limit is finite (validated with the configuration), so this one comparison
        // also refuses an infinite or NaN value.
        value.abs() <= self.config.signal_limit
    }

    /// One sample: returns the command u_k [V] to hold until the next sample.
    pub fn step(&mut self, input: &Measurement) -> f64 {
        let reference = input.reference;
        let supplied = self.config.reference_derivatives == ReferenceDerivatives::Supplied;
        let measurement_ok = self.usable(input.y);
        let reference_ok = self.usable(reference.position)
            && (!supplied
                || (self.usable(reference.velocity)
                    && self.usable(reference.acceleration)
                    && self.usable(reference.jerk)));
        let known_ok = input
            .known_state
            .is_none_or(|x| x.iter().all(|&v| self.usable(v)));
        if !(measurement_ok && reference_ok && known_ok) {
            return self.hold(measurement_ok.then_some(input.y));
        }
        if self.needs_seed {
            self.seed(input.y);
            self.needs_seed = false;
        }
        // After a reset, or when the reference may have jumped while it was unusable, the
        // differentiator starts at the reference at rest rather than chasing a step.
        if self.needs_reference_seed || self.diagnostics.fault {
            self.seed_reference(reference.position);
        }

        let filtered = match &mut self.prefilter {
            Some(prefilter) => prefilter.step(input.y),
            None => input.y,
        };
        self.observer.update(self.previous_command, filtered);

        let (velocity, acceleration, jerk) = if supplied {
            (reference.velocity, reference.acceleration, reference.jerk)
        } else {
            let v = self.reference_differentiator.step(reference.position);
            (v[1], v[2], v[3])
        };
        let states = input.known_state.unwrap_or_else(|| self.observer.states());
        let disturbance = self.observer.disturbance();
        let error = [
            states[0] - reference.position,
            states[1] - velocity,
            states[2] - acceleration,
        ];
        let sliding = self.surface.sliding_variable(error);

        let (unlimited, equivalent) = match self.config.controller {
            ControllerKind::Pid => (self.pid_command(reference.position - input.y), 0.0),
            kind => {
                let reference_term = self.surface.reference_term(velocity, acceleration, jerk);
                let model_term = self.surface.model_term(states);
                let equivalent =
                    self.surface
                        .equivalent_command(reference_term, model_term, disturbance);
                let gain = if kind == ControllerKind::AdaptiveSmc {
                    match self.config.adaptation.uncertainty_estimate {
                        UncertaintyEstimate::SlidingRate => self.adaptive.update(
                            sliding,
                            &self.config.switching,
                            self.config.adaptation.literal_desired_gain,
                        ),
                        UncertaintyEstimate::DisturbanceLag => {
                            self.update_gain_from_disturbance(false, sliding, disturbance)
                        }
                        UncertaintyEstimate::Larger => {
                            self.update_gain_from_disturbance(true, sliding, disturbance)
                        }
                    }
                    self.adaptive.gain()
                } else {
                    self.config.fixed_switching_gain
                };
                let action = gain
                    * self
                        .config
                        .switching
                        .for_gain(gain, self.period)
                        .apply(sliding);
                (self.surface.command(equivalent, action), equivalent)
            }
        };

        let command = self.limit(unlimited);
        let [x1, x2, x3] = self.observer.states();
        let internal_ok = all_finite([
            command,
            sliding,
            disturbance,
            x1,
            x2,
            x3,
            self.adaptive.gain(),
            self.adaptive.desired_gain(),
        ]);
        if !internal_ok {
            // Only extreme (valid but absurd) tunings overflow to Inf or NaN; never let one out
            // or keep it in a state: restart the estimates and adaptation from the last good
            // measurement and hold the command.
            return self.recover_from_overflow();
        }
        match self.config.controller {
            ControllerKind::Pid => self.pid_integrate(unlimited, command),
            ControllerKind::AdaptiveSmc => self
                .adaptive
                .record_action(self.surface.delivered_switching(equivalent, command)),
            ControllerKind::FixedSmc => {}
        }
        let saturated = (command - unlimited).abs() > 1e-12 * (1.0 + unlimited.abs());
        self.previous_command = command;
        self.last_good_measurement = input.y;
        self.diagnostics = Diagnostics {
            command,
            position_estimate: x1,
            velocity_estimate: x2,
            acceleration_estimate: x3,
            disturbance_estimate: disturbance,
            sliding_variable: sliding,
            switching_gain: self.current_gain(),
            desired_switching_gain: match self.config.controller {
                ControllerKind::AdaptiveSmc => self.adaptive.desired_gain(),
                _ => self.current_gain(),
            },
            tracking_error: input.y - reference.position,
            saturated,
            fault: false,
        };
        command
    }

    /// Observe only, for comparing observers on the same signals while another law drives the
    /// plant (Section IV.B): advance the estimates to t_k with y_k and `applied`, the command
    /// that was applied over [t_{k-1}, t_k); no law runs, and `applied` is reported as the
    /// command. A non-finite or out-of-range y or `applied` raises the fault flag and leaves the
    /// estimates as they were.
    pub fn observe(&mut self, measurement: f64, applied: f64) {
        if !self.usable(measurement) || !applied.is_finite() {
            self.diagnostics.fault = true;
            return;
        }
        if self.needs_seed {
            self.seed(measurement);
            self.needs_seed = false;
        }
        let filtered = match &mut self.prefilter {
            Some(prefilter) => prefilter.step(measurement),
            None => measurement,
        };
        self.observer.update(applied, filtered);
        self.previous_command = applied;
        self.last_good_measurement = measurement;
        let [x1, x2, x3] = self.observer.states();
        self.diagnostics = Diagnostics {
            command: applied,
            position_estimate: x1,
            velocity_estimate: x2,
            acceleration_estimate: x3,
            disturbance_estimate: self.observer.disturbance(),
            switching_gain: self.current_gain(),
            desired_switching_gain: self.current_gain(),
            ..Diagnostics::default()
        };
    }

    /// An internal value overflowed: re-seed everything dynamic from the last good measurement
    /// (the reference differentiator at the next good sample), hold the command, raise the fault.
    #[cold]
    #[inline(never)]
    fn recover_from_overflow(&mut self) -> f64 {
        self.seed(self.last_good_measurement);
        self.needs_reference_seed = true;
        self.adaptive.reset();
        self.pid.reset();
        let gain = self.current_gain();
        self.diagnostics.sliding_variable = 0.0;
        self.diagnostics.switching_gain = gain;
        self.diagnostics.desired_switching_gain = gain;
        self.hold(None)
    }

    /// Fault path: hold the last command and keep the observer running: on the new measurement
    /// when only the reference was bad, else on its own extrapolation of the position.
    #[cold]
    #[inline(never)]
    fn hold(&mut self, measurement: Option<f64>) -> f64 {
        if !self.needs_seed {
            // Without a usable y the observer is fed its own extrapolation x1_hat + Ts x2_hat,
            // which leaves its correction term about zero: it runs on the model with the held
            // command and keeps moving with the rod. Fed the last good y instead, it was
            // pulled to a frozen position, and a 0.2 s outage ended with a jump of y that the
            // law read as a 0.1 m error (fmu-test-support's hardening_signals).
            let y = measurement.unwrap_or_else(|| {
                let [position, velocity, _] = self.observer.states();
                position + self.period * velocity
            });
            let filtered = match &mut self.prefilter {
                Some(prefilter) => prefilter.step(y),
                None => y,
            };
            self.observer.update(self.previous_command, filtered);
            self.last_good_measurement = y;
        }
        self.adaptive.interrupt();
        self.pid.interrupt();
        let [x1, x2, x3] = self.observer.states();
        self.diagnostics.command = self.previous_command;
        self.diagnostics.position_estimate = x1;
        self.diagnostics.velocity_estimate = x2;
        self.diagnostics.acceleration_estimate = x3;
        self.diagnostics.disturbance_estimate = self.observer.disturbance();
        self.diagnostics.fault = true;
        self.previous_command
    }

    /// Magnitude limit +-u_max and rate limit around the last applied command.
    #[inline]
    fn limit(&self, command: f64) -> f64 {
        let limits = &self.config.limits;
        let step = limits.max_rate * self.period;
        command
            .clamp(self.previous_command - step, self.previous_command + step)
            .clamp(-limits.max_command, limits.max_command)
    }

    /// Write the dynamic state as [`STATE_LEN`] f64 words (flags as 0 or 1).
    pub fn export_state(&self, out: &mut [f64; STATE_LEN]) {
        let mut w = Writer { out, at: 0 };
        w.put(&self.observer.export());
        w.put(&self.prefilter.map_or([0.0; 3], |p| p.state()));
        w.put(self.reference_differentiator.state().as_slice());
        w.put(&[self.reference_differentiator.previous_input()]);
        w.put(&self.adaptive.export());
        w.put(&self.pid.export());
        w.put(&[
            self.previous_command,
            self.last_good_measurement,
            flag(self.needs_seed),
            flag(self.needs_reference_seed),
        ]);
        let d = &self.diagnostics;
        w.put(&d.reals());
        w.put(&[flag(d.saturated), flag(d.fault)]);
    }

    /// Restore the words of [`Self::export_state`]; refuses a wrong length, non-finite words
    /// or flags other than 0 and 1, and then changes nothing.
    pub fn import_state(&mut self, words: &[f64]) -> Result<(), StateError> {
        if words.len() != STATE_LEN {
            return Err(StateError::Length {
                got: words.len(),
                expected: STATE_LEN,
            });
        }
        if let Some((index, &value)) = words.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StateError::Invalid { index, value });
        }
        const FLAGS: [usize; 6] = [
            OBSERVER_STATE_LEN + 3 + 5 + ADAPTIVE_STATE_LEN - 1,
            OBSERVER_STATE_LEN + 3 + 5 + ADAPTIVE_STATE_LEN + 3,
            OBSERVER_STATE_LEN + 3 + 5 + ADAPTIVE_STATE_LEN + PID_STATE_LEN + 2,
            OBSERVER_STATE_LEN + 3 + 5 + ADAPTIVE_STATE_LEN + PID_STATE_LEN + 3,
            STATE_LEN - 2,
            STATE_LEN - 1,
        ];
        for index in FLAGS {
            let value = words[index];
            if value != 0.0 && value != 1.0 {
                return Err(StateError::Invalid { index, value });
            }
        }
        let mut r = Reader { words, at: 0 };
        self.observer.import(r.take());
        let prefilter: [f64; 3] = r.take();
        if let Some(p) = &mut self.prefilter {
            p.set_state(prefilter);
        }
        let reference: [f64; 5] = r.take();
        self.reference_differentiator.set_state(
            SVector::<f64, 4>::new(reference[0], reference[1], reference[2], reference[3]),
            reference[4],
        );
        self.adaptive.import(r.take());
        self.pid.import(r.take());
        let [previous_command, last_good, needs_seed, needs_reference_seed]: [f64; 4] = r.take();
        self.previous_command = previous_command;
        self.last_good_measurement = last_good;
        self.needs_seed = needs_seed != 0.0;
        self.needs_reference_seed = needs_reference_seed != 0.0;
        let d: [f64; DIAGNOSTIC_LEN] = r.take();
        self.diagnostics = Diagnostics {
            command: d[0],
            position_estimate: d[1],
            velocity_estimate: d[2],
            acceleration_estimate: d[3],
            disturbance_estimate: d[4],
            sliding_variable: d[5],
            switching_gain: d[6],
            desired_switching_gain: d[7],
            tracking_error: d[8],
            saturated: d[9] != 0.0,
            fault: d[10] != 0.0,
        };
        Ok(())
    }
}

/// Every value finite, tested without a branch per value and in one comparison each (|x| <=
/// f64::MAX fails for an infinite or NaN x; `is_finite` is a longer test of the bits): the
/// check of every sample, so short.
#[inline]
fn all_finite<const N: usize>(values: [f64; N]) -> bool {
    values
        .iter()
        .fold(true, |all, v| all & (v.abs() <= f64::MAX))
}

fn flag(value: bool) -> f64 {
    f64::from(u8::from(value))
}

struct Writer<'a> {
    out: &'a mut [f64],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, words: &[f64]) {
        self.out[self.at..self.at + words.len()].copy_from_slice(words);
        self.at += words.len();
    }
}

struct Reader<'a> {
    words: &'a [f64],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [f64; N] {
        let mut out = [0.0; N];
        out.copy_from_slice(&self.words[self.at..self.at + N]);
        self.at += N;
        out
    }
}

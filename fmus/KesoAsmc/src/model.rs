//! KesoAsmc.fmu's model: the control core's [`Controller`] behind the generic FMI layer.
//!
//! The FMU's contract (time and samples, parameters, known-state and observe-only runs, FMU
//! state) is written once, in the docs book: `docs/src/fmus/KesoAsmc.md` (also the FMU's
//! `documentation/index.html`). This module holds the mapping and the state: [`config_from`]
//! maps the variables (read into the generated, typed [`Parameters`]) onto a
//! [`ControllerConfig`], and [`KesoAsmcModel`] keeps the controller with the sampling record.
//! A tunable set while running re-tunes the controller once, at the set (`Model::retune`).
//! Which sample a doStep runs, and for which interval, is [`crate::sampling`]'s (the rule is
//! the book's page `docs/src/guide/communication-step.md`); what the FMU says about a sample
//! (faults, the advisor's findings) is `advice.rs`'s.
#![forbid(unsafe_code)]

use fmi_export::clock::SampleClock;
use fmi_export::model::{Model, ModelInfo, Values, Variable};
use fmi_export::state::{StateReader, StateWriter};
use fmi_export::status::{Failure, Outcome, OK};
use keso_control::advisor::Advisor;
use keso_control::bandwidth::kalman_ratio_for_bandwidth;
use keso_control::{
    ActuatorLimits, AdaptationConfig, Controller, ControllerConfig, ControllerKind, Diagnostics,
    ObserverConfig, ObserverKind, PhysicalParameters, PidConfig, PlantModel, PlantScaling,
    ReferenceDerivatives, SwitchingFunction, UncertaintyEstimate, STATE_LEN,
};

use crate::sampling::{self, Said, Timing};

include!(concat!(env!("OUT_DIR"), "/KesoAsmc.rs"));

/// A configuration error as an FMI failure naming the FMU variables involved (each
/// variable's `field` in KesoAsmc.toml).
pub(crate) fn config_failure(e: &keso_control::ConfigError) -> Failure {
    use fmi_export::model::Requirement as R;
    use keso_control::ConfigError as E;
    let (name, value, requirement) = match *e {
        E::NotFinite { name, value } => (name, value, R::Finite),
        E::NotPositive { name, value } => (name, value, R::Positive),
        E::Negative { name, value } => (name, value, R::NonNegative),
        E::OutOfOrder {
            name,
            value,
            other,
            other_value,
        } => (name, value, R::AtLeast { other, other_value }),
        E::OutOfRange {
            name,
            value,
            reason,
        } => (name, value, R::Reason(reason)),
        _ => return MODEL_INFO.parameter_failure(e, e.parameters()),
    };
    MODEL_INFO.requirement_failure(name, value, requirement, e)
}

/// The controller configuration the parameters in `values` describe. With `observerBandwidth`
/// in use (> 0) the KESO's Q is R omega_o^8 / b^2 on the nominal plant, R kept
/// (keso_control::bandwidth; Theorem 1: only Q/R matters). With `lambda` = 0 the sliding
/// surface follows the nominal model: lambda = surfacePerMode sqrt(-a1)
/// (`ControllerConfig::scaled_to_plant`). The `preset` is applied first ([`crate::preset`]).
pub fn config_from(values: &Values) -> Result<ControllerConfig, Failure> {
    let p = Parameters::from_values(&crate::preset::resolved(values))?;
    let mut config = config_of(&p);
    if p.lambda == 0.0 {
        let rules = PlantScaling {
            surface_per_mode: p.surface_per_mode,
            differentiator_per_surface: None,
        };
        config = config
            .scaled_to_plant(&rules)
            .map_err(|e| config_failure(&e))?;
    }
    if p.observer_bandwidth > 0.0 {
        let ratio = config
            .plant
            .nominal()
            .and_then(|plant| kalman_ratio_for_bandwidth(p.observer_bandwidth, &plant))
            .map_err(|e| config_failure(&e))?;
        config.observer.process_noise_variance = ratio * config.observer.measurement_noise_variance;
    }
    Ok(config)
}

/// Whichever of `observerBandwidth` and Q, R was set last wins: a set of Q or R hands the
/// observer back to them (observerBandwidth reads 0 again).
pub(crate) fn after_set_float64(values: &mut Values, var: &'static Variable) {
    if var.slot == Q.0 || var.slot == R.0 {
        values[OBSERVER_BANDWIDTH] = 0.0;
    }
}

/// The controller configuration of the typed parameters `p` (every enumeration item by name:
/// an item added to KesoAsmc.toml does not compile until it is mapped here).
pub fn config_of(p: &Parameters) -> ControllerConfig {
    let observer_kind = match p.observer_kind {
        enums::ObserverKind::Keso => ObserverKind::Keso,
        enums::ObserverKind::KesoDiscrete => ObserverKind::KesoDiscrete,
        enums::ObserverKind::LesoModel => ObserverKind::LesoModelBased,
        enums::ObserverKind::LesoChain => ObserverKind::LesoIntegratorChain,
    };
    let controller = match p.controller_kind {
        enums::ControllerKind::Asmc => ControllerKind::AdaptiveSmc,
        enums::ControllerKind::Smc => ControllerKind::FixedSmc,
        enums::ControllerKind::Pid => ControllerKind::Pid,
    };
    let reference_derivatives = match p.reference_source {
        enums::ReferenceSource::TrackingDifferentiator => {
            ReferenceDerivatives::TrackingDifferentiator
        }
        enums::ReferenceSource::Supplied => ReferenceDerivatives::Supplied,
    };
    let uncertainty_estimate = match p.uncertainty_estimate {
        enums::UncertaintyEstimate::SlidingRate => UncertaintyEstimate::SlidingRate,
        enums::UncertaintyEstimate::DisturbanceLag => UncertaintyEstimate::DisturbanceLag,
        enums::UncertaintyEstimate::Larger => UncertaintyEstimate::Larger,
    };
    // boundaryLayerPeriods > 0 (the scaled layer) takes precedence over boundaryLayer.
    let switching = if p.boundary_layer_periods > 0.0 {
        SwitchingFunction::ScaledBoundaryLayer {
            periods: p.boundary_layer_periods,
        }
    } else if p.boundary_layer > 0.0 {
        SwitchingFunction::BoundaryLayer {
            width: p.boundary_layer,
        }
    } else {
        SwitchingFunction::Sign
    };
    let mut config = ControllerConfig {
        plant: PlantModel::Physical(PhysicalParameters {
            piston_area: p.a_p,
            pump_displacement: p.d_p,
            moving_mass: p.m_p,
            bulk_modulus: p.beta_e,
            leakage_coefficient: p.c_t,
            chamber_volume: p.v_c,
            control_gain: p.k_a,
        }),
        sample_period: p.ts,
        observer: ObserverConfig {
            kind: observer_kind,
            process_noise_variance: p.q,
            measurement_noise_variance: p.r,
            bandwidth: p.w0,
            prefilter_cutoff_hz: (p.f_c > 0.0).then_some(p.f_c),
        },
        controller,
        surface_lambda: p.lambda,
        switching,
        fixed_switching_gain: p.k_s_fixed,
        adaptation: AdaptationConfig {
            base_gain: p.k_b,
            rate_constant: p.lambda_ks,
            rate_proportional: p.lambda_ac,
            min_gain: p.k_min,
            max_gain: p.k_max,
            differentiator_bandwidth: p.w_s,
            literal_desired_gain: p.literal_eq19,
            uncertainty_estimate,
        },
        pid: PidConfig {
            proportional: p.k_p,
            integral: p.k_i,
            derivative: p.k_d,
            derivative_filter_time: p.t_f,
            anti_windup_time: p.t_t,
        },
        limits: ActuatorLimits {
            max_command: p.u_max,
            max_rate: if p.du_max > 0.0 {
                p.du_max
            } else {
                f64::INFINITY
            },
        },
        reference_derivatives,
        reference_differentiator_bandwidth: p.w_ref,
        signal_limit: p.signal_limit,
    };
    if config.sample_period == 0.0 {
        config.sample_period = provisional_period(&config);
    }
    config
}

/// With Ts = 0 (follow the communication step) the controller is built before the first
/// step's h is known: for a period of 1 ms, or shorter where a tracking differentiator or the
/// low-pass needs it (so that the configuration's own checks pass); the first doStep
/// re-discretizes it for h.
fn provisional_period(c: &ControllerConfig) -> f64 {
    let mut period: f64 = 1e-3;
    if c.uses_reference_differentiator() {
        period = period.min(1.0 / c.reference_differentiator_bandwidth);
    }
    if c.uses_adaptation_differentiator() {
        period = period.min(1.0 / c.adaptation.differentiator_bandwidth);
    }
    if let Some(f_c) = c.observer.prefilter_cutoff_hz {
        period = period.min(0.25 / f_c);
    }
    period
}

fn build(values: &Values) -> Result<Controller, Failure> {
    let config = config_from(values)?;
    Controller::new(&config).map_err(|e| config_failure(&e))
}

pub(crate) fn write_calculated(values: &mut Values, c: &Controller) {
    let p = c.plant();
    values[A1] = p.a1;
    values[A2] = p.a2;
    values[B] = p.b;
    let [l1, l2, l3, l4] = c.observer_gain();
    values[L1] = l1;
    values[L2] = l2;
    values[L3] = l3;
    values[L4] = l4;
    values[LAMBDA_IN_USE] = c.config().surface_lambda;
}

// The real outputs u .. e are consecutive slots of the value store (KesoAsmc.toml declares
// them in the order of `Diagnostics::reals`), so write_outputs stores them with one bounds
// check.
const _: () = assert!(
    X1_HAT.0 == U.0 + 1
        && X2_HAT.0 == U.0 + 2
        && X3_HAT.0 == U.0 + 3
        && D_HAT.0 == U.0 + 4
        && S_HAT.0 == U.0 + 5
        && K_S.0 == U.0 + 6
        && K_S0.0 == U.0 + 7
        && E.0 == U.0 + 8
);

/// The outputs of the sample the diagnostics `d` describe.
#[inline]
pub(crate) fn write_outputs(values: &mut Values, d: &Diagnostics) {
    values.float64[U.0..=E.0].copy_from_slice(&d.reals());
    values[SATURATED] = d.saturated;
    values[FAULT] = d.fault;
}

/// The KesoAsmc model: the controller (once initialized), its sample clock, and when it
/// sampled and what it reported.
#[derive(Debug, Clone)]
pub struct KesoAsmcModel {
    controller: Option<Box<Controller>>,
    clock: SampleClock,
    timing: Timing,
    /// Not serialized with the FMU state (a deserialized state starts with no episodes).
    advisor: Advisor,
}

impl Model for KesoAsmcModel {
    fn info() -> &'static ModelInfo {
        &MODEL_INFO
    }

    fn after_set_float64(values: &mut Values, var: &'static Variable) {
        after_set_float64(values, var);
    }

    fn new(values: &Values) -> Self {
        Self {
            controller: None,
            clock: SampleClock::new(0.0, values[TS].max(f64::MIN_POSITIVE)),
            timing: Timing::new(values[TS], [values[W_REF], values[W_S]]),
            advisor: Advisor::new(),
        }
    }

    fn update(&mut self, values: &mut Values) -> Outcome {
        // What initialization would give (the same code as at its end).
        let mut c = build(values)?;
        c.reset(values[Y]);
        write_calculated(values, &c);
        write_outputs(values, &c.diagnostics());
        OK
    }

    /// The running controller re-tuned (its dynamic state kept), built once at the set.
    type Retuned = Box<Controller>;

    fn retune(&self, values: &Values) -> Result<Box<Controller>, Failure> {
        let config = config_from(values)?;
        let mut c = self
            .controller
            .clone()
            .ok_or_else(|| Failure::error("the controller is not initialized"))?;
        c.reconfigure(&config).map_err(|e| config_failure(&e))?;
        Ok(c)
    }

    fn apply_retuned(&mut self, controller: Box<Controller>, values: &mut Values) {
        write_calculated(values, &controller);
        self.controller = Some(controller);
    }

    fn exit_initialization_mode(&mut self, values: &mut Values, start_time: f64) -> Outcome {
        let mut c = build(values)?;
        c.reset(values[Y]);
        write_calculated(values, &c);
        write_outputs(values, &c.diagnostics());
        self.clock = SampleClock::new(start_time, c.period());
        self.timing = Timing::new(values[TS], c.bandwidths());
        self.advisor = Advisor::new();
        self.controller = Some(Box::new(c));
        OK
    }

    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Outcome {
        let Some(c) = self.controller.as_deref_mut() else {
            return Err(Failure::error("the controller is not initialized"));
        };
        let mut said = Said::default();
        sampling::step(
            c,
            &mut self.clock,
            &mut self.timing,
            &mut self.advisor,
            values,
            t,
            h,
            &mut said,
        )?;
        if said.is_quiet() {
            OK
        } else {
            Ok(said.into_success())
        }
    }

    /// 2: the sampling record of issue 11 (last sample, last h, warnings given, bandwidths in
    /// use, the controller's interval) follows the clock.
    const STATE_VERSION: u32 = 2;

    fn save_state(&self, w: &mut StateWriter) {
        w.f64(self.clock.t0());
        w.u64(self.clock.next_index());
        let timing = &self.timing;
        w.f64(timing.last_sample);
        w.f64(timing.last_step);
        w.u64(u64::from(timing.step_warnings));
        w.f64s(&timing.bandwidths);
        match &self.controller {
            None => w.bool(false),
            Some(c) => {
                w.bool(true);
                w.f64(c.period());
                let mut words = [0.0; STATE_LEN];
                c.export_state(&mut words);
                w.f64s(&words);
            }
        }
    }

    fn load_state(values: &Values, r: &mut StateReader) -> Result<Self, Failure> {
        let t0 = r.f64()?;
        let next = r.u64()?;
        if !t0.is_finite() {
            return Err(Failure::error(
                "serialized FMU state: sample clock start is not finite",
            ));
        }
        let last_sample = r.f64()?;
        let last_step = r.f64()?;
        let step_warnings = u32::try_from(r.u64()?)
            .map_err(|_| Failure::error("serialized FMU state: warning count out of range"))?;
        let bandwidths: [f64; 2] = r.f64s()?;
        let controller = if r.bool()? {
            let period = r.f64()?;
            let words: [f64; STATE_LEN] = r.f64s()?;
            let mut c = build(values)?;
            c.set_period(period)
                .map_err(|e| Failure::error(format!("serialized FMU state: {e}")))?;
            c.import_state(&words)
                .map_err(|e| Failure::error(format!("serialized FMU state: {e}")))?;
            Some(Box::new(c))
        } else {
            None
        };
        // With Ts = 0 the clock is not used (every step is a whole step); it still needs a
        // positive period.
        let clock_period = if values[TS] > 0.0 {
            values[TS]
        } else {
            controller.as_ref().map_or(1e-3, |c| c.period())
        };
        Ok(Self {
            controller,
            clock: SampleClock::from_parts(t0, clock_period, next),
            timing: Timing {
                nominal: values[TS],
                last_sample,
                last_step,
                step_warnings,
                bandwidths,
            },
            advisor: Advisor::new(),
        })
    }
}

#[cfg(test)]
mod tests;

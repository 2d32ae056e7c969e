//! KesoAsmc.fmu's model: the control core's [`Controller`] behind the generic FMI layer.
//!
//! The FMU's contract (time and samples, parameters, known-state and observe-only runs, FMU
//! state) is written once, in the docs book: `docs/src/fmus/KesoAsmc.md` (also the FMU's
//! `documentation/index.html`). This module implements it: [`config_from`] maps the
//! variables onto a [`ControllerConfig`], a [`SampleClock`] decides which samples a step runs,
//! and a tunable set while running re-tunes the controller once, at the set
//! (`Model::retune`). When the communication step h differs from Ts, [`Timing`] decides what
//! a step samples and the controller is re-discretized for the interval it closes
//! ([`Controller::set_period`]); the rule is the book's page `docs/src/guide/communication-step.md`.
#![forbid(unsafe_code)]

use fmi_export::clock::{SampleClock, SAMPLE_TOLERANCE};
use fmi_export::model::{Model, ModelInfo, Values};
use fmi_export::state::{StateReader, StateWriter};
use fmi_export::status::{Failure, Outcome, Success, OK};
use keso_control::{
    ActuatorLimits, AdaptationConfig, Controller, ControllerConfig, ControllerKind, Diagnostics,
    Measurement, ObserverConfig, ObserverKind, PhysicalParameters, PidConfig, PlantModel,
    Reference, ReferenceDerivatives, SwitchingFunction, STATE_LEN,
};

include!(concat!(env!("OUT_DIR"), "/KesoAsmc.rs"));

/// A configuration error as an FMI failure naming the FMU variables involved (each
/// variable's `field` in KesoAsmc.toml).
fn config_failure(e: &keso_control::ConfigError) -> Failure {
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

fn enum_error(name: &str, value: i64) -> Failure {
    Failure::error(format!("`{name}` = {value} is not a known item"))
}

/// Most controller samples one doStep runs (about 0.4 s of computing): a longer step is
/// discarded unchanged, so that no step size can make a call hang.
pub const MAX_SAMPLES_PER_STEP: f64 = 1e7;

/// Longest communication step [s] the controller follows with Ts = 0 (a discretization over
/// longer intervals is refused as a discarded step).
pub const MAX_FOLLOWED_STEP: f64 = 1e4;

/// The warning of a fault episode's first sample: which inputs are bad and what happens.
fn fault_message(values: &Values) -> String {
    let limit = values[SIGNALLIMIT];
    let mut bad: Vec<String> = Vec::new();
    let mut inputs = vec![("y", values[Y]), ("x_ref", values[X_REF])];
    if values[OBSERVEONLY] {
        inputs.push(("u_applied", values[U_APPLIED]));
    }
    if values[REFERENCESOURCE] == 2 {
        inputs.extend([
            ("dx_ref", values[DX_REF]),
            ("ddx_ref", values[DDX_REF]),
            ("dddx_ref", values[DDDX_REF]),
        ]);
    }
    if values[USEKNOWNSTATE] {
        inputs.extend([
            ("x1_true", values[X1_TRUE]),
            ("x2_true", values[X2_TRUE]),
            ("x3_true", values[X3_TRUE]),
        ]);
    }
    for (name, x) in inputs {
        if !(x.is_finite() && x.abs() <= limit) {
            bad.push(format!("`{name}` = {x}"));
        }
    }
    format!(
        "faulty input signal ({}; non-finite or beyond signalLimit = {limit}): u held at {}, \
         `fault` raised; not reported again until the signals are good",
        if bad.is_empty() {
            "an input".to_string()
        } else {
            bad.join(", ")
        },
        values[U]
    )
}

/// The controller configuration the parameters in `values` describe.
pub fn config_from(values: &Values) -> Result<ControllerConfig, Failure> {
    let v = values;
    let observer_kind = match v[OBSERVERKIND] {
        1 => ObserverKind::Keso,
        2 => ObserverKind::KesoDiscrete,
        3 => ObserverKind::LesoModelBased,
        4 => ObserverKind::LesoIntegratorChain,
        x => return Err(enum_error("observerKind", x)),
    };
    let controller = match v[CONTROLLERKIND] {
        1 => ControllerKind::AdaptiveSmc,
        2 => ControllerKind::FixedSmc,
        3 => ControllerKind::Pid,
        x => return Err(enum_error("controllerKind", x)),
    };
    let reference_derivatives = match v[REFERENCESOURCE] {
        1 => ReferenceDerivatives::TrackingDifferentiator,
        2 => ReferenceDerivatives::Supplied,
        x => return Err(enum_error("referenceSource", x)),
    };
    let mut config = ControllerConfig {
        plant: PlantModel::Physical(PhysicalParameters {
            piston_area: v[A_P],
            pump_displacement: v[D_P],
            moving_mass: v[M_P],
            bulk_modulus: v[BETA_E],
            leakage_coefficient: v[C_T],
            chamber_volume: v[V_C],
            motor_gain: v[K_A],
        }),
        sample_period: v[TS],
        observer: ObserverConfig {
            kind: observer_kind,
            process_noise_variance: v[Q],
            measurement_noise_variance: v[R],
            bandwidth: v[W0],
            prefilter_cutoff_hz: (v[F_C] > 0.0).then_some(v[F_C]),
        },
        controller,
        surface_lambda: v[LAMBDA],
        switching: if v[BOUNDARYLAYER] > 0.0 {
            SwitchingFunction::BoundaryLayer {
                width: v[BOUNDARYLAYER],
            }
        } else {
            SwitchingFunction::Sign
        },
        fixed_switching_gain: v[K_S_FIXED],
        adaptation: AdaptationConfig {
            base_gain: v[K_B],
            rate_constant: v[LAMBDA_KS],
            rate_proportional: v[LAMBDA_AC],
            min_gain: v[K_MIN],
            max_gain: v[K_MAX],
            differentiator_bandwidth: v[W_S],
            literal_desired_gain: v[LITERALEQ19],
        },
        pid: PidConfig {
            proportional: v[K_P],
            integral: v[K_I],
            derivative: v[K_D],
            derivative_filter_time: v[T_F],
            anti_windup_time: v[T_T],
        },
        limits: ActuatorLimits {
            max_command: v[U_MAX],
            max_rate: if v[DU_MAX] > 0.0 {
                v[DU_MAX]
            } else {
                f64::INFINITY
            },
        },
        reference_derivatives,
        reference_differentiator_bandwidth: v[W_REF],
        signal_limit: v[SIGNALLIMIT],
    };
    if config.sample_period == 0.0 {
        config.sample_period = provisional_period(&config);
    }
    Ok(config)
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

fn write_calculated(values: &mut Values, c: &Controller) {
    let p = c.plant();
    values[A1] = p.a1;
    values[A2] = p.a2;
    values[B] = p.b;
    let [l1, l2, l3, l4] = c.observer_gain();
    values[L1] = l1;
    values[L2] = l2;
    values[L3] = l3;
    values[L4] = l4;
}

#[inline]
fn write_outputs(values: &mut Values, d: &Diagnostics) {
    values[U] = d.command;
    values[X1_HAT] = d.position_estimate;
    values[X2_HAT] = d.velocity_estimate;
    values[X3_HAT] = d.acceleration_estimate;
    values[D_HAT] = d.disturbance_estimate;
    values[S_HAT] = d.sliding_variable;
    values[K_S] = d.switching_gain;
    values[K_S0] = d.desired_switching_gain;
    values[E] = d.tracking_error;
    values[SATURATED] = d.saturated;
    values[FAULT] = d.fault;
}

/// How many changes of the communication step are reported (each with a warning) before
/// the FMU stops reporting them: a master that varies h at every step (jitter) gets this many
/// warnings, not one per step.
pub const STEP_CHANGES_REPORTED: u32 = 3;

/// When the controller samples, given the communication steps (see the module documentation,
/// "Communication step and sample time").
#[derive(Debug, Clone, Copy, PartialEq)]
struct Timing {
    /// Ts as set; 0 = follow the communication step.
    nominal: f64,
    /// Time of the last sample run; NaN before the first.
    last_sample: f64,
    /// h of the previous doStep; NaN before the first.
    last_step: f64,
    /// Warnings about h given so far.
    step_warnings: u32,
    /// The bandwidths [w_ref, w_s] in use when last reported (the configured ones at first).
    bandwidths: [f64; 2],
}

impl Timing {
    fn new(nominal: f64, bandwidths: [f64; 2]) -> Self {
        Self {
            nominal,
            last_sample: f64::NAN,
            last_step: f64::NAN,
            step_warnings: 0,
            bandwidths,
        }
    }

    fn follows_the_step(&self) -> bool {
        self.nominal == 0.0
    }

    /// A step of at least Ts (or any step with Ts = 0): one sample at its start.
    fn whole_step(&self, h: f64) -> bool {
        self.follows_the_step() || h >= self.nominal * (1.0 - SAMPLE_TOLERANCE)
    }

    /// The interval a sample at `t` closes: since the last sample, or `first` for the first
    /// one; snapped to Ts, then to the controller's current period, when within the
    /// tolerance (accumulated rounding of the communication points must not re-discretize).
    fn interval(&self, t: f64, first: f64, current: f64) -> f64 {
        let dt = if self.last_sample.is_finite() {
            t - self.last_sample
        } else {
            first
        };
        let near = |a: f64, b: f64| (a - b).abs() <= SAMPLE_TOLERANCE * b;
        if !self.follows_the_step() && near(dt, self.nominal) {
            self.nominal
        } else if near(dt, current) {
            current
        } else {
            dt
        }
    }

    /// The warning for a step of size `h`, if h changed and is worth one (see
    /// [`step_message`]); counts it.
    fn report_step(&mut self, h: f64) -> Option<String> {
        let same = (h - self.last_step).abs() <= SAMPLE_TOLERANCE * self.last_step;
        self.last_step = h;
        if same || self.follows_the_step() || self.step_warnings >= STEP_CHANGES_REPORTED {
            return None;
        }
        let at_ts = (h - self.nominal).abs() <= SAMPLE_TOLERANCE * self.nominal;
        if at_ts && self.step_warnings == 0 {
            return None; // h = Ts from the first step: as designed, nothing to say
        }
        let mut m = step_message(h, self.nominal);
        m.push_str(self.count());
        Some(m)
    }

    /// Count a warning about the timing; the last one allowed says so.
    fn count(&mut self) -> &'static str {
        self.step_warnings += 1;
        if self.step_warnings == STEP_CHANGES_REPORTED {
            " (the sample interval has changed 3 times: further changes are not reported)"
        } else {
            ""
        }
    }
}

/// What the controller does with a communication step `h` that differs from `ts`, and how
/// to make them match.
fn step_message(h: f64, ts: f64) -> String {
    let matching = format!(
        "To sample at Ts, give the FMU a communication step of Ts = {ts} s (Simulink FMU Import \
         block: sample time; Amesim FMI import: communication interval; OMSimulator: step size; \
         fmpy: output_interval / step_size); to run at this step instead, set Ts = {h} s, or \
         Ts = 0 to follow the communication step; either silences this message"
    );
    let ratio = h / ts;
    if (h - ts).abs() <= SAMPLE_TOLERANCE * ts {
        format!(
            "communicationStepSize h = {h} s equals Ts = {ts} s again: one sample per step, \
             discretized for Ts"
        )
    } else if h > ts {
        let multiple = (ratio - ratio.round()).abs() <= SAMPLE_TOLERANCE * ratio;
        format!(
            "communicationStepSize h = {h} s differs from Ts = {ts} s (h = {ratio} Ts{}): the \
             inputs change only at communication points and the master holds u over the step, so \
             the controller samples once per step, at h instead of Ts: it computes u from the \
             inputs at the step's start, holds it over the step, and advances the observer, the \
             filters and the adaptive gain over the actual interval since its last sample, \
             discretized exactly for that interval. {matching}.",
            if multiple {
                ""
            } else {
                ", not a whole multiple"
            }
        )
    } else {
        let divisor = ((1.0 / ratio) - (1.0 / ratio).round()).abs() <= SAMPLE_TOLERANCE / ratio;
        format!(
            "communicationStepSize h = {h} s is shorter than Ts = {ts} s{}: the controller keeps \
             sampling every Ts on its own grid; a step that contains a sample instant runs it with \
             the inputs set at the step's start (up to h earlier), and the outputs change only \
             after such steps. {matching}.",
            if divisor {
                ""
            } else {
                " and does not divide it"
            }
        )
    }
}

/// The warning when a tracking differentiator's bandwidth had to be lowered for the
/// interval `dt` (or is back to its configured value).
fn bandwidth_message(name: &str, configured: f64, used: f64, dt: f64) -> String {
    if used < configured {
        format!(
            "`{name}` = {configured} rad/s times the sample interval {dt} s is {} > {}: the tracking \
             differentiator would ring after every corner of its input; lowered to {used} rad/s \
             while the interval is {dt} s (set `{name}` <= {used}, or use a shorter step)",
            configured * dt,
            keso_control::MAX_BANDWIDTH_PERIOD_PRODUCT
        )
    } else {
        format!("`{name}` is back to its configured {configured} rad/s (sample interval {dt} s)")
    }
}

/// Time constant [s] of the advisor's fractions ("the fraction of the last second"): an
/// exponentially weighted average of each condition over the samples, weight dt / 1 s, so
/// that it needs no buffer (the per-sample path allocates nothing) and follows any sample
/// interval.
pub const ADVISOR_WINDOW: f64 = 1.0;

/// A fraction's episode ends when it falls below this share of `advisorFraction` (hysteresis:
/// a fraction hovering at the threshold is one episode, not one warning per crossing).
pub const ADVISOR_HYSTERESIS: f64 = 0.5;

/// k_s counts as at k_max within this relative distance (the adaptation clamps it to k_max
/// exactly; the margin only absorbs rounding).
pub const ADVISOR_GAIN_TOLERANCE: f64 = 1e-9;

/// d_hat counts as at +-u_max from this share of u_max on (the KESO's extended state is not
/// clamped: a d_hat this close to the whole command range leaves the law nothing to act with).
pub const ADVISOR_DISTURBANCE_SHARE: f64 = 0.99;

/// One of the advisor's conditions: its weighted fraction (or the time it has held since)
/// and whether its episode has been reported.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Episode {
    /// The weighted fraction of the last second the condition held (fractions), or the time
    /// it began (NaN when it does not hold; k_s at k_max).
    measure: f64,
    reported: bool,
}

impl Episode {
    const fn new(measure: f64) -> Self {
        Self {
            measure,
            reported: false,
        }
    }

    /// Weights `holds` into the fraction over the interval `dt`; true when an episode starts
    /// (the fraction crosses `limit` while none is reported).
    #[inline]
    fn fraction(&mut self, holds: bool, dt: f64, limit: f64) -> bool {
        let w = (dt / ADVISOR_WINDOW).clamp(0.0, 1.0);
        self.measure += w * (f64::from(u8::from(holds)) - self.measure);
        if self.reported {
            self.reported = self.measure >= ADVISOR_HYSTERESIS * limit;
            false
        } else {
            self.reported = holds && self.measure > limit;
            self.reported
        }
    }

    /// True when `holds` has held since `since` for longer than `limit` at `t` (an episode
    /// starts); the episode ends when it stops holding.
    #[inline]
    fn duration(&mut self, holds: bool, t: f64, limit: f64) -> bool {
        if !holds {
            *self = Self::new(f64::NAN);
            return false;
        }
        if self.measure.is_nan() {
            self.measure = t;
        }
        let start = !self.reported && t - self.measure >= limit;
        self.reported |= start;
        start
    }

    /// An episode that begins at once and ends when the condition stops holding.
    #[inline]
    fn instant(&mut self, holds: bool) -> bool {
        let start = holds && !self.reported;
        self.reported = holds;
        start
    }
}

/// The diagnostics advisor: watches the controller's outputs and inputs after every sample
/// and warns, once per episode, about what usually means a wrong model, unit or sign (see the
/// book's page `docs/src/guide/diagnostics.md`, "The diagnostics advisor"). It only
/// observes: nothing it does reaches the outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Advisor {
    gain: Episode,
    saturation: Episode,
    disturbance: Episode,
    stroke: Episode,
    observer: Episode,
}

impl Advisor {
    const fn new() -> Self {
        Self {
            gain: Episode::new(f64::NAN),
            saturation: Episode::new(0.0),
            disturbance: Episode::new(0.0),
            stroke: Episode::new(0.0),
            observer: Episode::new(0.0),
        }
    }

    /// After the sample at `t` closing the interval `dt` (outputs written to `values`): the
    /// warnings of the episodes that start at it, through `say` (formatted only then).
    fn observe(
        &mut self,
        values: &Values,
        c: &Controller,
        t: f64,
        dt: f64,
        mut say: impl FnMut(String),
    ) {
        if !values[ADVISORENABLED] {
            return;
        }
        let config = c.config();
        let fraction = values[ADVISORFRACTION];
        let u_max = config.limits.max_command;
        let adaptive = config.controller == ControllerKind::AdaptiveSmc;
        let k_max = config.adaptation.max_gain;
        let at_max = adaptive && values[K_S] >= k_max * (1.0 - ADVISOR_GAIN_TOLERANCE);
        if self.gain.duration(at_max, t, values[ADVISORGAINTIME]) {
            say(format!(
                "advisor: `k_s` has been at `k_max` = {k_max} m/s3 for {} s (since t = {} s; \
                 `advisorGainTime` = {} s): the adaptive switching gain asks for more than it \
                 may have, so the disturbance it has to reject is larger than the model expects \
                 (plant model `A_p`, `D_p`, `m_p`, `beta_e`, `V_c`, `K_a` or the units or sign of \
                 `y` and `u` wrong?), or `k_max` is too low; not reported again until `k_s` \
                 leaves `k_max`",
                t - self.gain.measure,
                self.gain.measure,
                values[ADVISORGAINTIME]
            ));
        }
        if !values[OBSERVEONLY] && self.saturation.fraction(values[SATURATED], dt, fraction) {
            say(format!(
                "advisor: `u` has been saturated (`saturated`; at `u_max` = {u_max} V or its \
                 rate limit `du_max`) for {:.0} % of the last second (`advisorFraction` = {}): \
                 a plant model, unit or sign mismatch (is `u` connected with the plant's sign, \
                 `y` in metres?) or a reference faster than the actuator; not reported again \
                 until it has been below {:.0} % for a while",
                100.0 * self.saturation.measure,
                fraction,
                100.0 * ADVISOR_HYSTERESIS * fraction
            ));
        }
        let d = values[D_HAT];
        let d_at_max = d.abs() >= ADVISOR_DISTURBANCE_SHARE * u_max;
        if self.disturbance.fraction(d_at_max, dt, fraction) {
            say(format!(
                "advisor: `d_hat` = {d} V has been at +-`u_max` = {u_max} V for {:.0} % of the \
                 last second (`advisorFraction` = {}): the observer attributes the whole command \
                 range to a disturbance, which means a plant model mismatch (`A_p`, `D_p`, \
                 `m_p`, `beta_e`, `V_c`, `K_a`), a unit mismatch of `y`, or `u` acting on the \
                 plant with the opposite sign; not reported again until it has been below {:.0} \
                 % for a while",
                100.0 * self.disturbance.measure,
                fraction,
                100.0 * ADVISOR_HYSTERESIS * fraction
            ));
        }
        let stroke = values[ADVISORSTROKE];
        let (y, x_ref) = (values[Y], values[X_REF]);
        let beyond = y.abs() > stroke || (!values[OBSERVEONLY] && x_ref.abs() > stroke);
        if self.stroke.instant(beyond) {
            say(format!(
                "advisor: `y` = {y} m, `x_ref` = {x_ref} m: beyond the plausible stroke \
                 +-`advisorStroke` = {stroke} m; positions are in metres (a stroke given in \
                 millimetres is 1000 times too large): scale the signal by 0.001 (or raise \
                 `advisorStroke` for a longer actuator); not reported again until both are \
                 within it"
            ));
        }
        let error = y - values[X1_HAT];
        let limit = values[ADVISOROBSERVERERROR];
        if self.observer.fraction(error.abs() > limit, dt, fraction) {
            say(format!(
                "advisor: the observer's output error `y` - `x1_hat` = {error} m has been beyond \
                 `advisorObserverError` = {limit} m for {:.0} % of the last second \
                 (`advisorFraction` = {}): the observer cannot follow `y`, a plant model \
                 mismatch (`A_p`, `D_p`, `m_p`, `beta_e`, `V_c`, `K_a`), `u_applied`/`u` not \
                 the command the plant gets, or `R`, `Q`, `w0` far off; not reported again until \
                 it has been below {:.0} % for a while",
                100.0 * self.observer.measure,
                fraction,
                100.0 * ADVISOR_HYSTERESIS * fraction
            ));
        }
    }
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
        let end = t + h;
        let measurement = Measurement {
            y: values[Y],
            reference: Reference {
                position: values[X_REF],
                velocity: values[DX_REF],
                acceleration: values[DDX_REF],
                jerk: values[DDDX_REF],
            },
            known_state: values[USEKNOWNSTATE]
                .then(|| [values[X1_TRUE], values[X2_TRUE], values[X3_TRUE]]),
        };
        let Some(c) = self.controller.as_deref_mut() else {
            return Err(Failure::error("the controller is not initialized"));
        };
        let ts = self.timing.nominal;
        let whole = self.timing.whole_step(h);
        // Bounded work and a sane discretization: refuse before touching anything.
        let periods = if self.timing.follows_the_step() {
            0.0
        } else if whole {
            h / ts
        } else {
            ((end - self.clock.next_time()) / ts).ceil()
        };
        let too_long = self.timing.follows_the_step() && h > MAX_FOLLOWED_STEP;
        if periods > MAX_SAMPLES_PER_STEP || too_long {
            return Err(Failure::discard(format!(
                "communicationStepSize = {h} covers {periods:e} sample periods of Ts = {ts}; at \
                 most {MAX_SAMPLES_PER_STEP:e} periods per step, and {MAX_FOLLOWED_STEP} s with \
                 Ts = 0 (split the step)"
            )));
        }
        // The sample of this step, if any, and the interval it closes: at the start of a whole
        // step; in a step shorter than Ts the grid instant inside it (at most one).
        let sample = if whole {
            Some((t, self.timing.interval(t, h, c.period())))
        } else {
            let mut clock = self.clock;
            clock
                .take_due(end)
                .map(|tk| (tk, self.timing.interval(tk, ts, c.period())))
        };
        let mut rediscretized = false;
        if let Some((_, dt)) = sample {
            if dt != c.period() {
                // On error set_period changes nothing: the step is refused, the instance as it was.
                c.set_period(dt).map_err(|e| {
                    Failure::discard(format!(
                        "communicationStepSize = {h}: the controller cannot be discretized for \
                         a sample interval of {dt} s ({}); use a shorter step",
                        config_failure(&e).message
                    ))
                })?;
                rediscretized = true;
            }
        }

        // Handled conditions (issue 23): a step other than Ts, and a bandwidth lowered for it,
        // are done exactly as documented (communication-step page), so their messages are
        // logged at OK (`logHandledConditions`); the advisor's and the fault's stay warnings.
        let mut handled = self.timing.report_step(h);
        let counted = handled.is_some();
        let mut report = String::new();
        let mut say = |m: String| {
            if !report.is_empty() {
                report.push('\n');
            }
            report.push_str(&m);
        };
        if rediscretized {
            let dt = c.period();
            let used = c.bandwidths();
            let config = c.config();
            let configured = [
                config.reference_differentiator_bandwidth,
                config.adaptation.differentiator_bandwidth,
            ];
            // Reported with the step's own warning, or counted as one (jitter: bounded).
            if used != self.timing.bandwidths
                && (counted || self.timing.step_warnings < STEP_CHANGES_REPORTED)
            {
                let suffix = if counted { "" } else { self.timing.count() };
                let mut m = String::new();
                for (i, name) in ["w_ref", "w_s"].into_iter().enumerate() {
                    if used[i] != self.timing.bandwidths[i] {
                        if !m.is_empty() {
                            m.push_str("; ");
                        }
                        m.push_str(&bandwidth_message(name, configured[i], used[i], dt));
                    }
                }
                m.push_str(suffix);
                handled = Some(match handled {
                    Some(step) => format!("{step}\n{m}"),
                    None => m,
                });
            }
            self.timing.bandwidths = used;
            write_calculated(values, c);
        }
        let mut fault_began = false;
        if let Some((tk, dt)) = sample {
            let before = c.diagnostics().fault;
            if values[OBSERVEONLY] {
                c.observe(values[Y], values[U_APPLIED]);
            } else {
                c.step(&measurement);
            }
            fault_began = !before && c.diagnostics().fault;
            self.timing.last_sample = tk;
            write_outputs(values, &c.diagnostics());
            self.advisor.observe(values, c, tk, dt, &mut say);
        }
        if whole {
            // The next step, should it be shorter than Ts, samples from its start on.
            self.clock = SampleClock::new(end, if ts > 0.0 { ts } else { h });
        } else if sample.is_some() {
            self.clock.take_due(end);
        }
        if fault_began {
            // Once per fault episode (the flag's rising edge), not at every bad sample.
            say(fault_message(values));
        }
        match (handled, report.is_empty()) {
            (None, true) => OK,
            (Some(m), true) => Ok(Success::Handled(m.into())),
            // A warning carries the handled messages along (one message, as before).
            (Some(m), false) => Ok(Success::Warning(format!("{m}\n{report}").into())),
            (None, false) => Ok(Success::Warning(report.into())),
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
mod tests {
    use super::*;
    use fmi_export::instance::Instance;
    use fmi_export::model::{Causality, Start, Variability};

    #[test]
    fn the_declared_start_values_are_the_control_cores_defaults() {
        let values = Values::start(&MODEL_INFO);
        assert_eq!(config_from(&values).unwrap(), ControllerConfig::default());
    }

    #[test]
    fn the_calculated_parameters_are_the_controllers_gains_for_table_1() {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        let mut g = [0.0; 7];
        i.get_float64(
            &[vr::A1, vr::A2, vr::B, vr::L1, vr::L2, vr::L3, vr::L4],
            &mut g,
        )
        .unwrap();
        let c = Controller::new(&ControllerConfig::default()).unwrap();
        let p = c.plant();
        assert_eq!(&g[..3], &[p.a1, p.a2, p.b]);
        assert_eq!(&g[3..], &c.observer_gain());
        // a1 = -A_p^2 beta_e / (m_p V_c) = -(7.854e-3)^2 * 9e8 / (1300 * 3.927e-3) = -10874.
        assert!((p.a1 + 10874.0).abs() < 1.0, "a1 = {}", p.a1);
    }

    #[test]
    fn an_inconsistent_parameter_is_reported_with_its_fmu_name() {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.set_float64(&[vr::K_MAX], &[100.0]).unwrap(); // below k_b = 200
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        let e = i.exit_initialization_mode().unwrap_err();
        assert!(e.message.contains("k_max"), "{}", e.message);
    }

    #[test]
    fn zero_selects_sgn_no_prefilter_and_no_rate_limit_and_a_positive_value_uses_it() {
        let mut values = Values::start(&MODEL_INFO);
        values[BOUNDARYLAYER] = 0.0;
        values[F_C] = 0.0;
        values[DU_MAX] = 0.0;
        let c = config_from(&values).unwrap();
        assert_eq!(c.switching, SwitchingFunction::Sign);
        assert_eq!(c.observer.prefilter_cutoff_hz, None);
        assert_eq!(c.limits.max_rate, f64::INFINITY);
        assert!(Controller::new(&c).is_ok());
        values[BOUNDARYLAYER] = 0.3;
        values[F_C] = 40.0;
        values[DU_MAX] = 500.0;
        let c = config_from(&values).unwrap();
        assert_eq!(c.switching, SwitchingFunction::BoundaryLayer { width: 0.3 });
        assert_eq!(c.observer.prefilter_cutoff_hz, Some(40.0));
        assert_eq!(c.limits.max_rate, 500.0);
    }

    #[test]
    fn with_ts_0_bandwidths_and_a_cut_off_too_high_for_1_ms_still_build_before_the_first_step() {
        // Above 2 / 1 ms (the differentiators) and 1 / (2 ms) (the low-pass): the provisional
        // period is shortened for each, so the configuration's checks pass.
        for (var, value) in [(W_REF, 5000.0), (W_S, 5000.0), (F_C, 600.0)] {
            let mut values = Values::start(&MODEL_INFO);
            values[TS] = 0.0;
            values[var] = value;
            let c = config_from(&values).unwrap();
            assert!(c.sample_period < 1e-3, "{value}: {}", c.sample_period);
            assert!(Controller::new(&c).is_ok(), "{value}");
        }
    }

    #[test]
    fn steps_shorter_than_ts_sample_once_per_ts_like_the_plain_controller() {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let ts = ControllerConfig::default().sample_period;
        let h = ts / 4.0;
        let mut plain = Controller::new(&ControllerConfig::default()).unwrap();
        i.set_float64(&[vr::X_REF], &[0.01]).unwrap();
        let mut expected = 0.0;
        for k in 0..12 {
            let y = 1e-4 * k as f64;
            i.set_float64(&[vr::Y], &[y]).unwrap();
            i.do_step(k as f64 * h, h).unwrap();
            if k % 4 == 0 {
                expected = plain.step(&Measurement {
                    y,
                    reference: Reference::position(0.01),
                    known_state: None,
                });
            }
            assert_eq!(i.values()[U].to_bits(), expected.to_bits(), "k = {k}");
        }
    }

    #[test]
    fn back_at_ts_after_a_longer_step_the_controller_is_discretized_for_ts_exactly() {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let ts = ControllerConfig::default().sample_period;
        // t accumulates in doubles: the intervals after the 10 Ts step are Ts to rounding only.
        let mut t = 0.0_f64;
        for (k, h) in [ts, 10.0 * ts, ts, ts, ts].into_iter().enumerate() {
            i.set_float64(&[vr::Y], &[1e-4 * k as f64]).unwrap();
            i.do_step(t, h).unwrap();
            t += h;
        }
        let c = i.model().controller.as_deref().unwrap();
        assert_eq!(c.period(), ts);
    }

    /// After a step of 0.4 Ts (its sample at 0), a step of `h` from 0.4 Ts: when was the next
    /// sample taken, and for which interval is the controller discretized?
    fn after_a_short_step(h: f64) -> (f64, f64) {
        let ts = ControllerConfig::default().sample_period;
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        i.do_step(0.0, 0.4 * ts).unwrap();
        assert_eq!(i.model().timing.last_sample, 0.0);
        i.do_step(0.4 * ts, h).unwrap();
        let c = i.model().controller.as_deref().unwrap();
        (i.model().timing.last_sample, c.period())
    }

    #[test]
    fn a_step_short_of_ts_by_less_than_the_tolerance_is_whole_and_by_more_samples_on_the_grid() {
        let ts = ControllerConfig::default().sample_period;
        // Ts (1 - tol/2) counts as Ts: one sample at the step's start, 0.4 Ts after the last.
        let (at, period) = after_a_short_step(ts * (1.0 - 0.5 * SAMPLE_TOLERANCE));
        assert_eq!(at, 0.4 * ts);
        assert_eq!(period, 0.4 * ts);
        // So does Ts itself.
        assert_eq!(after_a_short_step(ts), (0.4 * ts, 0.4 * ts));
        // Ts (1 - 2 tol) is a step shorter than Ts: its sample is the grid instant Ts inside it,
        // one Ts after the last.
        let (at, period) = after_a_short_step(ts * (1.0 - 2.0 * SAMPLE_TOLERANCE));
        assert_eq!(at, ts);
        assert_eq!(period, ts);
    }

    #[test]
    fn an_advisor_fraction_weights_each_interval_up_to_a_whole_window_and_starts_above_the_limit() {
        // Half a window holding: the fraction is 1/2, exactly at a limit of 1/2: no episode yet.
        let mut e = Episode::new(0.0);
        assert!(!e.fraction(true, 0.5 * ADVISOR_WINDOW, 0.5));
        assert_eq!(e.measure, 0.5);
        // A bit more: above the limit, the episode starts, once.
        assert!(e.fraction(true, 0.1 * ADVISOR_WINDOW, 0.5));
        assert!(!e.fraction(true, 0.1 * ADVISOR_WINDOW, 0.5));
        // An interval longer than the window counts as one whole window.
        let mut e = Episode::new(0.0);
        assert!(e.fraction(true, 1.5 * ADVISOR_WINDOW, 0.5));
        assert_eq!(e.measure, 1.0);
        // Reported until the fraction falls below the hysteresis share of the limit.
        let limit = 0.5;
        let mut falls = 0;
        while e.reported {
            e.fraction(false, 0.05 * ADVISOR_WINDOW, limit);
            falls += 1;
            if e.reported {
                assert!(e.measure >= ADVISOR_HYSTERESIS * limit);
            }
        }
        assert!(e.measure < ADVISOR_HYSTERESIS * limit && falls > 1);
    }

    #[test]
    fn an_advisor_duration_starts_once_the_condition_has_held_for_the_limit_and_ends_with_it() {
        let limit = 0.5;
        let mut e = Episode::new(f64::NAN);
        assert!(!e.duration(false, 0.5, limit));
        assert!(!e.duration(true, 1.0, limit), "just began");
        assert!(!e.duration(true, 1.25, limit), "held for half the limit");
        assert!(e.duration(true, 1.5, limit), "held for the limit");
        assert!(!e.duration(true, 2.0, limit), "reported once");
        assert!(!e.duration(false, 2.1, limit));
        assert!(e.measure.is_nan() && !e.reported);
        assert!(!e.duration(true, 3.0, limit), "a new episode begins");
        assert!(e.duration(true, 3.5, limit));
    }

    /// The advisor's warnings after one sample closing `dt`, on the start values changed by `set`.
    fn advised(dt: f64, set: impl Fn(&mut Values)) -> Vec<String> {
        let mut values = Values::start(&MODEL_INFO);
        set(&mut values);
        let c = Controller::new(&config_from(&values).unwrap()).unwrap();
        let mut said = Vec::new();
        Advisor::new().observe(&values, &c, 0.0, dt, |m| said.push(m));
        said
    }

    #[test]
    fn the_stroke_warning_is_for_y_or_x_ref_strictly_beyond_it_x_ref_only_when_driving() {
        let stroke = Values::start(&MODEL_INFO)[ADVISORSTROKE];
        let says = |y: f64, x_ref: f64, observe_only: bool| {
            advised(1e-3, |v| {
                v[Y] = y;
                v[X1_HAT] = y;
                v[X_REF] = x_ref;
                v[OBSERVEONLY] = observe_only;
            })
            .iter()
            .any(|m| m.contains("beyond the plausible stroke"))
        };
        assert!(!says(stroke, stroke, false), "at the stroke");
        assert!(says(2.0 * stroke, 0.0, false), "y alone");
        assert!(says(0.0, 2.0 * stroke, false), "x_ref alone, driving");
        assert!(
            !says(0.0, 2.0 * stroke, true),
            "x_ref is not used observing only"
        );
        assert!(says(2.0 * stroke, 0.0, true), "y, observing only");
    }

    #[test]
    fn the_disturbance_warning_is_for_d_hat_at_99_percent_of_u_max_or_more() {
        let u_max = Values::start(&MODEL_INFO)[U_MAX];
        let says = |d: f64| {
            // A whole window at that d_hat: the fraction is 1.
            advised(ADVISOR_WINDOW, |v| v[D_HAT] = d)
                .iter()
                .any(|m| m.contains("`d_hat`"))
        };
        assert!(says(ADVISOR_DISTURBANCE_SHARE * u_max));
        assert!(says(-u_max));
        assert!(!says(0.98 * u_max));
    }

    #[test]
    fn the_observer_warning_is_for_an_output_error_strictly_beyond_its_limit() {
        let limit = Values::start(&MODEL_INFO)[ADVISOROBSERVERERROR];
        let says = |error: f64| {
            advised(ADVISOR_WINDOW, |v| {
                v[Y] = error;
                v[X1_HAT] = 0.0;
            })
            .iter()
            .any(|m| m.contains("observer's output error"))
        };
        assert!(!says(limit), "at the limit");
        assert!(says(1.01 * limit));
        assert!(says(-1.01 * limit));
    }

    #[test]
    fn a_step_of_more_than_1e7_periods_is_discarded_and_short_steps_late_in_a_long_run_are_not() {
        use fmi_export::status::Severity;
        let ts = ControllerConfig::default().sample_period;
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let e = i.do_step(0.0, 2e7 * ts).unwrap_err();
        assert_eq!(e.severity, Severity::Discard, "{}", e.message);
        assert!(e.message.contains("sample periods"), "{}", e.message);
        i.do_step(0.0, 1e6 * ts).unwrap();
        // With Ts = 0 (follow the step) the limit is MAX_FOLLOWED_STEP.
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.set_float64(&[vr::TS], &[0.0]).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let e = i.do_step(0.0, 2.0 * MAX_FOLLOWED_STEP).unwrap_err();
        assert_eq!(e.severity, Severity::Discard, "{}", e.message);
        assert!(e.message.contains("sample periods"), "{}", e.message);
        // The limits themselves are allowed.
        i.do_step(0.0, MAX_FOLLOWED_STEP).unwrap();
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        // Ts = 2^-10 s: h / Ts = 1e7 exactly.
        i.set_float64(&[vr::TS], &[1.0 / 1024.0]).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        i.do_step(0.0, MAX_SAMPLES_PER_STEP / 1024.0).unwrap();
        // Steps of Ts/4 starting at t = 1e5 s: one sample per Ts, none refused.
        let t0 = 1e5;
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, t0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        i.set_float64(&[vr::X_REF], &[0.01]).unwrap();
        let mut us = Vec::new();
        for k in 0..8 {
            i.do_step(t0 + k as f64 * ts / 4.0, ts / 4.0).unwrap();
            us.push(i.values()[U]);
        }
        assert_ne!(us[0], us[4], "sampled again after Ts");
        assert_eq!(us[1], us[0], "no sample inside the first Ts");
    }

    #[test]
    fn a_serialized_state_taken_between_short_steps_continues_bitwise_like_the_original() {
        let ts = ControllerConfig::default().sample_period;
        let mut a = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        a.enter_initialization_mode(None, 0.0, None).unwrap();
        a.exit_initialization_mode().unwrap();
        a.set_float64(&[vr::X_REF], &[0.01]).unwrap();
        // A sample closing a 10 Ts interval, then steps of Ts/4: saved between two samples,
        // with the controller discretized for 10 Ts and the clock at Ts.
        let mut t = 0.0;
        for h in [ts, 10.0 * ts, ts / 4.0, ts / 4.0] {
            a.do_step(t, h).unwrap();
            t += h;
        }
        let bytes = Instance::<KesoAsmcModel>::serialize(&a.snapshot().unwrap());
        let mut b = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        b.restore(&Instance::<KesoAsmcModel>::deserialize(&bytes).unwrap());
        let mut samples = 0;
        for k in 0..12 {
            let y = 1e-4 * k as f64;
            for i in [&mut a, &mut b] {
                i.set_float64(&[vr::Y], &[y]).unwrap();
                i.do_step(t, ts / 4.0).unwrap();
            }
            let (ua, ub) = (a.values()[U], b.values()[U]);
            assert_eq!(ua.to_bits(), ub.to_bits(), "k = {k}");
            samples += usize::from(k > 0 && ua != 0.0);
            t += ts / 4.0;
        }
        assert!(samples > 0);
    }

    #[test]
    fn after_a_step_of_3_ts_steps_of_ts_over_4_sample_on_the_ts_grid_from_its_end() {
        let ts = ControllerConfig::default().sample_period;
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        i.set_float64(&[vr::X_REF], &[0.01]).unwrap();
        i.do_step(0.0, 3.0 * ts).unwrap();
        let mut t = 3.0 * ts;
        let mut sampled = Vec::new();
        for k in 0..9 {
            let before = i.values()[U];
            // y moves at every step, so each sample changes u.
            i.set_float64(&[vr::Y], &[1e-4 * (k + 1) as f64]).unwrap();
            i.do_step(t, ts / 4.0).unwrap();
            t += ts / 4.0;
            sampled.push(i.values()[U] != before);
        }
        let expected: Vec<bool> = (0..9).map(|k| k % 4 == 0).collect();
        assert_eq!(sampled, expected);
    }

    #[test]
    fn each_kind_of_refusal_leads_with_the_fmu_variable_and_says_what_to_set() {
        use keso_control::ConfigError as E;
        let cases = [
            (
                E::NotFinite {
                    name: "surface_lambda",
                    value: f64::NAN,
                },
                "`lambda`",
                "set `lambda` to a finite value",
            ),
            (
                E::NotPositive {
                    name: "surface_lambda",
                    value: -1.0,
                },
                "`lambda`",
                "set `lambda` > 0",
            ),
            (
                E::Negative {
                    name: "fixed_switching_gain",
                    value: -1.0,
                },
                "`k_s_fixed`",
                "set `k_s_fixed` >= 0",
            ),
            (
                E::OutOfOrder {
                    name: "max_gain",
                    value: 100.0,
                    other: "base_gain",
                    other_value: 200.0,
                },
                "`k_max`",
                "must be >= `k_b` = 200",
            ),
            (
                E::OutOfRange {
                    name: "reference_differentiator_bandwidth",
                    value: 5000.0,
                    reason: "too high",
                },
                "`w_ref`",
                "is out of range: too high",
            ),
        ];
        for (e, leads, says) in cases {
            let m = config_failure(&e).message;
            assert!(m.starts_with(leads) && m.contains(says), "{e:?}: {m}");
        }
    }

    /// Runs 300 samples of a sine reference with a lagging y and a true state that differs
    /// from what the observer can infer from y; returns the FMU's u and x1_hat per sample
    /// next to the plain controller's.
    fn known_state_run(use_known: bool) -> Vec<(f64, f64, f64, f64)> {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.set_boolean(&[vr::USEKNOWNSTATE], &[use_known]).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let mut c = Controller::new(&ControllerConfig::default()).unwrap();
        c.reset(0.0);
        let mut out = Vec::new();
        for k in 0..300 {
            let t = k as f64 * 1e-3;
            let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
            let truth = [
                0.008 * (t * 5.0).sin(),
                0.04 * (t * 5.0).cos(),
                -0.2 * (t * 5.0).sin(),
            ];
            i.set_float64(
                &[vr::X_REF, vr::Y, vr::X1_TRUE, vr::X2_TRUE, vr::X3_TRUE],
                &[xr, y, truth[0], truth[1], truth[2]],
            )
            .unwrap();
            i.do_step(t, 1e-3).unwrap();
            let u = c.step(&Measurement {
                y,
                reference: Reference::position(xr),
                known_state: Some(truth),
            });
            let mut got = [0.0; 2];
            i.get_float64(&[vr::U, vr::X1_HAT], &mut got).unwrap();
            out.push((got[0], u, got[1], c.diagnostics().position_estimate));
        }
        out
    }

    #[test]
    fn with_use_known_state_the_law_uses_the_true_state_inputs_and_the_observer_still_runs() {
        for (k, (u_fmu, u_plain, x1_fmu, x1_plain)) in known_state_run(true).into_iter().enumerate()
        {
            assert_eq!(u_fmu.to_bits(), u_plain.to_bits(), "u at sample {k}");
            assert_eq!(x1_fmu.to_bits(), x1_plain.to_bits(), "x1_hat at sample {k}");
        }
    }

    #[test]
    fn without_use_known_state_the_true_state_inputs_are_ignored() {
        let run = known_state_run(false);
        // The FMU ignores x*_true: its u differs from the known-state controller's...
        assert!(run.iter().any(|(u_fmu, u_known, _, _)| u_fmu != u_known));
        // ...and equals a run with the inputs left at 0 (the default sample test below).
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        for (k, (u_fmu, ..)) in run.iter().enumerate() {
            let t = k as f64 * 1e-3;
            let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
            i.set_float64(&[vr::X_REF, vr::Y], &[xr, y]).unwrap();
            i.do_step(t, 1e-3).unwrap();
            let mut u = [0.0];
            i.get_float64(&[vr::U], &mut u).unwrap();
            assert_eq!(u[0].to_bits(), u_fmu.to_bits(), "sample {k}");
        }
    }

    #[test]
    fn observe_only_instances_fed_the_driving_command_hold_the_driving_estimates() {
        let start = |observe: bool| {
            let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
            i.set_boolean(&[vr::OBSERVEONLY], &[observe]).unwrap();
            i.enter_initialization_mode(None, 0.0, None).unwrap();
            i.exit_initialization_mode().unwrap();
            i
        };
        let (mut driving, mut observing) = (start(false), start(true));
        let mut applied = 0.0;
        for k in 0..300 {
            let t = k as f64 * 1e-3;
            let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
            driving.set_float64(&[vr::X_REF, vr::Y], &[xr, y]).unwrap();
            // The observer needs the command of the previous interval, as the driver used it.
            observing
                .set_float64(&[vr::Y, vr::U_APPLIED], &[y, applied])
                .unwrap();
            driving.do_step(t, 1e-3).unwrap();
            observing.do_step(t, 1e-3).unwrap();
            let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
            let outputs = [vr::U, vr::X1_HAT, vr::X2_HAT, vr::X3_HAT, vr::D_HAT];
            driving.get_float64(&outputs, &mut a).unwrap();
            observing.get_float64(&outputs, &mut b).unwrap();
            assert_eq!(
                b[0].to_bits(),
                applied.to_bits(),
                "u repeats u_applied, sample {k}"
            );
            for j in 1..5 {
                assert_eq!(a[j].to_bits(), b[j].to_bits(), "estimate {j} at sample {k}");
            }
            applied = a[0];
        }
    }

    #[test]
    fn use_known_state_is_a_fixed_parameter_off_by_default() {
        let v = MODEL_INFO.variable(vr::USEKNOWNSTATE).unwrap();
        assert_eq!(v.start, Some(Start::Boolean(false)));
        assert_eq!(v.variability, Variability::Fixed);
        for r in [vr::X1_TRUE, vr::X2_TRUE, vr::X3_TRUE] {
            let v = MODEL_INFO.variable(r).unwrap();
            assert_eq!(v.causality, Causality::Input);
            assert_eq!(v.start, Some(Start::Float64(0.0)));
        }
    }

    /// A tunable set while running is checked once, by re-tuning the running controller, and
    /// that re-tuned controller is the one the next sample uses: nothing is rebuilt at the
    /// step, and the result is bitwise what re-tuning a plain controller at that point gives.
    #[test]
    fn a_tunable_set_while_running_is_retuned_once_at_the_set_and_used_by_the_next_sample() {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let ts = ControllerConfig::default().sample_period;
        let sample = |y: f64| Measurement {
            y,
            reference: Reference {
                position: 0.01,
                velocity: 0.0,
                acceleration: 0.0,
                jerk: 0.0,
            },
            known_state: None,
        };
        i.set_float64(&[vr::X_REF], &[0.01]).unwrap();
        for k in 0..5 {
            i.set_float64(&[vr::Y], &[1e-4 * k as f64]).unwrap();
            i.do_step(k as f64 * ts, ts).unwrap();
        }
        // The set re-tunes at once: the running controller has the new lambda before any step.
        i.set_float64(&[vr::LAMBDA], &[55.0]).unwrap();
        let c = i.model().controller.as_deref().unwrap();
        assert_eq!(c.config().surface_lambda, 55.0);
        // The next sample runs on exactly that controller (no second re-tune at the step).
        let mut expected = c.clone();
        i.set_float64(&[vr::Y], &[6e-4]).unwrap();
        i.do_step(5.0 * ts, ts).unwrap();
        let u = expected.step(&sample(6e-4));
        assert_eq!(i.values()[U].to_bits(), u.to_bits());
        // A refused set leaves the running controller untouched.
        assert!(i.set_float64(&[vr::LAMBDA], &[-1.0]).is_err());
        assert_eq!(
            i.model()
                .controller
                .as_deref()
                .unwrap()
                .config()
                .surface_lambda,
            55.0
        );
    }

    #[test]
    fn the_fmu_samples_equal_the_plain_controller_for_one_sample_per_step() {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let mut c = Controller::new(&ControllerConfig::default()).unwrap();
        c.reset(0.0);
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
            i.set_float64(&[vr::X_REF, vr::Y], &[xr, y]).unwrap();
            i.do_step(t, 1e-3).unwrap();
            let u = c.step(&Measurement {
                y,
                reference: Reference::position(xr),
                known_state: None,
            });
            let mut out = [0.0];
            i.get_float64(&[vr::U], &mut out).unwrap();
            assert_eq!(out[0].to_bits(), u.to_bits(), "sample {k}");
        }
    }

    /// Runs `n` steps of size `h` with a sine reference and a lagging y (inputs at each
    /// communication point); returns u's bits after each step and the warnings logged.
    fn stepped(ts: f64, h: impl Fn(usize) -> f64, n: usize) -> (Vec<u64>, Vec<String>) {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.set_float64(&[vr::TS], &[ts]).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let (mut us, mut warnings, mut t) = (Vec::new(), Vec::new(), 0.0_f64);
        for k in 0..n {
            let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
            i.set_float64(&[vr::X_REF, vr::Y], &[xr, y]).unwrap();
            if let Success::Warning(m) | Success::Handled(m) = i.do_step(t, h(k)).unwrap() {
                warnings.push(m.into_owned());
            }
            t += h(k);
            let mut u = [0.0];
            i.get_float64(&[vr::U], &mut u).unwrap();
            us.push(u[0].to_bits());
        }
        (us, warnings)
    }

    #[test]
    fn a_run_at_h_equal_to_ts_logs_no_warning() {
        assert!(stepped(1e-3, |_| 1e-3, 1000).1.is_empty());
        assert!(stepped(0.7e-3, |_| 0.7e-3, 1000).1.is_empty());
    }

    #[test]
    fn a_step_of_10_ts_is_one_sample_discretized_for_10_ts_like_ts_0_and_the_plain_controller() {
        let (u, warnings) = stepped(1e-3, |_| 1e-2, 300);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("h = 10 Ts") && warnings[0].contains("Ts = 0"));
        // w_ref = 500 rad/s x 10 ms = 5 > 2: lowered, said in the same warning.
        assert!(warnings[0].contains("`w_ref` = 500"), "{}", warnings[0]);
        let (follow, quiet) = stepped(0.0, |_| 1e-2, 300);
        assert_eq!(u, follow);
        assert_eq!(quiet.len(), 1, "only the lowered w_ref: {quiet:?}");
        let mut c = Controller::new(&ControllerConfig::default()).unwrap();
        c.reset(0.0);
        c.set_period(1e-2).unwrap();
        let mut t = 0.0_f64;
        for (k, &bits) in u.iter().enumerate() {
            let (xr, y) = (0.01 * (t * 5.0).sin(), 0.009 * (t * 5.0).sin());
            let plain = c.step(&Measurement {
                y,
                reference: Reference::position(xr),
                known_state: None,
            });
            assert_eq!(plain.to_bits(), bits, "sample {k}");
            t += 1e-2;
        }
    }

    #[test]
    fn a_jittering_step_is_reported_a_bounded_number_of_times_not_at_every_step() {
        let h = |k: usize| [1.5e-3, 2.5e-3, 3.5e-3, 0.5e-3][k % 4];
        let (_, warnings) = stepped(1e-3, h, 400);
        assert_eq!(
            warnings.len(),
            STEP_CHANGES_REPORTED as usize,
            "{warnings:?}"
        );
        assert!(warnings.last().unwrap().contains("not reported"));
        assert!(warnings.iter().any(|w| w.contains("shorter than Ts")) || h(3) < 1e-3);
        // With Ts = 0 nothing is said about h, but a w_ref lowered and restored at every
        // other step is reported a bounded number of times too.
        let (_, warnings) = stepped(0.0, |k| [1e-3, 6e-3][k % 2], 400);
        assert_eq!(
            warnings.len(),
            STEP_CHANGES_REPORTED as usize,
            "{warnings:?}"
        );
        assert!(warnings[0].contains("lowered to 333.3"), "{}", warnings[0]);
        assert!(
            warnings[1].contains("back to its configured 500"),
            "{}",
            warnings[1]
        );
        assert!(warnings[2].contains("not reported"), "{}", warnings[2]);
    }

    #[test]
    fn h_changing_once_is_reported_once_and_back_to_ts_once_more() {
        let (_, warnings) = stepped(
            1e-3,
            |k| {
                if k < 100 {
                    1e-3
                } else if k < 200 {
                    2e-3
                } else {
                    1e-3
                }
            },
            300,
        );
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(warnings[0].contains("h = 2 Ts"), "{}", warnings[0]);
        assert!(warnings[1].contains("equals Ts"), "{}", warnings[1]);
    }

    #[test]
    fn a_differentiator_bandwidth_too_high_for_ts_is_refused_with_its_fmu_name() {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.set_float64(&[vr::W_REF], &[5000.0]).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        let e = i.exit_initialization_mode().unwrap_err();
        assert!(e.message.contains("w_ref"), "{}", e.message);
        // With Ts = 0 it is accepted, and lowered at a step too long for it (handled: OK).
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.set_float64(&[vr::W_REF, vr::TS], &[5000.0, 0.0]).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        match i.do_step(0.0, 1e-3).unwrap() {
            Success::Handled(m) => assert!(m.contains("lowered to 2000"), "{m}"),
            other => panic!("not handled: {other:?}"),
        }
    }

    /// The closed loop of the three FMUs' models at h = Ts (the coupling order of the docs),
    /// `set` applied to the controller before initialization and `plant_sign` times u fed to
    /// the plant; `y_scale` times the plant's y fed to the controller. Returns the warnings.
    fn advised_loop(
        seconds: f64,
        set: impl FnOnce(&mut Instance<KesoAsmcModel>),
        plant_sign: f64,
        y_scale: f64,
    ) -> Vec<String> {
        use eha_plant::reference::ReferenceTrajectory;
        use eha_plant::{Plant, PlantParameters};
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        set(&mut i);
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let mut plant = Plant::new(PlantParameters::default()).unwrap();
        let reference = ReferenceTrajectory::default();
        let mut warnings = Vec::new();
        let ts = 1e-3;
        for k in 0..(seconds / ts).round() as usize {
            let t = k as f64 * ts;
            let y = plant.outputs().measured_position;
            let x_ref = reference.sample(t).position;
            i.set_float64(&[vr::X_REF, vr::Y], &[y_scale * x_ref, y_scale * y])
                .unwrap();
            if let Success::Warning(m) = i.do_step(t, ts).unwrap() {
                warnings.push(m.into_owned());
            }
            plant.advance(ts, plant_sign * i.values()[U]).unwrap();
        }
        warnings
    }

    #[test]
    fn the_default_closed_loop_over_10_s_logs_no_advisor_warning() {
        let w = advised_loop(10.0, |_| {}, 1.0, 1.0);
        assert!(w.is_empty(), "{w:?}");
    }

    #[test]
    fn the_advisor_only_observes_the_outputs_are_the_same_with_it_off() {
        let run = |enabled: bool| {
            let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
            i.set_boolean(&[vr::ADVISORENABLED], &[enabled]).unwrap();
            i.set_float64(&[vr::ADVISOROBSERVERERROR], &[1e-9]).unwrap();
            i.enter_initialization_mode(None, 0.0, None).unwrap();
            i.exit_initialization_mode().unwrap();
            let mut out = Vec::new();
            for k in 0..2000 {
                let t = k as f64 * 1e-3;
                let y = if (k / 20) % 2 == 0 { 0.0 } else { 0.005 };
                i.set_float64(&[vr::X_REF, vr::Y], &[2000.0, y]).unwrap();
                let warned = matches!(i.do_step(t, 1e-3).unwrap(), Success::Warning(_));
                out.push((i.values()[U].to_bits(), i.values()[D_HAT].to_bits(), warned));
            }
            out
        };
        let (on, off) = (run(true), run(false));
        assert!(on.iter().any(|r| r.2), "the provoking run warns");
        assert!(off.iter().all(|r| !r.2), "disabled: silent");
        for (k, (a, b)) in on.iter().zip(&off).enumerate() {
            assert_eq!((a.0, a.1), (b.0, b.1), "sample {k}");
        }
    }

    #[test]
    fn a_stroke_in_millimetres_is_reported_once_naming_y_and_x_ref() {
        // The trapezoid in millimetres (y following it): beyond 10 m from 10 mm on, once.
        let reference = eha_plant::reference::ReferenceTrajectory::default();
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let mut w = Vec::new();
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            let mm = 1000.0 * reference.sample(t).position;
            i.set_float64(&[vr::X_REF, vr::Y], &[mm, mm]).unwrap();
            if let Success::Warning(m) = i.do_step(t, 1e-3).unwrap() {
                w.push(m.into_owned());
            }
        }
        let stroke: Vec<_> = w.iter().filter(|m| m.contains("advisorStroke")).collect();
        assert_eq!(stroke.len(), 1, "{w:?}");
        let m = stroke[0];
        assert!(
            m.contains("`y` = ") && m.contains("`x_ref` = ") && m.contains("millimetres"),
            "{m}"
        );
    }

    #[test]
    fn a_plant_driven_with_the_opposite_sign_saturates_u_and_is_reported_once() {
        let w = advised_loop(3.0, |_| {}, -1.0, 1.0);
        let sat: Vec<_> = w
            .iter()
            .filter(|m| m.contains("`u` has been saturated"))
            .collect();
        assert_eq!(sat.len(), 1, "{w:?}");
        assert!(
            sat[0].contains("`u_max` = 15 V") && sat[0].contains("sign"),
            "{}",
            sat[0]
        );
    }

    #[test]
    fn a_gain_stuck_at_k_max_is_reported_once_naming_k_s_and_k_max() {
        // k_max = k_b: the gain starts at k_max and the load's disturbance keeps it there.
        let w = advised_loop(
            4.0,
            |i| {
                i.set_float64(&[vr::K_MAX, vr::ADVISORGAINTIME], &[200.0, 0.2])
                    .unwrap();
            },
            1.0,
            1.0,
        );
        let gain: Vec<_> = w
            .iter()
            .filter(|m| m.contains("`k_s` has been at `k_max`"))
            .collect();
        assert_eq!(gain.len(), 1, "{w:?}");
        assert!(gain[0].contains("`advisorGainTime` = 0.2 s"), "{}", gain[0]);
    }

    #[test]
    fn a_disturbance_estimate_at_u_max_is_reported_once_naming_d_hat() {
        let w = advised_loop(3.0, |_| {}, -1.0, 1.0);
        let d: Vec<_> = w.iter().filter(|m| m.contains("`d_hat` =")).collect();
        assert_eq!(d.len(), 1, "{w:?}");
        assert!(d[0].contains("`u_max` = 15 V"), "{}", d[0]);
    }

    #[test]
    fn a_persistently_large_observer_error_is_reported_once_naming_y_and_x1_hat() {
        // y jumps by 5 mm every 20 ms: no plant the observer models does that.
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        let mut w = Vec::new();
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            let y = if (k / 20) % 2 == 0 { 0.0 } else { 0.005 };
            i.set_float64(&[vr::Y], &[y]).unwrap();
            if let Success::Warning(m) = i.do_step(t, 1e-3).unwrap() {
                w.push(m.into_owned());
            }
        }
        let obs: Vec<_> = w.iter().filter(|m| m.contains("`y` - `x1_hat`")).collect();
        assert_eq!(obs.len(), 1, "{w:?}");
        assert!(
            obs[0].contains("`advisorObserverError` = 0.001 m"),
            "{}",
            obs[0]
        );
    }
}

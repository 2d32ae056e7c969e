//! KesoAsmc.fmu: the control core's [`Controller`] as an FMI model.
//!
//! # Time (sampled-data, zero-order hold)
//! The controller samples at `t_k = t_start + k Ts` (`t_start` from
//! fmi3EnterInitializationMode). `fmi3DoStep(t, h)` runs every sample with
//! `t_k < t + h - 1e-6 Ts` that has not run yet (see [`fmi_export::clock`]): the sample at
//! `t` itself (within the tolerance) uses the inputs the importer set at `t`; samples inside
//! the step use the same held inputs. After the step the outputs hold the values of the last
//! sample run (the zero-order hold that drives u over `[t_k, t_k + Ts)`); a step shorter than
//! Ts that contains no sample leaves them unchanged. So with h = Ts the u read after
//! `fmi3DoStep(t, Ts)` is the command computed from y(t), to apply over `[t, t + Ts)`. Any
//! step pattern that sets the same inputs at the same sample instants produces bitwise the
//! same samples.
//!
//! # Parameters
//! Tunable parameters set during Step Mode are checked at the set (the layer re-tunes a copy
//! of the controller, `Model::check_parameters`): an inconsistent combination is refused
//! there with an error naming the variable, and the previous values are kept. An accepted
//! set is applied (the controller re-tuned, keeping its dynamic state) before the next
//! sample, or at once when a calculated parameter is read or an FMU state is taken.
//! Fixed parameters (the plant, Ts, the kinds, f_c, differentiator bandwidths) can only be
//! set before fmi3ExitInitializationMode.
//!
//! # Known-state experiments
//! With the fixed parameter `useKnownState` = true the control law takes x1, x2, x3 from the
//! inputs `x1_true`, `x2_true`, `x3_true` (the paper's Sections IV.B and IV.C: the controller
//! with the true states, to separate the observer's error from the control law's); the
//! observer still runs on y, so its estimates stay readable as outputs. A non-finite or
//! out-of-range known state is a faulty signal like a bad y (u held, `fault`).
//!
//! # Observer comparisons
//! With the fixed parameter `observeOnly` = true no law runs: at each sample the observer
//! advances with y and the input `u_applied`, the command the driving controller applied over
//! the last sample interval, and `u` repeats `u_applied` (Section IV.B: several observers fed
//! the same y and u while one controller drives the plant).
#![forbid(unsafe_code)]

use fmi_export::clock::SampleClock;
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
    MODEL_INFO.parameter_failure(e, e.parameters())
}

fn enum_error(name: &str, value: i64) -> Failure {
    Failure::error(format!("`{name}` = {value} is not a known item"))
}

/// Most controller samples one doStep runs (about 0.4 s of computing): a longer step is
/// discarded unchanged, so that no step size can make a call hang.
pub const MAX_SAMPLES_PER_STEP: f64 = 1e7;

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
    Ok(ControllerConfig {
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
    })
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

/// The KesoAsmc model: the controller (once initialized), its sample clock and whether
/// tunable parameters changed since it was last tuned.
#[derive(Debug, Clone)]
pub struct KesoAsmcModel {
    controller: Option<Box<Controller>>,
    clock: SampleClock,
    retune: bool,
}

impl KesoAsmcModel {
    fn controller(&mut self) -> Result<&mut Controller, Failure> {
        self.controller
            .as_deref_mut()
            .ok_or_else(|| Failure::error("the controller is not initialized"))
    }

    fn retune(&mut self, values: &mut Values) -> Outcome {
        let config = config_from(values)?;
        let c = self.controller()?;
        c.reconfigure(&config).map_err(|e| config_failure(&e))?;
        write_calculated(values, c);
        self.retune = false;
        OK
    }
}

impl Model for KesoAsmcModel {
    fn info() -> &'static ModelInfo {
        &MODEL_INFO
    }

    fn new(values: &Values) -> Self {
        Self {
            controller: None,
            clock: SampleClock::new(0.0, values[TS]),
            retune: false,
        }
    }

    fn update(&mut self, values: &mut Values, running: bool) -> Outcome {
        if running {
            return self.retune(values);
        }
        // Before the run: what initialization would give (the same code as at its end).
        let mut c = build(values)?;
        c.reset(values[Y]);
        write_calculated(values, &c);
        write_outputs(values, &c.diagnostics());
        OK
    }

    fn parameters_changed(&mut self) {
        self.retune = true;
    }

    fn exit_initialization_mode(&mut self, values: &mut Values, start_time: f64) -> Outcome {
        let mut c = build(values)?;
        c.reset(values[Y]);
        write_calculated(values, &c);
        write_outputs(values, &c.diagnostics());
        self.clock = SampleClock::new(start_time, values[TS]);
        self.controller = Some(Box::new(c));
        self.retune = false;
        OK
    }

    #[inline]
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Outcome {
        if self.retune {
            self.retune(values)?;
        }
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
        // Bounded work per call (no hang on a huge step): refuse before touching anything.
        let due = ((end - self.clock.next_time()) / self.clock.period()).ceil();
        if due > MAX_SAMPLES_PER_STEP {
            return Err(Failure::discard(format!(
                "communicationStepSize = {h} covers {due:e} samples of Ts; at most \
                 {MAX_SAMPLES_PER_STEP:e} per step (split the step)"
            )));
        }
        let observe_only = values[OBSERVEONLY];
        let mut ran = false;
        let mut fault_began = false;
        while self.clock.take_due(end).is_some() {
            let before = c.diagnostics().fault;
            if observe_only {
                c.observe(values[Y], values[U_APPLIED]);
            } else {
                c.step(&measurement);
            }
            fault_began |= !before && c.diagnostics().fault;
            ran = true;
        }
        if ran {
            write_outputs(values, &c.diagnostics());
        }
        if fault_began {
            // Once per fault episode (the flag's rising edge), not at every bad sample.
            return Ok(Success::Warning(fault_message(values).into()));
        }
        OK
    }

    const STATE_VERSION: u32 = 1;

    fn save_state(&self, w: &mut StateWriter) {
        w.f64(self.clock.t0());
        w.u64(self.clock.next_index());
        match &self.controller {
            None => w.bool(false),
            Some(c) => {
                w.bool(true);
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
        let controller = if r.bool()? {
            let words: [f64; STATE_LEN] = r.f64s()?;
            let mut c = build(values)?;
            c.import_state(&words)
                .map_err(|e| Failure::error(format!("serialized FMU state: {e}")))?;
            Some(Box::new(c))
        } else {
            None
        };
        Ok(Self {
            controller,
            clock: SampleClock::from_parts(t0, values[TS], next),
            retune: false,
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
}

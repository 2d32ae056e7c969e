//! EhaPlant.fmu's model: the plant crate's [`Plant`] (the EHA with its rope-and-pulley load)
//! behind the generic FMI layer.
//!
//! The FMU's contract (time and integration, measurement noise, parameters, FMU state) is
//! written once, in the docs book: `docs/src/fmus/EhaPlant.md` (also the FMU's
//! `documentation/index.html`). This module implements it: [`parameters_from`] maps the
//! variables onto [`PlantParameters`], each step calls [`Plant::advance`] once, and a tunable
//! set while running rebuilds the plant from its exact state once, at the set
//! (`Model::retune`).
#![forbid(unsafe_code)]

use eha_plant::{Integrator, NoiseParameters, Plant, PlantError, PlantParameters};
use fmi_export::model::{Model, ModelInfo, Values};
use fmi_export::state::{StateReader, StateWriter};
use fmi_export::status::{Failure, Outcome, OK};

include!(concat!(env!("OUT_DIR"), "/EhaPlant.rs"));

/// A plant error as an FMI failure naming the FMU variable involved (each variable's
/// `field` in EhaPlant.toml).
fn plant_failure(e: &PlantError) -> Failure {
    use eha_plant::ParameterError as E;
    use fmi_export::model::Requirement as R;
    let PlantError::Parameter(p) = e else {
        return MODEL_INFO.parameter_failure(e, e.parameter());
    };
    let (name, value, requirement) = match *p {
        E::NotFinite { name, value } => (name, value, R::Finite),
        E::NotPositive { name, value } => (name, value, R::Positive),
        E::Negative { name, value } => (name, value, R::NonNegative),
        E::OutOfRange {
            name,
            value,
            min,
            max,
        } => (name, value, R::Within { min, max }),
    };
    MODEL_INFO.requirement_failure(name, value, requirement, e)
}

/// The integrator the enumeration `integrator` selects.
fn integrator_from(values: &Values) -> Result<Integrator, Failure> {
    let x = values[INTEGRATOR];
    match enums::Integrator::from_value(x) {
        Some(enums::Integrator::DormandPrince45) => Ok(Integrator::DormandPrince),
        Some(enums::Integrator::Rk4) => Ok(Integrator::Rk4),
        None => Err(Failure::error(format!(
            "`integrator` = {x} is not a known item (FMU variable `integrator`)"
        ))),
    }
}

/// The plant parameters the FMU parameters in `values` describe (an unknown `integrator`
/// item: the default; [`plant_parameters`] refuses it).
pub fn parameters_from(values: &Values) -> PlantParameters {
    let v = values;
    PlantParameters {
        integrator: integrator_from(values).unwrap_or_default(),
        tolerance: v[TOLERANCE],
        piston_area: v[A_P],
        pump_displacement: v[D_P],
        bulk_modulus: v[BETA_E],
        leakage_coefficient: v[C_T],
        external_leakage: v[EXTERNAL_LEAKAGE],
        stroke: v[STROKE],
        mid_stroke_position: v[MID_STROKE_POSITION],
        dead_volume: v[DEAD_VOLUME],
        charge_pressure: v[CHARGE_PRESSURE],
        check_valve_conductance: v[CHECK_VALVE_CONDUCTANCE],
        relief_pressure: v[RELIEF_PRESSURE],
        relief_conductance: v[RELIEF_CONDUCTANCE],
        flushing_conductance: v[FLUSHING_CONDUCTANCE],
        flushing_pressure: v[FLUSHING_PRESSURE],
        flushing_shift_pressure: v[FLUSHING_SHIFT_PRESSURE],
        initial_low_pressure: v[INITIAL_LOW_PRESSURE],
        control_gain: v[K_A],
        speed_time_constant: v[SPEED_TIME_CONSTANT],
        max_pump_speed: v[MAX_PUMP_SPEED],
        carriage_mass: v[CARRIAGE_MASS],
        load_mass: v[LOAD_MASS],
        gravity: v[GRAVITY],
        carriage_gravity_factor: v[CARRIAGE_GRAVITY_FACTOR],
        coulomb_friction: v[COULOMB_FRICTION],
        static_friction: v[STATIC_FRICTION],
        stribeck_velocity: v[STRIBECK_VELOCITY],
        friction_smoothing_velocity: v[FRICTION_SMOOTHING_VELOCITY],
        viscous_friction: v[VISCOUS_FRICTION],
        end_stop_stiffness: v[END_STOP_STIFFNESS],
        end_stop_damping: v[END_STOP_DAMPING],
        rope_stiffness: v[ROPE_STIFFNESS],
        rope_damping: v[ROPE_DAMPING],
        rope_pickup_position: v[ROPE_PICKUP_POSITION],
        floor_stiffness: v[FLOOR_STIFFNESS],
        floor_damping: v[FLOOR_DAMPING],
        initial_position: v[INITIAL_POSITION],
        spring_stiffness: v[SPRING_STIFFNESS],
        spring_rest_position: v[SPRING_REST_POSITION],
        max_step: v[MAX_STEP],
        noise: NoiseParameters {
            enabled: v[NOISE_ENABLED],
            white_variance: v[NOISE_VARIANCE],
            harmonic1_amplitude: v[NOISE_AMPLITUDE1],
            harmonic1_frequency: v[NOISE_FREQUENCY1],
            harmonic2_amplitude: v[NOISE_AMPLITUDE2],
            harmonic2_frequency: v[NOISE_FREQUENCY2],
            // The documented mapping: the Int64's bits are the seed.
            seed: v[NOISE_SEED] as u64,
        },
    }
}

/// The plant parameters, refusing an unknown `integrator` item.
fn plant_parameters(values: &Values) -> Result<PlantParameters, Failure> {
    integrator_from(values)?;
    Ok(parameters_from(values))
}

/// Most RK4 substeps one doStep runs (about a second of computing): a longer step is
/// discarded unchanged, so that no step size can make a call hang.
pub const MAX_SUBSTEPS_PER_STEP: f64 = 1e6;

/// Longest communication step of the adaptive integrator [s] (about a second of computing at
/// its usual steps); a longer one is discarded unchanged. Within it the integrator's own bound
/// (`eha_plant::integrator::MAX_STEPS` steps) discards a step that needs more.
pub const MAX_ADAPTIVE_STEP: f64 = 1e3;

/// Checks the inputs before they touch the plant, naming the FMU variable.
fn inputs(values: &Values) -> Result<(f64, f64), Failure> {
    for (value, name) in [(values[U], "u"), (values[F_EXT], "F_ext")] {
        if !value.is_finite() {
            return Err(Failure::error(format!(
                "input `{name}` must be finite (got {value})"
            )));
        }
    }
    Ok((values[U], values[F_EXT]))
}

/// A plant at its start with the inputs in `values` latched (so the initial outputs that
/// depend on them, `a`, `F_L`, `omega` without speed lag, are consistent).
fn build(values: &Values) -> Result<Plant, Failure> {
    let mut plant = Plant::new(plant_parameters(values)?).map_err(|e| plant_failure(&e))?;
    let (u, f_ext) = inputs(values)?;
    plant
        .set_external_force(f_ext)
        .map_err(|e| plant_failure(&e))?;
    plant.advance(0.0, u).map_err(|e| plant_failure(&e))?;
    Ok(plant)
}

fn write_calculated(values: &mut Values, p: &PlantParameters) {
    let n = p.nominal_plant();
    values[M_P] = p.moving_mass();
    values[V_C] = p.effective_volume(p.mid_stroke_position);
    values[A1] = n.a1;
    values[A2] = n.a2;
    values[B] = n.b;
}

#[inline]
fn write_outputs(values: &mut Values, plant: &Plant) {
    let o = plant.outputs();
    values[Y] = o.measured_position;
    values[X] = o.position;
    values[V] = o.velocity;
    values[A] = o.acceleration;
    values[P_L] = o.load_pressure;
    values[P_A] = o.pressure_a;
    values[P_B] = o.pressure_b;
    values[OMEGA] = o.pump_speed;
    values[F_ROPE] = o.rope_tension;
    values[F_L] = o.load_force;
    values[F_F] = o.friction_force;
    values[NOISE] = o.measurement_noise;
}

/// The EhaPlant model: the plant, once initialized.
#[derive(Debug, Clone)]
pub struct EhaPlantModel {
    plant: Option<Box<Plant>>,
}

impl Model for EhaPlantModel {
    fn info() -> &'static ModelInfo {
        &MODEL_INFO
    }

    fn new(_values: &Values) -> Self {
        Self { plant: None }
    }

    fn update(&mut self, values: &mut Values) -> Outcome {
        // What initialization would give (the same code as at its end).
        let plant = build(values)?;
        write_calculated(values, plant.parameters());
        write_outputs(values, &plant);
        OK
    }

    /// The plant rebuilt with the new (tunable) parameters from its exact state, once, at
    /// the set.
    type Retuned = Box<Plant>;

    fn retune(&self, values: &Values) -> Result<Box<Plant>, Failure> {
        let plant = self
            .plant
            .as_deref()
            .ok_or_else(|| Failure::error("the plant is not initialized"))?;
        let mut words = [0.0; Plant::STATE_LEN];
        plant.export_state(&mut words);
        let mut rebuilt = Plant::new(plant_parameters(values)?).map_err(|e| plant_failure(&e))?;
        rebuilt
            .import_state(&words)
            .map_err(|e| Failure::error(format!("re-tuning the plant: {e}")))?;
        Ok(Box::new(rebuilt))
    }

    fn apply_retuned(&mut self, plant: Box<Plant>, values: &mut Values) {
        write_calculated(values, plant.parameters());
        self.plant = Some(plant);
    }

    fn exit_initialization_mode(&mut self, values: &mut Values, _start_time: f64) -> Outcome {
        let plant = build(values)?;
        write_calculated(values, plant.parameters());
        write_outputs(values, &plant);
        self.plant = Some(Box::new(plant));
        OK
    }

    fn do_step(&mut self, values: &mut Values, _t: f64, h: f64) -> Outcome {
        let (u, f_ext) = inputs(values)?;
        // Bounded work per call (no hang on a huge step): refuse before touching anything.
        let substeps = (h / values[MAX_STEP]).ceil();
        if values[INTEGRATOR] != enums::Integrator::Rk4.value() && h > MAX_ADAPTIVE_STEP {
            return Err(Failure::discard(format!(
                "communicationStepSize = {h} is longer than the {MAX_ADAPTIVE_STEP} s the adaptive \
                 integrator takes in one step (split the step)"
            )));
        }
        if values[INTEGRATOR] == enums::Integrator::Rk4.value() && substeps > MAX_SUBSTEPS_PER_STEP
        {
            return Err(Failure::discard(format!(
                "communicationStepSize = {h} needs {substeps:e} substeps of maxStep; at most \
                 {MAX_SUBSTEPS_PER_STEP:e} per step (split the step)"
            )));
        }
        let plant = self
            .plant
            .as_deref_mut()
            .ok_or_else(|| Failure::error("the plant is not initialized"))?;
        // On failure the plant is left as before the step (advance changes nothing on error;
        // the external force is put back).
        let mut before = [0.0; Plant::STATE_LEN];
        plant.export_state(&mut before);
        plant
            .set_external_force(f_ext)
            .map_err(|e| plant_failure(&e))?;
        if let Err(e) = plant.advance(h, u) {
            // Restoring a state the plant itself exported cannot fail.
            let _ = plant.import_state(&before);
            if let PlantError::StepBudget { .. } = e {
                return Err(Failure::discard(format!("{e} (split the step)")));
            }
            return Err(plant_failure(&e));
        }
        write_outputs(values, plant);
        OK
    }

    /// 2: the plant state carries the adaptive integrator's memory.
    const STATE_VERSION: u32 = 2;

    fn save_state(&self, w: &mut StateWriter) {
        match &self.plant {
            None => w.bool(false),
            Some(p) => {
                w.bool(true);
                let mut words = [0.0; Plant::STATE_LEN];
                p.export_state(&mut words);
                w.f64s(&words);
            }
        }
    }

    fn load_state(values: &Values, r: &mut StateReader) -> Result<Self, Failure> {
        let plant = if r.bool()? {
            let words: [f64; Plant::STATE_LEN] = r.f64s()?;
            let mut p = Plant::new(plant_parameters(values)?).map_err(|e| plant_failure(&e))?;
            p.import_state(&words)
                .map_err(|e| Failure::error(format!("serialized FMU state: {e}")))?;
            Some(Box::new(p))
        } else {
            None
        };
        Ok(Self { plant })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_export::instance::Instance;
    use fmi_export::model::{Causality, Start, VarType, Variability};

    /// EhaPlant.toml's `field` of every real parameter names the plant field that
    /// [`parameters_from`] sets from it (the table the calibration example reads too): a
    /// parameter mapped onto another field, or a `field` the plant does not know, fails here.
    #[test]
    fn every_real_parameter_sets_the_plant_field_its_toml_entry_names() {
        let start = Values::start(&MODEL_INFO);
        let mut checked = 0;
        for v in MODEL_INFO.variables {
            let (Causality::Parameter, VarType::Float64, Some(field)) =
                (v.causality, v.ty, v.field)
            else {
                continue;
            };
            let mut values = start.clone();
            let var = fmi_export::model::F64Var(v.slot);
            values[var] = 1.5 * values[var] + 0.25;
            let mut expected = parameters_from(&start);
            *expected
                .value_mut(field)
                .unwrap_or_else(|| panic!("`{}`: the plant has no field `{field}`", v.name)) =
                values[var];
            assert_eq!(parameters_from(&values), expected, "`{}`", v.name);
            checked += 1;
        }
        assert!(checked >= 40, "{checked}");
    }

    const OUTS: [u32; 12] = [
        vr::Y,
        vr::X,
        vr::V,
        vr::A,
        vr::P_L,
        vr::P_A,
        vr::P_B,
        vr::OMEGA,
        vr::F_ROPE,
        vr::F_L,
        vr::F_F,
        vr::NOISE,
    ];

    fn outputs_of(o: &eha_plant::PlantOutputs) -> [f64; 12] {
        [
            o.measured_position,
            o.position,
            o.velocity,
            o.acceleration,
            o.load_pressure,
            o.pressure_a,
            o.pressure_b,
            o.pump_speed,
            o.rope_tension,
            o.load_force,
            o.friction_force,
            o.measurement_noise,
        ]
    }

    fn read(i: &mut Instance<EhaPlantModel>) -> [f64; 12] {
        let mut out = [0.0; 12];
        i.get_float64(&OUTS, &mut out).unwrap();
        out
    }

    fn bits(x: &[f64]) -> Vec<u64> {
        x.iter().map(|v| v.to_bits()).collect()
    }

    /// A command that lifts the load, holds and lowers it again, with a force pulse.
    fn command(k: usize) -> (f64, f64) {
        let t = k as f64 * 1e-3;
        let u = 12.0 * (std::f64::consts::PI * t / 0.4).sin();
        let f = if (150..200).contains(&k) { 500.0 } else { 0.0 };
        (u, f)
    }

    fn running(noise: bool) -> Instance<EhaPlantModel> {
        let mut i = Instance::<EhaPlantModel>::new("t", None, false).unwrap();
        i.set_boolean(&[vr::NOISE_ENABLED], &[noise]).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        i
    }

    #[test]
    fn the_declared_start_values_are_the_plant_defaults() {
        assert_eq!(
            parameters_from(&Values::start(&MODEL_INFO)),
            PlantParameters::default()
        );
    }

    #[test]
    fn every_float_parameter_failing_validation_is_reported_with_its_fmu_name() {
        // Every plant parameter is checked for finiteness first, so a NaN in any of them
        // names exactly that one: this covers the whole name table.
        for var in MODEL_INFO
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter && v.ty == VarType::Float64)
        {
            let mut values = Values::start(&MODEL_INFO);
            values.float64[var.slot] = f64::NAN;
            let e = build(&values).unwrap_err();
            // The message leads with the FMU variable and says what to set.
            assert!(
                e.message
                    .starts_with(&format!("`{}` = NaN: must be finite", var.name))
                    && e.message
                        .ends_with(&format!("set `{}` to a finite value", var.name)),
                "{}: {}",
                var.name,
                e.message
            );
        }
    }

    #[test]
    fn a_bad_parameter_is_refused_at_exit_initialization_naming_the_fmu_variable() {
        let mut i = Instance::<EhaPlantModel>::new("t", None, false).unwrap();
        i.set_float64(&[vr::STATIC_FRICTION], &[900.0]).unwrap(); // below coulombFriction
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        let e = i.exit_initialization_mode().unwrap_err();
        assert!(e.message.contains("`staticFriction`"), "{}", e.message);
        assert_eq!(i.mode(), fmi_export::instance::Mode::InitializationMode);
    }

    #[test]
    fn the_fmu_outputs_equal_the_plain_plant_bitwise_over_a_run() {
        let mut i = running(true);
        let mut params = PlantParameters::default();
        params.noise.enabled = true;
        let mut plant = Plant::new(params).unwrap();
        assert_eq!(bits(&read(&mut i)), bits(&outputs_of(&plant.outputs())));
        let mut moved = 0.0_f64;
        for k in 0..400 {
            let (u, f) = command(k);
            i.set_float64(&[vr::U, vr::F_EXT], &[u, f]).unwrap();
            i.do_step(k as f64 * 1e-3, 1e-3).unwrap();
            plant.set_external_force(f).unwrap();
            plant.advance(1e-3, u).unwrap();
            let o = plant.outputs();
            assert_eq!(bits(&read(&mut i)), bits(&outputs_of(&o)), "step {k}");
            moved = moved.max(o.position);
        }
        // The run did something: the carriage moved and the noise was on.
        assert!(moved > 0.01, "moved {moved}");
        assert_ne!(read(&mut i)[11], 0.0);
    }

    #[test]
    fn one_long_step_is_the_plants_advance_over_it() {
        let mut i = running(false);
        i.set_float64(&[vr::U], &[5.0]).unwrap();
        i.do_step(0.0, 0.05).unwrap();
        let mut plant = Plant::new(PlantParameters::default()).unwrap();
        plant.advance(0.05, 5.0).unwrap();
        assert_eq!(bits(&read(&mut i)), bits(&outputs_of(&plant.outputs())));
        assert!((i.time() - 0.05).abs() < 1e-15);
    }

    #[test]
    fn a_restored_or_deserialized_state_continues_bitwise() {
        let mut i = running(true);
        for k in 0..100 {
            let (u, f) = command(k);
            i.set_float64(&[vr::U, vr::F_EXT], &[u, f]).unwrap();
            i.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        }
        let snap = i.snapshot().unwrap();
        let bytes = Instance::<EhaPlantModel>::serialize(&snap);
        let run = |i: &mut Instance<EhaPlantModel>| -> Vec<u64> {
            let mut all = Vec::new();
            for k in 100..250 {
                let (u, f) = command(k);
                i.set_float64(&[vr::U, vr::F_EXT], &[u, f]).unwrap();
                i.do_step(k as f64 * 1e-3, 1e-3).unwrap();
                all.extend(bits(&read(i)));
            }
            all
        };
        let first = run(&mut i);
        i.restore(&snap);
        assert_eq!(run(&mut i), first, "restored");
        let mut j = running(true);
        j.restore(&Instance::<EhaPlantModel>::deserialize(&bytes).unwrap());
        assert_eq!(run(&mut j), first, "deserialized into another instance");
    }

    #[test]
    fn a_tunable_friction_change_applies_at_the_next_step_from_the_exact_state() {
        let mut i = running(false);
        let mut plant = Plant::new(PlantParameters::default()).unwrap();
        for k in 0..150 {
            let (u, _) = command(k);
            i.set_float64(&[vr::U], &[u]).unwrap();
            i.do_step(k as f64 * 1e-3, 1e-3).unwrap();
            plant.advance(1e-3, u).unwrap();
        }
        i.set_float64(
            &[vr::COULOMB_FRICTION, vr::STATIC_FRICTION],
            &[3000.0, 3000.0],
        )
        .unwrap();
        let mut words = [0.0; Plant::STATE_LEN];
        plant.export_state(&mut words);
        let mut retuned = Plant::new(PlantParameters {
            coulomb_friction: 3000.0,
            static_friction: 3000.0,
            ..PlantParameters::default()
        })
        .unwrap();
        retuned.import_state(&words).unwrap();
        let (u, _) = command(150);
        i.set_float64(&[vr::U], &[u]).unwrap();
        i.do_step(0.15, 1e-3).unwrap();
        retuned.advance(1e-3, u).unwrap();
        plant.advance(1e-3, u).unwrap();
        let got = read(&mut i);
        assert_eq!(bits(&got), bits(&outputs_of(&retuned.outputs())));
        assert_ne!(got[10], plant.outputs().friction_force);
    }

    #[test]
    fn a_non_finite_input_is_refused_naming_it_and_the_plant_is_unchanged() {
        let mut i = running(false);
        i.set_float64(&[vr::U], &[3.0]).unwrap();
        i.do_step(0.0, 1e-3).unwrap();
        let before = read(&mut i);
        i.set_float64(&[vr::F_EXT], &[f64::NAN]).unwrap();
        let e = i.do_step(1e-3, 1e-3).unwrap_err();
        assert!(e.message.contains("`F_ext`"), "{}", e.message);
        i.set_float64(&[vr::F_EXT, vr::U], &[0.0, f64::INFINITY])
            .unwrap();
        let e = i.do_step(1e-3, 1e-3).unwrap_err();
        assert!(e.message.contains("`u`"), "{}", e.message);
        assert_eq!(bits(&read(&mut i)), bits(&before));
        assert!((i.time() - 1e-3).abs() < 1e-15);
    }

    #[test]
    fn noise_is_off_by_default_and_one_white_sample_is_drawn_per_step() {
        let mut quiet = running(false);
        quiet.do_step(0.0, 1e-3).unwrap();
        assert_eq!(read(&mut quiet)[11], 0.0);
        // With noise, y - x is the noise output, and a new white sample comes with every
        // step however long (two steps of 1 ms or one of 2 ms: different sample counts).
        let mut a = running(true);
        let mut b = running(true);
        a.do_step(0.0, 1e-3).unwrap();
        a.do_step(1e-3, 1e-3).unwrap();
        b.do_step(0.0, 2e-3).unwrap();
        let (oa, ob) = (read(&mut a), read(&mut b));
        assert_eq!(oa[0] - oa[1], oa[11]);
        assert_ne!(oa[11], ob[11]);
    }

    #[test]
    fn the_seed_is_the_int64_bits_and_the_calculated_parameters_are_table_1() {
        let seed = MODEL_INFO.variable(vr::NOISE_SEED).unwrap();
        assert_eq!(seed.variability, Variability::Fixed);
        let mut values = Values::start(&MODEL_INFO);
        values[NOISE_SEED] = -1;
        assert_eq!(parameters_from(&values).noise.seed, u64::MAX);
        let mut i = Instance::<EhaPlantModel>::new("t", None, false).unwrap();
        let mut g = [0.0; 5];
        // The calibrated default's dead volume (0.484 A_p) makes the mid-stroke oil column
        // longer than Table 1's V_c = 0.5 A_p; with the long-rope plant's 0.4 A_p (the volume
        // the paper's nominal model implies) the calculated parameters are Table 1's.
        i.get_float64(&[vr::V_C], &mut g[..1]).unwrap();
        assert!(g[0] > 0.5 * 7.854e-3 * 1.05, "default V_c = {}", g[0]);
        i.set_float64(&[vr::DEAD_VOLUME], &[0.4 * 7.854e-3])
            .unwrap();
        i.get_float64(&[vr::M_P, vr::V_C, vr::A1, vr::A2, vr::B], &mut g)
            .unwrap();
        assert_eq!(g[0], 1300.0);
        assert!((g[1] - 0.5 * 7.854e-3).abs() < 1e-15, "V_c = {}", g[1]);
        // The paper's nominal model: a1 = -10874.8, a2 = -91.673, b = 591.52.
        assert!((g[2] + 10874.8).abs() < 0.1, "a1 = {}", g[2]);
        assert!((g[3] + 91.673).abs() < 1e-3, "a2 = {}", g[3]);
        assert!((g[4] - 591.52).abs() < 0.01, "b = {}", g[4]);
        assert_eq!(
            MODEL_INFO.variable(vr::NOISE_ENABLED).unwrap().start,
            Some(Start::Boolean(false))
        );
    }
}

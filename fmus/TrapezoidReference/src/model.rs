//! TrapezoidReference.fmu's model: the plant crate's [`ReferenceTrajectory`] (the paper's
//! reciprocating trapezoidal-velocity reference, Section IV.A) behind the generic FMI layer.
//!
//! The FMU's contract is written once, in the docs book: `docs/src/fmus/TrapezoidReference.md`
//! (also the FMU's `documentation/index.html`). The outputs are the trajectory sampled at the
//! communication point.
#![forbid(unsafe_code)]

use eha_plant::{ReferenceError, ReferenceParameters, ReferenceTrajectory};
use fmi_export::model::{Model, ModelInfo, Values};
use fmi_export::state::{StateReader, StateWriter};
use fmi_export::status::{Failure, Outcome, OK};

include!(concat!(env!("OUT_DIR"), "/TrapezoidReference.rs"));

/// A reference error as an FMI failure naming the FMU variables involved (each variable's
/// `field` in TrapezoidReference.toml).
fn reference_failure(e: &ReferenceError) -> Failure {
    use fmi_export::model::Requirement as R;
    match *e {
        ReferenceError::NotPositive { name, value } => {
            MODEL_INFO.requirement_failure(name, value, R::Positive, e)
        }
        ReferenceError::Negative { name, value } => {
            MODEL_INFO.requirement_failure(name, value, R::NonNegative, e)
        }
        _ => MODEL_INFO.parameter_failure(e, e.parameters()),
    }
}

/// The reference parameters the FMU parameters in `values` describe.
pub fn parameters_from(values: &Values) -> ReferenceParameters {
    ReferenceParameters {
        bottom: values[BOTTOM],
        stroke: values[STROKE],
        period: values[PERIOD],
        start_dwell: values[START_DWELL],
        move_time: values[MOVE_TIME],
        accel_time: values[ACCEL_TIME],
        top_dwell: values[TOP_DWELL],
    }
}

fn build(values: &mut Values) -> Result<ReferenceTrajectory, Failure> {
    let r = ReferenceTrajectory::new(parameters_from(values)).map_err(|e| reference_failure(&e))?;
    values[V_MAX] = r.max_velocity();
    values[A_MAX] = r.max_acceleration();
    Ok(r)
}

#[inline]
fn write_outputs(values: &mut Values, r: &ReferenceTrajectory, t: f64) {
    let s = r.sample(t);
    values[X_REF] = s.position;
    values[DX_REF] = s.velocity;
    values[DDX_REF] = s.acceleration;
    values[DDDX_REF] = s.jerk;
}

/// The TrapezoidReference model: the trajectory (once initialized) and the start time.
#[derive(Debug, Clone)]
pub struct TrapezoidReferenceModel {
    trajectory: Option<ReferenceTrajectory>,
    start_time: f64,
}

impl Model for TrapezoidReferenceModel {
    fn info() -> &'static ModelInfo {
        &MODEL_INFO
    }

    fn new(_values: &Values) -> Self {
        Self {
            trajectory: None,
            start_time: MODEL_INFO.default_start_time.unwrap_or(0.0),
        }
    }

    fn enter_initialization_mode(&mut self, start_time: f64) {
        self.start_time = start_time;
    }

    fn update(&mut self, values: &mut Values) -> Outcome {
        let r = build(values)?;
        write_outputs(values, &r, self.start_time);
        OK
    }

    /// The trajectory for new parameters (the reference has no tunable parameter today, so
    /// this runs only if one is added to the TOML).
    type Retuned = ReferenceTrajectory;

    fn retune(&self, values: &Values) -> Result<ReferenceTrajectory, Failure> {
        ReferenceTrajectory::new(parameters_from(values)).map_err(|e| reference_failure(&e))
    }

    fn apply_retuned(&mut self, trajectory: ReferenceTrajectory, values: &mut Values) {
        values[V_MAX] = trajectory.max_velocity();
        values[A_MAX] = trajectory.max_acceleration();
        self.trajectory = Some(trajectory);
    }

    fn exit_initialization_mode(&mut self, values: &mut Values, start_time: f64) -> Outcome {
        let r = build(values)?;
        write_outputs(values, &r, start_time);
        self.start_time = start_time;
        self.trajectory = Some(r);
        OK
    }

    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Outcome {
        let r = self
            .trajectory
            .as_ref()
            .ok_or_else(|| Failure::error("the reference is not initialized"))?;
        write_outputs(values, r, t + h);
        OK
    }

    const STATE_VERSION: u32 = 1;

    fn save_state(&self, w: &mut StateWriter) {
        w.f64(self.start_time);
        w.bool(self.trajectory.is_some());
    }

    fn load_state(values: &Values, r: &mut StateReader) -> Result<Self, Failure> {
        let start_time = r.f64()?;
        if !start_time.is_finite() {
            return Err(Failure::error(
                "serialized FMU state: start time is not finite",
            ));
        }
        let trajectory = if r.bool()? {
            Some(
                ReferenceTrajectory::new(parameters_from(values))
                    .map_err(|e| reference_failure(&e))?,
            )
        } else {
            None
        };
        Ok(Self {
            trajectory,
            start_time,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_export::instance::Instance;

    fn sample(i: &mut Instance<TrapezoidReferenceModel>) -> [f64; 4] {
        let mut out = [0.0; 4];
        i.get_float64(
            &[vr::X_REF, vr::DX_REF, vr::DDX_REF, vr::DDDX_REF],
            &mut out,
        )
        .unwrap();
        out
    }

    #[test]
    fn the_declared_start_values_are_the_reference_defaults() {
        assert_eq!(
            parameters_from(&Values::start(&MODEL_INFO)),
            ReferenceParameters::default()
        );
    }

    #[test]
    fn the_outputs_are_the_trajectory_at_every_communication_point() {
        let r = ReferenceTrajectory::default();
        let mut i = Instance::<TrapezoidReferenceModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.7, None).unwrap();
        let s = r.sample(0.7);
        // Already in Initialization Mode, at the start time: mid acceleration ramp.
        assert_eq!(
            sample(&mut i),
            [s.position, s.velocity, s.acceleration, s.jerk]
        );
        i.exit_initialization_mode().unwrap();
        let mut t = 0.7;
        for k in 0..6000 {
            let h = if k % 3 == 0 { 1e-3 } else { 2.5e-3 };
            i.do_step(t, h).unwrap();
            t += h;
            let s = r.sample(t);
            assert_eq!(
                sample(&mut i),
                [s.position, s.velocity, s.acceleration, s.jerk],
                "t = {t}"
            );
        }
    }

    #[test]
    fn cruise_speed_and_ramp_acceleration_are_the_papers() {
        let mut i = Instance::<TrapezoidReferenceModel>::new("t", None, false).unwrap();
        let mut g = [0.0; 2];
        i.get_float64(&[vr::V_MAX, vr::A_MAX], &mut g).unwrap();
        assert!((g[0] - 2.0 / 3.0).abs() < 1e-12, "v_max = {}", g[0]);
        assert!((g[1] - 4.0 / 3.0).abs() < 1e-12, "a_max = {}", g[1]);
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        i.do_step(0.0, 1.5).unwrap(); // cruise of the rise: 0.5 s dwell + 0.5 s ramp + 0.5 s
        let [x, v, a, j] = sample(&mut i);
        assert!((v - 2.0 / 3.0).abs() < 1e-12 && a == 0.0 && j == 0.0);
        // x = a_max ta^2 / 2 + v_max (1.5 - 1.0) = 1/6 + 1/3.
        assert!((x - 0.5).abs() < 1e-12, "x = {x}");
    }

    #[test]
    fn inconsistent_parameters_are_refused_naming_the_fmu_variables() {
        let mut i = Instance::<TrapezoidReferenceModel>::new("t", None, false).unwrap();
        i.set_float64(&[vr::ACCEL_TIME], &[1.5]).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        let e = i.exit_initialization_mode().unwrap_err();
        assert!(
            e.message.contains("`accelTime`") && e.message.contains("`moveTime`"),
            "{}",
            e.message
        );
    }

    #[test]
    fn a_restored_state_reports_the_same_time_and_sample() {
        let mut i = Instance::<TrapezoidReferenceModel>::new("t", None, false).unwrap();
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        i.do_step(0.0, 2.2).unwrap();
        let snap = i.snapshot().unwrap();
        let bytes = Instance::<TrapezoidReferenceModel>::serialize(&snap);
        let at = sample(&mut i);
        i.do_step(2.2, 1.0).unwrap();
        assert_ne!(sample(&mut i), at);
        i.restore(&Instance::<TrapezoidReferenceModel>::deserialize(&bytes).unwrap());
        assert_eq!(sample(&mut i), at);
        i.do_step(2.2, 1.0).unwrap();
        assert_eq!(i.time(), 3.2);
    }
}

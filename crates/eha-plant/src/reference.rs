//! Reference trajectory: reciprocating motion with a trapezoidal velocity
//! profile (paper Section IV.A: 1 m maximum stroke, 5 s cycle).
//!
//! One cycle (defaults in brackets), `t` taken modulo the period:
//!
//! | phase          | duration                     | motion                      |
//! |----------------|------------------------------|-----------------------------|
//! | bottom dwell   | `start_dwell` [0.5 s]        | rest at `bottom` [0 m]      |
//! | rise           | `move_time` [2.0 s]          | `bottom` -> `bottom+stroke` |
//! | top dwell      | `top_dwell` [0.5 s]          | rest at the top [1 m]       |
//! | fall           | `move_time` [2.0 s]          | back to `bottom`            |
//! | bottom dwell   | the rest of `period` [0 s]   | rest at `bottom`            |
//!
//! Each move accelerates at a constant rate for `accel_time` [0.5 s], cruises,
//! and decelerates for `accel_time`: peak speed `stroke / (move_time -
//! accel_time)` = 0.667 m/s and acceleration 1.333 m/s^2 with the defaults. The
//! peak speed needs a pump speed of about 308 rad/s plus about 28 rad/s for the
//! leakage at the holding pressure, i.e. 80 % of the default 4000 rpm motor limit
//! (see [`crate::PlantParameters::max_pump_speed`]).
//!
//! Position and velocity are continuous, acceleration is piecewise constant.
//! The jerk is therefore zero inside every phase, with Dirac impulses at the
//! phase switches (weights `+a`, `-a`, `-a`, `+a` at the four corners of the
//! rise, the opposite signs for the fall). [`ReferenceSample::jerk`] is the
//! piecewise (impulse-free) value, i.e. always 0; the impulses are listed by
//! [`ReferenceTrajectory::jerk_impulses`]. At a switching instant the sample is
//! right-continuous (the value of the phase that starts there). For `t < 0` the
//! reference rests at `bottom`.

use thiserror::Error;

/// One sample of the reference: `x_d` and its derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceSample {
    /// Desired position x_d \[m\].
    pub position: f64,
    /// Desired velocity [m/s].
    pub velocity: f64,
    /// Desired acceleration [m/s^2].
    pub acceleration: f64,
    /// Piecewise jerk [m/s^3]: 0 for a trapezoidal velocity profile (the
    /// impulses at phase switches are not included, see the module docs).
    pub jerk: f64,
}

/// Shape of the reciprocating trapezoidal-velocity reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceParameters {
    /// Lower end of the motion \[m\]. Default 0 (the plant's bottom dwell position).
    pub bottom: f64,
    /// Travel of one move \[m\]. Paper: 1 m.
    pub stroke: f64,
    /// Cycle period \[s\]. Paper: 5 s.
    pub period: f64,
    /// Rest at the bottom before the rise, at the start of each cycle \[s\]. Default 0.5 s.
    pub start_dwell: f64,
    /// Duration of the rise and of the fall \[s\]. Default 2.0 s.
    pub move_time: f64,
    /// Duration of the acceleration (and of the deceleration) ramp of one move
    /// \[s\]. Default 0.5 s; must not exceed `move_time / 2`.
    pub accel_time: f64,
    /// Rest at the top between rise and fall \[s\]. Default 0.5 s.
    pub top_dwell: f64,
}

impl Default for ReferenceParameters {
    fn default() -> Self {
        Self {
            bottom: 0.0,
            stroke: 1.0,
            period: 5.0,
            start_dwell: 0.5,
            move_time: 2.0,
            accel_time: 0.5,
            top_dwell: 0.5,
        }
    }
}

/// Invalid reference parameters.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ReferenceError {
    #[error("reference parameter `{name}` must be finite")]
    NotFinite { name: &'static str },
    #[error("reference parameter `{name}` must be > 0 (got {value})")]
    NotPositive { name: &'static str, value: f64 },
    #[error("reference parameter `{name}` must be >= 0 (got {value})")]
    Negative { name: &'static str, value: f64 },
    #[error("reference `accel_time` ({accel_time} s) exceeds half of `move_time` ({move_time} s)")]
    AccelTooLong { accel_time: f64, move_time: f64 },
    #[error("reference phases ({needed} s) do not fit into `period` ({period} s)")]
    PhasesExceedPeriod { needed: f64, period: f64 },
}

impl ReferenceError {
    /// The parameters this error is about, by their [`ReferenceParameters`] field names.
    pub fn parameters(&self) -> impl Iterator<Item = &'static str> {
        let (first, second) = match *self {
            Self::NotFinite { name }
            | Self::NotPositive { name, .. }
            | Self::Negative { name, .. } => (Some(name), None),
            Self::AccelTooLong { .. } => (Some("accel_time"), Some("move_time")),
            Self::PhasesExceedPeriod { .. } => (Some("period"), None),
        };
        first.into_iter().chain(second)
    }
}

impl ReferenceParameters {
    /// Checks the parameters; the error names the offending field.
    pub fn validate(&self) -> Result<(), ReferenceError> {
        let fields = [
            ("bottom", self.bottom),
            ("stroke", self.stroke),
            ("period", self.period),
            ("start_dwell", self.start_dwell),
            ("move_time", self.move_time),
            ("accel_time", self.accel_time),
            ("top_dwell", self.top_dwell),
        ];
        for (name, value) in fields {
            if !value.is_finite() {
                return Err(ReferenceError::NotFinite { name });
            }
        }
        for (name, value) in [
            ("stroke", self.stroke),
            ("period", self.period),
            ("move_time", self.move_time),
            ("accel_time", self.accel_time),
        ] {
            if value <= 0.0 {
                return Err(ReferenceError::NotPositive { name, value });
            }
        }
        for (name, value) in [
            ("start_dwell", self.start_dwell),
            ("top_dwell", self.top_dwell),
        ] {
            if value < 0.0 {
                return Err(ReferenceError::Negative { name, value });
            }
        }
        if self.accel_time > 0.5 * self.move_time {
            return Err(ReferenceError::AccelTooLong {
                accel_time: self.accel_time,
                move_time: self.move_time,
            });
        }
        let needed = self.start_dwell + 2.0 * self.move_time + self.top_dwell;
        if needed > self.period {
            return Err(ReferenceError::PhasesExceedPeriod {
                needed,
                period: self.period,
            });
        }
        Ok(())
    }
}

/// The reciprocating trapezoidal-velocity reference; cheap to copy, no state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceTrajectory {
    p: ReferenceParameters,
    v_max: f64,
    a_max: f64,
}

impl Default for ReferenceTrajectory {
    fn default() -> Self {
        Self::new(ReferenceParameters::default()).expect("default reference parameters are valid")
    }
}

impl ReferenceTrajectory {
    /// Builds the trajectory after validating `params`.
    pub fn new(params: ReferenceParameters) -> Result<Self, ReferenceError> {
        params.validate()?;
        let v_max = params.stroke / (params.move_time - params.accel_time);
        Ok(Self {
            p: params,
            v_max,
            a_max: v_max / params.accel_time,
        })
    }

    /// The parameters.
    pub fn parameters(&self) -> &ReferenceParameters {
        &self.p
    }

    /// Cruise speed [m/s].
    pub fn max_velocity(&self) -> f64 {
        self.v_max
    }

    /// Magnitude of the ramp acceleration [m/s^2].
    pub fn max_acceleration(&self) -> f64 {
        self.a_max
    }

    /// Start of the rise, of the top dwell, of the fall and of the final bottom
    /// dwell within one cycle \[s\].
    pub fn phase_starts(&self) -> [f64; 4] {
        let rise = self.p.start_dwell;
        let top = rise + self.p.move_time;
        let fall = top + self.p.top_dwell;
        [rise, top, fall, fall + self.p.move_time]
    }

    /// Times within one cycle \[s\] and weights [m/s^2] of the jerk impulses
    /// (acceleration jumps). Coincident corners (`accel_time == move_time/2`)
    /// appear as two entries at the same time.
    pub fn jerk_impulses(&self) -> [(f64, f64); 8] {
        let [rise, _, fall, _] = self.phase_starts();
        let (t, ta, a) = (self.p.move_time, self.p.accel_time, self.a_max);
        [
            (rise, a),
            (rise + ta, -a),
            (rise + t - ta, -a),
            (rise + t, a),
            (fall, -a),
            (fall + ta, a),
            (fall + t - ta, a),
            (fall + t, -a),
        ]
    }

    /// Position, velocity and acceleration of one move from 0 to `stroke`, at
    /// time `tau` in [0, move_time].
    #[inline]
    fn move_profile(&self, tau: f64) -> (f64, f64, f64) {
        let (t, ta, a, vm) = (self.p.move_time, self.p.accel_time, self.a_max, self.v_max);
        if tau < ta {
            (0.5 * a * tau * tau, a * tau, a)
        } else if tau < t - ta {
            (0.5 * a * ta * ta + vm * (tau - ta), vm, 0.0)
        } else if tau < t {
            let r = t - tau;
            (self.p.stroke - 0.5 * a * r * r, a * r, -a)
        } else {
            (self.p.stroke, 0.0, 0.0)
        }
    }

    /// The reference at time `t` \[s\].
    pub fn sample(&self, t: f64) -> ReferenceSample {
        let bottom = self.p.bottom;
        if t.is_nan() || t < 0.0 {
            return ReferenceSample {
                position: bottom,
                ..ReferenceSample::default()
            };
        }
        let tc = t.rem_euclid(self.p.period);
        let [rise, top, fall, end] = self.phase_starts();
        let (x, v, a) = if tc < rise {
            (0.0, 0.0, 0.0)
        } else if tc < top {
            self.move_profile(tc - rise)
        } else if tc < fall {
            (self.p.stroke, 0.0, 0.0)
        } else if tc < end {
            let (x, v, a) = self.move_profile(tc - fall);
            (self.p.stroke - x, -v, -a)
        } else {
            (0.0, 0.0, 0.0)
        };
        ReferenceSample {
            position: bottom + x,
            velocity: v,
            acceleration: a,
            jerk: 0.0,
        }
    }
}

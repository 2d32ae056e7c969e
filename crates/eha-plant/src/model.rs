//! The EHA plant: equations, fixed-step RK4 integration, outputs and state
//! export. See the [module docs](super) for the physics.

use super::integrator::{self, Counters, Memory};
use super::noise::Xoshiro256PlusPlus;
use super::params::{Integrator, ParameterError, PlantParameters};
use thiserror::Error;

/// Number of continuous states.
pub const NUM_STATES: usize = 7;

/// Continuous state vector, indexed by the constants in [`idx`].
pub type StateVector = [f64; NUM_STATES];

/// Indices into [`StateVector`].
pub mod idx {
    /// Carriage (piston) position x_p \[m\].
    pub const X: usize = 0;
    /// Carriage velocity [m/s].
    pub const V: usize = 1;
    /// Chamber A (lifting side) pressure [Pa, gauge].
    pub const PA: usize = 2;
    /// Chamber B pressure [Pa, gauge].
    pub const PB: usize = 3;
    /// Pump (motor) speed [rad/s]. With `speed_time_constant == 0` it is not
    /// integrated but set to `sat(K_a u)` after every step.
    pub const OMEGA: usize = 4;
    /// Height of the hanging load above the unloaded floor surface \[m\]
    /// (negative while it compresses the landing pad).
    pub const Z: usize = 5;
    /// Load velocity [m/s].
    pub const ZD: usize = 6;
}

/// Errors of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum PlantError {
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    #[error("step size dt must be finite and >= 0 (got {0})")]
    InvalidStep(f64),
    #[error("input `{name}` must be finite (got {value})")]
    InvalidInput { name: &'static str, value: f64 },
    #[error("state vector has length {got}, expected {expected}")]
    StateLength { expected: usize, got: usize },
    #[error("state element {index} is invalid: {reason}")]
    InvalidState { index: usize, reason: &'static str },
    #[error("integration produced a non-finite state at t = {time} s; state left unchanged")]
    NonFinite { time: f64 },
    #[error(
        "the adaptive integrator needed more than {} steps for the step from t = {time} s; \
         state left unchanged",
        integrator::MAX_STEPS
    )]
    StepBudget { time: f64 },
}

impl PlantError {
    /// The parameter or input this error is about, by its [`PlantParameters`] field name (or
    /// the input's name), if any.
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Parameter(p) => Some(p.name()),
            Self::InvalidInput { name, .. } => Some(name),
            _ => None,
        }
    }
}

/// Forces, flows and other algebraic quantities at one state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Auxiliary {
    /// Pump speed used [rad/s].
    pub pump_speed: f64,
    /// Pump flow from B to A, D_p w [m^3/s].
    pub pump_flow: f64,
    /// Load pressure p_L = p_A - p_B \[Pa\].
    pub load_pressure: f64,
    /// Chamber volumes [m^3] (floored at 10 % of the dead volume).
    pub volume_a: f64,
    pub volume_b: f64,
    /// Internal leakage A to B [m^3/s].
    pub internal_leakage_flow: f64,
    /// Make-up check valve flows into A and B [m^3/s] (>= 0).
    pub check_flow_a: f64,
    pub check_flow_b: f64,
    /// Net relief flow from A to B [m^3/s] (negative: B to A).
    pub relief_flow: f64,
    /// Flushing flow out of A and B to tank [m^3/s] (>= 0).
    pub flushing_flow_a: f64,
    pub flushing_flow_b: f64,
    /// Rope tension \[N\] (>= 0), the external load force F_L on the carriage
    /// apart from gravity.
    pub rope_tension: f64,
    /// Floor contact force on the load \[N\] (>= 0).
    pub floor_force: f64,
    /// Friction force f_f on the carriage \[N\], opposing the velocity.
    pub friction_force: f64,
    /// End-stop force on the carriage \[N\] (+: pushes towards +x).
    pub end_stop_force: f64,
    /// Total load force F_L of eq. (3) \[N\]: `A_p p_L - m_c a - f_f` =
    /// rope tension - carriage weight component - end stop - external force.
    pub load_force: f64,
    /// Carriage acceleration [m/s^2].
    pub acceleration: f64,
}

/// Right-hand side of the plant equations: derivatives and algebraic values
/// at state `s` with input `u` \[V\] and external force `f_ext` [N, +x].
#[inline]
pub fn evaluate(
    p: &PlantParameters,
    s: &StateVector,
    u: f64,
    f_ext: f64,
) -> (StateVector, Auxiliary) {
    evaluate_with(p, s, u, f_ext, Physical)
}

/// The switches of the plant: each contact or valve whose force or flow changes its
/// formula at a threshold (`max(0, ...)`), by its bit in a [`Sides`] mask.
pub(crate) mod switch {
    /// Rope taut (stretched and pulling).
    pub const ROPE: usize = 0;
    /// Load on the floor pad (compressed and pushing).
    pub const FLOOR: usize = 1;
    /// Carriage in the lower end stop (penetrating and pushing).
    pub const STOP_LO: usize = 2;
    /// Carriage in the upper end stop.
    pub const STOP_HI: usize = 3;
    /// Make-up check valve into A open.
    pub const CHECK_A: usize = 4;
    /// Make-up check valve into B open.
    pub const CHECK_B: usize = 5;
    /// Relief A to B open.
    pub const RELIEF_AB: usize = 6;
    /// Relief B to A open.
    pub const RELIEF_BA: usize = 7;
    /// Flushing relief of A open.
    pub const FLUSH_A: usize = 8;
    /// Flushing relief of B open.
    pub const FLUSH_B: usize = 9;
    /// Number of switches.
    pub const COUNT: usize = 10;
}

/// Which side of each switch the right-hand side takes.
pub(crate) trait Sides: Copy {
    /// Whether switch `k` is on, given whether its physical condition holds.
    fn on(self, k: usize, condition: bool) -> bool;
}

/// Every switch on its physical side (the plain equations; [`evaluate`]).
#[derive(Clone, Copy)]
pub(crate) struct Physical;

impl Sides for Physical {
    #[inline(always)]
    fn on(self, _k: usize, condition: bool) -> bool {
        condition
    }
}

/// Every switch held on the side of its bit, whatever the state (the smooth
/// right-hand side one adaptive step integrates; see `integrator`).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub(crate) struct Latched(pub u32);

impl Sides for Latched {
    #[inline(always)]
    fn on(self, k: usize, _condition: bool) -> bool {
        (self.0 >> k) & 1 == 1
    }
}

/// The switching functions at state `s`: `g[k] > 0` exactly where switch `k` is on
/// (each a length or a pressure; a switch that cannot act, e.g. the flushing valve
/// without conductance, is -1).
#[inline]
pub(crate) fn switching_functions(p: &PlantParameters, s: &StateVector) -> [f64; switch::COUNT] {
    use switch::*;
    let mut g = [-1.0; COUNT];
    let (x, v, pa, pb) = (s[idx::X], s[idx::V], s[idx::PA], s[idx::PB]);
    if p.load_mass > 0.0 {
        let (z, zd) = (s[idx::Z], s[idx::ZD]);
        let stretch = x - p.rope_pickup_position - z;
        g[ROPE] = stretch.min(stretch + p.rope_damping / p.rope_stiffness * (v - zd));
        g[FLOOR] = (-z).min(-z - p.floor_damping / p.floor_stiffness * zd);
    }
    let (lo, hi) = p.end_stops();
    let c = p.end_stop_damping / p.end_stop_stiffness;
    g[STOP_LO] = (lo - x).min(lo - x - c * v);
    g[STOP_HI] = (x - hi).min(x - hi + c * v);
    g[CHECK_A] = p.charge_pressure - pa;
    g[CHECK_B] = p.charge_pressure - pb;
    let pl = pa - pb;
    g[RELIEF_AB] = pl - p.relief_pressure;
    g[RELIEF_BA] = -pl - p.relief_pressure;
    if p.flushing_conductance > 0.0 {
        g[FLUSH_A] = pa - p.flushing_pressure;
        g[FLUSH_B] = pb - p.flushing_pressure;
    }
    g
}

/// The mask of the switches that are on at `s` (`g > 0`).
#[inline]
pub(crate) fn physical_sides(p: &PlantParameters, s: &StateVector) -> Latched {
    let g = switching_functions(p, s);
    let mut bits = 0;
    for (k, gk) in g.iter().enumerate() {
        if *gk > 0.0 {
            bits |= 1 << k;
        }
    }
    Latched(bits)
}

/// The right-hand side with each switch on the side `sides` gives it.
#[inline(always)]
pub(crate) fn evaluate_with<S: Sides>(
    p: &PlantParameters,
    s: &StateVector,
    u: f64,
    f_ext: f64,
    sides: S,
) -> (StateVector, Auxiliary) {
    use switch::*;
    let x = s[idx::X];
    let v = s[idx::V];
    let pa = s[idx::PA];
    let pb = s[idx::PB];
    let area = p.piston_area;
    let beta = p.bulk_modulus;

    // Pump: speed loop, eq. (2) with a first-order lag and a speed limit.
    let w_cmd = (p.control_gain * u).clamp(-p.max_pump_speed, p.max_pump_speed);
    let (w, dw) = if p.speed_time_constant > 0.0 {
        let w = s[idx::OMEGA];
        (w, (w_cmd - w) / p.speed_time_constant)
    } else {
        (w_cmd, 0.0)
    };
    let q_pump = p.pump_displacement * w;

    // Chamber volumes.
    let (va, vb) = p.chamber_volumes(x);
    let v_floor = 0.1 * p.dead_volume;
    let va = va.max(v_floor);
    let vb = vb.max(v_floor);

    // Valves and leakage: one-way flows `G max(0, dp)`, each a switch.
    let one_way = |k: usize, g: f64, dp: f64| {
        if sides.on(k, dp > 0.0) {
            g * dp
        } else {
            0.0
        }
    };
    let pl = pa - pb;
    let q_int = p.leakage_coefficient * pl;
    let q_ext_a = p.external_leakage * pa;
    let q_ext_b = p.external_leakage * pb;
    let q_chk_a = one_way(CHECK_A, p.check_valve_conductance, p.charge_pressure - pa);
    let q_chk_b = one_way(CHECK_B, p.check_valve_conductance, p.charge_pressure - pb);
    let q_rel = one_way(RELIEF_AB, p.relief_conductance, pl - p.relief_pressure)
        - one_way(RELIEF_BA, p.relief_conductance, -pl - p.relief_pressure);
    let (q_fl_a, q_fl_b) = if p.flushing_conductance > 0.0 {
        // Shuttle: weight 1 on the lower-pressure side.
        let w_a = 0.5 * (1.0 - crate::portable::tanh(pl / p.flushing_shift_pressure));
        let g = p.flushing_conductance;
        (
            one_way(FLUSH_A, g * w_a, pa - p.flushing_pressure),
            one_way(FLUSH_B, g * (1.0 - w_a), pb - p.flushing_pressure),
        )
    } else {
        (0.0, 0.0)
    };
    let dpa = beta / va * (q_pump - area * v - q_int - q_ext_a + q_chk_a - q_rel - q_fl_a);
    let dpb = beta / vb * (-q_pump + area * v + q_int - q_ext_b + q_chk_b + q_rel - q_fl_b);

    // Friction: Stribeck curve times tanh-smoothed sign, plus viscous.
    let vs = v / p.stribeck_velocity;
    let f_fric = (p.coulomb_friction
        + (p.static_friction - p.coulomb_friction) * crate::portable::exp(-vs * vs))
        * crate::portable::tanh(v / p.friction_smoothing_velocity)
        + p.viscous_friction * v;

    // End stops: one-sided spring-damper, pushing only.
    let (lo, hi) = p.end_stops();
    let push_lo = p.end_stop_stiffness * (lo - x) - p.end_stop_damping * v;
    let push_hi = p.end_stop_stiffness * (x - hi) + p.end_stop_damping * v;
    let f_stop = if sides.on(STOP_LO, x < lo && push_lo > 0.0) {
        push_lo
    } else if sides.on(STOP_HI, x > hi && push_hi > 0.0) {
        -push_hi
    } else {
        0.0
    };

    // Rope and hanging load.
    let (tension, f_floor, dz, dzd) = if p.load_mass > 0.0 {
        let z = s[idx::Z];
        let zd = s[idx::ZD];
        let stretch = x - p.rope_pickup_position - z;
        let pull = p.rope_stiffness * stretch + p.rope_damping * (v - zd);
        let tension = if sides.on(ROPE, stretch > 0.0 && pull > 0.0) {
            pull
        } else {
            0.0
        };
        let push = -p.floor_stiffness * z - p.floor_damping * zd;
        let f_floor = if sides.on(FLOOR, z < 0.0 && push > 0.0) {
            push
        } else {
            0.0
        };
        let zdd = (tension + f_floor) / p.load_mass - p.gravity;
        (tension, f_floor, zd, zdd)
    } else {
        (0.0, 0.0, 0.0, 0.0)
    };

    let f_grav = p.carriage_mass * p.gravity * p.carriage_gravity_factor;
    let load_force = tension - f_grav - f_stop - f_ext - p.spring_force(x);
    let acc = (area * pl - load_force - f_fric) / p.carriage_mass;

    let mut d = [0.0; NUM_STATES];
    d[idx::X] = v;
    d[idx::V] = acc;
    d[idx::PA] = dpa;
    d[idx::PB] = dpb;
    d[idx::OMEGA] = dw;
    d[idx::Z] = dz;
    d[idx::ZD] = dzd;
    let aux = Auxiliary {
        pump_speed: w,
        pump_flow: q_pump,
        load_pressure: pl,
        volume_a: va,
        volume_b: vb,
        internal_leakage_flow: q_int,
        check_flow_a: q_chk_a,
        check_flow_b: q_chk_b,
        relief_flow: q_rel,
        flushing_flow_a: q_fl_a,
        flushing_flow_b: q_fl_b,
        rope_tension: tension,
        floor_force: f_floor,
        friction_force: f_fric,
        end_stop_force: f_stop,
        load_force,
        acceleration: acc,
    };
    (d, aux)
}

/// Everything the plant reports at the current instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantOutputs {
    /// Time \[s\].
    pub time: f64,
    /// Measured displacement y = x_p + noise \[m\] (the only signal the paper's
    /// controller sees).
    pub measured_position: f64,
    /// Noise part of `measured_position` \[m\].
    pub measurement_noise: f64,
    /// True carriage position x_p \[m\].
    pub position: f64,
    /// True velocity [m/s].
    pub velocity: f64,
    /// True acceleration [m/s^2].
    pub acceleration: f64,
    /// Load pressure p_L = p_A - p_B \[Pa\].
    pub load_pressure: f64,
    /// Chamber A pressure \[Pa\].
    pub pressure_a: f64,
    /// Chamber B pressure \[Pa\].
    pub pressure_b: f64,
    /// Pump speed [rad/s].
    pub pump_speed: f64,
    /// Pump flow B to A [m^3/s].
    pub pump_flow: f64,
    /// Rope tension \[N\].
    pub rope_tension: f64,
    /// Total load force F_L of eq. (3) \[N\].
    pub load_force: f64,
    /// Friction force f_f \[N\].
    pub friction_force: f64,
    /// End-stop force \[N\].
    pub end_stop_force: f64,
    /// Hanging load height above the unloaded floor \[m\].
    pub load_position: f64,
    /// Hanging load velocity [m/s].
    pub load_velocity: f64,
    /// Floor contact force on the load \[N\].
    pub floor_force: f64,
    /// Net relief flow A to B [m^3/s].
    pub relief_flow: f64,
    /// Make-up check valve flow into A plus into B [m^3/s].
    pub check_flow: f64,
}

/// Format tag in element 0 of an exported state (2: with the adaptive
/// integrator's memory).
const STATE_FORMAT: f64 = 2.0;

/// The adaptive integrator's work counters, kept out of the plant's equality
/// (they are not part of its state).
#[derive(Debug, Clone, Copy, Default)]
struct Work(Counters);

impl PartialEq for Work {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The electro-hydraulic actuator with its rope-and-pulley load.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    params: PlantParameters,
    s: StateVector,
    t: f64,
    u: f64,
    f_ext: f64,
    white: f64,
    rng: Xoshiro256PlusPlus,
    memory: Memory,
    work: Work,
}

impl Plant {
    /// Length of the vector written by [`Plant::export_state`]:
    /// `[format=2, t, x, v, p_A, p_B, w, z, z', white noise sample, u, f_ext,
    /// rng word 0 low 32 bits, word 0 high 32 bits, ..., word 3 high,
    /// next step size, step-size controller error memory, switch sides (bit
    /// mask)]`: the last three are the memory of [`Integrator::DormandPrince`].
    pub const STATE_LEN: usize = 12 + 8 + 3;

    /// A plant at its initial state (see [`Plant::reset`]).
    pub fn new(params: PlantParameters) -> Result<Self, PlantError> {
        params.validate()?;
        let mut plant = Self {
            params,
            s: [0.0; NUM_STATES],
            t: 0.0,
            u: 0.0,
            f_ext: 0.0,
            white: 0.0,
            rng: Xoshiro256PlusPlus::from_seed(params.noise.seed),
            memory: Memory::fresh(&params, &[0.0; NUM_STATES]),
            work: Work::default(),
        };
        plant.reset();
        Ok(plant)
    }

    /// Back to t = 0: carriage at rest at `initial_position`, load in static
    /// equilibrium on the rope and/or floor, pump at rest, pressures holding the
    /// carriage with the low side at `initial_low_pressure`; the noise generator
    /// reseeded and the first output sample drawn.
    pub fn reset(&mut self) {
        let p = &self.params;
        let x0 = p.initial_position;
        let g = p.gravity;
        let (z0, tension) = if p.load_mass > 0.0 {
            let w = p.load_mass * g;
            let d = x0 - p.rope_pickup_position;
            let z_hang = d - w / p.rope_stiffness;
            if z_hang >= 0.0 {
                (z_hang, w)
            } else {
                let z_both = (p.rope_stiffness * d - w) / (p.rope_stiffness + p.floor_stiffness);
                if d - z_both > 0.0 {
                    (z_both, p.rope_stiffness * (d - z_both))
                } else {
                    (-w / p.floor_stiffness, 0.0)
                }
            }
        } else {
            (0.0, 0.0)
        };
        let f_grav = p.carriage_mass * g * p.carriage_gravity_factor;
        let pl0 = (tension - f_grav - p.spring_force(x0)) / p.piston_area;
        let low = p.initial_low_pressure;
        let (pa, pb) = if pl0 >= 0.0 {
            (low + pl0, low)
        } else {
            (low, low - pl0)
        };
        let mut s = [0.0; NUM_STATES];
        s[idx::X] = x0;
        s[idx::PA] = pa;
        s[idx::PB] = pb;
        s[idx::Z] = z0;
        self.s = s;
        self.t = 0.0;
        self.u = 0.0;
        self.f_ext = 0.0;
        self.rng = Xoshiro256PlusPlus::from_seed(p.noise.seed);
        self.white = p.noise.draw_white(&mut self.rng);
        self.memory = Memory::fresh(p, &self.s);
    }

    /// Work of the adaptive integrator since this plant was made (steps,
    /// rejections, events, right-hand side evaluations; not part of the state).
    pub fn integrator_counters(&self) -> Counters {
        self.work.0
    }

    /// The parameters.
    pub fn parameters(&self) -> &PlantParameters {
        &self.params
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Current continuous state.
    pub fn state(&self) -> &StateVector {
        &self.s
    }

    /// Overwrites the continuous state (e.g. to start from a chosen operating
    /// point). Time, input and noise are kept; the adaptive integrator starts
    /// afresh (first step size, switches on their sides at `s`).
    pub fn set_state(&mut self, s: StateVector) -> Result<(), PlantError> {
        for (index, v) in s.iter().enumerate() {
            if !v.is_finite() {
                return Err(PlantError::InvalidState {
                    index,
                    reason: "not finite",
                });
            }
        }
        self.s = s;
        self.memory = Memory::fresh(&self.params, &self.s);
        Ok(())
    }

    /// Additional external force on the carriage along +x \[N\], held until
    /// changed (a disturbance input; default 0).
    pub fn set_external_force(&mut self, f: f64) -> Result<(), PlantError> {
        if !f.is_finite() {
            return Err(PlantError::InvalidInput {
                name: "external_force",
                value: f,
            });
        }
        self.f_ext = f;
        Ok(())
    }

    /// Derivatives at state `s` with input `u` (and the current external force).
    pub fn derivatives(&self, s: &StateVector, u: f64) -> StateVector {
        evaluate(&self.params, s, u, self.f_ext).0
    }

    /// Integrates from `t` to `t + dt` with the control input `u` \[V\] held
    /// constant (zero-order hold), landing exactly on `t + dt`, with the
    /// [`PlantParameters::integrator`]: adaptive Dormand-Prince 5(4) with
    /// located switch events (default), or classic RK4 with `n = ceil(dt /
    /// max_step)` equal substeps `dt / n`. A new measurement-noise sample is
    /// drawn at the end if `dt > 0`; `dt == 0` only latches `u`. On a
    /// non-finite result (or, adaptive, more than
    /// [`MAX_STEPS`](crate::integrator::MAX_STEPS) steps) the plant is left
    /// unchanged.
    pub fn advance(&mut self, dt: f64, u: f64) -> Result<(), PlantError> {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(PlantError::InvalidStep(dt));
        }
        if !u.is_finite() {
            return Err(PlantError::InvalidInput {
                name: "u",
                value: u,
            });
        }
        let p = &self.params;
        let lag = p.speed_time_constant > 0.0;
        if dt == 0.0 {
            self.u = u;
            if !lag {
                self.s[idx::OMEGA] =
                    (p.control_gain * u).clamp(-p.max_pump_speed, p.max_pump_speed);
            }
            return Ok(());
        }
        let f = self.f_ext;
        let mut s = self.s;
        let mut memory = self.memory;
        let t_new = self.t + dt;
        match p.integrator {
            Integrator::Rk4 => {
                let n = ((dt / p.max_step) * (1.0 - 1e-12)).ceil().max(1.0);
                let steps = n as u64;
                let h = dt / n;
                for _ in 0..steps {
                    s = rk4_step(p, &s, u, f, h);
                }
            }
            Integrator::DormandPrince => {
                integrator::integrate(p, u, f, dt, &mut s, &mut memory, &mut self.work.0).map_err(
                    |e| match e {
                        integrator::Failure::Budget => PlantError::StepBudget { time: self.t },
                        integrator::Failure::NonFinite => PlantError::NonFinite { time: t_new },
                    },
                )?;
            }
        }
        if !lag {
            s[idx::OMEGA] = (p.control_gain * u).clamp(-p.max_pump_speed, p.max_pump_speed);
        }
        if !s.iter().all(|v| v.is_finite()) {
            return Err(PlantError::NonFinite { time: t_new });
        }
        self.s = s;
        self.memory = memory;
        self.t = t_new;
        self.u = u;
        self.white = p.noise.draw_white(&mut self.rng);
        Ok(())
    }

    /// Measured displacement y at the current sample instant \[m\].
    pub fn measured_position(&self) -> f64 {
        self.s[idx::X] + (self.white + self.params.noise.harmonic(self.t))
    }

    /// All outputs at the current instant (with the last input).
    pub fn outputs(&self) -> PlantOutputs {
        let (_, a) = evaluate(&self.params, &self.s, self.u, self.f_ext);
        let noise = self.white + self.params.noise.harmonic(self.t);
        PlantOutputs {
            time: self.t,
            measured_position: self.s[idx::X] + noise,
            measurement_noise: noise,
            position: self.s[idx::X],
            velocity: self.s[idx::V],
            acceleration: a.acceleration,
            load_pressure: a.load_pressure,
            pressure_a: self.s[idx::PA],
            pressure_b: self.s[idx::PB],
            pump_speed: a.pump_speed,
            pump_flow: a.pump_flow,
            rope_tension: a.rope_tension,
            load_force: a.load_force,
            friction_force: a.friction_force,
            end_stop_force: a.end_stop_force,
            load_position: self.s[idx::Z],
            load_velocity: self.s[idx::ZD],
            floor_force: a.floor_force,
            relief_flow: a.relief_flow,
            check_flow: a.check_flow_a + a.check_flow_b,
        }
    }

    /// Algebraic quantities at the current state (with the last input).
    pub fn auxiliary(&self) -> Auxiliary {
        evaluate(&self.params, &self.s, self.u, self.f_ext).1
    }

    /// Writes the complete dynamic state (time, continuous states, held inputs,
    /// current noise sample, generator words split into exact u32 halves) into
    /// `out[..STATE_LEN]`. Panics if `out` is shorter than [`Plant::STATE_LEN`].
    pub fn export_state(&self, out: &mut [f64]) {
        let out = &mut out[..Self::STATE_LEN];
        out[0] = STATE_FORMAT;
        out[1] = self.t;
        out[2..2 + NUM_STATES].copy_from_slice(&self.s);
        out[9] = self.white;
        out[10] = self.u;
        out[11] = self.f_ext;
        for (i, w) in self.rng.state().iter().enumerate() {
            out[12 + 2 * i] = (w & 0xFFFF_FFFF) as f64;
            out[13 + 2 * i] = (w >> 32) as f64;
        }
        out[20] = self.memory.step;
        out[21] = self.memory.error;
        out[22] = f64::from(self.memory.sides);
    }

    /// Restores a state written by [`Plant::export_state`] (with the same
    /// parameters); continuing from it is bitwise identical to continuing the
    /// original. Nothing is changed on error.
    pub fn import_state(&mut self, data: &[f64]) -> Result<(), PlantError> {
        if data.len() != Self::STATE_LEN {
            return Err(PlantError::StateLength {
                expected: Self::STATE_LEN,
                got: data.len(),
            });
        }
        if data[0] != STATE_FORMAT {
            return Err(PlantError::InvalidState {
                index: 0,
                reason: "unknown state format",
            });
        }
        for (index, v) in data.iter().enumerate() {
            if !v.is_finite() {
                return Err(PlantError::InvalidState {
                    index,
                    reason: "not finite",
                });
            }
        }
        if data[1] < 0.0 {
            return Err(PlantError::InvalidState {
                index: 1,
                reason: "negative time",
            });
        }
        let mut words = [0u64; 4];
        for (i, w) in words.iter_mut().enumerate() {
            let mut halves = [0u64; 2];
            for (k, h) in halves.iter_mut().enumerate() {
                let index = 12 + 2 * i + k;
                let v = data[index];
                if !(0.0..4_294_967_296.0).contains(&v) || v.fract() != 0.0 {
                    return Err(PlantError::InvalidState {
                        index,
                        reason: "generator word half is not an integer in [0, 2^32)",
                    });
                }
                *h = v as u64;
            }
            *w = halves[0] | (halves[1] << 32);
        }
        let rng = Xoshiro256PlusPlus::from_state(words).ok_or(PlantError::InvalidState {
            index: 12,
            reason: "all-zero generator state",
        })?;
        for index in [20, 21] {
            if data[index] <= 0.0 {
                return Err(PlantError::InvalidState {
                    index,
                    reason: "integrator step size or error memory is not positive",
                });
            }
        }
        let sides = data[22];
        if !(0.0..f64::from(1u32 << switch::COUNT)).contains(&sides) || sides.fract() != 0.0 {
            return Err(PlantError::InvalidState {
                index: 22,
                reason: "switch sides are not an integer bit mask",
            });
        }
        self.t = data[1];
        self.s.copy_from_slice(&data[2..2 + NUM_STATES]);
        self.white = data[9];
        self.u = data[10];
        self.f_ext = data[11];
        self.rng = rng;
        self.memory = Memory {
            step: data[20],
            error: data[21],
            sides: sides as u32,
        };
        Ok(())
    }
}

#[inline]
fn rk4_step(p: &PlantParameters, s: &StateVector, u: f64, f: f64, h: f64) -> StateVector {
    #[inline(always)]
    fn axpy(s: &StateVector, k: &StateVector, c: f64) -> StateVector {
        let mut r = *s;
        for i in 0..NUM_STATES {
            r[i] += c * k[i];
        }
        r
    }
    let k1 = evaluate(p, s, u, f).0;
    let k2 = evaluate(p, &axpy(s, &k1, 0.5 * h), u, f).0;
    let k3 = evaluate(p, &axpy(s, &k2, 0.5 * h), u, f).0;
    let k4 = evaluate(p, &axpy(s, &k3, h), u, f).0;
    let mut r = *s;
    let c = h / 6.0;
    for i in 0..NUM_STATES {
        r[i] += c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    r
}

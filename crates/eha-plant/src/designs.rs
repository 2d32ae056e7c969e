//! A family of independent EHA designs for choosing controller defaults: differing in scale
//! (piston area 0.3-3x with a matching pump, moving mass 200-5000 kg) and in structure (rigid
//! load, rope-hung load picked up mid-stroke, spring load, horizontal cylinder), motor lag
//! 1-5 ms, leakage 0.2-5x, bulk modulus 0.5-1.5x and measurement noise 0.3-10x.
//!
//! Each [`Design`] is a plant ([`PlantParameters`]), a reference ([`ReferenceParameters`]) and
//! an optional spring load. The design study's loop (`examples/design_study.rs`) applies the
//! spring as the external force `-spring_stiffness (x - spring_rest_position)` held over each
//! sample ([`Design::spring_force`]), as it did before the plant had a spring; the FMU loop of
//! the tuner's `family --designs` sets the plant's own spring
//! ([`PlantParameters::spring_stiffness`], continuous, held at reset) from the same two numbers
//! (the exported family file, `examples/design_export.rs`). [`Design::nominal`] gives the seven numbers a user enters
//! following `docs/src/guide/connect-your-plant.md` plus `u_max`, and the a1, a2, b they imply.
//!
//! [`family`] fixes which designs are for tuning ([`Role::Training`]) and which are kept out of
//! every tuning run ([`Role::HeldOut`], a third of them); the split is part of this file so that
//! it is decided before any study.
//!
//! Feasibility ([`Design::feasibility`]): the steady pressure to hold and accelerate the load
//! along the reference must stay within [`PRESSURE_MARGIN`] of the relief pressure, and the pump
//! speed for the reference's peak velocity (plus the leakage at that pressure) within
//! [`SPEED_MARGIN`] of the speed `u_max` commands. [`Design::resized`] makes a failing design
//! feasible (a bigger piston with a matching pump for pressure, a bigger pump and then a slower
//! reference for speed) and records what it changed; no design is dropped.

use super::params::{NominalPlant, PlantParameters};
use super::reference::{ReferenceParameters, ReferenceTrajectory};

/// The largest fraction of the relief pressure the steady load may need.
pub const PRESSURE_MARGIN: f64 = 0.8;
/// The largest fraction of the pump speed at `u_max` the reference may need.
pub const SPEED_MARGIN: f64 = 0.9;
/// `u_max` as a fraction of the command that reaches the motor's speed limit, rounded down to
/// 0.1 V: the drive keeps 10 % of its speed range in reserve (15 V of 16.67 V for the calibrated
/// plant, the controller's default `u_max`).
pub const COMMAND_FRACTION: f64 = 0.9;

/// Whether a design may be used for tuning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Used by the studies that choose defaults.
    Training,
    /// Kept out of every tuning run; evaluated once at the end.
    HeldOut,
}

/// One EHA design: plant, reference and spring load.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Short name (`large-rope`).
    pub name: &'static str,
    /// What differs from the calibrated plant, in a line.
    pub description: &'static str,
    pub role: Role,
    pub plant: PlantParameters,
    pub reference: ReferenceParameters,
    /// Stiffness of a spring between the carriage and the frame [N/m] (0: none).
    pub spring_stiffness: f64,
    /// Carriage position at which the spring is relaxed \[m\].
    pub spring_rest_position: f64,
    /// What [`Design::resized`] changed to make the design feasible (empty if nothing).
    pub resizing: Vec<String>,
}

/// What a user enters for a design (connect-your-plant.md), and the model (4) it implies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalParameters {
    /// A_p [m^2].
    pub piston_area: f64,
    /// D_p [m^3/rad].
    pub pump_displacement: f64,
    /// m_p: carriage plus the load referred to the piston \[kg\].
    pub moving_mass: f64,
    /// beta_e \[Pa\].
    pub bulk_modulus: f64,
    /// C_t [m^3/(s Pa)].
    pub leakage_coefficient: f64,
    /// V_c = V_A V_B / (V_A + V_B) at mid-stroke, dead volumes included [m^3].
    pub chamber_volume: f64,
    /// K_a [rad/(s V)].
    pub control_gain: f64,
    /// u_max (V): [`COMMAND_FRACTION`] of the command at the motor's speed limit, rounded down
    /// to 0.1 V.
    pub max_command: f64,
    /// a1, a2, b of eq. (4) from the seven numbers above.
    pub model: NominalPlant,
}

/// The result of [`Design::feasibility`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feasibility {
    /// Steady pressure to hold and accelerate the load along the reference \[Pa\].
    pub required_pressure: f64,
    /// [`PRESSURE_MARGIN`] x relief pressure \[Pa\].
    pub allowed_pressure: f64,
    /// Pump speed for the peak velocity plus the leakage at `required_pressure` [rad/s].
    pub required_speed: f64,
    /// [`SPEED_MARGIN`] x K_a u_max [rad/s].
    pub allowed_speed: f64,
}

impl Feasibility {
    pub fn pressure_ok(&self) -> bool {
        self.required_pressure <= self.allowed_pressure
    }

    pub fn speed_ok(&self) -> bool {
        self.required_speed <= self.allowed_speed
    }

    pub fn ok(&self) -> bool {
        self.pressure_ok() && self.speed_ok()
    }
}

impl Design {
    /// The nominal parameters a user would enter: the plant's own A_p, D_p, beta_e, C_t, K_a;
    /// m_p = carriage + load (the load referred 1:1 through the rope); V_c the series
    /// compliance of the two chambers at mid-stroke; u_max = [`COMMAND_FRACTION`] of the
    /// command at the speed limit. The spring, friction and the rope are not in model (4).
    pub fn nominal(&self) -> NominalParameters {
        let p = &self.plant;
        NominalParameters {
            piston_area: p.piston_area,
            pump_displacement: p.pump_displacement,
            moving_mass: p.moving_mass(),
            bulk_modulus: p.bulk_modulus,
            leakage_coefficient: p.leakage_coefficient,
            chamber_volume: p.effective_volume(p.mid_stroke_position),
            control_gain: p.control_gain,
            max_command: (10.0 * COMMAND_FRACTION * p.max_pump_speed / p.control_gain).floor()
                / 10.0,
            model: p.nominal_plant(),
        }
    }

    /// The spring force on the carriage at position `x` \[N\] (+x), to apply as the external
    /// force.
    pub fn spring_force(&self, x: f64) -> f64 {
        -self.spring_stiffness * (x - self.spring_rest_position)
    }

    /// The feasibility rule: worst-case steady force over the reference (load weight against
    /// the carriage's gravity pull, m_p a_max, break-away and viscous friction at v_max, the
    /// spring at its farthest point) over A_p against the relief pressure; pump speed for
    /// A_p v_max plus the leakage C_t p at that pressure against K_a u_max.
    pub fn feasibility(&self) -> Feasibility {
        let p = &self.plant;
        let r = &self.reference;
        let trajectory = ReferenceTrajectory::new(*r).expect("a design's reference is valid");
        let (v_max, a_max) = (trajectory.max_velocity(), trajectory.max_acceleration());
        let weight = p.gravity * (p.load_mass - p.carriage_mass * p.carriage_gravity_factor);
        let spring = self.spring_stiffness
            * (r.bottom - self.spring_rest_position)
                .abs()
                .max((r.bottom + r.stroke - self.spring_rest_position).abs());
        let force = weight.abs()
            + p.moving_mass() * a_max
            + p.static_friction
            + p.viscous_friction * v_max
            + spring;
        let required_pressure = force / p.piston_area;
        let nominal = self.nominal();
        Feasibility {
            required_pressure,
            allowed_pressure: PRESSURE_MARGIN * p.relief_pressure,
            required_speed: (p.piston_area * v_max + p.leakage_coefficient * required_pressure)
                / p.pump_displacement,
            allowed_speed: SPEED_MARGIN * p.control_gain * nominal.max_command,
        }
    }

    /// This design made feasible: while the pressure fails, piston area and pump displacement
    /// grow together by 10 % (the speed per volt stays); while the speed fails, the pump grows
    /// by 10 % up to twice its size, then the moves slow down by 10 % (longer move and cycle).
    /// Every step is recorded in [`Design::resizing`].
    pub fn resized(mut self) -> Self {
        let mut pump_growth = 1.0;
        for _ in 0..200 {
            let f = self.feasibility();
            if f.ok() {
                return self;
            }
            let step = if !f.pressure_ok() {
                self.plant.piston_area *= 1.1;
                self.plant.pump_displacement *= 1.1;
                format!(
                    "pressure {:.1} MPa > {:.1} MPa: A_p -> {:.4e} m^2, D_p -> {:.3e} m^3/rad",
                    f.required_pressure / 1e6,
                    f.allowed_pressure / 1e6,
                    self.plant.piston_area,
                    self.plant.pump_displacement
                )
            } else if pump_growth < 2.0 {
                pump_growth *= 1.1;
                self.plant.pump_displacement *= 1.1;
                format!(
                    "pump speed {:.0} rad/s > {:.0} rad/s: D_p -> {:.3e} m^3/rad",
                    f.required_speed, f.allowed_speed, self.plant.pump_displacement
                )
            } else {
                let r = &mut self.reference;
                let extra = 0.1 * r.move_time;
                r.move_time += extra;
                r.accel_time *= 1.1;
                r.period += 2.0 * extra;
                format!(
                    "pump speed {:.0} rad/s > {:.0} rad/s with the pump doubled: move time -> {:.2} s, cycle -> {:.2} s",
                    f.required_speed, f.allowed_speed, r.move_time, r.period
                )
            };
            self.resizing.push(step);
        }
        panic!("design `{}` could not be made feasible", self.name);
    }

    /// The calibrated plant's measurement noise times `factor` in power: white variance x
    /// factor, harmonic amplitudes x sqrt(factor).
    fn with_noise(mut self, factor: f64) -> Self {
        let n = &mut self.plant.noise;
        n.white_variance *= factor;
        n.harmonic1_amplitude *= factor.sqrt();
        n.harmonic2_amplitude *= factor.sqrt();
        self
    }
}

/// A rigid load: no rope, all the mass on the carriage, its weight against the lift by
/// `net_weight_fraction` (1: a vertical cylinder lifting it, 0: horizontal).
fn rigid(mass: f64, net_weight_fraction: f64) -> PlantParameters {
    PlantParameters {
        carriage_mass: mass,
        load_mass: 0.0,
        carriage_gravity_factor: -net_weight_fraction,
        ..PlantParameters::default()
    }
}

/// Piston area and pump displacement both `scale` x the calibrated plant's (the same speed per
/// volt), dead volume scaled with the area (the same V_c / A_p), friction with the area (seal
/// circumference grows slower, but the seals' pressure load grows with it).
fn scaled(mut p: PlantParameters, scale: f64) -> PlantParameters {
    p.piston_area *= scale;
    p.pump_displacement *= scale;
    p.dead_volume *= scale;
    p.coulomb_friction *= scale;
    p.static_friction *= scale;
    p.viscous_friction *= scale;
    p
}

fn design(
    name: &'static str,
    description: &'static str,
    role: Role,
    plant: PlantParameters,
) -> Design {
    Design {
        name,
        description,
        role,
        plant,
        reference: ReferenceParameters::default(),
        spring_stiffness: 0.0,
        spring_rest_position: 0.0,
        resizing: Vec::new(),
    }
}

/// The family, each design resized to feasibility. Eight for training, four held out.
pub fn family() -> Vec<Design> {
    use Role::{HeldOut, Training};
    let calibrated = PlantParameters::default();
    let designs = vec![
        design(
            "calibrated",
            "the default plant: 500 kg carriage, 800 kg load on a long rope, soft buffer",
            Training,
            calibrated,
        ),
        design(
            "long-rope",
            "200 kg carriage lifting 1100 kg on a 1e6 N/m rope, slack at the bottom, stiff pad",
            Training,
            PlantParameters::long_rope(),
        ),
        design(
            "small-rigid",
            "A_p x0.3 with a matching pump, 200 kg rigid load lifted, 1 ms motor lag",
            Training,
            PlantParameters {
                speed_time_constant: 1e-3,
                ..scaled(rigid(200.0, 1.0), 0.3)
            },
        ),
        design(
            "large-rope-mid",
            "A_p x3, 5000 kg: 1000 kg carriage and 4000 kg rope-hung load picked up mid-stroke",
            Training,
            PlantParameters {
                carriage_mass: 1000.0,
                load_mass: 4000.0,
                carriage_gravity_factor: 0.0,
                rope_stiffness: 4e6,
                rope_damping: 2e4,
                rope_pickup_position: 0.5,
                floor_stiffness: 5e6,
                floor_damping: 5e4,
                ..scaled(calibrated, 3.0)
            },
        ),
        design(
            "spring",
            "800 kg rigid horizontal load against a 2e5 N/m return spring",
            Training,
            rigid(800.0, 0.0),
        ),
        design(
            "leaky-soft",
            "leakage x5, bulk modulus x0.5 (aerated oil, worn pump), calibrated load",
            Training,
            PlantParameters {
                leakage_coefficient: 5.0 * calibrated.leakage_coefficient,
                bulk_modulus: 0.5 * calibrated.bulk_modulus,
                ..calibrated
            },
        ),
        design(
            "noisy-heavy",
            "2500 kg rigid load lifted, A_p x1.5, noise x10 (power)",
            Training,
            scaled(rigid(2500.0, 1.0), 1.5),
        ),
        design(
            "tight-quiet",
            "leakage x0.2, bulk modulus x1.5, noise x0.3, 1300 kg rigid load lifted",
            Training,
            PlantParameters {
                leakage_coefficient: 0.2 * calibrated.leakage_coefficient,
                bulk_modulus: 1.5 * calibrated.bulk_modulus,
                ..rigid(1300.0, 1.0)
            },
        ),
        design(
            "no-rope",
            "the long-rope plant with the load rigidly attached (net 900 kg against the lift)",
            HeldOut,
            PlantParameters {
                carriage_mass: 1300.0,
                load_mass: 0.0,
                carriage_gravity_factor: (200.0 - 1100.0) / 1300.0,
                ..PlantParameters::long_rope()
            },
        ),
        design(
            "slow-motor-mid",
            "A_p x1.5, 5 ms motor lag, 600 kg carriage and 1400 kg load picked up at 0.3 m",
            HeldOut,
            PlantParameters {
                speed_time_constant: 5e-3,
                carriage_mass: 600.0,
                load_mass: 1400.0,
                rope_stiffness: 2e6,
                rope_damping: 8000.0,
                rope_pickup_position: 0.3,
                floor_stiffness: 3e6,
                floor_damping: 3e4,
                ..scaled(calibrated, 1.5)
            },
        ),
        design(
            "light-horizontal",
            "A_p x0.5, 400 kg horizontal rigid load, bulk modulus x0.7, leakage x3, noise x3",
            HeldOut,
            PlantParameters {
                bulk_modulus: 0.7 * calibrated.bulk_modulus,
                leakage_coefficient: 3.0 * calibrated.leakage_coefficient,
                ..scaled(rigid(400.0, 0.0), 0.5)
            },
        ),
        design(
            "heavy-spring",
            "A_p x2, 3000 kg rigid load lifted against a 5e5 N/m spring, 2 ms motor lag",
            HeldOut,
            PlantParameters {
                speed_time_constant: 2e-3,
                ..scaled(rigid(3000.0, 1.0), 2.0)
            },
        ),
    ];
    designs
        .into_iter()
        .map(|d| match d.name {
            "spring" => Design {
                spring_stiffness: 2e5,
                spring_rest_position: 0.5,
                ..d
            },
            "heavy-spring" => Design {
                spring_stiffness: 5e5,
                spring_rest_position: 0.0,
                ..d
            },
            "noisy-heavy" => d.with_noise(10.0),
            "tight-quiet" => d.with_noise(0.3),
            "light-horizontal" => d.with_noise(3.0),
            _ => d,
        })
        .map(Design::resized)
        .collect()
}

//! Plant parameters: Table 1 of the paper plus every quantity the paper leaves
//! to its Amesim model, each with unit and the reason for its default.

use super::noise::NoiseParameters;
use thiserror::Error;

/// A parameter that failed [`PlantParameters::validate`]; every variant names it.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ParameterError {
    #[error("plant parameter `{name}` must be finite (got {value})")]
    NotFinite { name: &'static str, value: f64 },
    #[error("plant parameter `{name}` must be > 0 (got {value})")]
    NotPositive { name: &'static str, value: f64 },
    #[error("plant parameter `{name}` must be >= 0 (got {value})")]
    Negative { name: &'static str, value: f64 },
    #[error("plant parameter `{name}` = {value} is outside [{min}, {max}]")]
    OutOfRange {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
}

impl ParameterError {
    /// Name of the offending parameter (the field name of [`PlantParameters`],
    /// `noise.`-prefixed for noise fields).
    pub fn name(&self) -> &'static str {
        match *self {
            Self::NotFinite { name, .. }
            | Self::NotPositive { name, .. }
            | Self::Negative { name, .. }
            | Self::OutOfRange { name, .. } => name,
        }
    }
}

/// Physical parameters of the EHA, the rope-and-pulley load and the integrator.
///
/// Pressures are gauge pressures (tank = 0 Pa). Positions are in the
/// coordinates of the reference trajectory: `x = 0` is the bottom of the 1 m
/// reference motion, `+x` lifts the load. Chamber A is the lifting chamber
/// (its volume grows with `x`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantParameters {
    // ---- hydraulics (Table 1 and Fig. 1) ----
    /// Piston area A_p [m^2]. Table 1: 7.854e-3 (printed unit "m" is a typo).
    pub piston_area: f64,
    /// Pump displacement D_p [m^3/rad]. Table 1: 1.70e-5.
    pub pump_displacement: f64,
    /// Effective bulk modulus beta_e \[Pa\]. Table 1: 900 MPa.
    pub bulk_modulus: f64,
    /// Total internal (cross-piston and pump slip) leakage coefficient C_t
    /// [m^3/(s Pa)], flow C_t (p_A - p_B) from A to B. Table 1: 4e-10.
    pub leakage_coefficient: f64,
    /// External leakage coefficient of each chamber to tank [m^3/(s Pa)], flow
    /// C_e p_i. Default 0: the paper neglects external leakage.
    pub external_leakage: f64,
    /// Cylinder stroke between the end stops \[m\]. Default 1.2 m: the 1 m
    /// reference motion plus 0.1 m of travel beyond each end, so the end stops
    /// are reached only on overshoot.
    pub stroke: f64,
    /// Piston position at mid-stroke \[m\]. Default 0.5 m, the middle of the 1 m
    /// reference motion; the end stops are at `mid_stroke_position -+ stroke/2`.
    pub mid_stroke_position: f64,
    /// Dead volume of each side (cylinder end, ports, hoses, pump port) [m^3].
    /// Chamber volumes are `V_A = V0 + A_p (stroke/2 + x - x_mid)` and
    /// `V_B = V0 + A_p (stroke/2 - x + x_mid)`. Default 3.8e-3 m^3 (0.484 A_p,
    /// calibrated: `python -m keso_asmc.paper calibrate`): 3.8 L of cylinder end,
    /// ports and a few metres of hose per side. With `0.4 A_p` (the long-rope
    /// plant, [`PlantParameters::long_rope`]) the series compliance of the two
    /// chambers at mid-stroke, `V_A V_B / (V_A + V_B) = (V0 + A_p stroke/2)/2`,
    /// equals Table 1's `V_c = 0.5 A_p` exactly; the calibrated value makes the
    /// oil column 8 % softer than the paper's nominal model. (A single-chamber
    /// reading of V_c is impossible: the high-pressure chamber of a cylinder with
    /// >= 1 m stroke and a positive dead volume exceeds 0.5 A_p at mid-stroke.)
    pub dead_volume: f64,
    /// Charge (auxiliary source) pressure \[Pa\]. Default 1 MPa, a usual charge
    /// pressure for closed circuits; check valves keep both sides above it.
    pub charge_pressure: f64,
    /// Flow gradient of each anti-cavitation/make-up check valve [m^3/(s Pa)]:
    /// flow `G (p_charge - p_i)` into a chamber below charge pressure. Default
    /// 1e-7 (6 L/min per 0.001 MPa): stiff enough that at full pump flow a
    /// chamber stays within 0.071 MPa of charge pressure statically (measured
    /// transient dip when starting against an end stop: 0.093 MPa).
    pub check_valve_conductance: f64,
    /// Cracking pressure difference of the two cross-port relief valves \[Pa\]
    /// (A to B opens at p_A - p_B > p_relief, B to A at p_B - p_A > p_relief).
    /// Default 25 MPa, a usual relief setting for this pressure class.
    pub relief_pressure: f64,
    /// Flow gradient of each relief valve above cracking [m^3/(s Pa)]. Default
    /// 2e-8: full pump flow (7.1e-3 m^3/s) passes at 0.36 MPa override.
    pub relief_conductance: f64,
    /// Flow gradient of the (optional) flushing valve [m^3/(s Pa)]: a shuttle
    /// connects the lower-pressure side to tank through a relief set at
    /// `flushing_pressure`. Default 0 (no flushing bleed): with a bleed, the low
    /// side sits on the make-up check valve and only the high-pressure chamber
    /// is compliant, which roughly halves the hydraulic stiffness relative to
    /// the nominal model (a harder plant; try e.g. 2e-10).
    pub flushing_conductance: f64,
    /// Cracking pressure of the flushing relief \[Pa\]. Default 1 MPa (= charge
    /// pressure).
    pub flushing_pressure: f64,
    /// Pressure difference over which the flushing shuttle shifts (tanh width)
    /// \[Pa\]. Default 0.2 MPa.
    pub flushing_shift_pressure: f64,
    /// Pressure of both chambers' low side at `reset` \[Pa\]; the high side is
    /// set to the static holding pressure above it. Default 2 MPa: the sealed
    /// closed circuit is pre-charged above charge pressure, so that at rest both
    /// chambers are compressible and the check valves are closed.
    pub initial_low_pressure: f64,

    // ---- servo motor and pump (eq. (2)) ----
    /// Control gain K_a of eq. (2), omega = K_a u: the static speed gain of the speed-controlled
    /// servo motor [rad/(s V)].
    /// Table 1: 25.13.
    pub control_gain: f64,
    /// Time constant of the closed speed loop \[s\], `tau w' = sat(K_a u) - w`.
    /// Default 3 ms (a vector-controlled servo drive with ~50 Hz speed
    /// bandwidth); 0 makes eq. (2) exact (`w = sat(K_a u)`).
    pub speed_time_constant: f64,
    /// Speed limit of the motor/pump [rad/s]. Default 418.88 rad/s (4000 rpm):
    /// the reference needs about 336 rad/s at cruise under load.
    pub max_pump_speed: f64,

    // ---- mechanics (eq. (3)) and the rope-and-pulley load (Fig. 3) ----
    /// Mass of the piston, rods and the carriage carrying the rope anchor \[kg\].
    /// Default 500 kg (calibrated): a carriage heavy enough to counterweight
    /// part of the load over the sheave; together with `load_mass` it makes
    /// Table 1's m_p = 1300 kg, the mass the nominal model assumes while the
    /// rope is taut. (Long-rope plant: 200 kg.)
    pub carriage_mass: f64,
    /// Mass of the hanging load lifted through the rope \[kg\]. Default 800 kg
    /// (1300 kg - carriage; long-rope plant: 1100 kg). 0 removes the rope and
    /// the load entirely.
    pub load_mass: f64,
    /// Gravitational acceleration [m/s^2]. Default 9.81.
    pub gravity: f64,
    /// Component of gravity on the carriage along +x, as a fraction of g (the
    /// cosine of the angle between +x and "down"). Default 1.0: the cylinder
    /// stands vertically and pulls the rope down over an overhead sheave, so the
    /// carriage weight helps lifting and, with a slack rope, must be held by a
    /// negative load pressure. Range [-1, 1]; 0 for a horizontal cylinder.
    pub carriage_gravity_factor: f64,
    /// Coulomb friction force F_c \[N\] (seals and carriage guides). Default 1500 N
    /// (calibrated; 1.2 % of the 130 kN force of 16.5 MPa on A_p, usual for
    /// piston and rod seals plus guides; long-rope plant: 1000 N).
    pub coulomb_friction: f64,
    /// Break-away (Stribeck peak) friction force F_s >= F_c \[N\]. Default 1800 N
    /// (1.2 F_c, as in the long-rope plant's 1200 N).
    pub static_friction: f64,
    /// Stribeck velocity [m/s]: friction falls from F_s to F_c as
    /// exp(-(v/v_st)^2). Default 0.01 m/s.
    pub stribeck_velocity: f64,
    /// Smoothing velocity of the Coulomb term, `F tanh(v/v_s)` [m/s]. Default
    /// 1 mm/s: small against the reference speeds, and the resulting slope
    /// (1.2e6 N s/m) is still well inside the RK4 stability region at 10 us.
    pub friction_smoothing_velocity: f64,
    /// Viscous friction coefficient [N s/m]. Default 1900 N s/m (calibrated;
    /// seals and guides, 1.3 kN at cruise speed; long-rope plant: 2000 N s/m).
    pub viscous_friction: f64,
    /// Stiffness of the end stops [N/m]. Default 1e8 N/m (about 2 mm
    /// penetration at 25 MPa on A_p).
    pub end_stop_stiffness: f64,
    /// Damping of the end stops [N s/m] (acting only while in contact and only
    /// pushing). Default 1e5 N s/m.
    pub end_stop_damping: f64,
    /// Rope stiffness [N/m]. Default 5.1e5 N/m (calibrated): EA / L of about
    /// 20 m of 16 mm steel wire rope (EA about 1e7 N) including the sling, a
    /// long lift; static stretch 15 mm under the 800 kg load, rope-load mode
    /// about 25 rad/s (4 Hz). (Long-rope plant: 1e6 N/m, 10 m.)
    pub rope_stiffness: f64,
    /// Rope damping [N s/m]. Default 6600 N s/m (calibrated; about 16 % of
    /// critical with the load: rope, sling and the sheave's bearing and bending
    /// losses; long-rope plant: 2000 N s/m, 3 %). Tension = max(0, k s + c s')
    /// while stretched.
    pub rope_damping: f64,
    /// Carriage position at which the rope is just tight with the load touching
    /// the unloaded floor \[m\]. Below it the load rests on the floor and the rope
    /// is slack. Default 0.044 m (calibrated): with the soft pad the load at the
    /// bottom hangs partly on the rope (1.5 kN), which takes up the rest of the
    /// load over the first 0.06 m of the rise (long-rope plant: 0.02 m, a stiff pad, a
    /// slack rope at the bottom).
    pub rope_pickup_position: f64,
    /// Floor (landing pad) contact stiffness [N/m]. Default 1.33e5 N/m
    /// (calibrated): a spring buffer under the load, as in lift pits, 59 mm
    /// compression under the full load (long-rope plant: 5e6 N/m rubber pad).
    pub floor_stiffness: f64,
    /// Floor contact damping [N s/m]. Default 1.1e4 N s/m (calibrated; about
    /// 53 % of critical with the load on the buffer; long-rope plant: 3e4 N s/m).
    pub floor_damping: f64,
    /// Carriage position at `reset` \[m\]. Default 0 (bottom of the reference).
    pub initial_position: f64,
    /// Stiffness of a linear spring between the carriage and the frame [N/m]: the force
    /// `-spring_stiffness (x - spring_rest_position)` on the carriage (a return spring, a
    /// spring-loaded clamp). Default 0: no spring.
    pub spring_stiffness: f64,
    /// Carriage position at which the spring is relaxed \[m\]. Default 0.
    pub spring_rest_position: f64,

    // ---- integration ----
    /// The integrator of [`Plant::advance`](crate::Plant::advance). Default
    /// [`Integrator::DormandPrince`], the adaptive one; [`Integrator::Rk4`] is
    /// the fixed-step reference.
    pub integrator: Integrator,
    /// Largest internal step of the fixed-step [`Integrator::Rk4`] reference
    /// \[s\] (unused by [`Integrator::DormandPrince`]). Default 10 us: the
    /// fastest modes are the make-up check valves (beta G / V up to 2.9e4 1/s,
    /// lambda h = 0.29) and the Coulomb smoothing (1.2e6 N s/m on 200 kg, 0.06);
    /// the oil column of the bare carriage (about 330 rad/s) and the end stops
    /// (710 rad/s) are resolved with more than 800 steps per period.
    pub max_step: f64,
    /// Error tolerance of [`Integrator::DormandPrince`] (dimensionless; unused
    /// by [`Integrator::Rk4`]). Each accepted step keeps the estimated local
    /// error of every state within `tolerance` times its scale (1 m for
    /// positions, 1 m/s for velocities, 1 MPa for pressures, 100 rad/s for the
    /// pump speed) plus `tolerance` times its magnitude. Default 1e-9: over
    /// every run of the main experiment job whose 10 us RK4 reference is itself
    /// converged (RK4 at 5 us within 1 um and 0.01 MPa of it), the plant then
    /// stays within 1 um in x and 0.01 MPa in the pressures of that reference
    /// (tested in `fmu-tests/test_plant_accuracy.py` and
    /// `tests/plant_accuracy.rs`; 1e-7 is not enough for the known-state SMC
    /// run with k_s = 200).
    pub tolerance: f64,

    /// Measurement noise on the displacement output.
    pub noise: NoiseParameters,
}

impl Default for PlantParameters {
    fn default() -> Self {
        let piston_area = 7.854e-3;
        Self {
            piston_area,
            pump_displacement: 1.70e-5,
            bulk_modulus: 900e6,
            leakage_coefficient: 4e-10,
            external_leakage: 0.0,
            stroke: 1.2,
            mid_stroke_position: 0.5,
            dead_volume: 3.8e-3,
            charge_pressure: 1.0e6,
            check_valve_conductance: 1e-7,
            relief_pressure: 25e6,
            relief_conductance: 2e-8,
            flushing_conductance: 0.0,
            flushing_pressure: 1.0e6,
            flushing_shift_pressure: 0.2e6,
            initial_low_pressure: 2.0e6,
            control_gain: 25.13,
            speed_time_constant: 3e-3,
            max_pump_speed: 4000.0 * core::f64::consts::PI / 30.0,
            carriage_mass: 500.0,
            load_mass: 800.0,
            gravity: 9.81,
            carriage_gravity_factor: 1.0,
            coulomb_friction: 1500.0,
            static_friction: 1800.0,
            stribeck_velocity: 0.01,
            friction_smoothing_velocity: 1e-3,
            viscous_friction: 1900.0,
            end_stop_stiffness: 1e8,
            end_stop_damping: 1e5,
            rope_stiffness: 5.1e5,
            rope_damping: 6600.0,
            rope_pickup_position: 0.044,
            floor_stiffness: 1.33e5,
            floor_damping: 1.1e4,
            initial_position: 0.0,
            spring_stiffness: 0.0,
            spring_rest_position: 0.0,
            integrator: Integrator::DormandPrince,
            max_step: 1e-5,
            tolerance: 1e-9,
            noise: NoiseParameters::default(),
        }
    }
}

/// How [`Plant::advance`](crate::Plant::advance) integrates the plant over a
/// communication step (the input held).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Dormand-Prince 5(4) (the embedded pair of `ode45`/DOPRI5) with error
    /// control to [`PlantParameters::tolerance`], a PI step-size controller
    /// whose last step size carries over to the next communication step, and
    /// the contacts and valves as located events: inside a step every switch
    /// (rope, floor, end stops, check, relief and flushing valves) keeps the
    /// side it had at the step start, and a step that ends with a switch on the
    /// other side is cut at the crossing (found on the step's dense output).
    #[default]
    DormandPrince,
    /// Classic RK4 with `ceil(dt / max_step)` equal substeps, the reference.
    Rk4,
}

/// The paper's nominal third-order model (4) of a plant: x''' = a1 x' + a2 x'' + b u.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalPlant {
    /// a1 = -A_p^2 beta_e / (m V_c) [1/s^2].
    pub a1: f64,
    /// a2 = -C_t beta_e / V_c [1/s].
    pub a2: f64,
    /// b = beta_e A_p D_p K_a / (m V_c) [m/(s^3 V)].
    pub b: f64,
}

impl PlantParameters {
    /// The real-valued parameter called `field` (a field of this struct, `noise.<field>` for
    /// the measurement noise's), as the typed errors and the EhaPlant FMU's `field`s name it:
    /// for programs that set parameters by name (the calibration example). None for another
    /// name.
    pub fn value_mut(&mut self, field: &str) -> Option<&mut f64> {
        Some(match field {
            "piston_area" => &mut self.piston_area,
            "pump_displacement" => &mut self.pump_displacement,
            "bulk_modulus" => &mut self.bulk_modulus,
            "leakage_coefficient" => &mut self.leakage_coefficient,
            "external_leakage" => &mut self.external_leakage,
            "stroke" => &mut self.stroke,
            "mid_stroke_position" => &mut self.mid_stroke_position,
            "dead_volume" => &mut self.dead_volume,
            "charge_pressure" => &mut self.charge_pressure,
            "check_valve_conductance" => &mut self.check_valve_conductance,
            "relief_pressure" => &mut self.relief_pressure,
            "relief_conductance" => &mut self.relief_conductance,
            "flushing_conductance" => &mut self.flushing_conductance,
            "flushing_pressure" => &mut self.flushing_pressure,
            "flushing_shift_pressure" => &mut self.flushing_shift_pressure,
            "initial_low_pressure" => &mut self.initial_low_pressure,
            "control_gain" => &mut self.control_gain,
            "speed_time_constant" => &mut self.speed_time_constant,
            "max_pump_speed" => &mut self.max_pump_speed,
            "carriage_mass" => &mut self.carriage_mass,
            "load_mass" => &mut self.load_mass,
            "gravity" => &mut self.gravity,
            "carriage_gravity_factor" => &mut self.carriage_gravity_factor,
            "coulomb_friction" => &mut self.coulomb_friction,
            "static_friction" => &mut self.static_friction,
            "stribeck_velocity" => &mut self.stribeck_velocity,
            "friction_smoothing_velocity" => &mut self.friction_smoothing_velocity,
            "viscous_friction" => &mut self.viscous_friction,
            "end_stop_stiffness" => &mut self.end_stop_stiffness,
            "end_stop_damping" => &mut self.end_stop_damping,
            "rope_stiffness" => &mut self.rope_stiffness,
            "rope_damping" => &mut self.rope_damping,
            "rope_pickup_position" => &mut self.rope_pickup_position,
            "floor_stiffness" => &mut self.floor_stiffness,
            "floor_damping" => &mut self.floor_damping,
            "spring_stiffness" => &mut self.spring_stiffness,
            "spring_rest_position" => &mut self.spring_rest_position,
            "initial_position" => &mut self.initial_position,
            "max_step" => &mut self.max_step,
            "tolerance" => &mut self.tolerance,
            "noise.white_variance" => &mut self.noise.white_variance,
            "noise.harmonic1_amplitude" => &mut self.noise.harmonic1_amplitude,
            "noise.harmonic1_frequency" => &mut self.noise.harmonic1_frequency,
            "noise.harmonic2_amplitude" => &mut self.noise.harmonic2_amplitude,
            "noise.harmonic2_frequency" => &mut self.noise.harmonic2_frequency,
            _ => return None,
        })
    }

    /// The long-rope plant (the default before the calibration of issue 13, the
    /// `long-rope` scenario of the experiments): a 200 kg carriage lifting an
    /// 1100 kg load on a 1e6 N/m rope (about 10 m), the load landing on a stiff
    /// 5e6 N/m rubber pad below x = 0.02 m (rope slack), dead volumes 0.4 A_p,
    /// 1000 N Coulomb friction.
    pub fn long_rope() -> Self {
        Self {
            dead_volume: 0.4 * 7.854e-3,
            carriage_mass: 200.0,
            load_mass: 1100.0,
            coulomb_friction: 1000.0,
            static_friction: 1200.0,
            viscous_friction: 2000.0,
            rope_stiffness: 1e6,
            rope_damping: 2000.0,
            rope_pickup_position: 0.02,
            floor_stiffness: 5e6,
            floor_damping: 3e4,
            ..Self::default()
        }
    }

    /// Chamber volumes (V_A, V_B) [m^3] at piston position `x` \[m\] (not floored).
    pub fn chamber_volumes(&self, x: f64) -> (f64, f64) {
        let xr = x - self.mid_stroke_position;
        let half = 0.5 * self.stroke;
        (
            self.dead_volume + self.piston_area * (half + xr),
            self.dead_volume + self.piston_area * (half - xr),
        )
    }

    /// Effective volume V_c(x) = V_A V_B / (V_A + V_B) [m^3] of eq. (1) while
    /// both chambers are compressible (check and relief valves closed).
    pub fn effective_volume(&self, x: f64) -> f64 {
        let (va, vb) = self.chamber_volumes(x);
        va * vb / (va + vb)
    }

    /// Total moving mass with a taut rope, m_p of Table 1 \[kg\].
    pub fn moving_mass(&self) -> f64 {
        self.carriage_mass + self.load_mass
    }

    /// Position of the lower and upper end stops \[m\].
    pub fn end_stops(&self) -> (f64, f64) {
        let half = 0.5 * self.stroke;
        (
            self.mid_stroke_position - half,
            self.mid_stroke_position + half,
        )
    }

    /// The spring's force on the carriage at position `x` [N, +x]: exactly 0 without a spring
    /// (so that a plant without one computes bit for bit what it did before the spring).
    #[inline]
    pub fn spring_force(&self, x: f64) -> f64 {
        if self.spring_stiffness == 0.0 {
            0.0
        } else {
            -self.spring_stiffness * (x - self.spring_rest_position)
        }
    }

    /// The nominal model (4) these parameters imply at mid-stroke, with the
    /// moving mass m_p = carriage + load and V_c = effective volume.
    pub fn nominal_plant(&self) -> NominalPlant {
        let m = self.moving_mass();
        let vc = self.effective_volume(self.mid_stroke_position);
        let (a, beta) = (self.piston_area, self.bulk_modulus);
        NominalPlant {
            a1: -a * a * beta / (m * vc),
            a2: -self.leakage_coefficient * beta / vc,
            b: beta * a * self.pump_displacement * self.control_gain / (m * vc),
        }
    }

    /// Checks every parameter; the error names the first offending one.
    pub fn validate(&self) -> Result<(), ParameterError> {
        fn finite(name: &'static str, value: f64) -> Result<(), ParameterError> {
            if value.is_finite() {
                Ok(())
            } else {
                Err(ParameterError::NotFinite { name, value })
            }
        }
        fn positive(name: &'static str, value: f64) -> Result<(), ParameterError> {
            finite(name, value)?;
            if value > 0.0 {
                Ok(())
            } else {
                Err(ParameterError::NotPositive { name, value })
            }
        }
        fn non_negative(name: &'static str, value: f64) -> Result<(), ParameterError> {
            finite(name, value)?;
            if value >= 0.0 {
                Ok(())
            } else {
                Err(ParameterError::Negative { name, value })
            }
        }
        fn in_range(
            name: &'static str,
            value: f64,
            min: f64,
            max: f64,
        ) -> Result<(), ParameterError> {
            finite(name, value)?;
            if (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(ParameterError::OutOfRange {
                    name,
                    value,
                    min,
                    max,
                })
            }
        }
        positive("piston_area", self.piston_area)?;
        positive("pump_displacement", self.pump_displacement)?;
        positive("bulk_modulus", self.bulk_modulus)?;
        non_negative("leakage_coefficient", self.leakage_coefficient)?;
        non_negative("external_leakage", self.external_leakage)?;
        positive("stroke", self.stroke)?;
        finite("mid_stroke_position", self.mid_stroke_position)?;
        positive("dead_volume", self.dead_volume)?;
        non_negative("charge_pressure", self.charge_pressure)?;
        positive("check_valve_conductance", self.check_valve_conductance)?;
        positive("relief_pressure", self.relief_pressure)?;
        positive("relief_conductance", self.relief_conductance)?;
        non_negative("flushing_conductance", self.flushing_conductance)?;
        non_negative("flushing_pressure", self.flushing_pressure)?;
        positive("flushing_shift_pressure", self.flushing_shift_pressure)?;
        non_negative("initial_low_pressure", self.initial_low_pressure)?;
        positive("control_gain", self.control_gain)?;
        non_negative("speed_time_constant", self.speed_time_constant)?;
        positive("max_pump_speed", self.max_pump_speed)?;
        positive("carriage_mass", self.carriage_mass)?;
        non_negative("load_mass", self.load_mass)?;
        non_negative("gravity", self.gravity)?;
        in_range(
            "carriage_gravity_factor",
            self.carriage_gravity_factor,
            -1.0,
            1.0,
        )?;
        non_negative("coulomb_friction", self.coulomb_friction)?;
        non_negative("static_friction", self.static_friction)?;
        if self.static_friction < self.coulomb_friction {
            return Err(ParameterError::OutOfRange {
                name: "static_friction",
                value: self.static_friction,
                min: self.coulomb_friction,
                max: f64::INFINITY,
            });
        }
        positive("stribeck_velocity", self.stribeck_velocity)?;
        positive(
            "friction_smoothing_velocity",
            self.friction_smoothing_velocity,
        )?;
        non_negative("viscous_friction", self.viscous_friction)?;
        positive("end_stop_stiffness", self.end_stop_stiffness)?;
        non_negative("end_stop_damping", self.end_stop_damping)?;
        positive("rope_stiffness", self.rope_stiffness)?;
        non_negative("rope_damping", self.rope_damping)?;
        finite("rope_pickup_position", self.rope_pickup_position)?;
        positive("floor_stiffness", self.floor_stiffness)?;
        non_negative("floor_damping", self.floor_damping)?;
        non_negative("spring_stiffness", self.spring_stiffness)?;
        finite("spring_rest_position", self.spring_rest_position)?;
        let (lo, hi) = self.end_stops();
        in_range("initial_position", self.initial_position, lo, hi)?;
        in_range("max_step", self.max_step, 1e-9, 1e-3)?;
        in_range("tolerance", self.tolerance, 1e-12, 1e-2)?;
        non_negative("noise.white_variance", self.noise.white_variance)?;
        finite("noise.harmonic1_amplitude", self.noise.harmonic1_amplitude)?;
        non_negative("noise.harmonic1_frequency", self.noise.harmonic1_frequency)?;
        finite("noise.harmonic2_amplitude", self.noise.harmonic2_amplitude)?;
        non_negative("noise.harmonic2_frequency", self.noise.harmonic2_frequency)?;
        Ok(())
    }
}

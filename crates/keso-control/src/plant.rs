//! The nominal EHA model of eq. (4): x''' = a1 x' + a2 x'' + b u + F.

use super::error::{finite, positive, ConfigError};

/// The physical parameters of Table 1 (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicalParameters {
    /// Piston area A_p [m^2]. Table 1: 7.854e-3 (printed with unit "m"; it is an area).
    pub piston_area: f64,
    /// Pump displacement D_p [m^3/rad]. Table 1: 1.70e-5.
    pub pump_displacement: f64,
    /// Moving mass m_p [kg]. Table 1: 1300.
    pub moving_mass: f64,
    /// Effective bulk modulus beta_e [Pa]. Table 1: 900 MPa.
    pub bulk_modulus: f64,
    /// Total leakage coefficient C_t [m^3/(s Pa)]. Table 1: 4e-10.
    pub leakage_coefficient: f64,
    /// High-pressure chamber volume V_c [m^3]. Table 1: 0.5 A_p (= 3.927e-3 m^3).
    pub chamber_volume: f64,
    /// Control gain K_a of eq. (2), omega = K_a u (the motor speed loop) [rad/(s V)]. Table 1:
    /// 25.13.
    pub control_gain: f64,
}

impl Default for PhysicalParameters {
    fn default() -> Self {
        Self::TABLE_1
    }
}

impl PhysicalParameters {
    /// The paper's Table 1.
    pub const TABLE_1: Self = Self {
        piston_area: 7.854e-3,
        pump_displacement: 1.70e-5,
        moving_mass: 1300.0,
        bulk_modulus: 900e6,
        leakage_coefficient: 4e-10,
        chamber_volume: 0.5 * 7.854e-3,
        control_gain: 25.13,
    };

    /// Check every parameter: finite, and positive where physical (C_t may be zero).
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("piston_area", self.piston_area)?;
        positive("pump_displacement", self.pump_displacement)?;
        positive("moving_mass", self.moving_mass)?;
        positive("bulk_modulus", self.bulk_modulus)?;
        super::error::non_negative("leakage_coefficient", self.leakage_coefficient)?;
        positive("chamber_volume", self.chamber_volume)?;
        positive("control_gain", self.control_gain)?;
        Ok(())
    }

    /// a1, a2, b of eq. (4).
    pub fn nominal(&self) -> Result<NominalPlant, ConfigError> {
        self.validate()?;
        let mass_volume = self.moving_mass * self.chamber_volume;
        NominalPlant::new(
            -self.piston_area * self.piston_area * self.bulk_modulus / mass_volume,
            -self.leakage_coefficient * self.bulk_modulus / self.chamber_volume,
            self.bulk_modulus * self.piston_area * self.pump_displacement * self.control_gain
                / mass_volume,
        )
    }
}

/// The coefficients of eq. (4): x''' = a1 x' + a2 x'' + b u + F.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalPlant {
    /// a1 = -A_p^2 beta_e / (m V_c) [1/s^2] (hydraulic stiffness over mass).
    pub a1: f64,
    /// a2 = -C_t beta_e / V_c [1/s] (leakage damping).
    pub a2: f64,
    /// b = beta_e A_p D_p K_a / (m V_c) [m/(s^3 V)] (input gain).
    pub b: f64,
}

impl NominalPlant {
    /// Coefficients given directly; a1 and a2 must be finite, b finite and non-zero.
    pub fn new(a1: f64, a2: f64, b: f64) -> Result<Self, ConfigError> {
        finite("a1", a1)?;
        finite("a2", a2)?;
        finite("b", b)?;
        if b == 0.0 {
            return Err(ConfigError::OutOfRange {
                name: "b",
                value: b,
                reason: "the input gain must not be zero",
            });
        }
        Ok(Self { a1, a2, b })
    }
}

/// How the controller is told the nominal plant: Table 1, or a1, a2, b directly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlantModel {
    Physical(PhysicalParameters),
    Coefficients { a1: f64, a2: f64, b: f64 },
}

impl Default for PlantModel {
    fn default() -> Self {
        Self::Physical(PhysicalParameters::TABLE_1)
    }
}

impl PlantModel {
    /// The checked coefficients of eq. (4).
    pub fn nominal(&self) -> Result<NominalPlant, ConfigError> {
        match *self {
            Self::Physical(p) => p.nominal(),
            Self::Coefficients { a1, a2, b } => NominalPlant::new(a1, a2, b),
        }
    }
}

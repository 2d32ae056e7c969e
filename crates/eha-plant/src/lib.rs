//! EHA plant and reference trajectory as plain Rust (no FMI, no unsafe, no
//! allocation per step): the "practical EHA system" the paper simulates in
//! Amesim (Fig. 1 and Fig. 3), for reproducing the paper without Amesim.
//!
//! ```
//! use eha_plant::{Plant, PlantParameters};
//!
//! let mut plant = Plant::new(PlantParameters::default()).unwrap();
//! for _ in 0..100 {
//!     plant.advance(1e-3, 2.0).unwrap(); // 2 V on the motor for 1 ms, held (zero-order hold)
//! }
//! let out = plant.outputs();
//! assert!(out.velocity > 0.0); // positive u drives the piston towards +x
//! println!("x = {} m, y = {} m", out.position, out.measured_position);
//! ```
//!
//! # Hydraulic circuit (Fig. 1)
//!
//! A servo motor drives a bidirectional fixed-displacement pump (speed loop
//! `tau w' = sat(K_a u, +-w_max) - w`, eq. (2) with a 3 ms lag and a 4000 rpm
//! limit) that moves `D_p w` from chamber B to chamber A of a double-rod
//! cylinder. Both chamber pressures are states (gauge, tank = 0):
//!
//! ```text
//! V_A/beta p_A' =  D_p w - A_p x' - C_t (p_A - p_B) - C_e p_A + q_chk,A - q_rel + ...
//! V_B/beta p_B' = -D_p w + A_p x' + C_t (p_A - p_B) - C_e p_B + q_chk,B + q_rel + ...
//! V_A = V0 + A_p (L/2 + x - x_mid),   V_B = V0 + A_p (L/2 - x + x_mid)
//! ```
//!
//! * make-up check valves from the auxiliary source at `charge_pressure` (1
//!   MPa): a stiff one-way flow `G (p_charge - p_i)` into a chamber below it;
//! * two cross-port relief valves (25 MPa cracking, linear flow above);
//! * internal leakage C_t (Table 1's total leakage), optional external leakage;
//! * an optional flushing valve (shuttle-selected bleed of the low side),
//!   off by default (see [`PlantParameters::flushing_conductance`]).
//!
//! While the valves are closed and `C_e = 0`, subtracting the two equations
//! gives exactly the paper's eq. (1) for `p_L = p_A - p_B` with
//! `V_c(x) = V_A V_B / (V_A + V_B)` (the series compliance of the two
//! chambers). The dead volume is chosen so that `V_c(mid-stroke) = 0.5 A_p`
//! (Table 1), which makes the small-signal model at mid-stroke, with the full
//! 1300 kg coupled mass, exactly the paper's a1 = -10874.8, a2 = -91.673,
//! b = 591.52 (tested in `tests/plant_linearization.rs`). Away from mid-stroke
//! V_c shrinks (0.375 A_p at the ends of the reference motion), and whenever a
//! chamber sits on its make-up check valve only the other chamber is compliant
//! — both real deviations from the nominal model that the observer must absorb.
//!
//! # Load (Fig. 3, pulley and wire rope)
//!
//! The moving mass m_p = 1300 kg of Table 1 is split into the carriage (piston,
//! rods and rope anchor, 500 kg by default) and a hanging load (800 kg). The
//! cylinder stands vertically and pulls the rope down over an overhead sheave:
//! `+x` lifts the load, and the carriage weight acts along `+x` (a partial
//! counterweight). The rope only pulls: tension `max(0, k s + c s')` for
//! stretch `s = x - x_pickup - z > 0`, else 0. The load (height `z`) obeys
//! `m_L z'' = T - m_L g + F_floor` with a one-sided spring-damper floor
//! (landing pad or buffer) at `z = 0`. The carriage obeys eq. (3):
//! `m_c x'' = A_p p_L - F_L - f_f`, `F_L = T - m_c g - F_stop - F_ext`, with
//! Stribeck/Coulomb friction smoothed by `tanh(v / 1 mm/s)`, viscous friction,
//! and stiff spring-damper end stops at `x_mid -+ L/2`.
//!
//! **Why the chambers swap.** The load pressure `p_L` changes sign wherever
//! the net force on the piston does. In the default plant (calibrated to the
//! paper's numbers, `python -m keso_asmc.paper calibrate`) the
//! 500 kg carriage counterweights most of the 800 kg load, and at the bottom
//! the load rests partly on a soft spring buffer: the net force changes sign at
//! the start of the rise (about 0.58 s of each 5 s cycle, load lifted off the
//! buffer over the first 0.06 m), at the start of the fall (3.07 s, the
//! downward acceleration), and twice near the end of the fall (4.50 s and 4.74
//! s, where the load is set down on the buffer). In the long-rope plant
//! ([`PlantParameters::long_rope`]: 200 kg carriage, 1100 kg load, stiff pad)
//! below `x_pickup` = 0.02 m the load rests on the floor and the rope is slack:
//! the pressure holds up the carriage alone, `p_L ~ -m_c g / A_p = -0.25 MPa`
//! (chamber B high); early in the rise the rope tightens with a snatch, lifts
//! the load off the pad, and `p_L` jumps to about `(m_L - m_c) g / A_p = +1.12
//! MPa`; late in the fall the load lands with a pressure impact; the swaps come
//! at about 0.7 s and 4.8 s and the effective moving mass jumps between 200 kg
//! and 1300 kg there. Either is a "model discontinuity and pressure impact" of
//! the kind the paper reports at its chamber transitions (its unspecified
//! trajectory gives them at 1.1 s and 4.1 s).
//!
//! # Integration
//!
//! [`Plant::advance`] integrates over one communication step with the input
//! held, landing exactly on its end, with the [`Integrator`] of the
//! parameters:
//!
//! * [`Integrator::DormandPrince`] (default): adaptive Dormand-Prince 5(4)
//!   with error control to [`PlantParameters::tolerance`] (1e-9), the step size
//!   carried over between communication steps, and the contacts and valves as
//!   located events (module [`integrator`]). The plant's time scales are slow
//!   against 1 ms (hydraulic mode about 104 rad/s with the load, 330 rad/s for
//!   the bare carriage, end stops 710 rad/s), and its stiffest active terms
//!   (the Coulomb smoothing, up to 6000 1/s, an open check valve, up to 2.3e4
//!   1/s) stay within the explicit stability region at the steps accuracy
//!   asks for; what a fixed step must resolve are the switches, and those are
//!   located instead. About 20 right-hand sides per 1 ms in closed loop.
//! * [`Integrator::Rk4`]: the reference, classic RK4 with equal substeps of at
//!   most `max_step` = 10 us (400 right-hand sides per 1 ms).
//!
//! # Measurement
//!
//! See [`noise`]: `y = x_p + white + 1e-4 sin(4 pi t) + 1e-5 sin(40 pi t)`,
//! one white sample (variance 1e-7 m^2) per output instant, seeded and
//! restorable. True states are separate outputs ([`PlantOutputs`]).

#![forbid(unsafe_code)]

pub mod designs;
pub mod integrator;
mod model;
pub mod noise;
mod params;
pub mod portable;
pub mod reference;

pub use model::{
    evaluate, idx, Auxiliary, Plant, PlantError, PlantOutputs, StateVector, NUM_STATES,
};
pub use noise::{MeasurementNoise, NoiseParameters, Xoshiro256PlusPlus};
pub use params::{Integrator, NominalPlant, ParameterError, PlantParameters};
pub use reference::{ReferenceError, ReferenceParameters, ReferenceSample, ReferenceTrajectory};

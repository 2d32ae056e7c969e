//! KESO-ASMC: the electro-hydraulic actuator controller of Lao & Chen,
//! "Adaptive Sliding Mode Control of an Electro-Hydraulic Actuator With a
//! Kalman Extended State Observer", IEEE Access 12 (2024).
//!
//! - [`control`] is the plain-Rust control core (no FMI, no unsafe);
//! - [`fmi`] is the FMI layer shared by every FMU of the project (its `fmi3` module holds the
//!   crate's only unsafe code: the C ABI);
//! - [`models`] is the per-model glue between the two (no unsafe).
//!
//! Unsafe code is denied crate-wide and allowed only in [`fmi`]; the modules that must never
//! contain any also `forbid` it.
#![deny(unsafe_code)]

pub mod control;
#[allow(unsafe_code)]
pub mod fmi;
pub mod models;
pub mod plant;

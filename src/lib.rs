//! KESO-ASMC: the electro-hydraulic actuator controller of Lao & Chen,
//! "Adaptive Sliding Mode Control of an Electro-Hydraulic Actuator With a
//! Kalman Extended State Observer", IEEE Access 12 (2024).
//!
//! [`control`] is the plain-Rust control core (no FMI, no unsafe).
#![forbid(unsafe_code)]

pub mod control;
pub mod plant;

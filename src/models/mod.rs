//! Per-model glue between the plain-Rust cores and the FMI layer: one module per FMU.
#![forbid(unsafe_code)]
pub mod eha_plant;
pub mod keso_asmc;
pub mod trapezoid_reference;

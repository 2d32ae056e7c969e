//! Per-model glue between the control core and the FMI layer: one module per FMU.
#![forbid(unsafe_code)]
pub mod keso_asmc;

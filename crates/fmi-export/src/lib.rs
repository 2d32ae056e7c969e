//! The FMI layer shared by every FMU of the project, modelled on the structure of the
//! Modelica Reference-FMUs: per-model code (each FMU's glue under `fmus/<Name>/src/lib.rs`)
//! apart from one front end written once and generic over a [`model::Model`].
//!
//! An FMU crate implements [`model::Model`] for its model, includes the table that
//! `fmi_model_description::build_script` generated from its TOML, and exports the C API:
//!
//! ```ignore
//! include!(concat!(env!("OUT_DIR"), "/Lag.rs")); // MODEL_INFO, typed handles, vr::*
//! #[cfg(feature = "fmi3")]
//! fmi_export::export_fmi3!(LagModel);
//! #[cfg(feature = "fmi2")]
//! fmi_export::export_fmi2!(LagModel);
//! ```
//!
//! - [`model`]: the model trait, the generated variable table types and the value store;
//! - [`instance`]: the state machine and every check (FMI-version independent);
//! - [`clock`]: sample instants of sampled-data models inside communication steps;
//! - [`state`]: the portable serialized-state format;
//! - [`log`]: log categories and policy;
//! - [`xml`]: modelDescription.xml (FMI 3.0) from the table;
//! - [`ffi`]: the C-ABI plumbing both front ends share (handles, panic barrier, pointer
//!   checks, logging, FMU-state boxes);
//! - [`fmi3`]: the FMI 3.0 C ABI and [`crate::export_fmi3!`];
//! - `fmi2` (feature `fmi2`): the FMI 2.0 co-simulation C ABI and `export_fmi2!`;
//! - [`xml2`], [`uri`]: the FMI 2.0 modelDescription.xml and resource-location URIs;
//! - unsafe code lives only in `ffi`, `fmi2` and `fmi3`;
//! - `fixture` (feature `fixture`): the `Lag` model that tests this layer on its own.
#![deny(clippy::undocumented_unsafe_blocks)]

// The generated model tables name `::fmi_export::model`, in this crate too (the fixture).
extern crate self as fmi_export;

pub mod clock;
pub mod ffi;
#[cfg(feature = "fmi2")]
pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod log;
pub mod model;
pub mod state;
pub mod status;
pub mod uri;
pub mod xml;
pub mod xml2;

#[cfg(any(test, feature = "fixture"))]
pub mod fixture;
#[cfg(test)]
mod tests;

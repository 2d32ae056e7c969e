//! The FMI layer shared by every FMU of the project, modelled on the structure of the
//! Modelica Reference-FMUs: per-model code ([`crate::models`]) apart from one front end
//! written once and generic over a [`model::Model`].
//!
//! - [`model`]: the model trait, the generated variable table types and the value store;
//! - [`instance`]: the state machine and every check (FMI-version independent);
//! - [`clock`]: sample instants of sampled-data models inside communication steps;
//! - [`state`]: the portable serialized-state format;
//! - [`log`]: log categories and policy;
//! - [`xml`]: modelDescription.xml and the README variable table from the table;
//! - [`ffi`]: the C-ABI plumbing both front ends share (handles, panic barrier, pointer
//!   checks, logging, FMU-state boxes);
//! - [`fmi3`]: the FMI 3.0 C ABI and [`crate::export_fmi3!`];
//! - `fmi2` (feature `fmi2`): the FMI 2.0 co-simulation C ABI and `export_fmi2!`;
//! - [`xml2`], [`uri`]: the FMI 2.0 modelDescription.xml and resource-location URIs;
//! - unsafe code lives only in `ffi`, `fmi2`, `fmi3` and `loader`;
//! - [`loader`]: a small importer (dlopen) for tests and benchmarks.
#![deny(clippy::undocumented_unsafe_blocks)]

pub mod clock;
pub mod ffi;
#[cfg(feature = "fmi2")]
pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod loader;
pub mod log;
pub mod model;
pub mod state;
pub mod status;
pub mod uri;
pub mod xml;
pub mod xml2;

#[cfg(test)]
pub(crate) mod fixture;
#[cfg(test)]
mod tests;

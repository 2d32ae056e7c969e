//! TrapezoidReference.fmu: the paper's trapezoidal displacement reference (`eha_plant::reference`) as an FMI co-simulation FMU.
//!
//! The model glue is in [`model`] (no unsafe code); the FMI plumbing is `fmi_export`'s,
//! shared by every FMU of the project. Built with feature `fmi3` this crate's cdylib exports
//! the FMI 3.0 C API, with feature `fmi2` the FMI 2.0 one (`cargo run -p xtask -- fmu`
//! builds both and packs `dist/TrapezoidReference.fmu` and `dist/TrapezoidReference-fmi2.fmu`). Its variables are in
//! `TrapezoidReference.toml` (the one source of truth) and in the generated `README.md` beside it.
pub mod model;

pub use model::{parameters_from, vr, Parameters, TrapezoidReferenceModel, MODEL_INFO};

#[cfg(feature = "fmi3")]
fmi_export::export_fmi3!(crate::model::TrapezoidReferenceModel);
#[cfg(feature = "fmi2")]
fmi_export::export_fmi2!(crate::model::TrapezoidReferenceModel);

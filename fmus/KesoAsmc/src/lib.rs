//! KesoAsmc.fmu: the KESO-ASMC controller of `keso_control` as an FMI co-simulation FMU.
//!
//! The model glue (no unsafe code) is in [`model`] (the mapping onto the control core and the
//! state), [`sampling`] (which sample a step runs) and `advice.rs` (what the FMU logs about it), [`preset`] (the `preset` parameter's rule); the FMI plumbing is `fmi_export`'s,
//! shared by every FMU of the project. Built with feature `fmi3` this crate's cdylib exports
//! the FMI 3.0 C API, with feature `fmi2` the FMI 2.0 one (`cargo run -p xtask -- fmu`
//! builds both and packs `dist/KesoAsmc.fmu` and `dist/KesoAsmc-fmi2.fmu`). Its variables are in
//! `KesoAsmc.toml` (the one source of truth) and in the generated `README.md` beside it.
mod advice;
pub mod model;
pub mod preset;
pub mod sampling;

pub use keso_control::advisor::{
    ADVISOR_DISTURBANCE_SHARE, ADVISOR_GAIN_TOLERANCE, ADVISOR_HYSTERESIS, ADVISOR_WINDOW,
};
pub use model::{config_from, config_of, enums, vr, KesoAsmcModel, Parameters, MODEL_INFO};
pub use sampling::{MAX_FOLLOWED_STEP, MAX_SAMPLES_PER_STEP, STEP_CHANGES_REPORTED};

#[cfg(feature = "fmi3")]
fmi_export::export_fmi3!(crate::model::KesoAsmcModel);
#[cfg(feature = "fmi2")]
fmi_export::export_fmi2!(crate::model::KesoAsmcModel);

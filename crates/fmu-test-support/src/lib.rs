//! Test tooling for the project's FMUs, kept out of the product crates:
//!
//! - [`loader`]: a small importer that dlopens a packaged FMU's binary (benchmarks, harness);
//! - [`abi`]: an in-process driver of the generic C functions behind `export_fmi3!` /
//!   `export_fmi2!` for one model, with log capture (the misuse matrix, the hardening tests);
//! - `examples/fmu_harness.rs`: the hardening harness (valgrind, threads, soak) over the
//!   dlopened binaries of `dist/`.
//!
//! The tests of this crate (`tests/`) drive every FMU through its C functions: the misuse
//! matrix and the bad-parameter and bad-signal tests.
#![allow(clippy::undocumented_unsafe_blocks)]

pub mod abi;
pub mod loader;

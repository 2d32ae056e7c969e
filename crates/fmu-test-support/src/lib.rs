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

/// Asserts that the docs page `page` (a path under `docs/src/`) states `phrase` word for word.
/// The tests that count something a page quotes (the misuse matrix's calls, the refused
/// parameter values) build the phrase from their own count, so the page cannot keep a number
/// the code no longer gives.
pub fn assert_the_docs_state(page: &str, phrase: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs/src")
        .join(page);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    assert!(
        text.contains(phrase),
        "docs/src/{page} does not state \"{phrase}\" (the count this test made): update the page"
    );
}

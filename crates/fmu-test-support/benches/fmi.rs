//! KesoAsmc.so through its C ABI, loaded with dlopen (`fmu_test_support::loader`):
//! - `fmi3DoStep` with h = Ts (one controller sample per call), target <= 200 ns median;
//! - instantiate + enter/exit initialization (+ free), target <= 200 us median.
//!
//! Builds the release FMU binary first (`cargo rustc --release -p keso-asmc-fmu --features fmi3 --lib --crate-type cdylib`), or uses
//! `$KESO_ASMC_SO`. Run: `cargo bench -p fmu-test-support --bench fmi`.
use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;

use criterion::{criterion_group, criterion_main, Criterion};
use fmi_export::fmi3::sys::fmi3Status_fmi3OK as OK;
use fmu_test_support::loader::Library;
use keso_asmc_fmu::{vr, MODEL_INFO};

const TS: f64 = 1e-3;

fn library() -> Library {
    let path = match std::env::var("KESO_ASMC_SO") {
        Ok(p) => PathBuf::from(p),
        Err(_) => {
            let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
            let status = Command::new(env!("CARGO"))
                .current_dir(&root)
                .args([
                    "rustc",
                    "--quiet",
                    "--release",
                    "-p",
                    "keso-asmc-fmu",
                    "--features",
                    "fmi3",
                ])
                // The lib as a cdylib (the crate declares an rlib), as xtask builds it.
                .args(["--lib", "--crate-type", "cdylib"])
                .status()
                .expect("cargo");
            assert!(status.success(), "building the FMU binary failed");
            root.join("target/release/libkeso_asmc_fmu.so")
        }
    };
    Library::load(&path).expect("load KesoAsmc.so")
}

fn benches(c: &mut Criterion) {
    let lib = library();
    let token = MODEL_INFO.instantiation_token;

    let inst = lib.instantiate("bench", token, false).expect("instantiate");
    assert_eq!(inst.enter_initialization_mode(0.0), OK);
    assert_eq!(inst.exit_initialization_mode(), OK);
    assert_eq!(inst.set_float64(&[vr::X_REF, vr::Y], &[0.01, 0.0]), OK);
    let mut k = 0u64;
    c.bench_function("fmi3DoStep h=Ts (one KESO-ASMC sample)", |b| {
        b.iter(|| {
            let (s, _) = inst.do_step(black_box(k as f64 * TS), TS);
            k += 1;
            s
        })
    });
    // Every timed call succeeded: the instance is still in step with the master's time.
    assert_eq!(
        inst.do_step(k as f64 * TS, TS).0,
        OK,
        "a timed fmi3DoStep failed"
    );
    let (_, u) = inst.get_float64(&[vr::U]);
    assert!(u[0].is_finite());
    drop(inst);

    c.bench_function("instantiate + enter/exit initialization + free", |b| {
        b.iter(|| {
            let i = lib.instantiate("bench", token, false).expect("instantiate");
            assert_eq!(i.enter_initialization_mode(0.0), OK);
            assert_eq!(i.exit_initialization_mode(), OK);
            i
        })
    });
}

criterion_group!(fmi, benches);
criterion_main!(fmi);

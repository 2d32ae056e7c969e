//! memory.x for cortex-m-rt's link.x, and the recorded loop (KESO_REPLAY, written by
//! scripts/target.sh) into the image.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    let replay = env::var("KESO_REPLAY").expect("KESO_REPLAY: the recorded loop (scripts/target.sh)");
    fs::copy(&replay, out.join("replay.bin")).unwrap();
    println!("cargo:rerun-if-env-changed=KESO_REPLAY");
    println!("cargo:rerun-if-changed={replay}");
}

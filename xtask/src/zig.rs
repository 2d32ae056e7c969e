//! The native Linux binaries through cargo-zigbuild and zig (both from the Python registry,
//! installed into the venv by scripts/setup.sh): linked against glibc 2.17 symbol stubs
//! (target `x86_64-unknown-linux-gnu.2.17`) and zig's static libunwind instead of
//! `libgcc_s.so.1`, so that the FMUs load on RHEL 7/8, Ubuntu 20.04 and HPC clusters, not only
//! on a glibc as new as the build machine's. rustc and the code it generates are the same as
//! with the default linker; only the link step differs ([`super::cross::check_linux_runtime`]
//! checks the result).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The Rust target of the native Linux binaries.
pub const TARGET: &str = "x86_64-unknown-linux-gnu";
/// The same, with the glibc version cargo-zigbuild links against.
pub const TARGET_GLIBC: &str = "x86_64-unknown-linux-gnu.2.17";

/// The venv's `bin` (`$VENV`, default `.venv`, as in scripts/setup.sh).
fn venv_bin(root: &Path) -> PathBuf {
    let venv = std::env::var("VENV").map_or_else(|_| root.join(".venv"), PathBuf::from);
    let venv = if venv.is_absolute() {
        venv
    } else {
        root.join(venv)
    };
    venv.join("bin")
}

/// `cargo-zigbuild` with the venv's zig on `PATH`.
pub fn cargo_zigbuild(root: &Path) -> Result<Command, String> {
    let bin = venv_bin(root);
    let exe = bin.join("cargo-zigbuild");
    if !exe.is_file() {
        return Err(format!(
            "{} missing: run `. scripts/setup.sh && setup_venv` (pip installs cargo-zigbuild \
             and ziglang into the venv)",
            exe.display()
        ));
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut paths = vec![bin];
    paths.extend(std::env::split_paths(&path));
    let mut c = Command::new(exe);
    c.env(
        "PATH",
        std::env::join_paths(paths).map_err(|e| e.to_string())?,
    );
    // fmi-sys runs bindgen in its build script. cargo-zigbuild hands it zig's include
    // directories relative to the working directory, which the build script (run in its own
    // directory) cannot find; the FMI headers need only stdint.h, stddef.h and stdlib.h, the
    // same in the host's glibc headers. This variable (the exact target) takes precedence
    // over cargo-zigbuild's (the underscored one).
    c.env(
        format!("BINDGEN_EXTRA_CLANG_ARGS_{TARGET}"),
        format!(
            "-I{} -I/usr/include/x86_64-linux-gnu -I/usr/include",
            super::cross::clang_resource_include()?.display()
        ),
    );
    Ok(c)
}

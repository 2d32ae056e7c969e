//! The platforms every FMU carries and the cross builds behind them.
//!
//! | platform | FMI 3.0 folder | FMI 2.0 folder | built by |
//! |---|---|---|---|
//! | x86_64 Linux | `x86_64-linux` | `linux64` | the host toolchain, linked by zig for glibc 2.17 (`zig.rs`) |
//! | x86_64 Windows | `x86_64-windows` | `win64` | Debian's rustc-web + rust-web-src, mingw-w64 |
//! | aarch64 Linux | `aarch64-linux` | (none: FMI 2.0 has no name for it) | the same, linked by zig for glibc 2.17 |
//!
//! The cross builds use Debian's compiler (`/usr/bin/cargo` with `RUSTC=/usr/bin/rustc`, both
//! overridable by `CROSS_CARGO` / `CROSS_RUSTC`) because it ships the std sources that
//! `-Zbuild-std` needs (`RUSTC_BOOTSTRAP=1`); the rustup proxies first on PATH do not match
//! those sources. They go to their own target dirs (`target/cross/<triple>`, under
//! `$CROSS_TARGET_DIR` if set) so the native incremental builds stay untouched and the targets
//! build at the same time (one cargo process each; the release profile's LTO link of a
//! library is single-threaded).
//!
//! `NATIVE_ONLY=1` in the environment, or `--native-only` on the command line, skips the
//! cross platforms (quick local work); the archives then carry the native binary only.
//!
//! Every cross binary is checked before it goes into an archive: its machine, that it exports
//! exactly the expected FMI functions, for Windows that it imports system DLLs only (no
//! mingw runtime such as libgcc_s or libwinpthread, which a user's machine does not have),
//! for Linux that it needs glibc's libraries only, up to GLIBC_2.17 ([`check_linux_runtime`]).

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use object::{Architecture, BinaryFormat, Object as _};

/// FMI versions, for the platform folder names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    V2,
    V3,
}

/// One platform an FMU carries a binary for.
pub struct Platform {
    /// Folder under `binaries/` in an FMI 3.0 archive.
    pub fmi3: &'static str,
    /// Folder under `binaries/` in an FMI 2.0 archive (`None`: not in FMI 2.0 archives).
    pub fmi2: Option<&'static str>,
    /// Rust target triple of a cross build; `None` for the native build.
    pub target: Option<&'static str>,
    /// The C cross compiler: the linker of a Windows target (Linux targets are linked by
    /// zig, `zig.rs`), and the smoke test's compiler.
    linker: &'static str,
    /// The cross sysroot's include directory for bindgen.
    include: &'static str,
    windows: bool,
    architecture: Architecture,
}

pub const PLATFORMS: &[Platform] = &[
    Platform {
        fmi3: "x86_64-linux",
        fmi2: Some("linux64"),
        target: None,
        linker: "cc",
        include: "/usr/include",
        windows: false,
        architecture: Architecture::X86_64,
    },
    Platform {
        fmi3: "x86_64-windows",
        fmi2: Some("win64"),
        target: Some("x86_64-pc-windows-gnu"),
        linker: "x86_64-w64-mingw32-gcc",
        include: "/usr/x86_64-w64-mingw32/include",
        windows: true,
        architecture: Architecture::X86_64,
    },
    Platform {
        fmi3: "aarch64-linux",
        fmi2: None,
        target: Some("aarch64-unknown-linux-gnu"),
        linker: "aarch64-linux-gnu-gcc",
        include: "/usr/aarch64-linux-gnu/include",
        windows: false,
        architecture: Architecture::Aarch64,
    },
];

/// DLLs a Windows binary may import: Windows system libraries only.
const WINDOWS_SYSTEM_DLLS: &[&str] = &[
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "ucrtbase.dll",
    "advapi32.dll",
    "bcrypt.dll",
    "bcryptprimitives.dll",
    "userenv.dll",
    "ws2_32.dll",
];

/// `dll` (lower case) is a Windows system library: [`WINDOWS_SYSTEM_DLLS`] or an API set.
fn is_windows_system_dll(dll: &str) -> bool {
    WINDOWS_SYSTEM_DLLS.contains(&dll) || dll.starts_with("api-ms-win-")
}

static NATIVE_ONLY_FLAG: AtomicBool = AtomicBool::new(false);

/// `--native-only` was given on the command line.
pub fn set_native_only(on: bool) {
    NATIVE_ONLY_FLAG.store(on, Ordering::Relaxed);
}

/// Only the native platform is wanted (`--native-only` or `NATIVE_ONLY` set and not `0`).
pub fn native_only() -> bool {
    NATIVE_ONLY_FLAG.load(Ordering::Relaxed)
        || std::env::var("NATIVE_ONLY").is_ok_and(|v| !v.is_empty() && v != "0")
}

impl Platform {
    /// The folder of this platform in an archive of `version`, if it has one there.
    pub fn folder(&self, version: FmiVersion) -> Option<&'static str> {
        match version {
            FmiVersion::V3 => Some(self.fmi3),
            FmiVersion::V2 => self.fmi2,
        }
    }

    /// The file name of a model's binary in the archive: `<id>.dll` or `<id>.so`.
    pub fn binary_name(&self, model_identifier: &str) -> String {
        let ext = if self.windows { "dll" } else { "so" };
        format!("{model_identifier}.{ext}")
    }

    /// The file cargo writes for the cdylib crate `crate_name` (underscores).
    fn cargo_file(&self, crate_name: &str) -> String {
        if self.windows {
            format!("{crate_name}.dll")
        } else {
            format!("lib{crate_name}.so")
        }
    }
}

/// The cross platforms to build now (none with [`native_only`]).
pub fn cross_platforms() -> impl Iterator<Item = &'static Platform> {
    let skip = native_only();
    PLATFORMS
        .iter()
        .filter(move |p| p.target.is_some() && !skip)
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn cross_target_dir() -> PathBuf {
    std::env::var_os("CROSS_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target").join("cross"))
}

/// clang's own include directory (stdbool.h, stddef.h: bindgen needs it for a cross target),
/// the newest of `/usr/lib/llvm-*/lib/clang/*/include`.
pub fn clang_resource_include() -> Result<PathBuf, String> {
    let mut found: Vec<(Vec<u32>, PathBuf)> = Vec::new();
    let version = |s: &str| -> Vec<u32> { s.split('.').filter_map(|p| p.parse().ok()).collect() };
    for llvm in fs::read_dir("/usr/lib").map_err(|e| format!("/usr/lib: {e}"))? {
        let llvm = llvm.map_err(|e| e.to_string())?;
        let name = llvm.file_name().to_string_lossy().into_owned();
        let Some(major) = name.strip_prefix("llvm-") else {
            continue;
        };
        let Ok(entries) = fs::read_dir(llvm.path().join("lib").join("clang")) else {
            continue;
        };
        for entry in entries.flatten() {
            let include = entry.path().join("include");
            if include.join("stdbool.h").is_file() {
                let mut v = version(major);
                v.extend(version(&entry.file_name().to_string_lossy()));
                found.push((v, include));
            }
        }
    }
    found.sort();
    found.pop().map(|(_, p)| p).ok_or_else(|| {
        "no clang resource include dir (/usr/lib/llvm-*/lib/clang/*/include/stdbool.h): \
         install libclang-dev"
            .into()
    })
}

/// Results of the cross builds of this run, by (target, package, feature): the built library.
type Built = HashMap<(&'static str, String, &'static str), Result<PathBuf, String>>;
static BUILT: Mutex<Option<Built>> = Mutex::new(None);

/// Builds the cdylib package `package` with the export feature `feature` (`fmi3` or `fmi2`;
/// its library file `file`) for `platform`, once per run, and returns the path of a copy of
/// the library that the other feature's build does not overwrite.
///
/// One package and one feature per cargo invocation: building both versions at once would
/// unify their features (`fmi2` enables `fmi-export/fmi2`, which must stay out of the FMI
/// 3.0 binaries). Each target has its own target dir, so the builds of different targets can
/// run at once.
fn build(
    platform: &Platform,
    package: &str,
    feature: &'static str,
    file: &str,
) -> Result<PathBuf, String> {
    let target = platform
        .target
        .ok_or("the native platform is built by the packaging itself")?;
    let key = (target, package.to_owned(), feature);
    if let Some(r) = BUILT
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .get_or_insert_with(HashMap::new)
        .get(&key)
    {
        return r.clone();
    }
    let r = run_cross_build(platform, target, package, feature).and_then(|dir| {
        let copy = dir.join(format!("{file}.{feature}"));
        fs::copy(dir.join(file), &copy).map_err(|e| format!("{}: {e}", copy.display()))?;
        Ok(copy)
    });
    BUILT
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .get_or_insert_with(HashMap::new)
        .insert(key, r.clone());
    r
}

/// The target dir of one FMI version's builds: `name` for fmi3, `name-fmi2` for fmi2. Cargo
/// names a cdylib without a hash of its features, so the fmi3 and fmi2 builds of one crate in
/// one target dir write the same file, and a build that cargo finds fresh (its fingerprint is
/// per feature set) would hand back the other version's binary (seen: a Windows fmi3 DLL
/// exporting the fmi2 functions). One dir per version costs one more build of the
/// dependencies (and of std, for a cross target) the first time.
pub fn feature_target_dir(name: &str, feature: &str) -> String {
    if feature == "fmi2" {
        format!("{name}-fmi2")
    } else {
        name.to_owned()
    }
}

fn run_cross_build(
    platform: &Platform,
    target: &str,
    package: &str,
    feature: &str,
) -> Result<PathBuf, String> {
    let cargo = std::env::var("CROSS_CARGO").unwrap_or_else(|_| "/usr/bin/cargo".into());
    let rustc = std::env::var("CROSS_RUSTC").unwrap_or_else(|_| "/usr/bin/rustc".into());
    let hint = "install Debian's rustc-web cargo-web rust-web-src gcc-mingw-w64-x86-64 \
                gcc-aarch64-linux-gnu libc6-dev-arm64-cross (see .ci/run), or set NATIVE_ONLY=1";
    if !Path::new(&cargo).exists() || !Path::new(&rustc).exists() {
        return Err(format!(
            "cross build for {target}: {cargo} or {rustc} missing: {hint}"
        ));
    }
    let target_env = target.replace('-', "_");
    let bindgen_args = format!(
        "-I{} -I{}",
        clang_resource_include()?.display(),
        platform.include
    );
    let dir = cross_target_dir().join(feature_target_dir(target, feature));
    let start = std::time::Instant::now();
    // Linux: Debian's cargo through cargo-zigbuild, linked by zig against glibc 2.17 with
    // zig's static libunwind (no libgcc_s), as the native binaries (zig.rs); Windows: mingw.
    let (mut command, target_arg) = if platform.windows {
        let mut c = Command::new(&cargo);
        c.env_remove("CARGO").env(
            format!("CARGO_TARGET_{}_LINKER", target_env.to_uppercase()),
            platform.linker,
        );
        (c, target.to_owned())
    } else {
        let mut c = super::zig::cargo_zigbuild(&root())?;
        c.env("CARGO", &cargo);
        (c, format!("{target}.2.17"))
    };
    let out = command
        .current_dir(root())
        // Settings of the outer (rustup) cargo must not leak into Debian's.
        .env_remove("RUSTUP_TOOLCHAIN")
        .env_remove("RUSTC_WRAPPER")
        .env("RUSTC", &rustc)
        .env("RUSTC_BOOTSTRAP", "1")
        .env(
            format!("BINDGEN_EXTRA_CLANG_ARGS_{target_env}"),
            &bindgen_args,
        )
        // The exact target's variable wins over the one cargo-zigbuild sets (zig.rs).
        .env(format!("BINDGEN_EXTRA_CLANG_ARGS_{target}"), &bindgen_args)
        .args([
            "rustc",
            "--quiet",
            "--release",
            "-p",
            package,
            "--features",
            feature,
        ])
        // The lib as a cdylib only (the crate declares an rlib, see fmus/*/Cargo.toml).
        .args(["--lib", "--crate-type", "cdylib"])
        .args(["-Zbuild-std=std,panic_unwind", "--target", &target_arg])
        .arg("--target-dir")
        .arg(&dir)
        .output()
        .map_err(|e| format!("{cargo}: {e}: {hint}"))?;
    if !out.status.success() {
        return Err(format!(
            "cross build of {package} ({feature}) for {target} failed ({hint}):\n{}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    eprintln!(
        "xtask: {package} ({feature}) for {target}: {:.0} s (target dir {})",
        start.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(dir.join(target).join("release"))
}

/// Checks a built binary for `platform`: the machine, exactly `n_functions` exports starting
/// with `prefix` and no other export but those in `others`, and for Windows imports of
/// system DLLs only.
pub fn check_binary(
    path: &Path,
    platform: &Platform,
    prefix: &str,
    n_functions: usize,
    others: &[&str],
) -> Result<(), String> {
    let data = fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let file = object::File::parse(&*data).map_err(|e| format!("{}: {e}", path.display()))?;
    let format = if platform.windows {
        BinaryFormat::Pe
    } else {
        BinaryFormat::Elf
    };
    if file.format() != format || file.architecture() != platform.architecture {
        return Err(format!(
            "{} is {:?} {:?}, expected {format:?} {:?}",
            path.display(),
            file.format(),
            file.architecture(),
            platform.architecture
        ));
    }
    let exports = file.exports().map_err(|e| e.to_string())?;
    let mut names: Vec<String> = exports
        .iter()
        .map(|e| String::from_utf8_lossy(e.name()).into_owned())
        .collect();
    names.sort();
    names.dedup();
    let extra: Vec<&String> = names
        .iter()
        .filter(|n| !n.starts_with(prefix) && !others.contains(&n.as_str()))
        .collect();
    let n = names.iter().filter(|n| n.starts_with(prefix)).count();
    if !extra.is_empty() || n != n_functions {
        return Err(format!(
            "{} must export exactly the {n_functions} {prefix} functions, exports {n} \
             (others: {extra:?})",
            path.display()
        ));
    }
    if !platform.windows {
        check_linux_runtime(path)?;
    }
    if platform.windows {
        let imports = file.imports().map_err(|e| e.to_string())?;
        let mut dlls: Vec<String> = imports
            .iter()
            .map(|i| String::from_utf8_lossy(i.library()).to_lowercase())
            .collect();
        dlls.sort();
        dlls.dedup();
        let foreign: Vec<&String> = dlls.iter().filter(|d| !is_windows_system_dll(d)).collect();
        if !foreign.is_empty() {
            return Err(format!(
                "{} imports non-system DLLs {foreign:?} (a mingw runtime such as libgcc_s or \
                 libwinpthread must be linked statically); imports: {dlls:?}",
                path.display()
            ));
        }
    }
    Ok(())
}

/// The newest glibc symbol version a Linux binary may need: the manylinux2014 baseline
/// (RHEL/CentOS 7, Ubuntu 14.04 and later; HPC clusters).
pub const MAX_GLIBC: (u32, u32) = (2, 17);

/// The shared libraries a Linux binary may need: glibc's own (libgcc_s, libstdc++ or any
/// other runtime must be linked statically: a user's machine may not have it).
const GLIBC_LIBRARIES: &[&str] = &[
    "libc.so.6",
    "libm.so.6",
    "libdl.so.2",
    "libpthread.so.0",
    "librt.so.1",
    "ld-linux-x86-64.so.2",
    "ld-linux-aarch64.so.1",
];

/// What a Linux binary needs from the system.
pub struct LinuxNeeds {
    /// The shared libraries (`NEEDED`).
    pub libraries: Vec<String>,
    /// The glibc versions of its symbols (`GLIBC_x.y` of its version needs), sorted.
    pub glibc: Vec<(u32, u32)>,
}

/// [`LinuxNeeds`] of a binary, as `readelf -d -V` prints them.
pub fn linux_needs(path: &Path) -> Result<LinuxNeeds, String> {
    let out = Command::new("readelf")
        .args(["-d", "-V", "-W"])
        .arg(path)
        .output()
        .map_err(|e| format!("readelf: {e} (binutils)"))?;
    if !out.status.success() {
        return Err(format!("readelf failed on {}", path.display()));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut needed = Vec::new();
    let mut versions = Vec::new();
    for line in text.lines() {
        if line.contains("(NEEDED)") {
            if let Some(lib) = line.split('[').nth(1).and_then(|s| s.split(']').next()) {
                needed.push(lib.to_owned());
            }
        }
        for word in line.split_whitespace() {
            if let Some(v) = word.strip_prefix("GLIBC_") {
                let mut parts = v.split('.').map(|p| p.parse::<u32>());
                if let (Some(Ok(major)), Some(Ok(minor))) = (parts.next(), parts.next()) {
                    versions.push((major, minor));
                }
            }
        }
    }
    needed.sort();
    needed.dedup();
    versions.sort();
    versions.dedup();
    Ok(LinuxNeeds {
        libraries: needed,
        glibc: versions,
    })
}

/// A Linux binary needs glibc's libraries only, at symbol versions up to [`MAX_GLIBC`].
pub fn check_linux_runtime(path: &Path) -> Result<(), String> {
    let LinuxNeeds {
        libraries: needed,
        glibc: versions,
    } = linux_needs(path)?;
    let foreign: Vec<&String> = needed
        .iter()
        .filter(|l| !GLIBC_LIBRARIES.contains(&l.as_str()))
        .collect();
    if !foreign.is_empty() {
        return Err(format!(
            "{} needs {foreign:?}: only glibc's libraries may be dynamic (needs: {needed:?})",
            path.display()
        ));
    }
    if let Some(&(major, minor)) = versions.iter().max() {
        if (major, minor) > MAX_GLIBC {
            return Err(format!(
                "{} needs GLIBC_{major}.{minor}, above {}.{} (it would not load on RHEL 8,                  Ubuntu 20.04 or most clusters): build with cargo-zigbuild (scripts/setup.sh)",
                path.display(),
                MAX_GLIBC.0,
                MAX_GLIBC.1
            ));
        }
    }
    Ok(())
}

/// What a binary of `version` exports: the prefix of its functions, their number, and other
/// symbols it may export.
fn expected_exports(version: FmiVersion) -> (&'static str, usize, &'static [&'static str]) {
    match version {
        FmiVersion::V3 => ("fmi3", 75, &[]),
        // Exactly the 44 functions (no fmi-sys `callback_log`, issue 16 point 7).
        FmiVersion::V2 => ("fmi2", 44, &[]),
    }
}

/// The FMI version of an archive whose native binary goes to `binaries/<native_folder>/`.
pub fn version_of_native_folder(native_folder: &str) -> Result<FmiVersion, String> {
    let native = &PLATFORMS[0];
    if native_folder == native.fmi3 {
        Ok(FmiVersion::V3)
    } else if Some(native_folder) == native.fmi2 {
        Ok(FmiVersion::V2)
    } else {
        Err(format!("unknown native platform folder {native_folder}"))
    }
}

/// The cross binaries of one FMU, for the archive whose native binary goes to
/// `binaries/<native_folder>/` (which tells the FMI version): (path in the archive, bytes).
/// `package` is the cargo package of the binary and `native_lib_file` its native library
/// file (`lib<crate>.so`). Builds on first use, the targets at once, and checks every binary
/// by [`check_binary`]. Empty with [`native_only`].
pub fn cross_binaries(
    native_folder: &str,
    package: &str,
    native_lib_file: &str,
    model_identifier: &str,
) -> Result<Vec<(String, Vec<u8>)>, String> {
    let version = version_of_native_folder(native_folder)?;
    let (prefix, n_functions, others) = expected_exports(version);
    let feature = prefix; // the FMU crates' export features are named `fmi3` and `fmi2`
    let crate_name = native_lib_file
        .strip_prefix("lib")
        .and_then(|s| s.strip_suffix(".so"))
        .ok_or_else(|| format!("{native_lib_file}: expected lib<crate>.so"))?;
    let platforms: Vec<(&Platform, &str)> = cross_platforms()
        .filter_map(|p| p.folder(version).map(|f| (p, f)))
        .collect();
    let built: Vec<Result<PathBuf, String>> = std::thread::scope(|s| {
        let handles: Vec<_> = platforms
            .iter()
            .map(|(p, _)| s.spawn(|| build(p, package, feature, &p.cargo_file(crate_name))))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("cross build thread panicked".into()))
            })
            .collect()
    });
    let mut out = Vec::new();
    for ((platform, folder), lib) in platforms.iter().zip(built) {
        let lib = lib?;
        check_binary(&lib, platform, prefix, n_functions, others)?;
        let bytes = fs::read(&lib).map_err(|e| format!("{}: {e}", lib.display()))?;
        out.push((
            format!(
                "binaries/{folder}/{}",
                platform.binary_name(model_identifier)
            ),
            bytes,
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mingw_runtime_dlls_are_not_system_dlls() {
        for dll in [
            "libgcc_s_seh-1.dll",
            "libwinpthread-1.dll",
            "libstdc++-6.dll",
        ] {
            assert!(!is_windows_system_dll(dll), "{dll}");
        }
        for dll in [
            "kernel32.dll",
            "msvcrt.dll",
            "ntdll.dll",
            "api-ms-win-core-synch-l1-2-0.dll",
        ] {
            assert!(is_windows_system_dll(dll), "{dll}");
        }
    }

    #[test]
    fn folders_per_fmi_version_leave_aarch64_out_of_fmi2() {
        let folders = |v| -> Vec<_> { PLATFORMS.iter().filter_map(|p| p.folder(v)).collect() };
        assert_eq!(
            folders(FmiVersion::V3),
            ["x86_64-linux", "x86_64-windows", "aarch64-linux"]
        );
        assert_eq!(folders(FmiVersion::V2), ["linux64", "win64"]);
        assert_eq!(version_of_native_folder("linux64"), Ok(FmiVersion::V2));
        assert_eq!(version_of_native_folder("x86_64-linux"), Ok(FmiVersion::V3));
        assert!(version_of_native_folder("win64").is_err());
        assert_eq!(PLATFORMS[1].binary_name("KesoAsmc"), "KesoAsmc.dll");
        assert_eq!(
            PLATFORMS[1].cargo_file("keso_asmc_fmu"),
            "keso_asmc_fmu.dll"
        );
        assert_eq!(
            PLATFORMS[2].cargo_file("keso_asmc_fmu"),
            "libkeso_asmc_fmu.so"
        );
    }

    #[test]
    fn check_binary_rejects_the_wrong_machine_and_extra_exports() {
        // The test executable itself: an x86_64 Linux ELF without fmi3 exports.
        let exe = std::env::current_exe().unwrap();
        let err = check_binary(&exe, &PLATFORMS[2], "fmi3", 75, &[]).unwrap_err();
        assert!(err.contains("expected Elf Aarch64"), "{err}");
        let err = check_binary(&exe, &PLATFORMS[1], "fmi3", 75, &[]).unwrap_err();
        assert!(err.contains("expected Pe"), "{err}");
        let err = check_binary(&exe, &PLATFORMS[0], "fmi3", 75, &[]).unwrap_err();
        assert!(
            err.contains("must export exactly the 75 fmi3 functions"),
            "{err}"
        );
    }

    #[test]
    fn the_clang_resource_include_dir_is_found() {
        assert!(clang_resource_include()
            .unwrap()
            .join("stdbool.h")
            .is_file());
    }
}

//! Project tasks.
//!
//! - `cargo run -p xtask -- fmu`: build every FMU binary (release: LTO, stripped) and write
//!   `dist/<Name>.fmu` for each FMU of [`FMUS`] (modelDescription.xml,
//!   binaries/x86_64-linux/<Name>.so, documentation/ with documentation/licenses/), checking
//!   that each library exports exactly the fmi3 functions it should and nothing else. FMI 2.0 FMUs go to
//!   `dist/<Name>-fmi2.fmu` (binaries/linux64/<Name>.so, the 44 fmi2 functions): the same
//!   crate built with its feature `fmi2` instead of `fmi3`.
//!   Every archive also carries the cross-built Windows and aarch64 Linux binaries
//!   (binaries/x86_64-windows, aarch64-linux; FMI 2.0: win64), see `cross.rs`;
//!   `fmu --native-only` or `NATIVE_ONLY=1` builds the native binary only.
//!   Then `dist/KesoAsmcLoop.ssp`: the closed loop of the FMI 2.0 FMUs as SSP (`ssp.rs`).
//! - `cargo run -p xtask -- release`: every platform built as by `fmu`, then
//!   `dist/release/keso-asmc-<version>/` and its zip: the six FMUs, the SSP, the licence, a
//!   README and SHA256SUMS (`release.rs`).
//! - `cargo run -p xtask -- generate [--check]`: write (or check) every generated file: each
//!   FMU's `fmus/<Name>/README.md` with its variable table (`tables.rs`) and its
//!   `documentation/index.html`, rendered from the docs book's page of the FMU (`docs.rs`),
//!   and its `documentation/licenses/third-party.txt`, the licences of the crates linked
//!   into its binaries from Cargo's metadata (`licenses.rs`).
//! - `cargo run -p xtask -- docs --check-links`: every relative link and anchor of README.md
//!   and the docs book resolves (`docs.rs`), and every file and function that the architecture
//!   page names exists (`names.rs`); `scripts/docs.sh` runs it, then mdBook.
//! - `cargo run -p xtask -- model-description [Name]`: print one modelDescription.xml.
//!
//! A new FMU is a folder `fmus/<Name>/` (Cargo.toml with features `fmi3`/`fmi2`, build.rs,
//! `<Name>.toml`, `src/`, `documentation/`, `LICENSE.txt`) and one line in [`FMUS`].

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::{SystemTime, UNIX_EPOCH};

mod constants;
mod cross;
mod docs;
mod licenses;
mod names;
mod release;
mod ssp;
mod tables;
mod zig;

use fmi_export::model::ModelInfo;
use fmi_export::{xml, xml2};

/// One FMU of the project: its folder `fmus/<name>/` and the cargo package of its binary.
struct Fmu {
    info: &'static ModelInfo,
    package: &'static str,
}

/// Every FMU of the project, one line each (the folder is `fmus/<model name>/`); every list
/// of FMUs in xtask is read from this one (a test checks that no other names an FMU crate).
pub(crate) const FMUS: &[Fmu] = &[
    Fmu {
        info: &keso_asmc_fmu::MODEL_INFO,
        package: "keso-asmc-fmu",
    },
    Fmu {
        info: &eha_plant_fmu::MODEL_INFO,
        package: "eha-plant-fmu",
    },
    Fmu {
        info: &trapezoid_reference_fmu::MODEL_INFO,
        package: "trapezoid-reference-fmu",
    },
];

impl Fmu {
    fn folder(&self) -> PathBuf {
        root().join("fmus").join(self.info.model_name)
    }

    /// The native library cargo writes: `lib<crate>.so`.
    fn lib_file(&self) -> String {
        format!("lib{}.so", self.package.replace('-', "_"))
    }
}

/// The FMI version a build exports, selected by the FMU crate's feature of the same name.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Version {
    /// `dist/<Name>.fmu`, binaries/x86_64-linux/, the 75 functions of fmi3Functions.h.
    Fmi3,
    /// `dist/<Name>-fmi2.fmu`, binaries/linux64/, the 44 functions of fmi2Functions.h.
    Fmi2,
}

impl Version {
    fn feature(self) -> &'static str {
        match self {
            Self::Fmi3 => "fmi3",
            Self::Fmi2 => "fmi2",
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn generation_time() -> String {
    let secs = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0)
        });
    xml::xs_date_time(secs)
}

fn exported_symbols(lib: &Path) -> Result<Vec<String>, String> {
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(lib)
        .output()
        .map_err(|e| format!("nm: {e}"))?;
    if !out.status.success() {
        return Err(format!("nm failed on {}", lib.display()));
    }
    let mut names: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2).map(str::to_owned))
        .collect();
    names.sort();
    Ok(names)
}

fn package(fmu: &Fmu, version: Version) -> Result<PathBuf, String> {
    let root = root();
    let workspace_target = std::env::var("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| root.join("target"));
    // The fmi2 builds in target/fmi2: see cross::feature_target_dir.
    let target = match version {
        Version::Fmi3 => workspace_target,
        Version::Fmi2 => workspace_target.join("fmi2"),
    };
    // Linked by zig against glibc 2.17 (zig.rs).
    let status = zig::cargo_zigbuild(&root)?
        .current_dir(&root)
        .args([
            "rustc",
            "--release",
            "-p",
            fmu.package,
            "--lib",
            "--crate-type",
            "cdylib",
            "--target",
            zig::TARGET_GLIBC,
        ])
        .args(["--features", version.feature()])
        .arg("--target-dir")
        .arg(&target)
        .status()
        .map_err(|e| format!("cargo-zigbuild: {e}"))?;
    if !status.success() {
        return Err(format!("building {} failed", fmu.package));
    }
    let lib = target
        .join(zig::TARGET)
        .join("release")
        .join(fmu.lib_file());
    cross::check_linux_runtime(&lib)?;
    let syms = exported_symbols(&lib)?;
    // Exactly the standard's functions: nothing else (fmi-export's FMI 2.0 front end does
    // not use fmi-sys's `fmi2` feature, whose `callback_log` used to be exported too).
    let (prefix, count) = match version {
        Version::Fmi3 => ("fmi3", 75),
        Version::Fmi2 => ("fmi2", 44),
    };
    let extra: Vec<&String> = syms.iter().filter(|s| !s.starts_with(prefix)).collect();
    let n = syms.iter().filter(|s| s.starts_with(prefix)).count();
    if !extra.is_empty() || n != count {
        return Err(format!(
            "{} must export exactly the {count} {prefix} functions, exports {n} (others: {extra:?})",
            lib.display(),
        ));
    }
    let id = fmu.info.model_identifier;
    let dist = root.join("dist");
    fs::create_dir_all(&dist).map_err(|e| e.to_string())?;
    let (file_name, md, platform) = match version {
        Version::Fmi3 => (
            format!("{id}.fmu"),
            xml::model_description(fmu.info, &generation_time()),
            "x86_64-linux",
        ),
        Version::Fmi2 => (
            format!("{id}-fmi2.fmu"),
            xml2::model_description(fmu.info, &generation_time())?,
            "linux64",
        ),
    };
    let path = dist.join(file_name);
    // x86_64-windows / win64 and aarch64-linux (FMI 3.0 only), unless NATIVE_ONLY: cross.rs.
    let cross_binaries = cross::cross_binaries(platform, fmu.package, &fmu.lib_file(), id)?;
    let file = fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut z = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: &[u8]| -> Result<(), String> {
        z.start_file(name, opts).map_err(|e| e.to_string())?;
        z.write_all(bytes).map_err(|e| e.to_string())
    };
    add("modelDescription.xml", md.as_bytes())?;
    let so = fs::read(&lib).map_err(|e| format!("{}: {e}", lib.display()))?;
    add(&format!("binaries/{platform}/{id}.so"), &so)?;
    for (name, bytes) in &cross_binaries {
        add(name, bytes)?;
    }
    let read = |name: &str| {
        let path = fmu.folder().join(name);
        fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))
    };
    add(
        "documentation/index.html",
        &read("documentation/index.html")?,
    )?;
    // FMI 3.0 §2.4.1 / FMI 2.0 §2.3: documentation/licenses/ with the entry point
    // license.{txt|html|spdx}; the third-party licences of what is linked (licenses.rs).
    add("documentation/licenses/license.txt", &read("LICENSE.txt")?)?;
    add(
        "documentation/licenses/third-party.txt",
        &read(licenses::THIRD_PARTY)?,
    )?;
    // The icon (fmus/<Name>/icon.png, drawn by scripts/make_icons.py): FMI 3.0 §2.4.1
    // terminalsAndIcons/icon.png, FMI 2.0 §2.3 model.png at the archive root.
    let icon = read("icon.png")?;
    match version {
        Version::Fmi3 => add("terminalsAndIcons/icon.png", &icon)?,
        Version::Fmi2 => add("model.png", &icon)?,
    }
    z.finish().map_err(|e| e.to_string())?;
    Ok(path)
}

/// Writes every generated file, or with `check` fails naming those that are stale: first
/// each FMU's README (its variable table, which the docs book includes), then its
/// `documentation/index.html`, rendered from the book's page of that FMU (with the table).
fn generate(check: bool) -> Result<(), String> {
    let mut stale = Vec::new();
    let mut update = |path: PathBuf, text: String| -> Result<(), String> {
        let old = fs::read_to_string(&path).unwrap_or_default();
        if old != text {
            if check {
                stale.push(path.display().to_string());
            } else {
                fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
                println!("wrote {}", path.display());
            }
        }
        Ok(())
    };
    for f in FMUS {
        update(f.folder().join("README.md"), tables::fmu_readme(f.info))?;
    }
    for f in FMUS {
        let page = docs::fmu_documentation(&root(), f.info.model_name)?;
        update(f.folder().join("documentation/index.html"), page)?;
    }
    let fmus: Vec<(&str, &str)> = FMUS
        .iter()
        .map(|f| (f.info.model_name, f.package))
        .collect();
    for (name, text) in licenses::third_party(&root(), &fmus)? {
        let path = root().join("fmus").join(name).join(licenses::THIRD_PARTY);
        if !check {
            fs::create_dir_all(path.parent().unwrap()).map_err(|e| e.to_string())?;
        }
        update(path, text)?;
    }
    if stale.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "stale generated files (run `cargo run -p xtask -- generate`): {}",
            stale.join(", ")
        ))
    }
}

/// Every FMU of both versions and the SSP into `dist/` (`cargo run -p xtask -- fmu`).
fn build_all() -> Result<(), String> {
    [Version::Fmi3, Version::Fmi2]
        .iter()
        .flat_map(|&v| FMUS.iter().map(move |f| (f, v)))
        .try_for_each(|(f, v)| package(f, v).map(|p| println!("wrote {}", p.display())))
        .and_then(|()| {
            let tables: Vec<&ModelInfo> = FMUS.iter().map(|f| f.info).collect();
            ssp::write(&root().join("dist"), &tables, &generation_time())
        })
        .map(|p| println!("wrote {}", p.display()))
}

/// `cargo run -p xtask -- release`: every platform built, then the bundle (`release.rs`).
fn release() -> Result<(), String> {
    if cross::native_only() {
        return Err("a release carries every platform: unset NATIVE_ONLY".into());
    }
    build_all()?;
    let mut fmus = Vec::new();
    for f in FMUS {
        let id = f.info.model_identifier;
        for (file, version) in [
            (format!("{id}.fmu"), cross::FmiVersion::V3),
            (format!("{id}-fmi2.fmu"), cross::FmiVersion::V2),
        ] {
            let binaries = cross::PLATFORMS
                .iter()
                .filter_map(|p| {
                    p.folder(version)
                        .map(|d| format!("binaries/{d}/{}", p.binary_name(id)))
                })
                .collect();
            fmus.push((file, binaries));
        }
    }
    let root = root();
    let license = fs::read(root.join("fmus/KesoAsmc/LICENSE.txt")).map_err(|e| e.to_string())?;
    let zip = release::bundle(
        &root.join("dist"),
        &root.join("dist/release"),
        env!("CARGO_PKG_VERSION"),
        &fmus,
        &license,
    )?;
    println!("wrote {}", zip.display());
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("fmu") => {
            cross::set_native_only(args.iter().any(|a| a == "--native-only"));
            build_all()
        }
        Some("release") => release(),
        Some("model-description") => {
            let name = args.get(1).map_or("KesoAsmc", String::as_str);
            match FMUS.iter().find(|f| f.info.model_name == name) {
                Some(f) => {
                    print!("{}", xml::model_description(f.info, &generation_time()));
                    Ok(())
                }
                None => Err(format!("no FMU called {name}")),
            }
        }
        Some("docs") if args.get(1).is_some_and(|a| a == "--check-links") => {
            docs::check_links(&root()).and_then(|()| names::check_named_code(&root()))
        }
        Some("generate") => {
            let check = args.get(1).is_some_and(|a| a == "--check");
            generate(check)
        }
        Some("constants") if args.get(1).is_some_and(|a| a == "--json") => {
            print!("{}", constants::json());
            Ok(())
        }
        _ => Err(
            "usage: cargo run -p xtask -- fmu [--native-only] | release | generate [--check] | docs --check-links | model-description [Name]".into(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `--check` guard of `cargo run -p xtask -- generate`.
    #[test]
    fn every_generated_file_is_up_to_date() {
        if let Err(e) = generate(true) {
            panic!("{e}");
        }
    }

    /// Adding an FMU is its folder and its line in FMUS: no other place of xtask lists the
    /// FMU crates' models (their `MODEL_INFO`) or picks FMUs by index into FMUS; the
    /// SSP's loop looks its three components up by name in FMUS. Naming one FMU's constant
    /// (the docs' contract limits in `constants.rs`) is not a list of the FMUs.
    #[test]
    fn fmus_is_the_only_list_of_the_fmu_crates_in_xtask() {
        let dir = root().join("xtask/src");
        let mut named = Vec::new();
        for entry in fs::read_dir(&dir).unwrap().flatten() {
            let text = fs::read_to_string(entry.path()).unwrap();
            let file = entry.file_name().to_string_lossy().into_owned();
            let body = match text.find("const FMUS: &[Fmu] = &[") {
                Some(at) => {
                    let end = at + text[at..].find("];").unwrap();
                    format!("{}{}", &text[..at], &text[end..])
                }
                None => text,
            };
            for (line, l) in body.lines().enumerate() {
                if l.contains("_fmu::MODEL_INFO") || l.contains("FMUS[") {
                    named.push(format!("{file}:{}: {l}", line + 1));
                }
            }
        }
        // The needles themselves, in this test.
        named.retain(|l| !l.contains("l.contains("));
        assert!(named.is_empty(), "FMUs listed outside FMUS: {named:#?}");
        for (_, model) in ssp::COMPONENTS {
            assert!(
                FMUS.iter().any(|f| f.info.model_name == model),
                "the SSP's component {model} is not in FMUS"
            );
        }
    }

    #[test]
    fn every_fmu_folder_is_registered_and_every_registered_fmu_has_its_folder() {
        let mut folders: Vec<String> = fs::read_dir(root().join("fmus"))
            .unwrap()
            .flatten()
            .filter(|e| e.path().is_dir())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        folders.sort();
        let mut registered: Vec<String> =
            FMUS.iter().map(|f| f.info.model_name.to_owned()).collect();
        registered.sort();
        assert_eq!(folders, registered);
        for f in FMUS {
            for file in [
                "Cargo.toml",
                "build.rs",
                "LICENSE.txt",
                "documentation/index.html",
                "icon.png",
            ] {
                assert!(
                    f.folder().join(file).is_file(),
                    "{}: {file}",
                    f.info.model_name
                );
            }
            let toml = format!("{}.toml", f.info.model_name);
            assert!(f.folder().join(&toml).is_file(), "{toml}");
        }
    }
}

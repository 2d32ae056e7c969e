//! Project tasks.
//!
//! - `cargo run -p xtask -- fmu`: build every FMU binary (release: LTO, stripped) and write
//!   `dist/<Name>.fmu` for each (`KesoAsmc`, `EhaPlant`, `TrapezoidReference`:
//!   modelDescription.xml, binaries/x86_64-linux/<Name>.so, documentation/, licenses/),
//!   checking that each library exports exactly the fmi3 functions it should and nothing else.
//!   FMI 2.0 FMUs go to `dist/<Name>-fmi2.fmu` (binaries/linux64/<Name>.so, the 44 fmi2
//!   functions).
//!   Every archive also carries the cross-built Windows and aarch64 Linux binaries
//!   (binaries/x86_64-windows, aarch64-linux; FMI 2.0: win64), see `cross.rs`;
//!   `fmu --native-only` or `NATIVE_ONLY=1` builds the native binary only.
//!   Then `dist/KesoAsmcLoop.ssp`: the closed loop of the FMI 2.0 FMUs as SSP (`ssp.rs`).
//! - `cargo run -p xtask -- readme [--check]`: write (or check) the README's variable table of
//!   every FMU, generated from its model description.
//! - `cargo run -p xtask -- model-description [Name]`: print one modelDescription.xml.

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::{SystemTime, UNIX_EPOCH};

mod cross;
mod ssp;

use keso_asmc::fmi::model::ModelInfo;
use keso_asmc::fmi::{xml, xml2};
use keso_asmc::models::eha_plant::MODEL_INFO as EHA_PLANT;
use keso_asmc::models::keso_asmc::MODEL_INFO as KESO_ASMC;
use keso_asmc::models::trapezoid_reference::MODEL_INFO as TRAPEZOID_REFERENCE;

/// One FMU of the project: its table and the cargo package of its binary.
struct Fmu {
    info: &'static ModelInfo,
    package: &'static str,
    lib_file: &'static str,
    doc: &'static str,
    license: &'static str,
    version: Version,
}

/// The FMI version an FMU crate exports.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Version {
    /// `dist/<Name>.fmu`, binaries/x86_64-linux/, the 75 functions of fmi3Functions.h.
    Fmi3,
    /// `dist/<Name>-fmi2.fmu`, binaries/linux64/, the 44 functions of fmi2Functions.h.
    Fmi2,
}

/// The one symbol besides the fmi2 functions an FMI 2.0 binary exports: fmi-sys's `fmi2`
/// feature (whose bindgen types the exports are checked against) defines it, for the logger
/// of Rust FMI 2.0 importers; nothing in the FMU calls it.
const FMI_SYS_FMI2_SYMBOL: &str = "callback_log";

const FMUS: &[Fmu] = &[
    Fmu {
        info: &KESO_ASMC,
        package: "keso-asmc-fmu",
        lib_file: "libkeso_asmc_fmu.so",
        doc: "fmus/keso-asmc/documentation/index.html",
        license: "fmus/keso-asmc/LICENSE.txt",
        version: Version::Fmi3,
    },
    Fmu {
        info: &EHA_PLANT,
        package: "eha-plant-fmu",
        lib_file: "libeha_plant_fmu.so",
        doc: "fmus/eha-plant/documentation/index.html",
        license: "fmus/eha-plant/LICENSE.txt",
        version: Version::Fmi3,
    },
    Fmu {
        info: &TRAPEZOID_REFERENCE,
        package: "trapezoid-reference-fmu",
        lib_file: "libtrapezoid_reference_fmu.so",
        doc: "fmus/trapezoid-reference/documentation/index.html",
        license: "fmus/trapezoid-reference/LICENSE.txt",
        version: Version::Fmi3,
    },
    Fmu {
        info: &KESO_ASMC,
        package: "keso-asmc-fmi2-fmu",
        lib_file: "libkeso_asmc_fmi2_fmu.so",
        doc: "fmus/keso-asmc/documentation/index.html",
        license: "fmus/keso-asmc/LICENSE.txt",
        version: Version::Fmi2,
    },
    Fmu {
        info: &EHA_PLANT,
        package: "eha-plant-fmi2-fmu",
        lib_file: "libeha_plant_fmi2_fmu.so",
        doc: "fmus/eha-plant/documentation/index.html",
        license: "fmus/eha-plant/LICENSE.txt",
        version: Version::Fmi2,
    },
    Fmu {
        info: &TRAPEZOID_REFERENCE,
        package: "trapezoid-reference-fmi2-fmu",
        lib_file: "libtrapezoid_reference_fmi2_fmu.so",
        doc: "fmus/trapezoid-reference/documentation/index.html",
        license: "fmus/trapezoid-reference/LICENSE.txt",
        version: Version::Fmi2,
    },
];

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

fn package(fmu: &Fmu) -> Result<PathBuf, String> {
    let root = root();
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .current_dir(&root)
        .args(["build", "--release", "-p", fmu.package])
        .status()
        .map_err(|e| format!("cargo: {e}"))?;
    if !status.success() {
        return Err(format!("building {} failed", fmu.package));
    }
    let target = std::env::var("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| root.join("target"));
    let lib = target.join("release").join(fmu.lib_file);
    let syms = exported_symbols(&lib)?;
    let (prefix, count, allowed) = match fmu.version {
        Version::Fmi3 => ("fmi3", 75, None),
        Version::Fmi2 => ("fmi2", 44, Some(FMI_SYS_FMI2_SYMBOL)),
    };
    let extra: Vec<&String> = syms
        .iter()
        .filter(|s| !s.starts_with(prefix) && Some(s.as_str()) != allowed)
        .collect();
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
    let (file_name, md, platform) = match fmu.version {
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
    let cross_binaries = cross::cross_binaries(platform, fmu.package, fmu.lib_file, id)?;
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
    let doc = fs::read(root.join(fmu.doc)).map_err(|e| format!("{}: {e}", fmu.doc))?;
    add("documentation/index.html", &doc)?;
    let license = fs::read(root.join(fmu.license)).map_err(|e| format!("{}: {e}", fmu.license))?;
    add("licenses/LICENSE.txt", &license)?;
    z.finish().map_err(|e| e.to_string())?;
    Ok(path)
}

/// The README with every FMU's generated variable table replaced (between the markers of
/// [`keso_asmc::fmi::xml::readme_table_markers`]).
fn readme_with_tables(readme: &str) -> Result<String, String> {
    let mut text = readme.to_owned();
    // One table per model: the FMI 2.0 FMUs share their model's table.
    for fmu in FMUS.iter().filter(|f| f.version == Version::Fmi3) {
        let (start_marker, end_marker) = xml::readme_table_markers(fmu.info);
        let start = text
            .find(&start_marker)
            .ok_or_else(|| format!("README.md has no marker `{start_marker}`"))?;
        let end = text
            .find(&end_marker)
            .ok_or_else(|| format!("README.md has no marker `{end_marker}`"))?;
        let table = xml::markdown_table(fmu.info);
        text = format!("{}{start_marker}\n{table}{}", &text[..start], &text[end..]);
    }
    Ok(text)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("fmu") => {
            cross::set_native_only(args.iter().any(|a| a == "--native-only"));
            FMUS.iter()
                .try_for_each(|f| package(f).map(|p| println!("wrote {}", p.display())))
                .and_then(|()| {
                    let tables = [&KESO_ASMC, &EHA_PLANT, &TRAPEZOID_REFERENCE];
                    ssp::write(&root().join("dist"), tables, &generation_time())
                })
                .map(|p| println!("wrote {}", p.display()))
        }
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
        Some("readme") => {
            let path = root().join("README.md");
            let check = args.get(1).is_some_and(|a| a == "--check");
            fs::read_to_string(&path)
                .map_err(|e| e.to_string())
                .and_then(|old| {
                    let new = readme_with_tables(&old)?;
                    if check {
                        if new == old {
                            Ok(())
                        } else {
                            Err("README.md variable tables are stale: run `cargo run -p xtask -- readme`".into())
                        }
                    } else {
                        fs::write(&path, new).map_err(|e| e.to_string())
                    }
                })
        }
        _ => Err(
            "usage: cargo run -p xtask -- fmu [--native-only] | readme [--check] | model-description [Name]".into(),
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

//! The third-party licences of what is linked into each FMU's binaries, from Cargo's own
//! metadata (`cargo metadata`: the resolved dependency graph and each package's `license`
//! and sources), written to `fmus/<Name>/documentation/licenses/third-party.txt` by
//! `cargo run -p xtask -- generate` (checked by `generate --check`), and packed into every
//! archive next to the FMU's own licence. A committed, checked file rather than a cargo
//! plug-in (cargo-about, cargo-license): the README's commands need no extra tool, and a
//! dependency change that is not reflected fails the check.
//!
//! The crates are those `cargo tree` finds under the FMU's package with the features of its
//! builds, through normal dependencies (build and dev dependencies and proc-macros are not
//! linked), on every target platform (a crate linked on one platform only is listed too);
//! the project's own crates are covered by its licence. For each crate: name, version, its SPDX licence
//! expression, and the licence files of its published source (LICENSE*, COPYING*, NOTICE*),
//! each distinct text once.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::Path;
use std::process::Command;

use serde_json::Value;

/// Where the generated file lives in an FMU's folder (and in its archive).
pub const THIRD_PARTY: &str = "documentation/licenses/third-party.txt";

/// One third-party crate linked into an FMU.
struct Crate {
    name: String,
    version: String,
    license: String,
    /// (file name, text) of its licence files.
    texts: Vec<(String, String)>,
}

/// The stdout of `cargo <args>` in `root`, or why it failed.
fn cargo(root: &Path, args: &[&str]) -> Result<Vec<u8>, String> {
    let what = format!("cargo {}", args.first().unwrap_or(&""));
    let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(args)
        .current_dir(root)
        .output()
        .map_err(|e| format!("{what}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{what} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(out.stdout)
}

/// `cargo metadata` of the workspace (locked: the versions of Cargo.lock).
fn metadata(root: &Path) -> Result<Value, String> {
    let out = cargo(root, &["metadata", "--format-version", "1", "--locked"])?;
    serde_json::from_slice(&out).map_err(|e| format!("cargo metadata: {e}"))
}

fn is_licence_file(name: &str) -> bool {
    let upper = name.to_ascii_uppercase();
    ["LICENSE", "LICENCE", "COPYING", "NOTICE", "UNLICENSE"]
        .iter()
        .any(|p| upper.starts_with(p))
}

/// The licence files next to a package's manifest, sorted by name.
fn licence_texts(manifest: &Path) -> Vec<(String, String)> {
    let Some(dir) = manifest.parent() else {
        return Vec::new();
    };
    let mut files: Vec<(String, String)> = fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().is_file())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            if !is_licence_file(&name) {
                return None;
            }
            let text = fs::read_to_string(e.path()).ok()?;
            Some((name, text.replace("\r\n", "\n")))
        })
        .collect();
    files.sort();
    files
}

/// The (name, version) of every third-party crate linked into `package`'s library with the
/// features the FMU build uses (`fmi3`, `fmi2`): `cargo tree` resolves the features; normal
/// dependencies on every target, proc-macros left out (they run in the compiler and are not
/// linked), the project's own crates (shown with their path) left out.
fn linked(root: &Path, package: &str) -> Result<BTreeSet<(String, String)>, String> {
    let mut out = BTreeSet::new();
    for feature in ["fmi3", "fmi2"] {
        let tree = cargo(
            root,
            &[
                "tree",
                "--locked",
                "-e",
                "normal,no-proc-macro",
                "--target",
                "all",
                "--prefix",
                "none",
                "--format",
                "{p}",
                "-p",
                package,
                "--features",
                feature,
            ],
        )?;
        for line in String::from_utf8_lossy(&tree).lines() {
            let line = line.trim_end_matches(" (*)");
            let mut words = line.split(' ');
            let (Some(name), Some(version), None) = (words.next(), words.next(), words.next())
            else {
                continue; // a path crate of the workspace: "name vX (/path)"
            };
            out.insert((name.to_owned(), version.trim_start_matches('v').to_owned()));
        }
    }
    Ok(out)
}

/// The third-party crates linked into the package called `package`, sorted by name and
/// version, with their licence and licence files from `cargo metadata`.
fn linked_crates(root: &Path, meta: &Value, package: &str) -> Result<Vec<Crate>, String> {
    let packages = meta["packages"].as_array().ok_or("no packages")?;
    linked(root, package)?
        .into_iter()
        .map(|(name, version)| {
            let p = packages
                .iter()
                .find(|p| p["name"] == name.as_str() && p["version"] == version.as_str())
                .ok_or_else(|| format!("{name} {version} is not in cargo metadata"))?;
            Ok(Crate {
                license: p["license"]
                    .as_str()
                    .unwrap_or("(no licence expression in its manifest)")
                    .to_owned(),
                texts: p["manifest_path"]
                    .as_str()
                    .map(|m| licence_texts(Path::new(m)))
                    .unwrap_or_default(),
                name,
                version,
            })
        })
        .collect()
}

/// The text of `third-party.txt` for the FMU whose crate is `package`.
fn render(model_name: &str, crates: &[Crate]) -> String {
    let mut out = format!(
        "Third-party software linked into the binaries of {model_name}\n\
         (generated by `cargo run -p xtask -- generate` from Cargo's metadata; do not edit)\n\n\
         The binaries also contain the Rust standard library (MIT OR Apache-2.0,\n\
         https://github.com/rust-lang/rust). The FMU's own licence: license.txt.\n\n"
    );
    for c in crates {
        out.push_str(&format!("- {} {}: {}\n", c.name, c.version, c.license));
    }
    // Each distinct licence text once, with the crates that ship it.
    let mut texts: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for c in crates {
        for (file, text) in &c.texts {
            texts
                .entry(text.trim_end())
                .or_default()
                .push(format!("{} {} ({file})", c.name, c.version));
        }
    }
    let mut ordered: Vec<(&str, Vec<String>)> = texts.into_iter().collect();
    ordered.sort_by(|a, b| a.1.cmp(&b.1));
    for (text, who) in ordered {
        out.push('\n');
        out.push_str(&"=".repeat(78));
        out.push_str(&format!("\n{}\n", who.join(", ")));
        out.push_str(&"=".repeat(78));
        out.push_str(&format!("\n\n{text}\n"));
    }
    out
}

/// `third-party.txt` of every FMU: (model name, text), one `cargo metadata` for all.
pub fn third_party(root: &Path, fmus: &[(&str, &str)]) -> Result<Vec<(String, String)>, String> {
    let meta = metadata(root)?;
    fmus.iter()
        .map(|&(model_name, package)| {
            let crates = linked_crates(root, &meta, package)?;
            Ok((model_name.to_owned(), render(model_name, &crates)))
        })
        .collect()
}

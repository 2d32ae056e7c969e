//! The code a developer page names still exists.
//!
//! A page such as `docs/src/developer/architecture.md` walks through the code: "`Instance::do_step`
//! in `crates/fmi-export/src/instance.rs` checks the state ...". When a function is renamed or a
//! file moves, such a page goes stale without any link breaking. This check reads every inline
//! code span of the [`CHECKED_PAGES`] and fails on
//!
//! - a **path** (a span with a `/` or ending in a source or data file's extension) that names no
//!   file or folder of the repository: relative to the repository's root, or, for a bare file
//!   name like `ffi.rs` or a tail like `src/lib.rs`, anywhere below it; `<Name>` in a path
//!   stands for each FMU's folder name under `fmus/`, and at least one of them must exist. Build
//!   output and the inside of an FMU archive (`dist/`, `binaries/`, `model.png`, ...: the
//!   [`NOT_REPOSITORY`] list) are not the repository's and are not checked;
//! - an **item** (a span with `::`, or ending in `()` or `!`) whose last segment is defined
//!   nowhere in the repository's Rust or Python sources (`fn`, `struct`, `enum`, `trait`, `mod`,
//!   `const`, `static`, `type`, `macro_rules!`, a `macro_rules!`-generated `export_*!`, `def`,
//!   `class`); a leading crate name (`keso_control::advisor`) also has to be a crate of the
//!   workspace.
//!
//! Other spans (values, variable names, C functions such as `fmi3DoStep`) are prose and are not
//! checked.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

use pulldown_cmark::{Event, Parser};

/// The pages whose named code is checked: the pages that describe the code's structure.
pub const CHECKED_PAGES: &[&str] = &["docs/src/developer/architecture.md"];

/// Folders that hold no source of the project (build output, environments, caches).
const SKIPPED_DIRS: &[&str] = &[
    ".git",
    "target",
    ".venv",
    "dist",
    "out",
    "node_modules",
    "__pycache__",
    ".pytest_cache",
];

/// Paths that are not the repository's files: build output, and what an FMU archive holds
/// (a page says where `cargo run -p xtask -- fmu` puts things).
const NOT_REPOSITORY: &[&str] = &[
    "dist/",
    "out/",
    "target/",
    "binaries/",
    "terminalsAndIcons/",
    "licenses/",
    "resources/",
    "sources/",
    "extra/",
    "modelDescription.xml",
    "model.png",
    // The archive's licence entry point, written from the FMU folder's LICENSE.txt.
    "documentation/licenses/license.txt",
];

/// File endings that make a span a path.
const PATH_ENDINGS: &[&str] = &[
    ".rs", ".py", ".toml", ".md", ".c", ".h", ".sh", ".json", ".html", ".png", ".xml", ".ssp",
    ".txt", ".lock",
];

/// What the repository holds: its files (relative, with `/`) and the names its sources define.
struct Repository {
    files: BTreeSet<String>,
    dirs: BTreeSet<String>,
    definitions: BTreeSet<String>,
    crates: BTreeSet<String>,
    fmu_folders: Vec<String>,
}

/// Every named path and item of the [`CHECKED_PAGES`] exists; `Err` lists those that do not.
pub fn check_named_code(root: &Path) -> Result<(), String> {
    let repo = Repository::read(root)?;
    let mut missing = Vec::new();
    for page in CHECKED_PAGES {
        let text = fs::read_to_string(root.join(page)).map_err(|e| format!("{page}: {e}"))?;
        for span in code_spans(&text) {
            if let Err(why) = repo.check(&span) {
                missing.push(format!("{page}: `{span}`: {why}"));
            }
        }
    }
    if missing.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} name{} on a developer page that the code no longer has:\n{}",
            missing.len(),
            if missing.len() == 1 { "" } else { "s" },
            missing.join("\n")
        ))
    }
}

/// The inline code spans of a Markdown text (not the fenced blocks: diagrams and examples).
fn code_spans(markdown: &str) -> Vec<String> {
    Parser::new(markdown)
        .filter_map(|event| match event {
            Event::Code(code) => Some(code.trim().to_string()),
            _ => None,
        })
        .collect()
}

/// What kind of name a span is, if any.
#[derive(Debug, PartialEq)]
enum Named {
    Path(String),
    Item { krate: Option<String>, name: String },
}

fn classify(span: &str) -> Option<Named> {
    if span.is_empty() || span.contains(char::is_whitespace) {
        return None;
    }
    let is_path_char = |c: char| c.is_ascii_alphanumeric() || "_-./<>".contains(c);
    if span.chars().all(is_path_char)
        && (span.contains('/') || PATH_ENDINGS.iter().any(|e| span.ends_with(e)))
        && !span.starts_with("..")
        && !span.starts_with('/')
    {
        let path = span.strip_prefix("./").unwrap_or(span);
        return Some(Named::Path(path.trim_end_matches('/').to_string()));
    }
    let bare = span
        .trim_end_matches("()")
        .trim_end_matches("(…)")
        .trim_end_matches('!');
    let is_item = span.contains("::") || span.ends_with("()") || span.ends_with('!');
    if !is_item {
        return None;
    }
    let segments: Vec<&str> = bare.split("::").collect();
    let is_ident = |s: &str| {
        !s.is_empty()
            && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && !s.starts_with(|c: char| c.is_ascii_digit())
    };
    if !segments.iter().all(|s| is_ident(s)) {
        return None;
    }
    let name = segments.last()?.to_string();
    let krate = (segments.len() > 1
        && segments[0]
            .chars()
            .all(|c| c.is_ascii_lowercase() || c == '_'))
    .then(|| segments[0].to_string())
    .filter(|k| k.contains('_') || matches!(k.as_str(), "xtask"));
    Some(Named::Item { krate, name })
}

impl Repository {
    fn read(root: &Path) -> Result<Self, String> {
        let mut repo = Repository {
            files: BTreeSet::new(),
            dirs: BTreeSet::new(),
            definitions: BTreeSet::new(),
            crates: BTreeSet::new(),
            fmu_folders: Vec::new(),
        };
        let mut pending = vec![PathBuf::new()];
        while let Some(rel) = pending.pop() {
            let dir = root.join(&rel);
            let entries = fs::read_dir(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            for entry in entries {
                let entry = entry.map_err(|e| format!("{}: {e}", dir.display()))?;
                let name = entry.file_name().to_string_lossy().into_owned();
                let path = rel.join(&name);
                let shown = path.to_string_lossy().replace('\\', "/");
                let kind = entry.file_type().map_err(|e| format!("{shown}: {e}"))?;
                if kind.is_dir() {
                    if !SKIPPED_DIRS.contains(&name.as_str()) {
                        repo.dirs.insert(shown);
                        pending.push(path);
                    }
                } else if kind.is_file() {
                    if name.ends_with(".rs") || name.ends_with(".py") {
                        let text = fs::read_to_string(root.join(&path)).unwrap_or_default();
                        repo.definitions.extend(definitions(&text));
                    }
                    if name == "Cargo.toml" {
                        let text = fs::read_to_string(root.join(&path)).unwrap_or_default();
                        if let Some(package) = package_name(&text) {
                            repo.crates.insert(package.replace('-', "_"));
                        }
                    }
                    repo.files.insert(shown);
                }
            }
        }
        let fmus = root.join("fmus");
        if let Ok(entries) = fs::read_dir(&fmus) {
            for entry in entries.flatten() {
                if entry.path().is_dir() {
                    repo.fmu_folders
                        .push(entry.file_name().to_string_lossy().into_owned());
                }
            }
        }
        // A library's name differs from its package's where the crate says so (keso-asmc-fmu
        // is `keso_asmc_fmu`, the same rule); `[lib] name` is not used in this workspace.
        Ok(repo)
    }

    fn check(&self, span: &str) -> Result<(), String> {
        match classify(span) {
            None => Ok(()),
            Some(Named::Path(path)) => self.check_path(&path),
            Some(Named::Item { krate, name }) => {
                if let Some(k) = &krate {
                    if !self.crates.contains(k) {
                        return Err(format!("no crate `{k}` in the workspace"));
                    }
                }
                if self.definitions.contains(&name) {
                    Ok(())
                } else {
                    Err(format!(
                        "`{name}` is defined nowhere in the Rust or Python sources"
                    ))
                }
            }
        }
    }

    fn check_path(&self, path: &str) -> Result<(), String> {
        if NOT_REPOSITORY
            .iter()
            .any(|p| path.starts_with(p) || path == p.trim_end_matches('/'))
        {
            return Ok(());
        }
        let candidates: Vec<String> = if path.contains("<Name>") {
            self.fmu_folders
                .iter()
                .map(|f| path.replace("<Name>", f))
                .collect()
        } else {
            vec![path.to_string()]
        };
        let exists = |p: &String| {
            self.files.contains(p)
                || self.dirs.contains(p)
                || self
                    .files
                    .iter()
                    .chain(&self.dirs)
                    .any(|f| f.ends_with(&format!("/{p}")))
        };
        if candidates.iter().any(exists) {
            Ok(())
        } else if path.contains('<') {
            Err("no FMU folder has this file".into())
        } else {
            Err("no such file or folder in the repository".into())
        }
    }
}

/// The names that a Rust or Python source defines.
fn definitions(text: &str) -> Vec<String> {
    const RUST: &[&str] = &[
        "fn", "struct", "enum", "trait", "mod", "const", "static", "type", "union",
    ];
    let mut names = Vec::new();
    for line in text.lines() {
        let words: Vec<&str> = line
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '!'))
            .filter(|w| !w.is_empty())
            .collect();
        for pair in words.windows(2) {
            let (keyword, name) = (pair[0], pair[1].trim_end_matches('!'));
            if RUST.contains(&keyword) || keyword == "macro_rules!" {
                names.push(name.to_string());
            }
            if (keyword == "def" || keyword == "class") && line.trim_start().starts_with(keyword) {
                names.push(name.to_string());
            }
        }
    }
    names
}

/// `name = "..."` of a Cargo.toml's `[package]` table.
fn package_name(cargo_toml: &str) -> Option<String> {
    let mut in_package = false;
    for line in cargo_toml.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_package = line == "[package]";
        } else if in_package {
            if let Some(value) = line.strip_prefix("name") {
                let value = value.trim_start().strip_prefix('=')?.trim();
                return Some(value.trim_matches('"').to_string());
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_are_paths_items_or_prose() {
        assert_eq!(
            classify("crates/fmi-export/src/ffi.rs"),
            Some(Named::Path("crates/fmi-export/src/ffi.rs".into()))
        );
        assert_eq!(classify("ffi.rs"), Some(Named::Path("ffi.rs".into())));
        assert_eq!(
            classify("./scripts/run.sh"),
            Some(Named::Path("scripts/run.sh".into()))
        );
        assert_eq!(
            classify("fmus/<Name>/"),
            Some(Named::Path("fmus/<Name>".into()))
        );
        assert_eq!(
            classify("Instance::do_step"),
            Some(Named::Item {
                krate: None,
                name: "do_step".into()
            })
        );
        assert_eq!(
            classify("keso_control::Controller::step"),
            Some(Named::Item {
                krate: Some("keso_control".into()),
                name: "step".into()
            })
        );
        assert_eq!(
            classify("export_fmi3!"),
            Some(Named::Item {
                krate: None,
                name: "export_fmi3".into()
            })
        );
        assert_eq!(
            classify("with_instance()"),
            Some(Named::Item {
                krate: None,
                name: "with_instance".into()
            })
        );
        // Prose: values, variable names, C functions, code with spaces.
        for prose in [
            "1e-9",
            "fmi3DoStep",
            "x_ref",
            "t + h",
            "TIME_TOLERANCE",
            "../x.md",
        ] {
            assert_eq!(classify(prose), None, "{prose}");
        }
    }

    #[test]
    fn definitions_are_read_from_rust_and_python() {
        let rust = "pub fn do_step(&mut self) {}\nstruct Timing;\nmacro_rules! export_fmi3 {}\n\
                    pub(crate) const MAX_SAMPLES: f64 = 1.0;";
        let names = definitions(rust);
        for n in ["do_step", "Timing", "export_fmi3", "MAX_SAMPLES"] {
            assert!(names.iter().any(|x| x == n), "{n} in {names:?}");
        }
        let python = "def simulate(fmu):\n    pass\nclass Loop:\n    x = 'def not_this'\n";
        let names = definitions(python);
        assert!(names.contains(&"simulate".to_string()) && names.contains(&"Loop".to_string()));
        assert!(!names.contains(&"not_this".to_string()), "{names:?}");
    }

    use crate::docs::tests::Tree;

    #[test]
    fn a_renamed_function_or_moved_file_fails_and_the_current_names_pass() {
        let page =
            "Step 1: `fmi_export::Instance::do_step` in `crates/fmi-export/src/instance.rs`,\n\
                    then `ffi.rs` and `fmus/<Name>/src/model.rs`; `fmi3DoStep` is prose.\n";
        let tree = Tree::new(
            "names",
            &[
                ("docs/src/developer/architecture.md", page),
                (
                    "crates/fmi-export/Cargo.toml",
                    "[package]\nname = \"fmi-export\"\n",
                ),
                (
                    "crates/fmi-export/src/instance.rs",
                    "impl X { pub fn do_step() {} }",
                ),
                ("crates/fmi-export/src/ffi.rs", ""),
                ("fmus/KesoAsmc/src/model.rs", ""),
            ],
        );
        check_named_code(&tree.0).unwrap();

        fs::write(
            tree.0.join("crates/fmi-export/src/instance.rs"),
            "impl X { pub fn step() {} }",
        )
        .unwrap();
        fs::remove_file(tree.0.join("crates/fmi-export/src/ffi.rs")).unwrap();
        // A tail must end at a folder boundary: `fi.rs` is not `ffi.rs`.
        fs::write(tree.0.join("crates/fmi-export/src/xffi.rs"), "").unwrap();
        let err = check_named_code(&tree.0).unwrap_err();
        assert!(err.starts_with("2 names"), "{err}");
        assert!(err.contains("`fmi_export::Instance::do_step`"), "{err}");
        assert!(err.contains("`ffi.rs`"), "{err}");

        fs::write(
            tree.0.join("docs/src/developer/architecture.md"),
            "`no_such_crate::f()`",
        )
        .unwrap();
        let err = check_named_code(&tree.0).unwrap_err();
        assert!(err.contains("no crate `no_such_crate`"), "{err}");
    }
}

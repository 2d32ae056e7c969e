//! `cargo run -p xtask -- release`: the bundle a user downloads, `dist/release/keso-asmc-<version>/`
//! and its zip: every FMU (FMI 3.0 and 2.0) with the binaries of every platform, the SSP of
//! the closed loop, the licences, a short README and `SHA256SUMS` (the format of
//! `sha256sum -c`).

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// The README of the bundle.
fn readme(version: &str, files: &[String]) -> String {
    let mut out = format!(
        "KESO-ASMC FMUs {version}\n\
         \n\
         A sampled-data electro-hydraulic actuator controller (KESO observer + adaptive sliding-mode\n\
         control, Lao & Chen, IEEE Access 2024), its plant and a trapezoidal reference, as FMI 3.0\n\
         and FMI 2.0 co-simulation FMUs, and the closed loop of the FMI 2.0 FMUs as SSP.\n\
         \n\
         Platforms (binaries/ inside each .fmu):\n\
         - x86_64 Linux (FMI 3.0 x86_64-linux, FMI 2.0 linux64): glibc 2.17 or newer, nothing else\n\
           (RHEL/CentOS 7+, Ubuntu 14.04+);\n\
         - x86_64 Windows (FMI 3.0 x86_64-windows, FMI 2.0 win64): Windows system DLLs only;\n\
         - aarch64 Linux (FMI 3.0 aarch64-linux; FMI 2.0 has no name for it): glibc 2.17 or newer.\n\
         \n\
         Use KesoAsmc.fmu (FMI 3.0) or KesoAsmc-fmi2.fmu (FMI 2.0) as the controller of your plant;\n\
         give it a communication step of Ts = 1 ms (or set Ts to your step).\n\
         Check the download: sha256sum -c SHA256SUMS\n\
         Licences: LICENSE.txt (these FMUs), and documentation/licenses/ inside each FMU (its\n\
         licence and the third-party crates linked into its binaries).\n\
         \n\
         Files:\n"
    );
    for f in files {
        out.push_str(&format!("- {f}\n"));
    }
    out
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Writes `<out>/keso-asmc-<version>/` from the FMUs and the SSP in `dist` (which must carry
/// every platform: `required_binaries` per FMU) and the licence `license`, and zips it to
/// `<out>/keso-asmc-<version>.zip`. Returns the zip's path.
pub fn bundle(
    dist: &Path,
    out: &Path,
    version: &str,
    fmus: &[(String, Vec<String>)],
    license: &[u8],
) -> Result<PathBuf, String> {
    let name = format!("keso-asmc-{version}");
    let dir = out.join(&name);
    if dir.exists() {
        fs::remove_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    for (file, binaries) in fmus {
        let path = dist.join(file);
        let bytes = fs::read(&path).map_err(|e| {
            format!(
                "{}: {e} (run `NATIVE_ONLY=0 cargo run -p xtask -- fmu` first)",
                path.display()
            )
        })?;
        let archive = zip::ZipArchive::new(std::io::Cursor::new(&bytes))
            .map_err(|e| format!("{file}: {e}"))?;
        let names: Vec<String> = archive
            .file_names()
            .map(|n| n.map(|n| n.into_owned()))
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{file}: {e}"))?;
        let missing: Vec<&String> = binaries.iter().filter(|b| !names.contains(b)).collect();
        if !missing.is_empty() {
            return Err(format!(
                "{file} lacks {missing:?}: a release carries every platform (build with \
                 NATIVE_ONLY=0 and the cross toolchains, see scripts/setup.sh)"
            ));
        }
        files.push((file.clone(), bytes));
    }
    let ssp = "KesoAsmcLoop.ssp";
    let ssp_bytes =
        fs::read(dist.join(ssp)).map_err(|e| format!("{}: {e}", dist.join(ssp).display()))?;
    files.push((ssp.to_owned(), ssp_bytes));
    files.push(("LICENSE.txt".to_owned(), license.to_vec()));
    let mut listed: Vec<String> = files.iter().map(|(n, _)| n.clone()).collect();
    listed.push("SHA256SUMS".to_owned());
    files.push((
        "README.txt".to_owned(),
        readme(version, &listed).into_bytes(),
    ));
    let sums: String = files
        .iter()
        .map(|(n, b)| format!("{}  {n}\n", sha256_hex(b)))
        .collect();
    files.push(("SHA256SUMS".to_owned(), sums.into_bytes()));
    for (n, b) in &files {
        fs::write(dir.join(n), b).map_err(|e| format!("{n}: {e}"))?;
    }
    let zip_path = out.join(format!("{name}.zip"));
    let file = fs::File::create(&zip_path).map_err(|e| format!("{}: {e}", zip_path.display()))?;
    let mut z = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (n, b) in &files {
        z.start_file(format!("{name}/{n}"), opts)
            .map_err(|e| e.to_string())?;
        z.write_all(b).map_err(|e| e.to_string())?;
    }
    z.finish().map_err(|e| e.to_string())?;
    Ok(zip_path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fake_fmu(path: &Path, entries: &[&str]) {
        let mut z = zip::ZipWriter::new(fs::File::create(path).unwrap());
        let opts = zip::write::SimpleFileOptions::default();
        for e in entries {
            z.start_file(*e, opts).unwrap();
            z.write_all(e.as_bytes()).unwrap();
        }
        z.finish().unwrap();
    }

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("xtask-release-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn the_bundle_holds_every_file_with_its_checksum_and_is_zipped() {
        let dist = temp("dist");
        let out = temp("out");
        let bins = vec!["binaries/x86_64-linux/A.so".to_owned()];
        fake_fmu(&dist.join("A.fmu"), &["modelDescription.xml", &bins[0]]);
        fs::write(dist.join("KesoAsmcLoop.ssp"), b"ssp").unwrap();
        let zip_path = bundle(
            &dist,
            &out,
            "9.9.9",
            &[("A.fmu".to_owned(), bins)],
            b"licence",
        )
        .unwrap();
        let dir = out.join("keso-asmc-9.9.9");
        let sums = fs::read_to_string(dir.join("SHA256SUMS")).unwrap();
        for f in ["A.fmu", "KesoAsmcLoop.ssp", "LICENSE.txt", "README.txt"] {
            let line = sums
                .lines()
                .find(|l| l.ends_with(&format!("  {f}")))
                .unwrap_or_else(|| panic!("{f} not in SHA256SUMS: {sums}"));
            let want = sha256_hex(&fs::read(dir.join(f)).unwrap());
            assert!(line.starts_with(&want), "{line}");
        }
        // The SHA-256 of "abc" (FIPS 180-2, appendix B.1).
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        let z = zip::ZipArchive::new(fs::File::open(zip_path).unwrap()).unwrap();
        let mut names: Vec<String> = z.file_names().map(|n| n.unwrap().into_owned()).collect();
        names.sort();
        assert_eq!(
            names,
            [
                "keso-asmc-9.9.9/A.fmu",
                "keso-asmc-9.9.9/KesoAsmcLoop.ssp",
                "keso-asmc-9.9.9/LICENSE.txt",
                "keso-asmc-9.9.9/README.txt",
                "keso-asmc-9.9.9/SHA256SUMS"
            ]
        );
    }

    #[test]
    fn an_fmu_without_every_platform_is_refused() {
        let dist = temp("dist-native");
        let out = temp("out-native");
        fake_fmu(&dist.join("A.fmu"), &["binaries/x86_64-linux/A.so"]);
        fs::write(dist.join("KesoAsmcLoop.ssp"), b"ssp").unwrap();
        let e = bundle(
            &dist,
            &out,
            "1",
            &[(
                "A.fmu".to_owned(),
                vec!["binaries/x86_64-windows/A.dll".to_owned()],
            )],
            b"",
        )
        .unwrap_err();
        assert!(e.contains("x86_64-windows"), "{e}");
    }
}

//! The checked-in header is what cbindgen makes of src/lib.rs today.

use std::path::Path;

#[test]
fn the_checked_in_header_is_generated_from_the_current_source() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).unwrap();
    let mut fresh = Vec::new();
    cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen parses src/lib.rs")
        .write(&mut fresh);
    let fresh = String::from_utf8(fresh).unwrap();
    let path = crate_dir.join("include/keso_control.h");
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    if fresh != checked_in {
        if std::env::var_os("KESO_WRITE_HEADER").is_some_and(|v| v == "1") {
            std::fs::write(&path, &fresh).unwrap();
            return;
        }
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("keso_control.h");
        std::fs::write(&out, &fresh).unwrap();
        panic!(
            "{} is out of date: the generated one is {} (KESO_WRITE_HEADER=1 writes it in place)",
            path.display(),
            out.display()
        );
    }
}

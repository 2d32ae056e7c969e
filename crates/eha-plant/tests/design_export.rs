//! The committed family file the Python tuner reads is what `design_export` prints from
//! `eha_plant::designs` (one source of truth): regenerate it with
//! `cargo run -p eha-plant --example design_export > python/keso_asmc/tuner/examples/designs.toml`.

#[path = "../examples/export/mod.rs"]
mod export;

#[test]
fn the_committed_family_file_is_what_the_designs_export_prints() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let committed = std::fs::read_to_string(root.join(export::COMMITTED))
        .unwrap_or_else(|e| panic!("{}: {e}", export::COMMITTED));
    let generated = export::designs_toml().unwrap();
    assert!(
        committed == generated,
        "{} drifted from eha_plant::designs: regenerate it with `cargo run -p eha-plant --example design_export > {}`",
        export::COMMITTED,
        export::COMMITTED
    );
}

#[test]
fn every_design_lists_its_spring_as_plant_start_values() {
    let text = export::designs_toml().unwrap();
    // the two spring designs of eha_plant::designs::family
    assert!(text.contains("[designs.spring.plant]\n"));
    let spring = text.split("[designs.spring.plant]").nth(1).unwrap();
    let spring = spring.split("\n[").next().unwrap();
    assert!(spring.contains("springStiffness = 200000.0"), "{spring}");
    assert!(spring.contains("springRestPosition = 0.5"), "{spring}");
}

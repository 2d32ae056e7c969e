//! Generates `$OUT_DIR/EhaPlant.rs` (the variable table and typed handles) from EhaPlant.toml.
fn main() {
    fmi_model_description::build_script("EhaPlant.toml");
}

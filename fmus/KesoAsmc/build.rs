//! Generates `$OUT_DIR/KesoAsmc.rs` (the variable table and typed handles) from KesoAsmc.toml.
fn main() {
    fmi_model_description::build_script("KesoAsmc.toml");
}

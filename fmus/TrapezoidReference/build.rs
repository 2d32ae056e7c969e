//! Generates `$OUT_DIR/TrapezoidReference.rs` (the variable table and typed handles) from TrapezoidReference.toml.
fn main() {
    fmi_model_description::build_script("TrapezoidReference.toml");
}

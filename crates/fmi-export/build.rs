//! Generates the test fixture's variable table from src/fixture/Lag.toml.
fn main() {
    fmi_model_description::build_script("src/fixture/Lag.toml");
}

//! Prints the design family as the tuner's TOML file:
//! `cargo run -p eha-plant --example design_export > python/keso_asmc/tuner/examples/designs.toml`.

#[path = "export/mod.rs"]
mod export;

fn main() -> Result<(), String> {
    print!("{}", export::designs_toml()?);
    Ok(())
}

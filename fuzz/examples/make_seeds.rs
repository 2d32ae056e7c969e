//! Writes the seed inputs of the fuzz corpora (`corpus/<target>/seed-*`): real serialized
//! states of each model in each mode, in both input forms of `state_deserialize`.
//! Run: `cargo run --manifest-path fuzz/Cargo.toml --example make_seeds`.
use std::path::Path;

use fmi_export::instance::Instance;
use fmi_export::model::Model;
use eha_plant_fmu::EhaPlantModel;
use keso_asmc_fmu::KesoAsmcModel;
use trapezoid_reference_fmu::TrapezoidReferenceModel;

fn seeds<M: Model>(index: u8, dir: &Path) {
    let mut inst = Instance::<M>::new("seed", None, false).unwrap();
    let mut states = vec![("instantiated", inst.snapshot().unwrap())];
    inst.enter_initialization_mode(None, 0.0, None).unwrap();
    states.push(("init", inst.snapshot().unwrap()));
    inst.exit_initialization_mode().unwrap();
    for k in 0..20 {
        inst.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    states.push(("step", inst.snapshot().unwrap()));
    inst.terminate().unwrap();
    states.push(("terminated", inst.snapshot().unwrap()));
    let name = M::info().model_name;
    let token_len = M::info().instantiation_token.len();
    for (mode, core) in states {
        let bytes = Instance::<M>::serialize(&core);
        let mut raw = vec![index];
        raw.extend_from_slice(&bytes);
        std::fs::write(dir.join(format!("seed-{name}-{mode}-raw")), raw).unwrap();
        let mut payload = vec![index | 0x80];
        payload.extend_from_slice(&bytes[28 + token_len..bytes.len() - 8]);
        std::fs::write(dir.join(format!("seed-{name}-{mode}-payload")), payload).unwrap();
    }
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/state_deserialize");
    std::fs::create_dir_all(&dir).unwrap();
    seeds::<KesoAsmcModel>(0, &dir);
    seeds::<EhaPlantModel>(1, &dir);
    seeds::<TrapezoidReferenceModel>(2, &dir);
    println!("seeds written to {}", dir.display());
}

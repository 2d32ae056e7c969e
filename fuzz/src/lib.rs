//! Shared checks of the fuzz targets: what must hold for any instance after any call.
use fmi_export::instance::Instance;
use fmi_export::model::{Causality, Model, VarType};
use keso_asmc_fmu::KesoAsmcModel;

/// Every Float64 output of `inst` is not NaN (outputs are what an importer reads).
pub fn assert_outputs_not_nan<M: Model>(inst: &Instance<M>) {
    for v in M::info().variables {
        if v.causality == Causality::Output && v.ty == VarType::Float64 {
            let x = inst.values().float64[v.slot];
            assert!(
                !x.is_nan(),
                "{}: output `{}` is NaN",
                M::info().model_name,
                v.name
            );
        }
    }
}

/// For the controller: the actuator command is finite and within ±u_max (the parameter the
/// instance holds). Other models: nothing more.
pub fn assert_command_bounded<M: Model>(inst: &Instance<M>) {
    if M::info().model_name != KesoAsmcModel::info().model_name {
        return;
    }
    let info = M::info();
    let slot = |name: &str| info.variable_by_name(name).expect(name).slot;
    let u = inst.values().float64[slot("u")];
    let u_max = inst.values().float64[slot("u_max")];
    assert!(u.is_finite(), "KesoAsmc: u = {u}");
    assert!(
        u.abs() <= u_max,
        "KesoAsmc: |u| = {} > u_max = {u_max}",
        u.abs()
    );
}

/// Little-endian u64 words of `data` (a short tail padded with zeros).
pub fn words(data: &[u8]) -> Vec<u64> {
    data.chunks(8)
        .map(|c| {
            let mut b = [0u8; 8];
            b[..c.len()].copy_from_slice(c);
            u64::from_le_bytes(b)
        })
        .collect()
}

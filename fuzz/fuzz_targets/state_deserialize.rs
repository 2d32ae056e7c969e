//! The FMU-state deserializer of every model (`Instance::deserialize`, the code behind
//! fmi3DeserializeFMUState / fmi2DeSerializeFMUstate).
//!
//! Input: byte 0 picks the model (mod 3) and the mode (bit 7):
//! - raw: the rest is the whole serialized buffer (header, checksum and all);
//! - payload: the rest is taken as payload words and wrapped in a correct header and checksum,
//!   so the fuzzer reaches the per-model `load_state` checks behind the checksum.
//!
//! Must hold: no panic; an accepted state serializes back to the same bytes; an accepted state
//! in Step Mode steps without panic and, after each step that succeeds, no output is NaN and
//! the controller's command is finite and within ±u_max.
#![no_main]

use fmi_export::instance::{Instance, Mode};
use fmi_export::model::Model;
use fmi_export::state;
use eha_plant_fmu::EhaPlantModel;
use keso_asmc_fmu::KesoAsmcModel;
use trapezoid_reference_fmu::TrapezoidReferenceModel;
use keso_asmc_fuzz::{assert_command_bounded, assert_outputs_not_nan, words};
use libfuzzer_sys::fuzz_target;

fn check<M: Model>(payload_mode: bool, data: &[u8]) {
    let bytes = if payload_mode {
        state::encode(
            M::info().instantiation_token,
            M::STATE_VERSION,
            &words(data),
        )
    } else {
        data.to_vec()
    };
    let Ok(core) = Instance::<M>::deserialize(&bytes) else {
        return;
    };
    assert_eq!(
        Instance::<M>::serialize(&core),
        bytes,
        "an accepted state does not serialize back to the same bytes"
    );
    let mut inst = Instance::<M>::new("fuzz", None, false).expect("instantiate");
    inst.restore(&core);
    if inst.mode() == Mode::StepMode {
        for _ in 0..4 {
            let t = inst.time();
            if inst.do_step(t, 1e-3).is_ok() {
                assert_outputs_not_nan(&inst);
                assert_command_bounded(&inst);
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let payload_mode = sel & 0x80 != 0;
    match sel % 3 {
        0 => check::<KesoAsmcModel>(payload_mode, rest),
        1 => check::<EhaPlantModel>(payload_mode, rest),
        _ => check::<TrapezoidReferenceModel>(payload_mode, rest),
    }
});

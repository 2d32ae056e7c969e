//! The 44 functions `export_fmi2!` emits have exactly the C signatures of `fmi2Functions.h`:
//! each is checked at compile time against the function type fmi-sys's bindgen made of the
//! standard's header (fmi-sys's `fmi2` feature is used here only, never in an FMU binary:
//! it would export `callback_log`, issue 16 point 7). The two functions taking a struct are
//! checked through the structs' layouts (the hand-written structs of `fmi_export::fmi2::sys`
//! and bindgen's are different Rust types of the same C layout).
#![allow(clippy::undocumented_unsafe_blocks)]

use std::mem::{align_of, offset_of, size_of};

use fmi_export::fmi2::sys as ours;
use fmi_sys::fmi2 as b;

mod lag {
    fmi_export::export_fmi2!(fmi_export::fixture::Lag);
}

#[rustfmt::skip]
mod signatures {
    use super::{b, lag};
    const _: b::fmi2GetTypesPlatformTYPE = Some(lag::fmi2_exports::fmi2GetTypesPlatform);
    const _: b::fmi2GetVersionTYPE = Some(lag::fmi2_exports::fmi2GetVersion);
    const _: b::fmi2SetDebugLoggingTYPE = Some(lag::fmi2_exports::fmi2SetDebugLogging);
    const _: b::fmi2FreeInstanceTYPE = Some(lag::fmi2_exports::fmi2FreeInstance);
    const _: b::fmi2SetupExperimentTYPE = Some(lag::fmi2_exports::fmi2SetupExperiment);
    const _: b::fmi2EnterInitializationModeTYPE = Some(lag::fmi2_exports::fmi2EnterInitializationMode);
    const _: b::fmi2ExitInitializationModeTYPE = Some(lag::fmi2_exports::fmi2ExitInitializationMode);
    const _: b::fmi2TerminateTYPE = Some(lag::fmi2_exports::fmi2Terminate);
    const _: b::fmi2ResetTYPE = Some(lag::fmi2_exports::fmi2Reset);
    const _: b::fmi2GetRealTYPE = Some(lag::fmi2_exports::fmi2GetReal);
    const _: b::fmi2GetIntegerTYPE = Some(lag::fmi2_exports::fmi2GetInteger);
    const _: b::fmi2GetBooleanTYPE = Some(lag::fmi2_exports::fmi2GetBoolean);
    const _: b::fmi2GetStringTYPE = Some(lag::fmi2_exports::fmi2GetString);
    const _: b::fmi2SetRealTYPE = Some(lag::fmi2_exports::fmi2SetReal);
    const _: b::fmi2SetIntegerTYPE = Some(lag::fmi2_exports::fmi2SetInteger);
    const _: b::fmi2SetBooleanTYPE = Some(lag::fmi2_exports::fmi2SetBoolean);
    const _: b::fmi2SetStringTYPE = Some(lag::fmi2_exports::fmi2SetString);
    const _: b::fmi2GetFMUstateTYPE = Some(lag::fmi2_exports::fmi2GetFMUstate);
    const _: b::fmi2SetFMUstateTYPE = Some(lag::fmi2_exports::fmi2SetFMUstate);
    const _: b::fmi2FreeFMUstateTYPE = Some(lag::fmi2_exports::fmi2FreeFMUstate);
    const _: b::fmi2SerializedFMUstateSizeTYPE = Some(lag::fmi2_exports::fmi2SerializedFMUstateSize);
    const _: b::fmi2SerializeFMUstateTYPE = Some(lag::fmi2_exports::fmi2SerializeFMUstate);
    const _: b::fmi2DeSerializeFMUstateTYPE = Some(lag::fmi2_exports::fmi2DeSerializeFMUstate);
    const _: b::fmi2GetDirectionalDerivativeTYPE = Some(lag::fmi2_exports::fmi2GetDirectionalDerivative);
    const _: b::fmi2EnterEventModeTYPE = Some(lag::fmi2_exports::fmi2EnterEventMode);
    const _: b::fmi2EnterContinuousTimeModeTYPE = Some(lag::fmi2_exports::fmi2EnterContinuousTimeMode);
    const _: b::fmi2CompletedIntegratorStepTYPE = Some(lag::fmi2_exports::fmi2CompletedIntegratorStep);
    const _: b::fmi2SetTimeTYPE = Some(lag::fmi2_exports::fmi2SetTime);
    const _: b::fmi2SetContinuousStatesTYPE = Some(lag::fmi2_exports::fmi2SetContinuousStates);
    const _: b::fmi2GetDerivativesTYPE = Some(lag::fmi2_exports::fmi2GetDerivatives);
    const _: b::fmi2GetEventIndicatorsTYPE = Some(lag::fmi2_exports::fmi2GetEventIndicators);
    const _: b::fmi2GetContinuousStatesTYPE = Some(lag::fmi2_exports::fmi2GetContinuousStates);
    const _: b::fmi2GetNominalsOfContinuousStatesTYPE = Some(lag::fmi2_exports::fmi2GetNominalsOfContinuousStates);
    const _: b::fmi2SetRealInputDerivativesTYPE = Some(lag::fmi2_exports::fmi2SetRealInputDerivatives);
    const _: b::fmi2GetRealOutputDerivativesTYPE = Some(lag::fmi2_exports::fmi2GetRealOutputDerivatives);
    const _: b::fmi2DoStepTYPE = Some(lag::fmi2_exports::fmi2DoStep);
    const _: b::fmi2CancelStepTYPE = Some(lag::fmi2_exports::fmi2CancelStep);
    const _: b::fmi2GetStatusTYPE = Some(lag::fmi2_exports::fmi2GetStatus);
    const _: b::fmi2GetRealStatusTYPE = Some(lag::fmi2_exports::fmi2GetRealStatus);
    const _: b::fmi2GetIntegerStatusTYPE = Some(lag::fmi2_exports::fmi2GetIntegerStatus);
    const _: b::fmi2GetBooleanStatusTYPE = Some(lag::fmi2_exports::fmi2GetBooleanStatus);
    const _: b::fmi2GetStringStatusTYPE = Some(lag::fmi2_exports::fmi2GetStringStatus);
}

macro_rules! same_layout {
    ($t:ident: $($f:ident),*) => {
        const _: () = {
            assert!(size_of::<ours::$t>() == size_of::<b::$t>());
            assert!(align_of::<ours::$t>() == align_of::<b::$t>());
            $(assert!(offset_of!(ours::$t, $f) == offset_of!(b::$t, $f));)*
        };
    };
}
same_layout!(fmi2CallbackFunctions: logger, allocateMemory, freeMemory, stepFinished, componentEnvironment);
same_layout!(fmi2EventInfo: newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
    valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime);

/// The field types of the callback struct are the same function types.
#[test]
fn callback_and_struct_argument_types_match_bindgen() {
    let cb = ours::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let theirs = b::fmi2CallbackFunctions {
        logger: cb.logger as b::fmi2CallbackLogger,
        allocateMemory: cb.allocateMemory as b::fmi2CallbackAllocateMemory,
        freeMemory: cb.freeMemory as b::fmi2CallbackFreeMemory,
        stepFinished: cb.stepFinished as b::fmi2StepFinished,
        componentEnvironment: cb.componentEnvironment,
    };
    assert!(theirs.logger.is_none());
    // fmi2Instantiate and fmi2NewDiscreteStates: the same signature once the struct
    // pointers are bindgen's (same layout, checked above).
    let _: b::fmi2InstantiateTYPE = Some(unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(
                b::fmi2String,
                b::fmi2Type,
                b::fmi2String,
                b::fmi2String,
                *const ours::fmi2CallbackFunctions,
                b::fmi2Boolean,
                b::fmi2Boolean,
            ) -> b::fmi2Component,
            unsafe extern "C" fn(
                b::fmi2String,
                b::fmi2Type,
                b::fmi2String,
                b::fmi2String,
                *const b::fmi2CallbackFunctions,
                b::fmi2Boolean,
                b::fmi2Boolean,
            ) -> b::fmi2Component,
        >(lag::fmi2_exports::fmi2Instantiate)
    });
    let _: b::fmi2NewDiscreteStatesTYPE = Some(unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(b::fmi2Component, *mut ours::fmi2EventInfo) -> b::fmi2Status,
            unsafe extern "C" fn(b::fmi2Component, *mut b::fmi2EventInfo) -> b::fmi2Status,
        >(lag::fmi2_exports::fmi2NewDiscreteStates)
    });
}

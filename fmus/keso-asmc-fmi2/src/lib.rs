//! KesoAsmc-fmi2.fmu's binary: the FMI 2.0 co-simulation API of the KESO-ASMC controller
//! model, the same model and instance logic as KesoAsmc.fmu (FMI 3.0).
keso_asmc::export_fmi2!(keso_asmc::models::keso_asmc::KesoAsmcModel);

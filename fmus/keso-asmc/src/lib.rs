//! KesoAsmc.fmu's binary: the FMI 3.0 API of the KESO-ASMC controller model.
keso_asmc::export_fmi3!(keso_asmc::models::keso_asmc::KesoAsmcModel);

//! EhaPlant-fmi2.fmu's binary: the FMI 2.0 co-simulation API of the EHA plant model, the same
//! model and instance logic as EhaPlant.fmu (FMI 3.0).
keso_asmc::export_fmi2!(keso_asmc::models::eha_plant::EhaPlantModel);

//! EhaPlant.fmu's binary: the FMI 3.0 API of the EHA plant model.
keso_asmc::export_fmi3!(keso_asmc::models::eha_plant::EhaPlantModel);

//! TrapezoidReference.fmu's binary: the FMI 3.0 API of the reference trajectory model.
keso_asmc::export_fmi3!(keso_asmc::models::trapezoid_reference::TrapezoidReferenceModel);

//! TrapezoidReference-fmi2.fmu's binary: the FMI 2.0 co-simulation API of the reference
//! trajectory model, the same model and instance logic as TrapezoidReference.fmu (FMI 3.0).
keso_asmc::export_fmi2!(keso_asmc::models::trapezoid_reference::TrapezoidReferenceModel);

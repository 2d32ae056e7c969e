"""The runs and helpers that the FMU conformance tests (fmu-tests/) and the golden fingerprints
(keso_asmc.paper.fingerprint) share, so that no product module imports a test module."""

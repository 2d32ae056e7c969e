//! `cargo run -p xtask -- constants --json`: the code's contract limits that the docs quote, as
//! one JSON object {name: value}, read by `docs/tools/constants.py`. The constants are referenced
//! here by path, so moving or renaming one fails this build instead of a docs test's regex.

/// Every constant the docs quote, with its value as Rust prints it (a JSON number).
fn table() -> [(&'static str, String); 7] {
    [
        (
            "MAX_SAMPLES_PER_STEP",
            keso_asmc_fmu::MAX_SAMPLES_PER_STEP.to_string(),
        ),
        (
            "STEP_CHANGES_REPORTED",
            keso_asmc_fmu::STEP_CHANGES_REPORTED.to_string(),
        ),
        (
            "MAX_SUBSTEPS_PER_STEP",
            eha_plant_fmu::MAX_SUBSTEPS_PER_STEP.to_string(),
        ),
        (
            "MAX_ADAPTIVE_STEP",
            eha_plant_fmu::MAX_ADAPTIVE_STEP.to_string(),
        ),
        ("MAX_STEPS", eha_plant::integrator::MAX_STEPS.to_string()),
        (
            "SAMPLE_TOLERANCE",
            fmi_export::clock::SAMPLE_TOLERANCE.to_string(),
        ),
        (
            "TIME_TOLERANCE",
            fmi_export::instance::TIME_TOLERANCE.to_string(),
        ),
    ]
}

/// The table as a JSON object, one constant per line.
pub(crate) fn json() -> String {
    let rows: Vec<String> = table()
        .iter()
        .map(|(name, value)| format!("  \"{name}\": {value}"))
        .collect();
    format!("{{\n{}\n}}\n", rows.join(",\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_is_a_json_number_and_every_name_appears_once() {
        let names: std::collections::BTreeSet<_> = table().iter().map(|(n, _)| *n).collect();
        assert_eq!(names.len(), table().len());
        for (name, value) in table() {
            let number: f64 = value.parse().unwrap_or_else(|_| panic!("{name} = {value}"));
            assert!(number.is_finite() && number > 0.0, "{name} = {value}");
        }
        assert!(json().starts_with("{\n  \"MAX_SAMPLES_PER_STEP\": 10000000,\n"));
    }
}

//! modelDescription.xml (FMI 3.0), written from a model's
//! generated [`ModelInfo`], so neither can disagree with the value references the code uses.
#![forbid(unsafe_code)]

use std::fmt::Write as _;

use super::log::CATEGORIES;
use super::model::{Causality, ModelInfo, Start, VarType, Variable};

/// Escape text for an XML attribute value.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            c => out.push(c),
        }
    }
    out
}

/// A float as xs:double text that parses back to the same value.
pub fn double(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x == f64::INFINITY {
        "INF".into()
    } else if x == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{x:?}")
    }
}

/// A start value as the text of a `start` attribute.
pub fn start_text(s: Start) -> String {
    match s {
        Start::Float64(x) => double(x),
        Start::Int64(x) => x.to_string(),
        Start::Boolean(b) => b.to_string(),
    }
}

fn vr_list(vrs: &[u32]) -> String {
    vrs.iter().map(u32::to_string).collect::<Vec<_>>().join(" ")
}

/// Convert seconds since the Unix epoch to `YYYY-MM-DDThh:mm:ssZ` (xs:dateTime, UTC).
pub fn xs_date_time(unix_seconds: u64) -> String {
    let days = (unix_seconds / 86_400) as i64;
    let secs = unix_seconds % 86_400;
    // Civil from days (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        (secs / 60) % 60,
        secs % 60
    )
}

fn variable_element(out: &mut String, v: &Variable) {
    let _ = write!(
        out,
        "    <{} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        v.ty.fmi3_name(),
        escape(v.name),
        v.vr,
        escape(v.description),
        v.causality.as_str(),
        v.variability.as_str()
    );
    if let Some(i) = v.initial {
        let _ = write!(out, " initial=\"{}\"", i.as_str());
    }
    if let Some(t) = v.declared_type {
        let _ = write!(out, " declaredType=\"{}\"", escape(t));
    }
    if let Some(u) = v.unit {
        let _ = write!(out, " unit=\"{}\"", escape(u));
    }
    if let Some(d) = v.display_unit {
        let _ = write!(out, " displayUnit=\"{}\"", escape(d));
    }
    if v.ty != VarType::Boolean {
        if let Some(m) = v.min {
            let _ = write!(out, " min=\"{}\"", number_for(v.ty, m));
        }
        if let Some(m) = v.max {
            let _ = write!(out, " max=\"{}\"", number_for(v.ty, m));
        }
    }
    if let Some(s) = v.start {
        let _ = write!(out, " start=\"{}\"", start_text(s));
    }
    out.push_str("/>\n");
}

fn number_for(ty: VarType, x: f64) -> String {
    match ty {
        VarType::Float64 => double(x),
        _ => format!("{}", x as i64),
    }
}

/// The complete modelDescription.xml of a model. `generation_date_and_time` must be an
/// xs:dateTime (see [`xs_date_time`]).
pub fn model_description(info: &ModelInfo, generation_date_and_time: &str) -> String {
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<fmiModelDescription\n  fmiVersion=\"3.0\"\n  modelName=\"{}\"\n  description=\"{}\"\n  \
         author=\"{}\"\n  version=\"{}\"\n  license=\"{}\"\n  generationTool=\"keso_asmc {}\"\n  \
         generationDateAndTime=\"{}\"\n  instantiationToken=\"{}\"\n  variableNamingConvention=\"flat\">",
        escape(info.model_name),
        escape(info.description),
        escape(info.author),
        escape(info.version),
        escape(info.license),
        env!("CARGO_PKG_VERSION"),
        escape(generation_date_and_time),
        escape(info.instantiation_token),
    );
    let _ = writeln!(
        out,
        "  <CoSimulation\n    modelIdentifier=\"{}\"\n    canHandleVariableCommunicationStepSize=\"{}\"\n    \
         canGetAndSetFMUState=\"{}\"\n    canSerializeFMUState=\"{}\"\n    \
         canBeInstantiatedOnlyOncePerProcess=\"false\"\n    needsExecutionTool=\"false\"\n    \
         hasEventMode=\"{}\"\n    providesIntermediateUpdate=\"false\"\n    \
         providesDirectionalDerivatives=\"false\"\n    providesAdjointDerivatives=\"false\"\n    \
         providesPerElementDependencies=\"false\"\n    maxOutputDerivativeOrder=\"0\"/>",
        escape(info.model_identifier),
        info.can_handle_variable_communication_step_size,
        info.can_get_and_set_fmu_state,
        info.can_serialize_fmu_state,
        info.has_event_mode,
    );
    write_unit_definitions(&mut out, info, false);
    if !info.enumerations.is_empty() {
        out.push_str("  <TypeDefinitions>\n");
        for e in info.enumerations {
            let _ = writeln!(
                out,
                "    <EnumerationType name=\"{}\" description=\"{}\">",
                escape(e.name),
                escape(e.description)
            );
            for i in e.items {
                let _ = writeln!(
                    out,
                    "      <Item name=\"{}\" value=\"{}\" description=\"{}\"/>",
                    escape(i.name),
                    i.value,
                    escape(i.description)
                );
            }
            out.push_str("    </EnumerationType>\n");
        }
        out.push_str("  </TypeDefinitions>\n");
    }
    out.push_str("  <LogCategories>\n");
    for c in &CATEGORIES {
        let _ = writeln!(
            out,
            "    <Category name=\"{}\" description=\"{}\"/>",
            c.name,
            escape(c.description)
        );
    }
    out.push_str("  </LogCategories>\n");
    if info.default_start_time.is_some()
        || info.default_stop_time.is_some()
        || info.default_step_size.is_some()
    {
        out.push_str("  <DefaultExperiment");
        if let Some(t) = info.default_start_time {
            let _ = write!(out, " startTime=\"{}\"", double(t));
        }
        if let Some(t) = info.default_stop_time {
            let _ = write!(out, " stopTime=\"{}\"", double(t));
        }
        if let Some(t) = info.default_step_size {
            let _ = write!(out, " stepSize=\"{}\"", double(t));
        }
        out.push_str("/>\n");
    }
    out.push_str("  <ModelVariables>\n");
    for v in info.variables {
        variable_element(&mut out, v);
    }
    out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for v in info
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
    {
        let deps = v.output_dependencies.unwrap_or(&[]);
        let _ = writeln!(
            out,
            "    <Output valueReference=\"{}\" dependencies=\"{}\"/>",
            v.vr,
            vr_list(deps)
        );
    }
    for v in info.variables.iter().filter(|v| v.is_initial_unknown()) {
        match v.initial_dependencies {
            Some(d) => {
                let _ = writeln!(
                    out,
                    "    <InitialUnknown valueReference=\"{}\" dependencies=\"{}\"/>",
                    v.vr,
                    vr_list(d)
                );
            }
            None => {
                let _ = writeln!(out, "    <InitialUnknown valueReference=\"{}\"/>", v.vr);
            }
        }
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    out
}

/// `<UnitDefinitions>`: the same element in FMI 2.0 and 3.0 model descriptions.
/// `<UnitDefinitions>` (the same element in FMI 3.0 and 2.0): each unit with its
/// `<BaseUnit>` and `<DisplayUnit>`s. `empty_base`: write `<BaseUnit/>` (all exponents 0) for
/// a dimensionless unit too (FMI 2.0: importers such as Dymola then know it is dimensionless,
/// not of unknown dimension).
pub(crate) fn write_unit_definitions(out: &mut String, info: &ModelInfo, empty_base: bool) {
    if info.units.is_empty() {
        return;
    }
    out.push_str("  <UnitDefinitions>\n");
    for u in info.units {
        if u.base.is_empty() && u.display.is_empty() && !empty_base {
            let _ = writeln!(out, "    <Unit name=\"{}\"/>", escape(u.name));
            continue;
        }
        let _ = writeln!(out, "    <Unit name=\"{}\">", escape(u.name));
        if !u.base.is_empty() || empty_base {
            let attrs: Vec<String> = u
                .base
                .iter()
                .map(|(k, e)| format!(" {k}=\"{e}\""))
                .collect();
            let _ = writeln!(out, "      <BaseUnit{}/>", attrs.concat());
        }
        for d in u.display {
            let _ = write!(out, "      <DisplayUnit name=\"{}\"", escape(d.name));
            if d.factor != 1.0 {
                let _ = write!(out, " factor=\"{}\"", double(d.factor));
            }
            if d.offset != 0.0 {
                let _ = write!(out, " offset=\"{}\"", double(d.offset));
            }
            out.push_str("/>\n");
        }
        out.push_str("    </Unit>\n");
    }
    out.push_str("  </UnitDefinitions>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn date_times_are_valid_xs_date_time_in_utc() {
        assert_eq!(xs_date_time(0), "1970-01-01T00:00:00Z");
        // 2024-02-29T12:34:56Z (a leap day) = 1709210096.
        assert_eq!(xs_date_time(1_709_210_096), "2024-02-29T12:34:56Z");
    }

    #[test]
    fn doubles_round_trip_through_their_text() {
        for x in [0.0, 1e-9, 0.172, 7.854e-3, 900e6, -3.25, f64::MAX] {
            assert_eq!(double(x).parse::<f64>().unwrap(), x);
        }
        assert_eq!(double(f64::INFINITY), "INF");
    }

    #[test]
    fn attribute_text_is_escaped() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}

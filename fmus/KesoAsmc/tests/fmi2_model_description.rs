//! KesoAsmc's FMI 2.0 modelDescription.xml (fmi_export::xml2) on the real model.
use fmi_export::model::Causality;
use fmi_export::xml2::{guid, listed, model_description, type_name};
use keso_asmc_fmu::MODEL_INFO;

#[test]
fn the_guid_is_guid_shaped_stable_and_not_the_fmi3_token() {
    let g = guid(&MODEL_INFO);
    assert_eq!(g.len(), 38, "{g}");
    assert!(g.starts_with('{') && g.ends_with('}'));
    assert_eq!(g, guid(&MODEL_INFO));
    assert_ne!(g, MODEL_INFO.instantiation_token);
}

#[test]
fn every_variable_appears_once_with_its_fmi2_type_and_outputs_by_index() {
    let xml = model_description(&MODEL_INFO, "2024-01-01T00:00:00Z").unwrap();
    assert!(xml.contains("fmiVersion=\"2.0\""));
    let listed = listed(&MODEL_INFO);
    assert_eq!(listed.len() + 1, MODEL_INFO.variables.len()); // all but `time`
    for v in MODEL_INFO.variables.iter() {
        let needle = format!(
            "<ScalarVariable name=\"{}\" valueReference=\"{}\"",
            v.name, v.vr
        );
        if v.causality == Causality::Independent {
            assert!(!xml.contains(&needle), "{}", v.name);
            continue;
        }
        let i = listed.iter().position(|w| w.vr == v.vr).unwrap();
        assert_eq!(xml.matches(&needle).count(), 1, "{}", v.name);
        let at = xml.find(&needle).unwrap();
        let body = &xml[at..at + xml[at..].find("</ScalarVariable>").unwrap()];
        assert!(
            body.contains(&format!("<{}", type_name(v.ty))),
            "{}",
            v.name
        );
        if v.causality == Causality::Output {
            assert!(xml.contains(&format!("<Unknown index=\"{}\" dependencies=\"\"/>", i + 1)));
        }
    }
    assert!(!xml.contains("Float64") && !xml.contains("Int64"));
    assert!(!xml.contains("fmi3"));
}

#[test]
fn every_enumeration_parameter_has_an_integer_override_with_its_own_value_reference_after_the_table_variables(
) {
    use fmi_export::model::VarType;
    use fmi_export::xml2::{integer_overrides, OVERRIDE_VR_OFFSET};
    let xml = model_description(&MODEL_INFO, "2024-01-01T00:00:00Z").unwrap();
    let overrides = integer_overrides(&MODEL_INFO).unwrap();
    let table = listed(&MODEL_INFO);
    let enums: Vec<_> = table
        .iter()
        .filter(|v| v.ty == VarType::Enumeration && v.causality == Causality::Parameter)
        .collect();
    assert!(
        enums.len() >= 3,
        "observerKind, controllerKind, referenceSource"
    );
    assert_eq!(overrides.len(), enums.len());
    let last_table_variable = xml
        .find(&format!("<!-- index {} -->", table.len()))
        .unwrap();
    for (o, v) in overrides.iter().zip(&enums) {
        assert_eq!(o.of.vr, v.vr);
        assert_eq!(o.vr, v.vr + OVERRIDE_VR_OFFSET);
        assert!(MODEL_INFO.variable(o.vr).is_none(), "{} taken", o.vr);
        assert_eq!(o.name, format!("{}Integer", v.name));
        let items = MODEL_INFO
            .enumeration(v.declared_type.unwrap())
            .unwrap()
            .items;
        let needle = format!(
            "<ScalarVariable name=\"{}\" valueReference=\"{}\"",
            o.name, o.vr
        );
        assert_eq!(xml.matches(&needle).count(), 1, "{}", o.name);
        // the Enumeration's value reference is its own: no alias set
        assert_eq!(
            xml.matches(&format!("valueReference=\"{}\"", v.vr)).count(),
            1,
            "{}",
            v.name
        );
        let at = xml.find(&needle).unwrap();
        assert!(at > last_table_variable, "{} not after the table", o.name);
        let body = &xml[at..at + xml[at..].find("</ScalarVariable>").unwrap()];
        let hi = items.iter().map(|i| i.value).max().unwrap();
        assert!(
            body.contains(&format!("<Integer min=\"0\" max=\"{hi}\" start=\"0\"/>")),
            "{body}"
        );
        assert!(body.contains("causality=\"parameter\""), "{body}");
        assert!(
            body.contains(&format!("0 = use the Enumeration `{}`", v.name)),
            "{body}"
        );
        for i in items {
            assert!(
                body.contains(&format!("{} = {}", i.value, i.name)),
                "{body}"
            );
        }
    }
}

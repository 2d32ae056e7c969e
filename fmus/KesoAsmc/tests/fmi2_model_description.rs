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
fn every_enumeration_has_an_integer_alias_with_its_value_reference_after_the_table_variables() {
    use fmi_export::model::{Start, VarType};
    use fmi_export::xml2::integer_aliases;
    let xml = model_description(&MODEL_INFO, "2024-01-01T00:00:00Z").unwrap();
    let aliases = integer_aliases(&MODEL_INFO).unwrap();
    let table = listed(&MODEL_INFO);
    let enums: Vec<_> = table
        .iter()
        .filter(|v| v.ty == VarType::Enumeration)
        .collect();
    assert!(
        enums.len() >= 3,
        "observerKind, controllerKind, referenceSource"
    );
    assert_eq!(aliases.len(), enums.len());
    let last_table_variable = xml
        .find(&format!("<!-- index {} -->", table.len()))
        .unwrap();
    for (a, v) in aliases.iter().zip(&enums) {
        assert_eq!(a.of.vr, v.vr);
        assert_eq!(a.name, format!("{}Integer", v.name));
        let items = MODEL_INFO
            .enumeration(v.declared_type.unwrap())
            .unwrap()
            .items;
        let Some(Start::Int64(start)) = v.start else {
            panic!("{} has no start", v.name)
        };
        let needle = format!(
            "<ScalarVariable name=\"{}\" valueReference=\"{}\"",
            a.name, v.vr
        );
        assert_eq!(xml.matches(&needle).count(), 1, "{}", a.name);
        let at = xml.find(&needle).unwrap();
        assert!(at > last_table_variable, "{} not after the table", a.name);
        let body = &xml[at..at + xml[at..].find("</ScalarVariable>").unwrap()];
        let (lo, hi) = (
            items.iter().map(|i| i.value).min().unwrap(),
            items.iter().map(|i| i.value).max().unwrap(),
        );
        assert!(
            body.contains(&format!(
                "<Integer min=\"{lo}\" max=\"{hi}\" start=\"{start}\"/>"
            )),
            "{body}"
        );
        assert!(body.contains("causality=\"parameter\""), "{body}");
        for i in items {
            assert!(
                body.contains(&format!("{} = {}", i.value, i.name)),
                "{body}"
            );
        }
    }
}

//! The generated Markdown of each FMU: `fmus/<Name>/README.md` with its variable table, from
//! the model's table (itself generated from `fmus/<Name>/<Name>.toml`).

use std::fmt::Write as _;

use fmi_export::model::ModelInfo;
use fmi_export::xml::start_text;
use fmi_export::xml2::integer_overrides;

/// `fmus/<Name>/README.md`: what the FMU is, where its archives and its guide are, and its
/// variables.
pub fn fmu_readme(info: &ModelInfo) -> String {
    let name = info.model_name;
    let (start, end) = readme_table_markers(info);
    format!(
        "# {name}\n\n{}\n\nFMI 3.0: `dist/{name}.fmu`; FMI 2.0: `dist/{name}-fmi2.fmu` \
         (`cargo run -p xtask -- fmu`). The guide to this FMU is the page \
         `docs/src/fmus/{name}.md` of the docs book. This file is generated from \
         `{name}.toml` by `cargo run -p xtask -- generate`; edit the TOML, not this file.\n\n\
         ## Variables\n\n<!-- ANCHOR: variables -->\n{start}\n{}{end}\n{}<!-- ANCHOR_END: variables -->\n",
        info.description,
        markdown_table(info),
        fmi2_override_table(info),
    )
}

/// The markers (start, end) around a model's [`markdown_table`] in its generated README (the
/// start marker line is followed by the table).
pub fn readme_table_markers(info: &ModelInfo) -> (String, String) {
    (
        format!(
            "<!-- BEGIN {} variables (generated: cargo run -p xtask -- generate) -->",
            info.model_name
        ),
        format!("<!-- END {} variables -->", info.model_name),
    )
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The variable table (Markdown) of a model.
pub fn markdown_table(info: &ModelInfo) -> String {
    let mut out = String::new();
    out.push_str("| name | vr | causality | variability | type | unit | start | description |\n");
    out.push_str("|---|---|---|---|---|---|---|---|\n");
    for v in info.variables {
        let ty = match v.declared_type {
            Some(t) => {
                let items: Vec<String> = info
                    .enumeration(t)
                    .map(|e| {
                        e.items
                            .iter()
                            .map(|i| format!("{}={}", i.value, i.name))
                            .collect()
                    })
                    .unwrap_or_default();
                format!("{t} ({})", items.join(", "))
            }
            None => v.ty.fmi3_name().to_string(),
        };
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} | {} | {} | {} |",
            v.name,
            v.vr,
            v.causality.as_str(),
            v.variability.as_str(),
            md_cell(&ty),
            v.unit.map(md_cell).unwrap_or_default(),
            v.start.map(start_text).unwrap_or_default(),
            md_cell(v.description)
        );
    }
    out
}

/// The FMI 2.0 FMU's Integer override parameters (`xml2::integer_overrides`) as a paragraph
/// and a Markdown table, or nothing if the model has no Enumeration parameter.
pub fn fmi2_override_table(info: &ModelInfo) -> String {
    let Ok(overrides) = integer_overrides(info) else {
        return String::new();
    };
    if overrides.is_empty() {
        return String::new();
    }
    let mut out = format!(
        "\nThe FMI 2.0 FMU (`{}-fmi2.fmu`) also has one Integer parameter per Enumeration \
         parameter, for importers that skip FMI 2.0 Enumerations (libcosim, ecos). It is a \
         parameter of its own, not another name of the Enumeration: 0 (the default) uses the \
         Enumeration's value, an item's value uses that item instead. Setting one never \
         changes the other.\n\n\
         | name | vr | causality | variability | type | start | description |\n\
         |---|---|---|---|---|---|---|\n",
        info.model_name
    );
    for o in &overrides {
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | Integer (0..{}) | 0 | {} |",
            o.name,
            o.vr,
            o.of.causality.as_str(),
            o.of.variability.as_str(),
            o.max,
            md_cell(&o.description)
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn models() -> impl Iterator<Item = &'static ModelInfo> {
        crate::FMUS.iter().map(|f| f.info)
    }

    #[test]
    fn tables_list_every_variable_once() {
        for info in models() {
            let table = markdown_table(info);
            for v in info.variables {
                assert_eq!(
                    table.matches(&format!("| `{}` |", v.name)).count(),
                    1,
                    "{}: {}",
                    info.model_name,
                    v.name
                );
            }
            assert_eq!(table.lines().count(), info.variables.len() + 2);
        }
    }

    #[test]
    fn an_fmu_readme_holds_its_table_between_the_markers() {
        for info in models() {
            let text = fmu_readme(info);
            let (start, end) = readme_table_markers(info);
            let from = text.find(&format!("{start}\n")).unwrap() + start.len() + 1;
            let to = text.find(&end).unwrap();
            assert_eq!(&text[from..to], markdown_table(info));
            assert!(text.contains(&fmi2_override_table(info)));
        }
    }

    #[test]
    fn the_fmi2_override_table_lists_each_enumeration_parameter_s_override_with_its_vr() {
        let kinds = crate::FMUS
            .iter()
            .find(|f| f.info.model_name == "KesoAsmc")
            .unwrap()
            .info;
        let table = fmi2_override_table(kinds);
        assert!(
            table.contains(
                "| `controllerKindInteger` | 1112 | parameter | fixed | Integer (0..3) | 0 |"
            ),
            "{table}"
        );
        assert!(table.contains("0 = use the Enumeration `controllerKind` (default), 1 = ASMC"));
        let reference = crate::FMUS
            .iter()
            .find(|f| f.info.model_name == "TrapezoidReference")
            .unwrap()
            .info;
        assert_eq!(fmi2_override_table(reference), "");
    }
}

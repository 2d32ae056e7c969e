//! The README's variable table of every FMU is the one generated from its model description.
use keso_asmc::fmi::model::ModelInfo;
use keso_asmc::fmi::xml::{markdown_table, readme_table_markers};
use keso_asmc::models::{eha_plant, keso_asmc as controller, trapezoid_reference};

fn models() -> [&'static ModelInfo; 3] {
    [
        &controller::MODEL_INFO,
        &eha_plant::MODEL_INFO,
        &trapezoid_reference::MODEL_INFO,
    ]
}

#[test]
fn readme_variable_tables_equal_the_generated_ones() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    for info in models() {
        let (start, end) = readme_table_markers(info);
        let start = format!("{start}\n");
        let from = readme
            .find(&start)
            .unwrap_or_else(|| panic!("{}: table start marker", info.model_name))
            + start.len();
        let to = readme
            .find(&end)
            .unwrap_or_else(|| panic!("{}: table end marker", info.model_name));
        assert_eq!(
            &readme[from..to],
            markdown_table(info),
            "README.md table of {} is stale: run `cargo run -p xtask -- readme`",
            info.model_name
        );
    }
}

#[test]
fn readme_tables_list_every_variable_once() {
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

//! The README's variable table is the one generated from the model description.
use keso_asmc::fmi::xml::markdown_table;
use keso_asmc::models::keso_asmc::MODEL_INFO;

#[test]
fn readme_variable_table_equals_the_generated_one() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = "<!-- BEGIN KesoAsmc variables (generated: cargo run -p xtask -- readme) -->\n";
    let from = readme.find(start).expect("table start marker") + start.len();
    let to = readme
        .find("<!-- END KesoAsmc variables -->")
        .expect("table end marker");
    assert_eq!(
        &readme[from..to],
        markdown_table(&MODEL_INFO),
        "README.md is stale: run `cargo run -p xtask -- readme`"
    );
}

#[test]
fn readme_table_lists_every_variable_once() {
    let table = markdown_table(&MODEL_INFO);
    for v in MODEL_INFO.variables {
        assert_eq!(
            table.matches(&format!("| `{}` |", v.name)).count(),
            1,
            "{}",
            v.name
        );
    }
    assert_eq!(table.lines().count(), MODEL_INFO.variables.len() + 2);
}

//! An FMU's model description TOML, the one source of truth for its variables, turned into
//! Rust: each FMU's build.rs calls [`build_script`], which writes `$OUT_DIR/<Name>.rs` holding
//! the model's static `ModelInfo` table (from which `fmi_export` writes modelDescription.xml
//! and xtask the variable tables of the docs) and typed handles for every variable. The XML
//! and the value references the code uses both come out of the same table.
//!
//! ```no_run
//! // fmus/KesoAsmc/build.rs
//! fmi_model_description::build_script("KesoAsmc.toml");
//! ```
//!
//! The generated names: for a variable `x_ref` of type Float64 there is
//! `pub const X_REF: F64Var` (its slot in the value store) and `vr::X_REF: u32`.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Description {
    model: ModelSection,
    #[serde(default)]
    units: Vec<UnitSpec>,
    #[serde(default)]
    enumerations: Vec<EnumSpec>,
    variables: Vec<VarSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelSection {
    name: String,
    model_identifier: String,
    description: String,
    version: String,
    author: String,
    license: String,
    can_handle_variable_communication_step_size: bool,
    can_get_and_set_fmu_state: bool,
    can_serialize_fmu_state: bool,
    has_event_mode: bool,
    default_start_time: Option<f64>,
    default_stop_time: Option<f64>,
    default_step_size: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UnitSpec {
    name: String,
    #[serde(default)]
    base: BTreeMap<String, i32>,
    /// Display units: a value in this unit shows as factor * value + offset.
    #[serde(default)]
    display: Vec<DisplayUnitSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DisplayUnitSpec {
    name: String,
    factor: f64,
    #[serde(default)]
    offset: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnumSpec {
    name: String,
    description: String,
    items: Vec<ItemSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ItemSpec {
    name: String,
    value: i64,
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VarSpec {
    name: String,
    vr: u32,
    #[serde(rename = "type")]
    ty: String,
    causality: String,
    variability: String,
    initial: Option<String>,
    start: Option<toml::Value>,
    min: Option<f64>,
    max: Option<f64>,
    unit: Option<String>,
    /// The display unit importers show by default: one of the unit's `display` entries.
    display_unit: Option<String>,
    declared_type: Option<String>,
    description: String,
    /// The model-core field or parameter this variable maps to (e.g. `piston_area`), as the
    /// core's typed errors name it: messages name the FMU variable through this, never by
    /// searching error text.
    field: Option<String>,
    /// Outputs: the inputs this output depends on directly (no entry = none: no feedthrough).
    output_dependencies: Option<Vec<String>>,
    /// Initial unknowns: the knowns this one depends on (absent = all knowns).
    initial_dependencies: Option<Vec<String>>,
    /// Why a parameter or input has neither `min` nor `max` (no physical or stability bound
    /// of its own); read by python/tests/test_parameter_ranges.py, not written anywhere.
    #[allow(dead_code)]
    range_reason: Option<String>,
}

const CAUSALITIES: &[(&str, &str)] = &[
    ("parameter", "Parameter"),
    ("calculatedParameter", "CalculatedParameter"),
    ("input", "Input"),
    ("output", "Output"),
    ("local", "Local"),
    ("independent", "Independent"),
];
const VARIABILITIES: &[(&str, &str)] = &[
    ("constant", "Constant"),
    ("fixed", "Fixed"),
    ("tunable", "Tunable"),
    ("discrete", "Discrete"),
    ("continuous", "Continuous"),
];
const INITIALS: &[(&str, &str)] = &[
    ("exact", "Exact"),
    ("approx", "Approx"),
    ("calculated", "Calculated"),
];
const BASE_UNITS: &[&str] = &["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

fn lookup(table: &[(&str, &'static str)], key: &str, what: &str, var: &str) -> &'static str {
    table
        .iter()
        .find(|(k, _)| *k == key)
        .map(|(_, v)| *v)
        .unwrap_or_else(|| panic!("variable `{var}`: unknown {what} `{key}`"))
}

/// The Rust constant of a variable: UPPER_SNAKE_CASE, a camelCase hump starting a word
/// (`observerKind` -> `OBSERVER_KIND`, `literalEq19` -> `LITERAL_EQ19`, `x_ref` -> `X_REF`).
pub fn const_name(name: &str) -> String {
    let mut out = String::new();
    let mut previous: Option<char> = None;
    for c in name.chars() {
        let hump = c.is_ascii_uppercase()
            && previous.is_some_and(|p| p.is_ascii_lowercase() || p.is_ascii_digit());
        previous = Some(c);
        if hump {
            out.push('_');
        }
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_uppercase());
        } else {
            out.push('_');
        }
    }
    if out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, '_');
    }
    out
}

/// The Rust field of a variable in the generated `Parameters`: snake_case
/// (`observerKind` -> `observer_kind`, `A_p` -> `a_p`).
pub fn field_name(name: &str) -> String {
    const KEYWORDS: &[&str] = &[
        "as", "box", "const", "crate", "enum", "fn", "impl", "in", "loop", "match", "mod", "move",
        "ref", "static", "struct", "type", "use", "where",
    ];
    let n = const_name(name).to_ascii_lowercase();
    if KEYWORDS.contains(&n.as_str()) {
        format!("r#{n}")
    } else {
        n
    }
}

/// The Rust variant of an enumeration item: UpperCamelCase from its words (`KESO_discrete`
/// -> `KesoDiscrete`, `RK4` -> `Rk4`, `TrackingDifferentiator` stays).
pub fn variant_name(item: &str) -> String {
    let mut out = String::new();
    for word in item.split(|c: char| !c.is_ascii_alphanumeric()) {
        let mut chars = word.chars();
        let Some(first) = chars.next() else { continue };
        out.push(first.to_ascii_uppercase());
        let rest: String = chars.collect();
        if word.chars().all(|c| !c.is_ascii_lowercase()) {
            out.push_str(&rest.to_ascii_lowercase());
        } else {
            out.push_str(&rest);
        }
    }
    if out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, '_');
    }
    out
}

/// Each variable's name with its `field` (the model-core field it maps to), in the order of
/// the model description at `text` (a model's TOML): the same table the build script reads,
/// for programs that set a core's parameters by FMU name without the FMU (the plant's
/// calibration example).
pub fn variable_fields(text: &str) -> Result<Vec<(String, Option<String>)>, String> {
    let desc: Description = toml::from_str(text).map_err(|e| e.to_string())?;
    Ok(desc
        .variables
        .into_iter()
        .map(|v| (v.name, v.field))
        .collect())
}

fn fnv1a(bytes: &[u8], basis: u64) -> u64 {
    let mut h = basis;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn f64_lit(v: f64) -> String {
    if v.is_nan() {
        "f64::NAN".into()
    } else if v == f64::INFINITY {
        "f64::INFINITY".into()
    } else if v == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        format!("{v:?}_f64")
    }
}

fn str_lit(s: &str) -> String {
    format!("{s:?}")
}

fn opt_str(s: &Option<String>) -> String {
    match s {
        Some(s) => format!("Some({})", str_lit(s)),
        None => "None".into(),
    }
}

fn opt_f64(v: Option<f64>) -> String {
    match v {
        Some(v) => format!("Some({})", f64_lit(v)),
        None => "None".into(),
    }
}

fn generate(path: &Path) -> (String, String) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let desc: Description =
        toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let m = &desc.model;
    // fmi-export implements no Event Mode (eventModeUsed is refused, fmi3UpdateDiscreteStates
    // returns Error): a model must not declare one.
    assert!(
        !m.has_event_mode,
        "{}: has_event_mode = true, but the FMI layer has no Event Mode",
        path.display()
    );

    let mut vars: Vec<&VarSpec> = desc.variables.iter().collect();
    vars.sort_by_key(|v| v.vr);
    let mut names = BTreeSet::new();
    let mut consts = BTreeSet::new();
    let mut fields = BTreeSet::new();
    for w in vars.windows(2) {
        assert!(
            w[0].vr != w[1].vr,
            "{}: value reference {} used twice",
            path.display(),
            w[0].vr
        );
    }
    for v in &vars {
        assert!(names.insert(v.name.clone()), "variable `{}` twice", v.name);
        assert!(
            consts.insert(const_name(&v.name)),
            "variable `{}`: its Rust name collides with another",
            v.name
        );
        if let Some(f) = &v.field {
            assert!(
                fields.insert(f.clone()),
                "variable `{}`: field `{f}` is mapped by another variable too",
                v.name
            );
        }
        assert!(
            !v.description.is_empty(),
            "variable `{}` has no description",
            v.name
        );
        if v.ty == "Float64" {
            assert!(
                v.unit.is_some(),
                "Float64 variable `{}` has no unit",
                v.name
            );
        }
        if let Some(u) = &v.unit {
            assert!(
                desc.units.iter().any(|d| &d.name == u),
                "variable `{}`: unit `{u}` not in [[units]]",
                v.name
            );
        }
        if let Some(d) = &v.display_unit {
            assert!(
                desc.units
                    .iter()
                    .any(|u| Some(&u.name) == v.unit.as_ref()
                        && u.display.iter().any(|x| &x.name == d)),
                "variable `{}`: display unit `{d}` is not a display unit of its unit",
                v.name
            );
        }
        let needs_start = matches!(v.causality.as_str(), "parameter" | "input");
        assert_eq!(
            v.start.is_some(),
            needs_start,
            "variable `{}`: parameters and inputs (only) carry a start value",
            v.name
        );
        if v.ty == "Enumeration" {
            let t = v
                .declared_type
                .as_ref()
                .unwrap_or_else(|| panic!("enumeration `{}` needs declared_type", v.name));
            assert!(
                desc.enumerations.iter().any(|e| &e.name == t),
                "variable `{}`: no enumeration `{t}`",
                v.name
            );
        }
    }
    for u in &desc.units {
        for k in u.base.keys() {
            assert!(
                BASE_UNITS.contains(&k.as_str()),
                "unit `{}`: base `{k}`",
                u.name
            );
        }
    }
    let vr_of = |n: &str| -> u32 {
        vars.iter()
            .find(|v| v.name == n)
            .unwrap_or_else(|| panic!("dependency on unknown variable `{n}`"))
            .vr
    };

    // Instantiation token: a hash of the description, formatted like a GUID. Stable as long
    // as the interface text does not change.
    let h1 = fnv1a(text.as_bytes(), 0xcbf2_9ce4_8422_2325);
    let h2 = fnv1a(text.as_bytes(), 0x6c62_272e_07bb_0142);
    let token = format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        h1 >> 32,
        (h1 >> 16) & 0xffff,
        h1 & 0xffff,
        h2 >> 48,
        h2 & 0xffff_ffff_ffff
    );

    let mut out = String::new();
    let _ = writeln!(
        out,
        "// Generated by build.rs from {}. Do not edit.",
        path.file_name().unwrap().to_string_lossy()
    );
    out.push_str("#[allow(unused_imports)]\nuse ::fmi_export::model::*;\n\n");

    // Typed handles.
    let (mut nf, mut ni, mut nb) = (0usize, 0usize, 0usize);
    let mut slots = Vec::new();
    let mut vr_mod = String::from("/// Value references.\n#[allow(dead_code)]\npub mod vr {\n");
    for v in &vars {
        let (slot, handle) = match v.ty.as_str() {
            "Float64" => {
                nf += 1;
                (nf - 1, "F64Var")
            }
            "Int64" | "Enumeration" => {
                ni += 1;
                (ni - 1, "I64Var")
            }
            "Boolean" => {
                nb += 1;
                (nb - 1, "BoolVar")
            }
            other => panic!("variable `{}`: unsupported type `{other}`", v.name),
        };
        slots.push(slot);
        let _ = writeln!(
            out,
            "/// `{}`: {}\n#[allow(dead_code)]\npub const {}: {handle} = {handle}({slot});",
            v.name,
            v.description,
            const_name(&v.name)
        );
        let _ = writeln!(
            vr_mod,
            "    pub const {}: u32 = {};",
            const_name(&v.name),
            v.vr
        );
    }
    vr_mod.push_str("}\n\n");
    out.push_str(&vr_mod);

    // The enumerations as Rust enums, items by name.
    out.push_str(&enums_module(&desc.enumerations));
    // The parameters as one typed struct.
    out.push_str(&parameters_struct(&vars, &slots));

    // Units.
    let _ = writeln!(out, "static UNITS: &[Unit] = &[");
    for u in &desc.units {
        let base: Vec<String> = u
            .base
            .iter()
            .map(|(k, e)| format!("({k:?}, {e})"))
            .collect();
        let display: Vec<String> = u
            .display
            .iter()
            .map(|d| {
                format!(
                    "DisplayUnit {{ name: {}, factor: {}, offset: {} }}",
                    str_lit(&d.name),
                    f64_lit(d.factor),
                    f64_lit(d.offset)
                )
            })
            .collect();
        let _ = writeln!(
            out,
            "    Unit {{ name: {}, base: &[{}], display: &[{}] }},",
            str_lit(&u.name),
            base.join(", "),
            display.join(", ")
        );
    }
    out.push_str("];\n\n");

    // Enumerations.
    let _ = writeln!(out, "static ENUMERATIONS: &[EnumerationType] = &[");
    for e in &desc.enumerations {
        let items: Vec<String> = e
            .items
            .iter()
            .map(|i| {
                format!(
                    "EnumItem {{ name: {}, value: {}, description: {} }}",
                    str_lit(&i.name),
                    i.value,
                    str_lit(&i.description)
                )
            })
            .collect();
        let _ = writeln!(
            out,
            "    EnumerationType {{ name: {}, description: {}, items: &[{}] }},",
            str_lit(&e.name),
            str_lit(&e.description),
            items.join(", ")
        );
    }
    out.push_str("];\n\n");

    // Variables.
    let _ = writeln!(out, "static VARIABLES: &[Variable] = &[");
    for (v, slot) in vars.iter().zip(&slots) {
        let ty = match v.ty.as_str() {
            "Float64" => "VarType::Float64",
            "Int64" => "VarType::Int64",
            "Enumeration" => "VarType::Enumeration",
            _ => "VarType::Boolean",
        };
        let start = match (&v.start, v.ty.as_str()) {
            (None, _) => "None".to_string(),
            (Some(s), "Float64") => {
                let x = s
                    .as_float()
                    .or_else(|| s.as_integer().map(|i| i as f64))
                    .unwrap_or_else(|| panic!("`{}`: Float64 start must be a number", v.name));
                format!("Some(Start::Float64({}))", f64_lit(x))
            }
            (Some(s), "Int64" | "Enumeration") => {
                let x = s
                    .as_integer()
                    .unwrap_or_else(|| panic!("`{}`: integer start expected", v.name));
                if v.ty == "Enumeration" {
                    let t = v.declared_type.as_ref().unwrap();
                    let e = desc.enumerations.iter().find(|e| &e.name == t).unwrap();
                    assert!(
                        e.items.iter().any(|i| i.value == x),
                        "`{}`: start {x} is no item of {t}",
                        v.name
                    );
                }
                format!("Some(Start::Int64({x}))")
            }
            (Some(s), _) => {
                let x = s
                    .as_bool()
                    .unwrap_or_else(|| panic!("`{}`: boolean start expected", v.name));
                format!("Some(Start::Boolean({x}))")
            }
        };
        let initial = match &v.initial {
            Some(i) => format!("Some(Initial::{})", lookup(INITIALS, i, "initial", &v.name)),
            None => "None".into(),
        };
        let deps = |d: &Option<Vec<String>>| match d {
            None => "None".to_string(),
            Some(list) => {
                let vrs: Vec<String> = list.iter().map(|n| vr_of(n).to_string()).collect();
                format!("Some(&[{}])", vrs.join(", "))
            }
        };
        let _ = writeln!(
            out,
            "    Variable {{ name: {}, vr: {}, ty: {ty}, slot: {slot}, causality: Causality::{}, \
             variability: Variability::{}, initial: {initial}, start: {start}, min: {}, max: {}, \
             unit: {}, display_unit: {}, declared_type: {}, description: {}, field: {}, \
             output_dependencies: {}, initial_dependencies: {} }},",
            str_lit(&v.name),
            v.vr,
            lookup(CAUSALITIES, &v.causality, "causality", &v.name),
            lookup(VARIABILITIES, &v.variability, "variability", &v.name),
            opt_f64(v.min),
            opt_f64(v.max),
            opt_str(&v.unit),
            opt_str(&v.display_unit),
            opt_str(&v.declared_type),
            str_lit(&v.description),
            opt_str(&v.field),
            deps(&v.output_dependencies),
            deps(&v.initial_dependencies),
        );
    }
    out.push_str("];\n\n");

    // The direct index vr -> row of VARIABLES that `ModelInfo::variable` reads in O(1): one
    // u16 per value reference up to the largest, NO_VARIABLE in the gaps; left empty (the
    // lookup then searches the sorted table) when the value references are too sparse.
    let max_vr = vars.last().map_or(0, |v| v.vr) as usize;
    let dense = vars.len() < usize::from(u16::MAX) && max_vr < 1024.max(16 * vars.len());
    let _ = writeln!(out, "static VR_INDEX: &[u16] = &[");
    if dense && !vars.is_empty() {
        let mut index = vec![None; max_vr + 1];
        for (row, v) in vars.iter().enumerate() {
            index[v.vr as usize] = Some(row);
        }
        for chunk in index.chunks(16) {
            let cells: Vec<String> = chunk
                .iter()
                .map(|c| c.map_or_else(|| "NO_VARIABLE".to_string(), |r| r.to_string()))
                .collect();
            let _ = writeln!(out, "    {},", cells.join(", "));
        }
    }
    out.push_str("];\n\n");

    let _ = writeln!(
        out,
        "/// The model's interface, generated from its description.\n\
         pub static MODEL_INFO: ModelInfo = ModelInfo {{\n    \
         model_name: {},\n    model_identifier: {},\n    description: {},\n    version: {},\n    \
         author: {},\n    license: {},\n    instantiation_token: {},\n    \
         can_handle_variable_communication_step_size: {},\n    can_get_and_set_fmu_state: {},\n    \
         can_serialize_fmu_state: {},\n    has_event_mode: {},\n    default_start_time: {},\n    \
         default_stop_time: {},\n    default_step_size: {},\n    units: UNITS,\n    \
         enumerations: ENUMERATIONS,\n    variables: VARIABLES,\n    vr_index: VR_INDEX,\n    \
         counts: SlotCounts {{ float64: {nf}, int64: {ni}, boolean: {nb} }},\n}};",
        str_lit(&m.name),
        str_lit(&m.model_identifier),
        str_lit(&m.description),
        str_lit(&m.version),
        str_lit(&m.author),
        str_lit(&m.license),
        str_lit(&token),
        m.can_handle_variable_communication_step_size,
        m.can_get_and_set_fmu_state,
        m.can_serialize_fmu_state,
        m.has_event_mode,
        opt_f64(m.default_start_time),
        opt_f64(m.default_stop_time),
        opt_f64(m.default_step_size),
    );
    (m.name.clone(), out)
}

/// `pub mod enums`: one Rust enum per `[[enumerations]]` entry, its variants the items by
/// name with their values as discriminants, and the conversion from the stored Int64.
fn enums_module(enumerations: &[EnumSpec]) -> String {
    let mut out = String::from(
        "/// The model's enumerations, one Rust enum each, items by name.\n\
         #[allow(dead_code)]\npub mod enums {\n",
    );
    for e in enumerations {
        let variants: Vec<(String, &ItemSpec)> =
            e.items.iter().map(|i| (variant_name(&i.name), i)).collect();
        let mut seen = BTreeSet::new();
        for (v, i) in &variants {
            assert!(
                seen.insert(v.clone()),
                "enumeration `{}`: item `{}` collides with another as `{v}`",
                e.name,
                i.name
            );
        }
        let _ = writeln!(
            out,
            "    /// {}\n    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]\n    pub enum {} {{",
            e.description, e.name
        );
        for (v, i) in &variants {
            let _ = writeln!(
                out,
                "        /// `{}`: {}\n        {v} = {},",
                i.name, i.description, i.value
            );
        }
        let _ = writeln!(out, "    }}\n\n    impl {} {{", e.name);
        let all: Vec<String> = variants.iter().map(|(v, _)| format!("Self::{v}")).collect();
        let _ = writeln!(
            out,
            "        /// Every item, in the order of the description.\n        \
             pub const ITEMS: &'static [Self] = &[{}];",
            all.join(", ")
        );
        out.push_str(
            "        /// The item whose value is `value`, if any.\n        \
             pub const fn from_value(value: i64) -> Option<Self> {\n            match value {\n",
        );
        for (v, i) in &variants {
            let _ = writeln!(out, "                {} => Some(Self::{v}),", i.value);
        }
        out.push_str(
            "                _ => None,\n            }\n        }\n\n        \
             /// The item's value (as stored and as modelDescription.xml declares it).\n        \
             pub const fn value(self) -> i64 {\n            self as i64\n        }\n\n        \
             /// The item's name in the model description.\n        \
             pub const fn name(self) -> &'static str {\n            match self {\n",
        );
        for (v, i) in &variants {
            let _ = writeln!(out, "                Self::{v} => {},", str_lit(&i.name));
        }
        out.push_str("            }\n        }\n    }\n\n");
    }
    out.push_str("}\n\n");
    out
}

/// `pub struct Parameters`: every variable of causality parameter as a typed field
/// (enumerations as their `enums` type), read from the value store at once.
fn parameters_struct(vars: &[&VarSpec], slots: &[usize]) -> String {
    let mut fields = String::new();
    let mut reads = String::new();
    for (v, slot) in vars.iter().zip(slots) {
        if v.causality != "parameter" {
            continue;
        }
        let f = field_name(&v.name);
        let (ty, read) = match v.ty.as_str() {
            "Float64" => ("f64".to_string(), format!("values[F64Var({slot})]")),
            "Int64" => ("i64".to_string(), format!("values[I64Var({slot})]")),
            "Boolean" => ("bool".to_string(), format!("values[BoolVar({slot})]")),
            _ => {
                let t = v.declared_type.as_ref().unwrap();
                (
                    format!("enums::{t}"),
                    format!(
                        "{{\n                let x = values[I64Var({slot})];\n                \
                         enums::{t}::from_value(x).ok_or_else(|| \
                         ::fmi_export::status::Failure::error(format!(\n                    \
                         \"`{}` = {{x}} is not a known item\"\n                )))?\n            }}",
                        v.name
                    ),
                )
            }
        };
        let _ = writeln!(
            fields,
            "    /// `{}`: {}\n    pub {f}: {ty},",
            v.name, v.description
        );
        let _ = writeln!(reads, "            {f}: {read},");
    }
    format!(
        "/// The model's parameters, typed: one field per variable of causality parameter.\n\
         #[allow(dead_code)]\n#[derive(Debug, Clone, PartialEq)]\npub struct Parameters {{\n{fields}}}\n\n\
         #[allow(dead_code)]\nimpl Parameters {{\n    \
         /// The parameters as `values` holds them; an enumeration value that is no item of \
         its type is refused, naming the variable.\n    \
         pub fn from_values(values: &Values) -> Result<Self, ::fmi_export::status::Failure> {{\n        \
         Ok(Self {{\n{reads}        }})\n    }}\n}}\n\n"
    )
}

/// The whole build script of an FMU crate: generates `$OUT_DIR/<Name>.rs` from the model
/// description at `path` (relative to the crate's manifest directory), `<Name>` being the
/// TOML's `model.name`. Panics (failing the build) with a message naming the variable on any
/// inconsistency in the description.
pub fn build_script(path: &str) {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("run from a build script"));
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("run from a build script"));
    let file = root.join(path);
    println!("cargo:rerun-if-changed={}", file.display());
    let (name, code) = generate(&file);
    std::fs::write(out_dir.join(format!("{name}.rs")), code).expect("write the generated table");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_names_are_upper_snake_case_with_a_word_per_camel_case_hump() {
        for (name, constant) in [
            ("observerKind", "OBSERVER_KIND"),
            ("advisorObserverError", "ADVISOR_OBSERVER_ERROR"),
            ("literalEq19", "LITERAL_EQ19"),
            ("noiseAmplitude1", "NOISE_AMPLITUDE1"),
            ("x_ref", "X_REF"),
            ("A_p", "A_P"),
            ("Ts", "TS"),
            ("k_s0", "K_S0"),
        ] {
            assert_eq!(const_name(name), constant, "{name}");
        }
        assert_eq!(field_name("observerKind"), "observer_kind");
        assert_eq!(field_name("A_p"), "a_p");
    }

    #[test]
    fn enumeration_items_become_upper_camel_case_variants() {
        for (item, variant) in [
            ("KESO", "Keso"),
            ("KESO_discrete", "KesoDiscrete"),
            ("LESO_chain", "LesoChain"),
            ("RK4", "Rk4"),
            ("DormandPrince45", "DormandPrince45"),
            ("TrackingDifferentiator", "TrackingDifferentiator"),
        ] {
            assert_eq!(variant_name(item), variant, "{item}");
        }
    }
}

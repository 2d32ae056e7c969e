//! modelDescription.xml for FMI 2.0 co-simulation, from the same generated [`ModelInfo`] as
//! the FMI 3.0 one ([`super::xml`]): the same variables, value references, names, units,
//! descriptions, start values, ranges and dependencies.
//!
//! How the table's (FMI 3.0) types map onto FMI 2.0:
//!
//! | FMI 3.0 | FMI 2.0 | accessed with |
//! |---|---|---|
//! | `Float64` | `Real` | fmi2GetReal / fmi2SetReal |
//! | `Int64` | `Integer` of the low 32 bits ([`int64_as_fmi2`]: fmi2Integer has 32 bits and e.g. EhaPlant's default `noiseSeed` needs 64; the high 32 bits are the start's; no min and max in the XML, they are still enforced on the 64-bit value when set) | fmi2GetInteger / fmi2SetInteger |
//! | `Enumeration` (Int64-valued) | `Enumeration` with a `SimpleType`, plus an `Integer` override parameter ([`integer_overrides`]) | fmi2GetInteger / fmi2SetInteger |
//! | `Boolean` | `Boolean` (`fmi2Boolean`, an int: 0 false, any other value true) | fmi2GetBoolean / fmi2SetBoolean |
//! | `instantiationToken` | `guid` (see [`guid`]) | fmi2Instantiate |
//!
//! ModelStructure lists outputs and initial unknowns by their 1-based index in
//! `ModelVariables` (FMI 2.0) where FMI 3.0 uses value references.
//!
//! Each Enumeration parameter also gets an `Integer` override parameter: a second
//! `ScalarVariable` `<name>Integer` with its own value reference (the Enumeration's plus
//! [`OVERRIDE_VR_OFFSET`]), the same causality and variability, `start="0"` and the range
//! `0 ..` the largest item value, listed after all the table's variables. 0 means "follow the
//! Enumeration"; an item value means "use this item instead". The value in effect is the
//! override where it is not 0, else the Enumeration (the FMI 2.0 front end keeps both in an
//! [`Override`], each getter returns its own). Importers that skip FMI 2.0 Enumerations (libcosim and ecos drop them
//! from the model, and with them every SSP parameter value naming them) set the override.
//! It is not an alias: FMI 2.0 §2.2.7 forbids two settable variables (and two start values)
//! in one alias set, so an importer that writes every start value in document order writes
//! 0 to the override and leaves the Enumeration the user set in effect.
//!
//! The independent variable (`time`) is left out: FMI 2.0 makes it optional, it has no
//! getter or setter in co-simulation anyway, and importers such as libcosim refuse a Real
//! without a `start` (which the independent variable may not have).
#![forbid(unsafe_code)]

use std::fmt::Write as _;

use super::log::CATEGORIES;
use super::model::{Causality, EnumItem, ModelInfo, Start, VarType, Variable};
use super::status::Failure;
use super::xml::{double, escape};

fn fnv1a(bytes: &[u8], basis: u64) -> u64 {
    let mut h = basis;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The FMI 2.0 `guid` of a model: a GUID-shaped hash of its instantiation token, so it
/// changes whenever the interface does, and differs from the FMI 3.0 FMU's token (tools that
/// cache unpacked FMUs by GUID never mix the two up). Serialized FMU states carry the model's
/// instantiation token, not this GUID: a state serialized by one FMI version's FMU can be
/// deserialized by the other's.
pub fn guid(info: &ModelInfo) -> String {
    let text = format!("fmi2:{}", info.instantiation_token);
    let h1 = fnv1a(text.as_bytes(), 0xcbf2_9ce4_8422_2325);
    let h2 = fnv1a(text.as_bytes(), 0x6c62_272e_07bb_0142);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        h1 >> 32,
        (h1 >> 16) & 0xffff,
        h1 & 0xffff,
        h2 >> 48,
        h2 & 0xffff_ffff_ffff
    )
}

/// How an Int64 variable is an FMI 2.0 Integer (i32 has 32 bits): fmi2GetInteger
/// gives its low 32 bits reinterpreted as a signed i32; fmi2SetInteger replaces the
/// low 32 bits of the variable's declared start value with the i32's bits and keeps
/// the start's high 32 bits (0 without a start). So the FMI 2.0 start (the low 32 bits of the
/// FMI 3.0 one) gives exactly the FMI 3.0 default, every i32 gives a different 64-bit
/// value, and a value got is set back unchanged. E.g. EhaPlant's `noiseSeed`: FMI 3.0 start
/// 5423832925544382465 = 0x4b45_534f_2024_0001, FMI 2.0 start 0x2024_0001 = 539230209.
pub fn int64_as_fmi2(x: i64) -> i32 {
    x as u32 as i32
}

/// The Int64 value an i32 `n` sets for a variable with the declared `start` (see
/// [`int64_as_fmi2`]).
pub fn int64_from_fmi2(start: Option<Start>, n: i32) -> i64 {
    let high = match start {
        Some(Start::Int64(s)) => s & !0xffff_ffff_i64,
        _ => 0,
    };
    high | i64::from(n as u32)
}

/// The FMI 2.0 element name of a variable type.
pub fn type_name(ty: VarType) -> &'static str {
    match ty {
        VarType::Float64 => "Real",
        VarType::Int64 => "Integer",
        VarType::Enumeration => "Enumeration",
        VarType::Boolean => "Boolean",
    }
}

fn int32(v: &Variable, what: &str, x: f64) -> Result<String, String> {
    if x.fract() != 0.0 || x < f64::from(i32::MIN) || x > f64::from(i32::MAX) {
        return Err(format!("`{}`: {what} {x} is no 32-bit fmi2Integer", v.name));
    }
    Ok(format!("{}", x as i64))
}

fn type_element(out: &mut String, v: &Variable) -> Result<(), String> {
    let _ = write!(out, "      <{}", type_name(v.ty));
    if let Some(t) = v.declared_type {
        let _ = write!(out, " declaredType=\"{}\"", escape(t));
    }
    if let (Some(u), VarType::Float64) = (v.unit, v.ty) {
        let _ = write!(out, " unit=\"{}\"", escape(u));
        if let Some(d) = v.display_unit {
            let _ = write!(out, " displayUnit=\"{}\"", escape(d));
        }
    }
    for (attr, value) in [("min", v.min), ("max", v.max)] {
        // FMI 2.0 Boolean has no range, and an Int64's is not one of its low 32 bits (the
        // instance logic still checks it).
        if let (Some(x), true) = (
            value,
            matches!(v.ty, VarType::Float64 | VarType::Enumeration),
        ) {
            let text = match v.ty {
                VarType::Float64 => double(x),
                _ => int32(v, attr, x)?,
            };
            let _ = write!(out, " {attr}=\"{text}\"");
        }
    }
    if let Some(s) = v.start {
        let text = match s {
            Start::Float64(x) => double(x),
            Start::Int64(x) if v.ty == VarType::Int64 => int64_as_fmi2(x).to_string(),
            Start::Int64(x) => int32(v, "start", x as f64)?,
            Start::Boolean(b) => b.to_string(),
        };
        let _ = write!(out, " start=\"{text}\"");
    }
    out.push_str("/>\n");
    Ok(())
}

/// The variables of the FMI 2.0 `ModelVariables`, in table order: all but the independent one.
pub fn listed(info: &ModelInfo) -> Vec<&Variable> {
    info.variables
        .iter()
        .filter(|v| v.causality != Causality::Independent)
        .collect()
}

/// What the value reference of an Enumeration's FMI 2.0 Integer override is offset by from
/// the Enumeration's own: `<name>Integer` of the Enumeration at value reference `vr` is at
/// `vr + 1000`. A fixed rule, so a new Enumeration in the TOML gets its override without a
/// field; [`integer_overrides`] refuses an override value reference another variable has.
pub const OVERRIDE_VR_OFFSET: u32 = 1000;

/// The FMI 2.0 Integer override parameter of an Enumeration parameter (see the module docs):
/// its own value reference, the Enumeration's causality and variability, start 0 (follow the
/// Enumeration), the range `0 ..= max` of the item values, and a description saying what 0
/// and each value mean.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegerOverride {
    pub name: String,
    pub description: String,
    /// Its value reference: the Enumeration's plus [`OVERRIDE_VR_OFFSET`].
    pub vr: u32,
    /// The Enumeration variable it overrides.
    pub of: &'static Variable,
    /// The largest item value (the minimum is 0: follow the Enumeration).
    pub max: i64,
}

/// The name of an Enumeration variable's Integer override: `<name>Integer`.
pub fn integer_override_name(v: &Variable) -> String {
    format!("{}Integer", v.name)
}

/// The Enumeration parameter that value reference `vr` is the FMI 2.0 Integer override of,
/// if any (the rule of [`OVERRIDE_VR_OFFSET`]; [`integer_overrides`] has checked at
/// generation time that no variable has that value reference).
#[inline]
pub fn overridden(info: &ModelInfo, vr: u32) -> Option<&'static Variable> {
    let of = info.variable(vr.checked_sub(OVERRIDE_VR_OFFSET)?)?;
    has_override(of).then_some(of)
}

/// Does the variable get an FMI 2.0 Integer override (an Enumeration parameter)?
#[inline]
pub fn has_override(v: &Variable) -> bool {
    v.ty == VarType::Enumeration && v.causality == Causality::Parameter
}

/// The Integer overrides of the model's Enumeration parameters, in table order; an error if
/// an override's name or value reference is taken or a variable's enumeration is not
/// declared.
pub fn integer_overrides(info: &ModelInfo) -> Result<Vec<IntegerOverride>, String> {
    let mut out = Vec::new();
    for v in info.variables.iter().filter(|v| has_override(v)) {
        let name = integer_override_name(v);
        if info.variable_by_name(&name).is_some() {
            return Err(format!(
                "`{name}` is taken: it would be the FMI 2.0 Integer override of `{}`",
                v.name
            ));
        }
        let vr = v.vr.checked_add(OVERRIDE_VR_OFFSET).ok_or_else(|| {
            format!(
                "`{}`: value reference {} + {OVERRIDE_VR_OFFSET} for its FMI 2.0 Integer \
                 override overflows",
                v.name, v.vr
            )
        })?;
        if let Some(w) = info.variable(vr) {
            return Err(format!(
                "value reference {vr} of `{}` is taken: it is the FMI 2.0 Integer override \
                 `{name}` of `{}` (value reference {} + {OVERRIDE_VR_OFFSET}); give `{}` \
                 another value reference",
                w.name, v.name, v.vr, w.name
            ));
        }
        let e = v
            .declared_type
            .and_then(|t| info.enumeration(t))
            .ok_or_else(|| format!("`{}`: no declared enumeration", v.name))?;
        let Some(max) = e.items.iter().map(|i| i.value).max() else {
            return Err(format!("enumeration {} has no items", e.name));
        };
        if e.items.iter().any(|i| i.value <= 0) {
            return Err(format!(
                "enumeration {} has an item value below 1: 0 is the FMI 2.0 Integer \
                 override's `follow {}`",
                e.name, v.name
            ));
        }
        let items = e
            .items
            .iter()
            .map(|i| format!("{} = {}", i.value, i.name))
            .collect::<Vec<_>>()
            .join(", ");
        out.push(IntegerOverride {
            description: format!(
                "Overrides {} for importers that skip FMI 2.0 Enumerations: 0 = use the \
                 Enumeration `{}` (default), {items}",
                v.name, v.name
            ),
            name,
            vr,
            of: v,
            max,
        });
    }
    Ok(out)
}

/// An Enumeration parameter with an FMI 2.0 Integer override `<name>Integer` (see
/// [`integer_overrides`]), as the FMI 2.0 front end holds it per instance: the two parameters' own values, each returned by its own
/// getter and changed only by its own setter. The model holds [`Self::effective`] at the
/// Enumeration's value reference, so its checks and logging stay the Enumeration's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Override {
    pub of: &'static Variable,
    items: &'static [EnumItem],
    /// The override's value reference (the Enumeration's plus [`OVERRIDE_VR_OFFSET`]).
    pub vr: u32,
    /// The value last set to the Enumeration (its start value at first).
    pub enumeration: i64,
    /// The value last set to the override: 0 = follow the Enumeration, else an item value.
    pub value: i64,
}

impl Override {
    /// Every Enumeration parameter's override of `info` at the start values (override 0).
    pub fn start_all(info: &'static ModelInfo) -> Vec<Self> {
        info.variables
            .iter()
            .filter(|v| has_override(v))
            .filter_map(|of| {
                Some(Self {
                    of,
                    items: info.enumeration(of.declared_type?)?.items,
                    vr: of.vr.checked_add(OVERRIDE_VR_OFFSET)?,
                    enumeration: match of.start {
                        Some(Start::Int64(x)) => x,
                        _ => 0,
                    },
                    value: 0,
                })
            })
            .collect()
    }

    /// The value in effect, the model's: the override where it is not 0, else the
    /// Enumeration.
    pub fn effective(&self) -> i64 {
        if self.value != 0 {
            self.value
        } else {
            self.enumeration
        }
    }

    pub fn is_item(&self, x: i64) -> bool {
        self.items.iter().any(|i| i.value == x)
    }

    /// Why the override refuses `x`: what 0 and each item value mean.
    #[cold]
    #[inline(never)]
    pub fn refusal(&self, x: i64) -> Failure {
        let items: Vec<String> = self
            .items
            .iter()
            .map(|i| format!("{} = {}", i.value, i.name))
            .collect();
        Failure::error(format!(
            "fmi2SetInteger: `{}Integer` = {x} is refused: it takes 0 = use the Enumeration \
             `{}`, or {}",
            self.of.name,
            self.of.name,
            items.join(", ")
        ))
    }
}

/// `dependencies` without the independent variable, which FMI 2.0 does not list (see
/// above): a dependency on time is left out. At initialization fmi2SetupExperiment sets the
/// start time before any value is exchanged; in a step the time is the master's
/// communication point: neither closes a loop between FMUs.
fn listed_only(info: &ModelInfo, dependencies: &[u32]) -> Vec<u32> {
    dependencies
        .iter()
        .copied()
        .filter(|&vr| {
            info.variable(vr)
                .is_some_and(|k| k.causality != Causality::Independent)
        })
        .collect()
}

/// The complete FMI 2.0 modelDescription.xml of a model, or why the table cannot be one.
pub fn model_description(
    info: &ModelInfo,
    generation_date_and_time: &str,
) -> Result<String, String> {
    let variables = listed(info);
    let index_of = |vr: u32| -> Result<usize, String> {
        variables
            .iter()
            .position(|v| v.vr == vr)
            .map(|i| i + 1)
            .ok_or_else(|| format!("dependency on unlisted value reference {vr}"))
    };
    let index_list = |vrs: &[u32]| -> Result<String, String> {
        let mut idx = vrs
            .iter()
            .map(|&vr| index_of(vr))
            .collect::<Result<Vec<_>, _>>()?;
        idx.sort_unstable();
        Ok(idx
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(" "))
    };

    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<fmiModelDescription\n  fmiVersion=\"2.0\"\n  modelName=\"{}\"\n  guid=\"{}\"\n  \
         description=\"{}\"\n  author=\"{}\"\n  version=\"{}\"\n  license=\"{}\"\n  \
         generationTool=\"keso_asmc {}\"\n  generationDateAndTime=\"{}\"\n  \
         variableNamingConvention=\"flat\"\n  numberOfEventIndicators=\"0\">",
        escape(info.model_name),
        escape(&guid(info)),
        escape(info.description),
        escape(info.author),
        escape(info.version),
        escape(info.license),
        env!("CARGO_PKG_VERSION"),
        escape(generation_date_and_time),
    );
    let _ = writeln!(
        out,
        "  <CoSimulation\n    modelIdentifier=\"{}\"\n    needsExecutionTool=\"false\"\n    \
         canHandleVariableCommunicationStepSize=\"{}\"\n    canInterpolateInputs=\"false\"\n    \
         maxOutputDerivativeOrder=\"0\"\n    canRunAsynchronuously=\"false\"\n    \
         canBeInstantiatedOnlyOncePerProcess=\"false\"\n    \
         canNotUseMemoryManagementFunctions=\"true\"\n    canGetAndSetFMUstate=\"{}\"\n    \
         canSerializeFMUstate=\"{}\"\n    providesDirectionalDerivative=\"false\"/>",
        escape(info.model_identifier),
        info.can_handle_variable_communication_step_size,
        info.can_get_and_set_fmu_state,
        info.can_serialize_fmu_state,
    );
    super::xml::write_unit_definitions(&mut out, info, true);
    if !info.enumerations.is_empty() {
        out.push_str("  <TypeDefinitions>\n");
        for e in info.enumerations {
            let _ = writeln!(
                out,
                "    <SimpleType name=\"{}\" description=\"{}\">\n      <Enumeration>",
                escape(e.name),
                escape(e.description)
            );
            for i in e.items {
                if i32::try_from(i.value).is_err() {
                    return Err(format!(
                        "enumeration {}: item {} = {} is no 32-bit fmi2Integer",
                        e.name, i.name, i.value
                    ));
                }
                let _ = writeln!(
                    out,
                    "        <Item name=\"{}\" value=\"{}\" description=\"{}\"/>",
                    escape(i.name),
                    i.value,
                    escape(i.description)
                );
            }
            out.push_str("      </Enumeration>\n    </SimpleType>\n");
        }
        out.push_str("  </TypeDefinitions>\n");
    }
    out.push_str("  <LogCategories>\n");
    for c in &CATEGORIES {
        let _ = writeln!(
            out,
            "    <Category name=\"{}\" description=\"{}\"/>",
            c.name,
            escape(&c.description.replace("fmi3", "fmi2"))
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
    for (i, v) in variables.iter().enumerate() {
        let _ = write!(
            out,
            "    <!-- index {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" \
             description=\"{}\" causality=\"{}\" variability=\"{}\"",
            i + 1,
            escape(v.name),
            v.vr,
            escape(v.description),
            v.causality.as_str(),
            v.variability.as_str()
        );
        // FMI 2.0 allows no `initial` on inputs.
        if v.causality != Causality::Input {
            if let Some(ini) = v.initial {
                let _ = write!(out, " initial=\"{}\"", ini.as_str());
            }
        }
        out.push_str(">\n");
        type_element(&mut out, v)?;
        out.push_str("    </ScalarVariable>\n");
    }
    // After the table's variables, so their indices (ModelStructure's) are unchanged.
    for (i, o) in integer_overrides(info)?.iter().enumerate() {
        let v = o.of;
        let _ = write!(
            out,
            "    <!-- index {}: the Integer override of {} -->\n    <ScalarVariable name=\"{}\" \
             valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
            variables.len() + i + 1,
            escape(v.name),
            escape(&o.name),
            o.vr,
            escape(&o.description),
            v.causality.as_str(),
            v.variability.as_str()
        );
        if let Some(ini) = v.initial {
            let _ = write!(out, " initial=\"{}\"", ini.as_str());
        }
        let _ = write!(
            out,
            ">\n      <Integer min=\"0\" max=\"{}\" start=\"0\"/>\n    </ScalarVariable>\n",
            int32(v, "max", o.max as f64)?
        );
    }
    out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let outputs: Vec<&Variable> = variables
        .iter()
        .copied()
        .filter(|v| v.causality == Causality::Output)
        .collect();
    if !outputs.is_empty() {
        out.push_str("    <Outputs>\n");
        for v in outputs {
            let deps = index_list(&listed_only(info, v.output_dependencies.unwrap_or(&[])))?;
            let _ = writeln!(
                out,
                "      <Unknown index=\"{}\" dependencies=\"{deps}\"/>",
                index_of(v.vr)?
            );
        }
        out.push_str("    </Outputs>\n");
    }
    let initial: Vec<&Variable> = variables
        .iter()
        .copied()
        .filter(|v| v.is_initial_unknown())
        .collect();
    if !initial.is_empty() {
        out.push_str("    <InitialUnknowns>\n");
        for v in initial {
            match v.initial_dependencies {
                Some(d) => {
                    let d = listed_only(info, d);
                    let _ = writeln!(
                        out,
                        "      <Unknown index=\"{}\" dependencies=\"{}\"/>",
                        index_of(v.vr)?,
                        index_list(&d)?
                    );
                }
                None => {
                    let _ = writeln!(out, "      <Unknown index=\"{}\"/>", index_of(v.vr)?);
                }
            }
        }
        out.push_str("    </InitialUnknowns>\n");
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::MODEL_INFO;

    #[test]
    fn an_enumeration_parameter_gets_one_integer_override_with_its_own_value_reference_start_0_and_items(
    ) {
        let overrides = integer_overrides(&MODEL_INFO).unwrap();
        let sign = MODEL_INFO.variable_by_name("sign").unwrap();
        assert_eq!(overrides.len(), 1);
        let o = &overrides[0];
        assert_eq!(
            (o.name.as_str(), o.of.vr, o.vr, o.max),
            ("signInteger", sign.vr, sign.vr + OVERRIDE_VR_OFFSET, 2)
        );
        assert!(MODEL_INFO.variable(o.vr).is_none());
        assert_eq!(overridden(&MODEL_INFO, o.vr).map(|v| v.vr), Some(sign.vr));
        assert!(overridden(&MODEL_INFO, sign.vr).is_none());
        assert!(
            o.description
                .contains("0 = use the Enumeration `sign` (default), 1 = positive, 2 = negative"),
            "{}",
            o.description
        );
        let xml = model_description(&MODEL_INFO, "2024-01-01T00:00:00Z").unwrap();
        let at = xml.find("name=\"signInteger\"").unwrap();
        // the last ScalarVariable, the ModelStructure's indices of the table's variables kept
        assert!(xml[at..].find("<ScalarVariable").is_none());
        assert!(xml[..at].ends_with(&format!(
            "<!-- index {}: the Integer override of sign -->\n    <ScalarVariable ",
            listed(&MODEL_INFO).len() + 1
        )));
        let body = &xml[at..at + xml[at..].find("</ScalarVariable>").unwrap()];
        assert!(
            body.contains(&format!(
                "valueReference=\"{}\"",
                sign.vr + OVERRIDE_VR_OFFSET
            )),
            "{body}"
        );
        assert!(
            body.contains("<Integer min=\"0\" max=\"2\" start=\"0\"/>"),
            "{body}"
        );
        // no other variable has the Enumeration's value reference (no alias set)
        assert_eq!(
            xml.matches(&format!("valueReference=\"{}\"", sign.vr))
                .count(),
            1
        );
    }

    #[test]
    fn an_override_name_taken_by_a_variable_is_refused() {
        let mut variables = MODEL_INFO.variables.to_vec();
        let u = variables.iter_mut().find(|v| v.name == "u").unwrap();
        u.name = "signInteger";
        let info = ModelInfo {
            variables: Box::leak(variables.into_boxed_slice()),
            ..MODEL_INFO
        };
        let err = integer_overrides(&info).unwrap_err();
        assert!(err.contains("`signInteger` is taken"), "{err}");
        assert!(model_description(&info, "").is_err());
    }

    #[test]
    fn an_override_value_reference_taken_by_a_variable_is_refused() {
        let sign = MODEL_INFO.variable_by_name("sign").unwrap().vr;
        let mut variables = MODEL_INFO.variables.to_vec();
        let u = variables.iter_mut().find(|v| v.name == "u").unwrap();
        u.vr = sign + OVERRIDE_VR_OFFSET;
        variables.sort_by_key(|v| v.vr);
        let info = ModelInfo {
            variables: Box::leak(variables.into_boxed_slice()),
            vr_index: &[],
            ..MODEL_INFO
        };
        let err = integer_overrides(&info).unwrap_err();
        assert!(
            err.contains(&format!(
                "value reference {} of `u` is taken: it is the FMI 2.0 Integer override `signInteger`",
                sign + OVERRIDE_VR_OFFSET
            )),
            "{err}"
        );
        assert!(model_description(&info, "").is_err());
    }
}

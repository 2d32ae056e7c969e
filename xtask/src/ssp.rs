//! `dist/KesoAsmcLoop.ssp`: the closed loop of the three FMI 2.0 FMUs as an SSP 1.0 archive
//! (System Structure and Parameterization), for tools that open a whole setup at once
//! (libcosim, ecos, ...).
//!
//! `SystemStructure.ssd` is generated from the same variable tables as the model
//! descriptions: one component per FMU (`resources/<Name>-fmi2.fmu`, carried in the archive),
//! a connector per input and output, the coupling of the docs' "Coupling the three FMUs" as connections, and a parameter
//! set per component with every parameter's default value, so a user edits values in one
//! place (all three sets share one name, [`PARAMETER_SET`]; an Enumeration is set by its FMI
//! 2.0 Integer override `<name>Integer`, written as 0 = use the Enumeration; an item's value there is used in place of the Enumeration). The default experiment is 0 .. one reference period with the controller's sample
//! time as the fixed communication step (libcosim reads it from its `osp:FixedStepAlgorithm`
//! annotation).

use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use fmi_export::model::{Causality, ModelInfo, Start, VarType, Variable};
use fmi_export::xml::{double, escape};
use fmi_export::xml2;

/// Component names in the SSD and the model of each.
pub const COMPONENTS: [(&str, &str); 3] = [
    ("reference", "TrapezoidReference"),
    ("controller", "KesoAsmc"),
    ("plant", "EhaPlant"),
];

/// (start component, start connector, end component, end connector): the docs' coupling,
/// with the reference derivatives (used when `referenceSource` = Supplied) and the plant
/// states for the known-state inputs (used when `useKnownState`).
pub const CONNECTIONS: [(&str, &str, &str, &str); 9] = [
    ("reference", "x_ref", "controller", "x_ref"),
    ("reference", "dx_ref", "controller", "dx_ref"),
    ("reference", "ddx_ref", "controller", "ddx_ref"),
    ("reference", "dddx_ref", "controller", "dddx_ref"),
    ("plant", "y", "controller", "y"),
    ("plant", "x", "controller", "x1_true"),
    ("plant", "v", "controller", "x2_true"),
    ("plant", "a", "controller", "x3_true"),
    ("controller", "u", "plant", "u"),
];

/// The FMI 2.0 type of a variable as an SSP connector or parameter type element name.
fn ssp_type(v: &Variable) -> &'static str {
    match v.ty {
        VarType::Float64 => "Real",
        VarType::Boolean => "Boolean",
        // FMI 2.0 side: the 64-bit integers are Integers of their low 32 bits (see xml2).
        VarType::Int64 => "Integer",
        // SSP 1.0 Enumeration connectors and values are by item name; importers such as
        // libcosim handle neither, and libcosim and ecos skip FMI 2.0 Enumeration variables:
        // an Enumeration parameter is set through its FMI 2.0 Integer override (`parameter_name`).
        VarType::Enumeration => "Integer",
    }
}

/// The name a parameter has in the parameter set: its own, or for an Enumeration its FMI 2.0
/// Integer override (`xml2::integer_overrides`: 1..N use that item, 0 follows the Enumeration), the name every importer here sees as a variable.
fn parameter_name(v: &Variable) -> String {
    match v.ty {
        VarType::Enumeration => xml2::integer_override_name(v),
        _ => v.name.to_string(),
    }
}

/// The one name of every component's parameter set: ecos applies the sets of one name,
/// across components, when its init is given that name (ecospy's
/// `init(parameter_set=...)`), and none without; libcosim applies each component's set.
pub const PARAMETER_SET: &str = "Defaults";

fn value(v: &Variable) -> Option<String> {
    Some(match v.start? {
        Start::Float64(x) => double(x),
        Start::Int64(x) if v.ty == VarType::Int64 => fmi_export::xml2::int64_as_fmi2(x).to_string(),
        Start::Int64(x) => x.to_string(),
        Start::Boolean(b) => b.to_string(),
    })
}

/// `SystemStructure.ssd` for the components `(name, table)`.
pub fn system_structure(
    components: &[(&str, &ModelInfo)],
    step_size: f64,
    stop_time: f64,
    generation_date_and_time: &str,
) -> Result<String, String> {
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<ssd:SystemStructureDescription version=\"1.0\" name=\"KesoAsmcLoop\"\n  \
         generationTool=\"keso_asmc xtask\" generationDateAndTime=\"{}\"\n  \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\"\n  \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\"\n  \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\"\n  \
         xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\"\n  \
         xmlns:oms=\"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd\">",
        escape(generation_date_and_time)
    );
    out.push_str(
        "  <ssd:System name=\"KesoAsmcLoop\" description=\"KESO-ASMC controller, EHA plant and \
         trapezoidal reference in closed loop (FMI 2.0 co-simulation FMUs)\">\n    <ssd:Elements>\n",
    );
    for (name, info) in components {
        let _ = writeln!(
            out,
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" \
             source=\"resources/{}-fmi2.fmu\">\n        <ssd:Connectors>",
            escape(name),
            escape(info.model_identifier)
        );
        for v in xml2::listed(info)
            .into_iter()
            .filter(|v| matches!(v.causality, Causality::Input | Causality::Output))
        {
            let kind = if v.causality == Causality::Input {
                "input"
            } else {
                "output"
            };
            let _ = writeln!(
                out,
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:{}/></ssd:Connector>",
                escape(v.name),
                ssp_type(v)
            );
        }
        out.push_str("        </ssd:Connectors>\n");
        let params: Vec<&Variable> = xml2::listed(info)
            .into_iter()
            .filter(|v| v.causality == Causality::Parameter)
            .collect();
        if !params.is_empty() {
            let _ = writeln!(
                out,
                "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            \
                 <ssd:ParameterValues>\n              \
                 <ssv:ParameterSet version=\"1.0\" name=\"{PARAMETER_SET}\">\n                \
                 <ssv:Parameters>"
            );
            for v in params {
                // An override holds 0 ("use the Enumeration"), so a tool that loads the SSP
                // and sets the Enumeration itself is not overruled by the parameter set.
                let text = if v.ty == VarType::Enumeration {
                    "0".to_string()
                } else {
                    value(v).ok_or_else(|| format!("parameter `{}` has no start", v.name))?
                };
                let _ = writeln!(
                    out,
                    "                  <ssv:Parameter name=\"{}\"><ssv:{} value=\"{}\"/></ssv:Parameter>",
                    escape(&parameter_name(v)),
                    ssp_type(v),
                    escape(&text)
                );
            }
            out.push_str(
                "                </ssv:Parameters>\n              </ssv:ParameterSet>\n            \
                 </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        \
                 </ssd:ParameterBindings>\n",
            );
        }
        out.push_str("      </ssd:Component>\n");
    }
    out.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (a, ac, b, bc) in CONNECTIONS {
        for (c, n) in [(a, ac), (b, bc)] {
            let info = components
                .iter()
                .find(|(name, _)| *name == c)
                .ok_or_else(|| format!("connection to unknown component {c}"))?
                .1;
            info.variable_by_name(n)
                .filter(|v| matches!(v.causality, Causality::Input | Causality::Output))
                .ok_or_else(|| format!("{c} ({}) has no input or output `{n}`", info.model_name))?;
        }
        let _ = writeln!(
            out,
            "      <ssd:Connection startElement=\"{a}\" startConnector=\"{ac}\" \
             endElement=\"{b}\" endConnector=\"{bc}\"/>"
        );
    }
    // OMSimulator needs its annotation naming the system type (a fixed-step co-simulation
    // master, stepSize = Ts) and refuses the system without it ("[NewSystem] internal
    // error"); the OSP annotation of the experiment is libcosim's.
    let _ = write!(
        out,
        "    </ssd:Connections>\n    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"org.openmodelica\">\n        <oms:Annotations>\n          \
         <oms:SimulationInformation>\n            \
         <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{}\"/>\n          \
         </oms:SimulationInformation>\n        </oms:Annotations>\n      </ssc:Annotation>\n    \
         </ssd:Annotations>\n  </ssd:System>\n  \
         <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{}\">\n    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm>\n          \
         <osp:FixedStepAlgorithm baseStepSize=\"{}\"/>\n        </osp:Algorithm>\n      \
         </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n\
         </ssd:SystemStructureDescription>\n",
        double(step_size),
        double(stop_time),
        double(step_size)
    );
    Ok(out)
}

fn start_of(info: &ModelInfo, name: &str) -> Result<f64, String> {
    match info.variable_by_name(name).and_then(|v| v.start) {
        Some(Start::Float64(x)) => Ok(x),
        _ => Err(format!(
            "{} has no Float64 `{name}` with a start",
            info.model_name
        )),
    }
}

/// Writes `<dist>/KesoAsmcLoop.ssp`: SystemStructure.ssd and the three
/// `resources/<Name>-fmi2.fmu`, taken from `dist` (package them first); `tables` are every
/// FMU's (xtask's FMUS), the loop's three looked up by name.
pub fn write(
    dist: &Path,
    tables: &[&ModelInfo],
    generation_date_and_time: &str,
) -> Result<PathBuf, String> {
    let components: Vec<(&str, &ModelInfo)> = COMPONENTS
        .iter()
        .map(|&(name, model)| {
            tables
                .iter()
                .find(|t| t.model_name == model)
                .map(|t| (name, *t))
                .ok_or_else(|| format!("no table for {model}"))
        })
        .collect::<Result<_, _>>()?;
    let by_model = |m: &str| {
        components
            .iter()
            .find(|(_, t)| t.model_name == m)
            .unwrap()
            .1
    };
    let ssd = system_structure(
        &components,
        start_of(by_model("KesoAsmc"), "Ts")?,
        start_of(by_model("TrapezoidReference"), "period")?,
        generation_date_and_time,
    )?;
    let path = dist.join("KesoAsmcLoop.ssp");
    let file = fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut z = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    z.start_file("SystemStructure.ssd", opts)
        .map_err(|e| e.to_string())?;
    z.write_all(ssd.as_bytes()).map_err(|e| e.to_string())?;
    for (_, info) in &components {
        let name = format!("{}-fmi2.fmu", info.model_identifier);
        let fmu = fs::read(dist.join(&name)).map_err(|e| format!("{name}: {e}"))?;
        // Stored, not deflated again: an FMU is a zip already.
        z.start_file(
            format!("resources/{name}"),
            opts.compression_method(zip::CompressionMethod::Stored),
        )
        .map_err(|e| e.to_string())?;
        z.write_all(&fmu).map_err(|e| e.to_string())?;
    }
    z.finish().map_err(|e| e.to_string())?;
    Ok(path)
}

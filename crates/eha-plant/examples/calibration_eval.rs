//! One evaluation of the plant calibration (`python -m keso_asmc.paper calibrate`) in plain Rust:
//! the runs of Section IV whose numbers the paper reports, on a plant with the given parameters,
//! printed as one JSON object. The same loops as the co-simulation of `keso_asmc.paper`
//! (controller first at t_k, then the plant over [t_k, t_k + Ts]), without the FMU layer:
//!
//! - IV.C: known state, no noise, KESO (K1) for d_hat; SMC k_s = 200, 500 and ASMC over four
//!   cycles, evaluated over the last two: max |e| [mm] and its time in the cycle [s], ASMC's
//!   peak k_s and its time in the cycle, the chamber swaps (sign changes of p_L);
//! - IV.B (no noise): the KESO (K1) x1 error mean and max [mm] of the known-state ASMC run
//!   (the observer of the driving law sees the same y and u as the observe-only one);
//! - IV.D.2: KESO-ASMC, KESO-SMC (500) and PID with the noisy measurement from start, first two
//!   cycles: MAAE, MAE [mm], IAE [mm s].
//!
//! `cargo run --release -p eha-plant --example calibration_eval -- [name=value ...]`, names as
//! in the EhaPlant FMU (`ropeStiffness=4e6`), plus controller settings `lambda=`, `w_s=`,
//! `lambda_ks=`, `lambda_ac=`, `boundary_layer=` (width in m/s^2, 0 for sgn), and `runs=C,B,D` to select run groups (default all).

use eha_plant::reference::ReferenceTrajectory;
use eha_plant::{Plant, PlantParameters};
use keso_control::{Controller, ControllerConfig, ControllerKind, ReferenceDerivatives};
use std::fmt::Write as _;

#[path = "../tests/common/mod.rs"]
mod common;

const CYCLE: f64 = 5.0;

struct Trace {
    t: Vec<f64>,
    e: Vec<f64>,
    x1_err: Vec<f64>,
    k_s: Vec<f64>,
    k_s0: Vec<f64>,
    p_l: Vec<f64>,
}

/// The EhaPlant FMU's model description: the table of its variable names and the plant
/// fields they set, read here as the FMU's build reads it.
const PLANT_TABLE: &str = include_str!("../../../fmus/EhaPlant/EhaPlant.toml");

/// Sets the plant parameter the EhaPlant FMU calls `name` (its `field` in the FMU's table).
fn set_plant(p: &mut PlantParameters, name: &str, v: f64) -> Result<(), String> {
    let fields = fmi_model_description::variable_fields(PLANT_TABLE)?;
    let field = fields
        .into_iter()
        .find(|(n, _)| n == name)
        .and_then(|(_, field)| field)
        .ok_or_else(|| format!("unknown plant parameter `{name}`"))?;
    *p.value_mut(&field)
        .ok_or_else(|| format!("plant parameter `{name}` (`{field}`) is not a real number"))? = v;
    Ok(())
}

fn run(
    params: &PlantParameters,
    config: &ControllerConfig,
    known_state: bool,
    noise: bool,
    stop: f64,
) -> Result<Trace, Box<dyn std::error::Error>> {
    let mut controller = Controller::new(config)?;
    let mut p = *params;
    p.noise.enabled = noise;
    let mut plant = Plant::new(p)?;
    let reference = ReferenceTrajectory::default();
    let h = config.sample_period;
    let n = (stop / h).round() as usize;
    let mut tr = Trace {
        t: Vec::with_capacity(n),
        e: Vec::with_capacity(n),
        x1_err: Vec::with_capacity(n),
        k_s: Vec::with_capacity(n),
        k_s0: Vec::with_capacity(n),
        p_l: Vec::with_capacity(n),
    };
    for k in 0..n {
        let t = k as f64 * h;
        let o = plant.outputs();
        let r = reference.sample(t);
        let u = controller.step(&common::measurement(&o, &r, known_state));
        let d = controller.diagnostics();
        tr.t.push(t);
        tr.e.push(o.position - r.position);
        tr.x1_err.push(d.position_estimate - o.position);
        tr.k_s.push(d.switching_gain);
        tr.k_s0.push(d.desired_switching_gain);
        tr.p_l.push(o.load_pressure);
        plant.advance(h, u)?;
    }
    Ok(tr)
}

fn window(t: &[f64], a: f64, b: f64) -> std::ops::Range<usize> {
    let lo = t.iter().position(|&x| x >= a - 1e-9).unwrap_or(t.len());
    let hi = t.iter().position(|&x| x >= b - 1e-9).unwrap_or(t.len());
    lo..hi
}

fn argmax_abs(v: &[f64]) -> (usize, f64) {
    v.iter().enumerate().fold(
        (0, 0.0),
        |(i, m), (j, &x)| if x.abs() > m { (j, x.abs()) } else { (i, m) },
    )
}

/// Sign changes of p_L with +-0.1 MPa hysteresis (as `experiments.pressure_swaps`).
fn swaps(tr: &Trace) -> Vec<f64> {
    let (mut out, mut state) = (Vec::new(), 0i8);
    for (k, &p) in tr.p_l.iter().enumerate() {
        let s = if p > 1e5 {
            1
        } else if p < -1e5 {
            -1
        } else {
            state
        };
        if state != 0 && s != state {
            out.push(tr.t[k]);
        }
        state = s;
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut params = PlantParameters::default();
    let mut base = ControllerConfig {
        reference_derivatives: ReferenceDerivatives::Supplied,
        ..ControllerConfig::default()
    };
    let mut groups = String::from("C,B,D");
    for arg in std::env::args().skip(1) {
        let (name, value) = arg
            .split_once('=')
            .ok_or_else(|| format!("expected name=value, got `{arg}`"))?;
        if name == "runs" {
            groups = value.to_string();
            continue;
        }
        let v: f64 = value.parse()?;
        match name {
            "lambda" => base.surface_lambda = v,
            "w_s" => base.adaptation.differentiator_bandwidth = v,
            "lambda_ks" => base.adaptation.rate_constant = v,
            "lambda_ac" => base.adaptation.rate_proportional = v,
            "boundary_layer" => {
                base.switching = if v > 0.0 {
                    keso_control::SwitchingFunction::BoundaryLayer { width: v }
                } else {
                    keso_control::SwitchingFunction::Sign
                }
            }
            _ => set_plant(&mut params, name, v)?,
        }
    }
    params.validate()?;
    let mut json = String::from("{");
    let mut first = true;
    let mut put = |json: &mut String, key: &str, value: String| {
        if !first {
            json.push(',');
        }
        first = false;
        let _ = write!(json, "\"{key}\":{value}");
    };
    let want_c = groups.contains('C');
    let want_b = groups.contains('B');
    if want_c || want_b {
        for (key, kind, ks) in [
            ("C.SMC200", ControllerKind::FixedSmc, 200.0),
            ("C.SMC500", ControllerKind::FixedSmc, 500.0),
            ("C.ASMC", ControllerKind::AdaptiveSmc, 500.0),
        ] {
            if !want_c && key != "C.ASMC" {
                continue;
            }
            let config = ControllerConfig {
                controller: kind,
                fixed_switching_gain: ks,
                ..base
            };
            let tr = run(&params, &config, true, false, 4.0 * CYCLE)?;
            let w = window(&tr.t, 2.0 * CYCLE, 4.0 * CYCLE);
            let (i, max_e) = argmax_abs(&tr.e[w.clone()]);
            let t_max = tr.t[w.start + i] % CYCLE;
            let mut fields = format!("\"max_e\":{:.6},\"t_max_e\":{:.4}", max_e * 1e3, t_max);
            if kind == ControllerKind::AdaptiveSmc {
                let ks = &tr.k_s[w.clone()];
                let (j, peak) = argmax_abs(ks);
                let sw: Vec<String> = swaps(&tr)
                    .into_iter()
                    .filter(|s| (2.0 * CYCLE..4.0 * CYCLE).contains(s))
                    .map(|s| format!("{:.4}", s % CYCLE))
                    .collect();
                let (_, peak0) = argmax_abs(&tr.k_s0[w.clone()]);
                let cap = 0.999 * config.adaptation.max_gain;
                let t_cap = ks.iter().filter(|&&k| k >= cap).count() as f64 * config.sample_period;
                let _ = write!(
                    fields,
                    ",\"max_ks\":{peak:.3},\"max_ks0\":{peak0:.3},\"t_max_ks\":{:.4},\"t_cap\":{t_cap:.4},\"swaps\":[{}]",
                    tr.t[w.start + j] % CYCLE,
                    sw.join(",")
                );
                if want_b {
                    let err = &tr.x1_err[w.clone()];
                    let mean = err.iter().map(|x| x.abs()).sum::<f64>() / err.len() as f64;
                    let (_, max) = argmax_abs(err);
                    put(
                        &mut json,
                        "B.clean.K1",
                        format!(
                            "{{\"x1_mean\":{:.6},\"x1_max\":{:.6}}}",
                            mean * 1e3,
                            max * 1e3
                        ),
                    );
                }
            }
            if want_c {
                put(&mut json, key, format!("{{{fields}}}"));
            }
        }
    }
    if groups.contains('D') {
        for (key, kind) in [
            ("D.ASMC", ControllerKind::AdaptiveSmc),
            ("D.SMC", ControllerKind::FixedSmc),
            ("D.PID", ControllerKind::Pid),
        ] {
            let config = ControllerConfig {
                controller: kind,
                ..base
            };
            let tr = run(&params, &config, false, true, 2.0 * CYCLE)?;
            let h = base.sample_period;
            let abs: Vec<f64> = tr.e.iter().map(|x| x.abs() * 1e3).collect();
            let maae = abs.iter().cloned().fold(0.0, f64::max);
            let sum: f64 = abs.iter().sum();
            put(
                &mut json,
                key,
                format!(
                    "{{\"MAAE\":{maae:.6},\"MAE\":{:.6},\"IAE\":{:.6}}}",
                    sum / abs.len() as f64,
                    sum * h
                ),
            );
        }
    }
    json.push('}');
    println!("{json}");
    Ok(())
}

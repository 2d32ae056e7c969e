//! The controller on the design family ([`eha_plant::designs`]), plain Rust, no FMI: for each
//! design the metrics of issue 21 with a controller configuration built from the design's
//! nominal parameters, against today's defaults on the same design.
//!
//! - known state, no noise, supplied derivatives, cycles 3-4: max |e| of ASMC, SMC k_s = 500,
//!   SMC k_s = 200 (the Fig. 8 order is adaptive < 500 < 200), ASMC's time at k_max;
//! - noisy, KESO in the loop, supplied derivatives, cycles 1-2 (0-10 s at the default cycle):
//!   MAE of KESO-ASMC and KESO-SMC (500), share of samples with |u| at u_max;
//! - the same KESO-ASMC run with the reference differentiator instead (x_ref only).
//!
//! `cargo run --release -p eha-plant --example design_study -- [set=training|held-out|all]
//! [name=value ...]` with the controller settings `lambda`, `w_s`, `k_b`, `lambda_ks`,
//! `lambda_ac`, `k_max`, `boundary_layer` (0 for sgn), `layer_periods` (the scaled layer),
//! `estimate` (1: the disturbance-lag estimate), `Q`, `R`, `w_ref`, and the rules
//! `lambda_per_mode` (lambda = value x sqrt(-a1), `ControllerConfig::scaled_to_plant`),
//! `w_s_per_lambda` (w_s = value x lambda, with `lambda_per_mode` only),
//! `boundary_per_lambda` (width = value x lambda^2 in m/s^2 per m of error: value is the
//! error in m at which the layer saturates). Prints one line per design and the summary.
//! `search=N seed=S` runs a random search of N configurations on the training set instead.

use eha_plant::designs::{family, Design, Role};
use eha_plant::reference::ReferenceTrajectory;
use eha_plant::Plant;
use keso_control::{
    Controller, ControllerConfig, ControllerKind, PhysicalParameters, PlantModel, PlantScaling,
    ReferenceDerivatives, SwitchingFunction, UncertaintyEstimate,
};

#[path = "../tests/common/mod.rs"]
mod common;

/// Settings beyond today's defaults; `None` keeps the default.
#[derive(Debug, Clone, Copy, Default)]
struct Settings {
    lambda: Option<f64>,
    lambda_per_mode: Option<f64>,
    w_s: Option<f64>,
    w_s_per_lambda: Option<f64>,
    k_b: Option<f64>,
    lambda_ks: Option<f64>,
    lambda_ac: Option<f64>,
    k_max: Option<f64>,
    boundary_layer: Option<f64>,
    boundary_per_lambda: Option<f64>,
    q: Option<f64>,
    r: Option<f64>,
    w_ref: Option<f64>,
    /// 1: [`UncertaintyEstimate::DisturbanceLag`], 2: [`UncertaintyEstimate::Larger`].
    estimate: Option<f64>,
    /// [`SwitchingFunction::ScaledBoundaryLayer`] with this many periods.
    layer_periods: Option<f64>,
    /// 1: the controller's default nominal model (Table 1, V_c = 0.5 A_p) instead of the
    /// design's, as a user who leaves the FMU's plant parameters alone has it.
    table1: Option<f64>,
    /// 1: the reference tracking differentiator in every run (known-state ones too).
    differentiator_everywhere: Option<f64>,
}

impl Settings {
    fn set(&mut self, name: &str, v: f64) -> Result<(), String> {
        let slot = match name {
            "lambda" => &mut self.lambda,
            "lambda_per_mode" => &mut self.lambda_per_mode,
            "w_s" => &mut self.w_s,
            "w_s_per_lambda" => &mut self.w_s_per_lambda,
            "k_b" => &mut self.k_b,
            "lambda_ks" => &mut self.lambda_ks,
            "lambda_ac" => &mut self.lambda_ac,
            "k_max" => &mut self.k_max,
            "boundary_layer" => &mut self.boundary_layer,
            "boundary_per_lambda" => &mut self.boundary_per_lambda,
            "Q" => &mut self.q,
            "R" => &mut self.r,
            "w_ref" => &mut self.w_ref,
            "estimate" => &mut self.estimate,
            "layer_periods" => &mut self.layer_periods,
            "table1" => &mut self.table1,
            "differentiator_everywhere" => &mut self.differentiator_everywhere,
            _ => return Err(format!("unknown setting `{name}`")),
        };
        *slot = Some(v);
        Ok(())
    }

    fn describe(&self) -> String {
        let mut out = Vec::new();
        let mut put = |n: &str, v: Option<f64>| {
            if let Some(v) = v {
                out.push(format!("{n}={v:.4}"));
            }
        };
        put("lambda", self.lambda);
        put("lambda_per_mode", self.lambda_per_mode);
        put("w_s", self.w_s);
        put("w_s_per_lambda", self.w_s_per_lambda);
        put("k_b", self.k_b);
        put("lambda_ks", self.lambda_ks);
        put("lambda_ac", self.lambda_ac);
        put("k_max", self.k_max);
        put("boundary_layer", self.boundary_layer);
        put("boundary_per_lambda", self.boundary_per_lambda);
        put("Q", self.q);
        put("R", self.r);
        put("w_ref", self.w_ref);
        put("estimate", self.estimate);
        put("layer_periods", self.layer_periods);
        put("table1", self.table1);
        put("differentiator_everywhere", self.differentiator_everywhere);
        if out.is_empty() {
            "today's defaults".into()
        } else {
            out.join(" ")
        }
    }

    /// The configuration for `design`: its nominal parameters and u_max, then these settings.
    fn config(&self, design: &Design) -> ControllerConfig {
        let n = design.nominal();
        let mut c = ControllerConfig {
            plant: PlantModel::Physical(PhysicalParameters {
                piston_area: n.piston_area,
                pump_displacement: n.pump_displacement,
                moving_mass: n.moving_mass,
                bulk_modulus: n.bulk_modulus,
                leakage_coefficient: n.leakage_coefficient,
                chamber_volume: n.chamber_volume,
                control_gain: n.control_gain,
            }),
            reference_derivatives: ReferenceDerivatives::Supplied,
            ..ControllerConfig::default()
        };
        c.limits.max_command = n.max_command;
        if self.differentiator_everywhere == Some(1.0) {
            c.reference_derivatives = ReferenceDerivatives::TrackingDifferentiator;
        }
        if self.table1 == Some(1.0) {
            c.plant = PlantModel::default();
        }
        if let Some(v) = self.lambda {
            c.surface_lambda = v;
        }
        if let Some(v) = self.w_s {
            c.adaptation.differentiator_bandwidth = v;
        }
        if let Some(surface_per_mode) = self.lambda_per_mode {
            c = c
                .scaled_to_plant(&PlantScaling {
                    surface_per_mode,
                    differentiator_per_surface: self.w_s_per_lambda,
                })
                .expect("every design has an oil-column mode");
        }
        let lambda = c.surface_lambda;
        if let Some(v) = self.k_b {
            c.adaptation.base_gain = v;
            c.adaptation.min_gain = v;
        }
        if let Some(v) = self.lambda_ks {
            c.adaptation.rate_constant = v;
        }
        if let Some(v) = self.lambda_ac {
            c.adaptation.rate_proportional = v;
        }
        if let Some(v) = self.k_max {
            c.adaptation.max_gain = v;
        }
        if let Some(v) = self.boundary_layer {
            c.switching = if v > 0.0 {
                SwitchingFunction::BoundaryLayer { width: v }
            } else {
                SwitchingFunction::Sign
            };
        }
        if let Some(v) = self.boundary_per_lambda {
            c.switching = SwitchingFunction::BoundaryLayer {
                width: v * lambda * lambda,
            };
        }
        if let Some(v) = self.q {
            c.observer.process_noise_variance = v;
        }
        if let Some(v) = self.r {
            c.observer.measurement_noise_variance = v;
        }
        if let Some(v) = self.w_ref {
            c.reference_differentiator_bandwidth = v;
        }
        if let Some(periods) = self.layer_periods {
            c.switching = SwitchingFunction::ScaledBoundaryLayer { periods };
        }
        match self.estimate {
            Some(1.0) => c.adaptation.uncertainty_estimate = UncertaintyEstimate::DisturbanceLag,
            Some(2.0) => c.adaptation.uncertainty_estimate = UncertaintyEstimate::Larger,
            _ => {}
        }
        c
    }
}

/// One closed-loop run.
struct Run {
    /// max |e| over cycles 3-4 [mm] (known-state runs).
    max_late: f64,
    /// MAE over cycles 1-2 [mm].
    mae_early: f64,
    /// Share of samples with |u| at u_max over the run.
    saturated: f64,
    /// Time at k_max after the first cycle [s].
    pinned: f64,
    /// Peak k_s over cycles 3-4.
    peak_gain: f64,
    /// Total variation of u over cycles 1-2 [V].
    variation: f64,
    failed: bool,
}

fn run(design: &Design, config: &ControllerConfig, known: bool, noise: bool, cycles: f64) -> Run {
    let mut plant_parameters = design.plant;
    plant_parameters.noise.enabled = noise;
    let failed = Run {
        max_late: f64::INFINITY,
        mae_early: f64::INFINITY,
        saturated: 1.0,
        pinned: 0.0,
        peak_gain: 0.0,
        variation: f64::INFINITY,
        failed: true,
    };
    let (Ok(mut controller), Ok(mut plant), Ok(reference)) = (
        Controller::new(config),
        Plant::new(plant_parameters),
        ReferenceTrajectory::new(design.reference),
    ) else {
        return failed;
    };
    let h = config.sample_period;
    // DESIGN_TRACE=leaky-soft:known:FixedSmc:500 prints that run every 10 ms on stderr.
    let trace = std::env::var("DESIGN_TRACE").is_ok_and(|v| {
        v == format!(
            "{}:{}:{:?}:{}",
            design.name,
            if known { "known" } else { "noisy" },
            config.controller,
            config.fixed_switching_gain
        )
    });
    let period = design.reference.period;
    let n = (cycles * period / h).round() as usize;
    let (mut max_late, mut sum_early, mut n_early, mut saturated, mut pinned) =
        (0.0f64, 0.0, 0usize, 0usize, 0usize);
    let mut peak_gain = 0.0f64;
    let (mut variation, mut previous_u) = (0.0f64, 0.0f64);
    let u_max = config.limits.max_command;
    let cap = 0.999 * config.adaptation.max_gain;
    for k in 0..n {
        let t = k as f64 * h;
        let o = plant.outputs();
        let r = reference.sample(t);
        let u = controller.step(&common::measurement(&o, &r, known));
        let e = (o.position - r.position).abs();
        if trace && k % 10 == 0 {
            let d = controller.diagnostics();
            eprintln!(
                "{t:.3} e {:.3} mm u {u:.3} V k_s {:.0} k_s0 {:.0} s {:.4} d_hat {:.3} p_L {:.2} MPa",
                (o.position - r.position) * 1e3,
                d.switching_gain,
                d.desired_switching_gain,
                d.sliding_variable,
                d.disturbance_estimate,
                o.load_pressure / 1e6
            );
        }
        if !e.is_finite() || e > 0.5 {
            return failed;
        }
        if t < 2.0 * period - 1e-9 {
            sum_early += e;
            n_early += 1;
            variation += (u - previous_u).abs();
        } else if t < 4.0 * period - 1e-9 {
            max_late = max_late.max(e);
            peak_gain = peak_gain.max(controller.diagnostics().switching_gain);
        }
        if u.abs() >= u_max * (1.0 - 1e-9) {
            saturated += 1;
        }
        // Pinned: at k_max after the first cycle (a start-up cap, as in the paper's Fig. 13,
        // is not pinned).
        if config.controller == ControllerKind::AdaptiveSmc
            && t >= period
            && controller.diagnostics().switching_gain >= cap
        {
            pinned += 1;
        }
        if design.spring_stiffness > 0.0 {
            let _ = plant.set_external_force(design.spring_force(o.position));
        }
        previous_u = u;
        if plant.advance(h, u).is_err() {
            return failed;
        }
    }
    Run {
        max_late: max_late * 1e3,
        mae_early: sum_early / n_early.max(1) as f64 * 1e3,
        saturated: saturated as f64 / n as f64,
        pinned: pinned as f64 * h,
        peak_gain,
        variation,
        failed: false,
    }
}

/// The numbers for one design and one configuration.
#[derive(Debug, Clone, Copy)]
struct Metrics {
    known_asmc: f64,
    known_500: f64,
    known_200: f64,
    known_pinned: f64,
    known_peak_gain: f64,
    noisy_asmc: f64,
    noisy_smc: f64,
    noisy_td: f64,
    noisy_saturated: f64,
    noisy_pinned: f64,
    noisy_variation: f64,
    failed: bool,
}

impl Metrics {
    fn fig8(&self) -> bool {
        self.known_asmc < self.known_500 && self.known_500 < self.known_200
    }
    fn table3(&self) -> bool {
        self.noisy_asmc <= self.noisy_smc
    }
    fn td_ratio(&self) -> f64 {
        self.noisy_td / self.noisy_asmc
    }
}

fn evaluate(design: &Design, config: &ControllerConfig) -> Metrics {
    let with = |kind, gain: f64| ControllerConfig {
        controller: kind,
        fixed_switching_gain: gain,
        ..*config
    };
    let asmc = with(ControllerKind::AdaptiveSmc, config.fixed_switching_gain);
    let ka = run(design, &asmc, true, false, 4.0);
    let k5 = run(
        design,
        &with(ControllerKind::FixedSmc, 500.0),
        true,
        false,
        4.0,
    );
    let k2 = run(
        design,
        &with(ControllerKind::FixedSmc, 200.0),
        true,
        false,
        4.0,
    );
    let na = run(design, &asmc, false, true, 2.0);
    let ns = run(
        design,
        &with(ControllerKind::FixedSmc, 500.0),
        false,
        true,
        2.0,
    );
    let td = ControllerConfig {
        reference_derivatives: ReferenceDerivatives::TrackingDifferentiator,
        ..asmc
    };
    let nt = run(design, &td, false, true, 2.0);
    Metrics {
        known_asmc: ka.max_late,
        known_500: k5.max_late,
        known_200: k2.max_late,
        known_pinned: ka.pinned,
        known_peak_gain: ka.peak_gain,
        noisy_asmc: na.mae_early,
        noisy_smc: ns.mae_early,
        noisy_td: nt.mae_early,
        noisy_saturated: na.saturated,
        noisy_pinned: na.pinned,
        noisy_variation: na.variation,
        // The configuration under test: its adaptive runs (a fixed-gain comparison that fails
        // shows as inf in the table).
        failed: ka.failed || na.failed || nt.failed,
    }
}

/// Evaluate every design on two threads.
fn evaluate_all(designs: &[Design], settings: &Settings) -> Vec<Metrics> {
    let mut out: Vec<Option<Metrics>> = vec![None; designs.len()];
    std::thread::scope(|scope| {
        let chunks: Vec<_> = out.chunks_mut(designs.len().div_ceil(2)).collect();
        let mut start = 0;
        for chunk in chunks {
            let begin = start;
            start += chunk.len();
            scope.spawn(move || {
                for (i, slot) in chunk.iter_mut().enumerate() {
                    let d = &designs[begin + i];
                    *slot = Some(evaluate(d, &settings.config(d)));
                }
            });
        }
    });
    out.into_iter().map(|m| m.unwrap()).collect()
}

struct Summary {
    mae_ratio: f64,
    fig8: usize,
    table3: usize,
    td_ok: usize,
    worst_td: f64,
    failed: usize,
    pinned: usize,
    saturated: usize,
    n: usize,
}

fn summarize(new: &[Metrics], old: &[Metrics]) -> Summary {
    let n = new.len();
    let log_ratio: f64 = new
        .iter()
        .zip(old)
        .map(|(a, b)| (a.noisy_asmc / b.noisy_asmc).ln())
        .sum::<f64>()
        / n as f64;
    Summary {
        mae_ratio: log_ratio.exp(),
        fig8: new.iter().filter(|m| m.fig8()).count(),
        table3: new.iter().filter(|m| m.table3()).count(),
        td_ok: new.iter().filter(|m| m.td_ratio() <= 1.3).count(),
        worst_td: new.iter().map(|m| m.td_ratio()).fold(0.0, f64::max),
        failed: new.iter().filter(|m| m.failed).count(),
        pinned: new
            .iter()
            .filter(|m| m.known_pinned > 0.0 || m.noisy_pinned > 0.0)
            .count(),
        saturated: new
            .iter()
            .zip(old)
            .filter(|(a, b)| a.noisy_saturated > 0.05 && b.noisy_saturated <= 0.05)
            .count(),
        n,
    }
}

/// Lower is better: the MAE ratio, plus a penalty for every member that misses an order.
fn score(s: &Summary) -> f64 {
    let miss = |k: usize| (s.n - k) as f64 / s.n as f64;
    s.mae_ratio.ln()
        + 0.5 * miss(s.fig8)
        + 0.5 * miss(s.table3)
        + 0.3 * miss(s.td_ok)
        + 10.0 * (s.failed + s.pinned + s.saturated) as f64
}

fn print_table(designs: &[Design], new: &[Metrics], old: &[Metrics]) {
    println!(
        "| design | known max|e| ASMC / 500 / 200 [mm] | Fig. 8 | noisy MAE ASMC / SMC [mm] | Table 3 | old ASMC MAE | new/old | TD/supplied | sat. | pinned [s] | peak k_s | TV(u) [V] |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for ((d, m), o) in designs.iter().zip(new).zip(old) {
        println!(
            "| {} | {:.3} / {:.3} / {:.3} | {} | {:.3} / {:.3} | {} | {:.3} | {:.2} | {:.2} | {:.1} % | {:.2} | {:.0} | {:.0} |",
            d.name,
            m.known_asmc,
            m.known_500,
            m.known_200,
            if m.fig8() { "yes" } else { "no" },
            m.noisy_asmc,
            m.noisy_smc,
            if m.table3() { "yes" } else { "no" },
            o.noisy_asmc,
            m.noisy_asmc / o.noisy_asmc,
            m.td_ratio(),
            100.0 * m.noisy_saturated,
            m.known_pinned + m.noisy_pinned,
            m.known_peak_gain,
            m.noisy_variation,
        );
    }
}

fn print_summary(s: &Summary) {
    println!(
        "geometric-mean MAE new/old {:.3}; Fig. 8 order {}/{}; ASMC <= SMC {}/{}; TD within 1.3x {}/{} (worst {:.2}); failed {}, pinned {}, newly saturated > 5 % {}",
        s.mae_ratio, s.fig8, s.n, s.table3, s.n, s.td_ok, s.n, s.worst_td, s.failed, s.pinned, s.saturated
    );
}

/// xorshift for the search (deterministic from the seed).
struct Random(u64);
impl Random {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + self.next() * (hi.ln() - lo.ln())).exp()
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut settings = Settings::default();
    let mut set = "training".to_string();
    let (mut search, mut seed, mut estimate_share) = (0usize, 1u64, 0.0);
    let (mut switch_kind, mut k_b_max) = (None, 600.0);
    for arg in std::env::args().skip(1) {
        let (name, value) = arg
            .split_once('=')
            .ok_or_else(|| format!("expected name=value, got `{arg}`"))?;
        match name {
            "set" => set = value.to_string(),
            "search" => search = value.parse()?,
            "seed" => seed = value.parse()?,
            // The share of search candidates with the DisturbanceLag estimate.
            "estimate_share" => estimate_share = value.parse()?,
            // Search one switching function only: 0 sgn, 1 fixed layer, 2 scaled layer.
            "switch_kind" => switch_kind = Some(value.parse::<f64>()?),
            "k_b_max" => k_b_max = value.parse()?,
            _ => settings.set(name, value.parse()?)?,
        }
    }
    let designs: Vec<Design> = family()
        .into_iter()
        .filter(|d| match set.as_str() {
            "training" => d.role == Role::Training,
            "held-out" => d.role == Role::HeldOut,
            _ => true,
        })
        .collect();
    if search > 0 && set != "training" {
        return Err("search runs on the training set only".into());
    }
    for d in &designs {
        let n = d.nominal();
        let f = d.feasibility();
        eprintln!(
            "{}: a1 {:.0}, a2 {:.1}, b {:.1}, u_max {:.1} V, pressure {:.1}/{:.1} MPa, speed {:.0}/{:.0} rad/s{}",
            d.name,
            n.model.a1,
            n.model.a2,
            n.model.b,
            n.max_command,
            f.required_pressure / 1e6,
            f.allowed_pressure / 1e6,
            f.required_speed,
            f.allowed_speed,
            if d.resizing.is_empty() {
                String::new()
            } else {
                format!(", resized in {} steps:\n  {}", d.resizing.len(), d.resizing.join("\n  "))
            }
        );
    }
    let old = evaluate_all(&designs, &Settings::default());
    if search == 0 {
        let new = evaluate_all(&designs, &settings);
        println!("settings: {}\n", settings.describe());
        print_table(&designs, &new, &old);
        println!();
        print_summary(&summarize(&new, &old));
        return Ok(());
    }
    let mut random = Random(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let mut best: Option<(f64, Settings)> = None;
    for i in 0..search {
        let mut switching = random.next();
        if let Some(kind) = switch_kind {
            switching = (kind + 0.5) / 3.0;
        }
        let estimate_draw = random.next();
        let candidate = Settings {
            lambda_per_mode: Some(random.log_uniform(0.2, 2.0)),
            w_s_per_lambda: Some(random.log_uniform(0.5, 30.0)),
            k_b: Some(random.log_uniform(50.0, k_b_max)),
            lambda_ks: Some(random.log_uniform(20.0, 1000.0)),
            lambda_ac: Some(random.log_uniform(5.0, 1000.0)),
            boundary_layer: Some(if switching < 1.0 / 3.0 {
                0.0
            } else {
                random.log_uniform(0.05, 2.0)
            }),
            layer_periods: (switching >= 2.0 / 3.0).then(|| random.log_uniform(0.5, 4.0)),
            estimate: Some(if estimate_draw < estimate_share {
                1.0
            } else {
                0.0
            }),
            q: Some(0.172 * random.log_uniform(0.1, 10.0)),
            w_ref: Some(random.log_uniform(100.0, 1500.0)),
            ..settings
        };
        let new = evaluate_all(&designs, &candidate);
        let s = summarize(&new, &old);
        let value = score(&s);
        println!("{i} score {value:.3}: {}", candidate.describe());
        print_summary(&s);
        if best.is_none_or(|(b, _)| value < b) {
            best = Some((value, candidate));
        }
    }
    if let Some((value, b)) = best {
        println!("\nbest score {value:.3}: {}", b.describe());
    }
    Ok(())
}

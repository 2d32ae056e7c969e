//! Section IV.D.2 in plain Rust: KESO-ASMC, KESO-SMC (k_s = 500) and PID on the EHA plant with
//! the paper's measurement noise, from simulation start over two cycles; prints Table 3's
//! layout (MAAE, MAE in mm, IAE in mm s) and writes it as Markdown.
//!
//! `cargo run --release --example paper_closed_loop -- [report.md]`

use eha_plant::reference::ReferenceTrajectory;
use eha_plant::{Plant, PlantParameters};
use keso_control::{Controller, ControllerConfig, ControllerKind, Measurement, Reference};
use std::fmt::Write as _;

/// Table 3 of the paper: (controller, MAAE, MAE, IAE).
const PAPER: [(&str, f64, f64, f64); 3] = [
    ("KESO-ASMC", 35.00, 0.83, 8.27),
    ("KESO-SMC", 40.50, 1.13, 11.29),
    ("PID", 50.40, 4.66, 46.64),
];

struct Metrics {
    maae: f64,
    mae: f64,
    iae: f64,
}

fn run(kind: ControllerKind) -> Result<Metrics, Box<dyn std::error::Error>> {
    let config = ControllerConfig {
        controller: kind,
        reference_derivatives: keso_control::ReferenceDerivatives::Supplied,
        ..ControllerConfig::default()
    };
    let period = config.sample_period;
    let mut controller = Controller::new(&config)?;
    let mut parameters = PlantParameters::default();
    parameters.noise.enabled = true;
    let mut plant = Plant::new(parameters)?;
    let reference = ReferenceTrajectory::default();
    let samples = (2.0 * reference.parameters().period / period).round() as usize;
    let (mut maae, mut sum) = (0.0f64, 0.0);
    for k in 0..samples {
        let t = k as f64 * period;
        let outputs = plant.outputs();
        let r = reference.sample(t);
        let u = controller.step(&Measurement {
            y: outputs.measured_position,
            reference: Reference {
                position: r.position,
                velocity: r.velocity,
                acceleration: r.acceleration,
                jerk: r.jerk,
            },
            known_state: None,
        });
        let error = (outputs.position - r.position).abs();
        maae = maae.max(error);
        sum += error;
        plant.advance(period, u)?;
    }
    Ok(Metrics {
        maae: maae * 1e3,
        mae: sum / samples as f64 * 1e3,
        iae: sum * period * 1e3,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1);
    let mut table = String::from(
        "| controller | MAAE [mm] | MAE [mm] | IAE [mm s] | paper MAAE | paper MAE | paper IAE |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for (kind, (name, p_maae, p_mae, p_iae)) in [
        ControllerKind::AdaptiveSmc,
        ControllerKind::FixedSmc,
        ControllerKind::Pid,
    ]
    .into_iter()
    .zip(PAPER)
    {
        eprintln!("running {name} ...");
        let m = run(kind)?;
        writeln!(
            table,
            "| {name} | {:.3} | {:.3} | {:.3} | {p_maae:.2} | {p_mae:.2} | {p_iae:.2} |",
            m.maae, m.mae, m.iae
        )?;
    }
    println!("{table}");
    if let Some(path) = path {
        let report = format!(
            "# Section IV.D.2: tracking from simulation start, two cycles, noisy measurement\n\n\
             Plant: `keso_asmc::plant` with its defaults (Table 1, rope-lifted 800 kg load on a \
             500 kg carriage, friction, relief valves, measurement noise of Section IV.B.2). \
             Controller: `ControllerConfig::default()` with supplied reference derivatives.\n\n{table}"
        );
        std::fs::write(&path, report)?;
        eprintln!("report written to {path}");
    }
    Ok(())
}

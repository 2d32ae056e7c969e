//! Shared fixtures for the control tests: the nominal plant of eq. (4) integrated by RK4 and
//! the paper's reference trajectory.
#![allow(dead_code)]

use eha_plant::reference::ReferenceTrajectory;
use keso_control::{Controller, Diagnostics, Measurement, NominalPlant, Reference};

/// x''' = a1 x' + a2 x'' + b (u + d): the nominal EHA of eq. (4)/(6), integrated with RK4 at a
/// step `substeps` times finer than the controller's Ts, u held over each sample.
pub struct NominalEha {
    pub plant: NominalPlant,
    /// [x1, x2, x3] = [position, velocity, acceleration].
    pub state: [f64; 3],
}

impl NominalEha {
    pub fn new(plant: NominalPlant, position: f64) -> Self {
        Self {
            plant,
            state: [position, 0.0, 0.0],
        }
    }

    fn derivative(&self, x: [f64; 3], u: f64, d: f64) -> [f64; 3] {
        let p = &self.plant;
        [x[1], x[2], p.a1 * x[1] + p.a2 * x[2] + p.b * (u + d)]
    }

    /// Advance `period` with u and the lumped disturbance d [V] held.
    pub fn advance(&mut self, period: f64, substeps: usize, u: f64, d: f64) {
        let h = period / substeps as f64;
        for _ in 0..substeps {
            let x = self.state;
            let k1 = self.derivative(x, u, d);
            let k2 = self.derivative(add(x, k1, h / 2.0), u, d);
            let k3 = self.derivative(add(x, k2, h / 2.0), u, d);
            let k4 = self.derivative(add(x, k3, h), u, d);
            for i in 0..3 {
                self.state[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
}

fn add(x: [f64; 3], k: [f64; 3], h: f64) -> [f64; 3] {
    [x[0] + h * k[0], x[1] + h * k[1], x[2] + h * k[2]]
}

/// The paper's reference (1 m stroke, 5 s period, trapezoidal velocity) from
/// [`eha_plant::reference`], as the controller's [`Reference`].
pub fn trapezoidal_reference(t: f64) -> Reference {
    let sample = ReferenceTrajectory::default().sample(t);
    Reference {
        position: sample.position,
        velocity: sample.velocity,
        acceleration: sample.acceleration,
        jerk: sample.jerk,
    }
}

/// One closed-loop run: the controller against the nominal plant with disturbance d(t),
/// returning the diagnostics and the true position of every sample.
pub fn run_closed_loop(
    controller: &mut Controller,
    plant: NominalPlant,
    seconds: f64,
    disturbance: impl Fn(f64) -> f64,
    noise: impl Fn(usize) -> f64,
) -> Vec<(f64, Diagnostics, [f64; 3])> {
    let ts = controller.config().sample_period;
    let mut eha = NominalEha::new(plant, 0.0);
    let samples = (seconds / ts).round() as usize;
    let mut log = Vec::with_capacity(samples);
    for k in 0..samples {
        let t = k as f64 * ts;
        let measurement = Measurement {
            y: eha.state[0] + noise(k),
            reference: trapezoidal_reference(t),
            known_state: None,
        };
        let u = controller.step(&measurement);
        log.push((t, controller.diagnostics(), eha.state));
        eha.advance(ts, 10, u, disturbance(t));
    }
    log
}

/// Mean absolute tracking error [m] and total variation of the command [V] of a run.
pub fn mae_and_variation(log: &[(f64, Diagnostics, [f64; 3])]) -> (f64, f64) {
    let mae = log
        .iter()
        .map(|(t, _, x)| (x[0] - trapezoidal_reference(*t).position).abs())
        .sum::<f64>()
        / log.len() as f64;
    let variation = log
        .windows(2)
        .map(|w| (w[1].1.command - w[0].1.command).abs())
        .sum();
    (mae, variation)
}

/// A small deterministic Gaussian noise source (SplitMix64 + Box-Muller) for reproducible tests.
pub struct Noise {
    state: u64,
}

impl Noise {
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal sample.
    pub fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

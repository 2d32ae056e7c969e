//! What the plain-Rust closed loops of eha-plant's examples and tests share (included with
//! `#[path]` by the examples; keso-control is a dev-dependency only, so this cannot live in
//! the library).

use eha_plant::reference::ReferenceSample;
use eha_plant::PlantOutputs;
use keso_control::{Measurement, Reference};

/// The controller's input at one sample of the loop: the plant's measured position, the
/// reference with its supplied derivatives, and the true state x1..x3 when `known` (the
/// paper's known-state runs of Section IV.B-C).
pub fn measurement(o: &PlantOutputs, r: &ReferenceSample, known: bool) -> Measurement {
    Measurement {
        y: o.measured_position,
        reference: Reference {
            position: r.position,
            velocity: r.velocity,
            acceleration: r.acceleration,
            jerk: r.jerk,
        },
        known_state: known.then_some([o.position, o.velocity, o.acceleration]),
    }
}

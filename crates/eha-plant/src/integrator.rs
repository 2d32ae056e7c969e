//! Dormand-Prince 5(4) with error control and located switch events, over one
//! communication step with the input held (see [`Integrator::DormandPrince`](crate::Integrator::DormandPrince)).
//!
//! * Stages: the DOPRI5 tableau (Dormand & Prince 1980; Hairer, Norsett &
//!   Wanner, *Solving ODEs I*, II.5), first-same-as-last, the 5th-order
//!   solution propagated (local extrapolation), the 4th-order embedded one for
//!   the error estimate, and the 4th-order continuous extension (dense output).
//! * Error norm: RMS over the states of `err_i / (tol (scale_i + max(|y0_i|,
//!   |y1_i|)))`, scales in [`SCALE`]; a step is accepted when the norm is <= 1.
//! * Step size: Hairer's PI controller (`beta = 0.04`, safety 0.9, factor in
//!   [0.2, 10], no growth right after a rejection). The proposal for the next
//!   step and the controller's memory carry over to the next communication
//!   step (they are part of the exported plant state).
//! * Switches (`model::switch`): every step integrates the right-hand side
//!   with each contact and valve held on the side it had at the step start
//!   (`Latched`), so the right-hand side is smooth within a step. An accepted
//!   step that ends with a switching function on the other side of zero is
//!   not taken: the earliest crossing is found on the dense output (Illinois
//!   regula falsi to 1e-12 s), the step is redone up to it, and that switch
//!   changes side there. A switch found inconsistent at the very start of a
//!   step (within 1e-12 s of the last event) changes side at once; after
//!   [`MAX_ZERO_LENGTH_EVENTS`] of those in one communication step (a switch
//!   that would chatter), the switches are re-latched from the state at each
//!   step start instead, and error control alone limits the steps across them.
//!
//! Everything is plain arithmetic on the state: no allocation, no dependence
//! on wall time; the same state and input give the same result bit for bit.

use super::model::{evaluate_with, physical_sides, switching_functions, Latched};
use super::model::{StateVector, NUM_STATES};
use super::params::PlantParameters;

/// Error scale of each state (x, v, p_A, p_B, w, z, z'), in its unit.
pub const SCALE: StateVector = [1.0, 1.0, 1e6, 1e6, 100.0, 1.0, 1.0];

/// Most steps (accepted or rejected) one communication step may take before
/// the plant gives up on it (unchanged), so that no input can make a call hang.
pub const MAX_STEPS: u64 = 1_000_000;

/// Zero-length switch events one communication step may take before the
/// switches are re-latched from the state at each step start.
pub const MAX_ZERO_LENGTH_EVENTS: u32 = 64;

/// Events closer than this to a step start change side there \[s\]; also the
/// precision of the located crossings.
const EVENT_TIME_TOLERANCE: f64 = 1e-12;

// The Dormand-Prince 5(4) tableau.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order minus embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's contd5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// Step-size controller.
const SAFETY: f64 = 0.9;
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;
const FAC_MIN: f64 = 0.2; // smallest factor h_new / h
const FAC_MAX: f64 = 10.0; // largest
/// The controller's error memory before the first accepted step.
pub const INITIAL_ERROR_MEMORY: f64 = 1e-4;
/// First step size when none is known yet \[s\].
pub const INITIAL_STEP: f64 = 1e-4;

/// What the adaptive integrator carries from one communication step to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Memory {
    /// Proposed size of the next step \[s\] (> 0).
    pub step: f64,
    /// The PI controller's error norm of the last accepted step.
    pub error: f64,
    /// Side of each switch (bit k = `model::switch` k on).
    pub sides: u32,
}

impl Memory {
    /// A fresh start at state `s`: the switches on their physical sides.
    pub fn fresh(p: &PlantParameters, s: &StateVector) -> Self {
        Self {
            step: INITIAL_STEP,
            error: INITIAL_ERROR_MEMORY,
            sides: physical_sides(p, s).0,
        }
    }
}

/// Work counters of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Accepted steps (including those cut at an event).
    pub accepted: u64,
    /// Rejected steps (error too large).
    pub rejected: u64,
    /// Steps redone up to a located switch crossing.
    pub events: u64,
    /// Right-hand side evaluations.
    pub evaluations: u64,
}

#[inline(always)]
fn comb(y: &StateVector, h: f64, terms: &[(f64, &StateVector)]) -> StateVector {
    let mut r = *y;
    for i in 0..NUM_STATES {
        let mut acc = 0.0;
        for (c, k) in terms {
            acc += c * k[i];
        }
        r[i] += h * acc;
    }
    r
}

/// One DOPRI5 step from `y` with first stage `k1`: (5th-order solution, its
/// derivative k7, error norm, dense-output coefficients r5).
struct Step {
    y1: StateVector,
    k7: StateVector,
    err: f64,
    r5: StateVector,
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn dopri_step(
    p: &PlantParameters,
    u: f64,
    f: f64,
    sides: Latched,
    tol: f64,
    y: &StateVector,
    k1: &StateVector,
    h: f64,
) -> Step {
    let rhs = |s: &StateVector| evaluate_with(p, s, u, f, sides).0;
    let k2 = rhs(&comb(y, h, &[(A21, k1)]));
    let k3 = rhs(&comb(y, h, &[(A31, k1), (A32, &k2)]));
    let k4 = rhs(&comb(y, h, &[(A41, k1), (A42, &k2), (A43, &k3)]));
    let k5 = rhs(&comb(
        y,
        h,
        &[(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)],
    ));
    let k6 = rhs(&comb(
        y,
        h,
        &[(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
    ));
    let y1 = comb(
        y,
        h,
        &[(A71, k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)],
    );
    let k7 = rhs(&y1);
    let mut sum = 0.0;
    let mut r5 = [0.0; NUM_STATES];
    for i in 0..NUM_STATES {
        let e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        let sc = tol * (SCALE[i] + y[i].abs().max(y1[i].abs()));
        let q = e / sc;
        sum += q * q;
        r5[i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
    }
    Step {
        y1,
        k7,
        err: (sum / NUM_STATES as f64).sqrt(),
        r5,
    }
}

/// The state at `theta` in [0, 1] of a step from `y0` (derivative `k1`) to `s`.
#[inline]
fn dense(y0: &StateVector, k1: &StateVector, s: &Step, h: f64, theta: f64) -> StateVector {
    let t1 = 1.0 - theta;
    let mut r = [0.0; NUM_STATES];
    for i in 0..NUM_STATES {
        let r2 = s.y1[i] - y0[i];
        let r3 = h * k1[i] - r2;
        let r4 = r2 - h * s.k7[i] - r3;
        r[i] = y0[i] + theta * (r2 + t1 * (r3 + theta * (r4 + t1 * s.r5[i])));
    }
    r
}

/// Whether switching function value `g` disagrees with the side `on`.
#[inline(always)]
fn crossed(g: f64, on: bool) -> bool {
    (g > 0.0) != on
}

/// The first `theta` in (0, 1] at which switch `k` (on: `on`) is crossed on the
/// dense output of the step, given that it is crossed at theta = 1: the end of
/// the final bracket on the crossed side.
fn locate(
    p: &PlantParameters,
    y0: &StateVector,
    k1: &StateVector,
    s: &Step,
    h: f64,
    k: usize,
    on: bool,
) -> f64 {
    // Signed so that the latched side is positive.
    let sign = if on { 1.0 } else { -1.0 };
    let g_at = |theta: f64| sign * switching_functions(p, &dense(y0, k1, s, h, theta))[k];
    let (mut a, mut b) = (0.0_f64, 1.0_f64);
    // The start is on the latched side by construction (else the event was taken at
    // once); a value on the wrong side there is rounding, counted as +0.
    let mut ga = (sign * switching_functions(p, y0)[k]).max(f64::MIN_POSITIVE);
    let mut gb = sign * switching_functions(p, &s.y1)[k];
    let mut side = 0;
    for _ in 0..100 {
        if (b - a) * h <= EVENT_TIME_TOLERANCE {
            break;
        }
        let mut m = (a * gb - b * ga) / (gb - ga);
        if !(m > a && m < b) {
            m = 0.5 * (a + b);
        }
        let gm = g_at(m);
        if gm > 0.0 {
            a = m;
            ga = gm;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        } else {
            b = m;
            gb = gm;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        }
    }
    b
}

/// Why [`integrate`] gave up.
pub(crate) enum Failure {
    /// More than [`MAX_STEPS`] steps.
    Budget,
    /// A non-finite error estimate or state.
    NonFinite,
}

/// Integrates `y` over `dt` > 0 with input `u` and external force `f` held;
/// updates `mem` (and `counters`). On failure `y` and `mem` may be partly
/// advanced: the caller keeps its own copies.
pub(crate) fn integrate(
    p: &PlantParameters,
    u: f64,
    f: f64,
    dt: f64,
    y: &mut StateVector,
    mem: &mut Memory,
    counters: &mut Counters,
) -> Result<(), Failure> {
    let tol = p.tolerance;
    let mut sides = Latched(mem.sides);
    let mut relatch = false; // after too many zero-length events
    let mut zero_events = 0;
    let mut t = 0.0_f64;
    let mut h = mem.step;
    let mut facold = mem.error;
    let mut ln_facold = crate::portable::ln(facold);
    let mut k1 = evaluate_with(p, y, u, f, sides).0;
    counters.evaluations += 1;
    let mut rejected_last = false;
    let mut steps = 0_u64;
    while t < dt {
        steps += 1;
        if steps > MAX_STEPS {
            return Err(Failure::Budget);
        }
        let rest = dt - t;
        let last = h >= rest * (1.0 - 1e-12);
        let h_try = if last { rest } else { h };
        let st = dopri_step(p, u, f, sides, tol, y, &k1, h_try);
        counters.evaluations += 6;
        let err = st.err;
        if !err.is_finite() {
            return Err(Failure::NonFinite);
        }
        if err > 1.0 {
            counters.rejected += 1;
            let fac11 = crate::portable::exp(EXPO1 * crate::portable::ln(err));
            h = h_try / (1.0 / FAC_MIN).min(fac11 / SAFETY);
            rejected_last = true;
            continue;
        }
        // Accepted by error control: does a switch change side within it?
        if !relatch {
            let g = switching_functions(p, &st.y1);
            let mut first: Option<(f64, usize)> = None;
            for (k, gk) in g.iter().enumerate() {
                let on = (sides.0 >> k) & 1 == 1;
                if crossed(*gk, on) {
                    let theta = locate(p, y, &k1, &st, h_try, k, on);
                    if first.is_none_or(|(t0, _)| theta < t0) {
                        first = Some((theta, k));
                    }
                }
            }
            if let Some((theta, k)) = first {
                let h_event = theta * h_try;
                if h_event <= EVENT_TIME_TOLERANCE {
                    // At the step start: change side there.
                    zero_events += 1;
                    if zero_events > MAX_ZERO_LENGTH_EVENTS {
                        relatch = true;
                        sides = physical_sides(p, y);
                    } else {
                        sides = Latched(sides.0 ^ (1 << k));
                    }
                    k1 = evaluate_with(p, y, u, f, sides).0;
                    counters.evaluations += 1;
                    continue;
                }
                if h_event < h_try {
                    // Redo the step up to the crossing (on the old side throughout).
                    let ev = dopri_step(p, u, f, sides, tol, y, &k1, h_event);
                    counters.evaluations += 6;
                    counters.events += 1;
                    if !(ev.err.is_finite()) {
                        return Err(Failure::NonFinite);
                    }
                    *y = ev.y1;
                    t += h_event;
                    counters.accepted += 1;
                    // The crossing switch changes side; any other one found on
                    // the other side here (rounding of the location) too.
                    let mut bits = sides.0 ^ (1 << k);
                    let g = switching_functions(p, y);
                    for (j, gj) in g.iter().enumerate() {
                        if j != k {
                            let on = (bits >> j) & 1 == 1;
                            if crossed(*gj, on) {
                                bits ^= 1 << j;
                            }
                        }
                    }
                    sides = Latched(bits);
                    k1 = evaluate_with(p, y, u, f, sides).0;
                    counters.evaluations += 1;
                    // Keep the step size the controller had (the cut was not its choice).
                    rejected_last = false;
                    continue;
                }
            }
        }
        counters.accepted += 1;
        // PI step-size control.
        // err^EXPO1 / facold^BETA in one exp, with ln(facold) carried from the last step.
        let ln_err = crate::portable::ln(err);
        let fac = (crate::portable::exp(EXPO1 * ln_err - BETA * ln_facold) / SAFETY)
            .clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
        let mut h_new = h_try / fac;
        facold = err.max(INITIAL_ERROR_MEMORY);
        ln_facold = if err >= INITIAL_ERROR_MEMORY {
            ln_err
        } else {
            crate::portable::ln(INITIAL_ERROR_MEMORY)
        };
        if rejected_last {
            h_new = h_new.min(h_try);
        }
        rejected_last = false;
        *y = st.y1;
        if last {
            t = dt;
            // A step cut to land on the end of the communication step does not
            // shrink the proposal for the next one.
            if !(h_try < h && h_new >= h_try) {
                h = h_new;
            } else {
                h = h.max(h_new);
            }
        } else {
            t += h_try;
            h = h_new;
        }
        if relatch {
            sides = physical_sides(p, y);
            k1 = evaluate_with(p, y, u, f, sides).0;
            counters.evaluations += 1;
        } else {
            k1 = st.k7;
        }
    }
    if !y.iter().all(|v| v.is_finite()) {
        return Err(Failure::NonFinite);
    }
    mem.step = h;
    mem.error = facold;
    mem.sides = sides.0;
    Ok(())
}

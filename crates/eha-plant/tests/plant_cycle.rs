//! Specification: following the reference, the hanging load is picked up and
//! set down once per cycle, so the high- and low-pressure chambers swap twice
//! per 5 s cycle (p_L changes sign), as in the paper's Fig. 8.

use eha_plant::{Plant, PlantParameters, ReferenceTrajectory};

/// A simple reference follower written for the test: velocity feedforward
/// (pump flow for A_p x_d'), leakage feedforward from the true load pressure,
/// and a proportional position loop on the (noise-free) measured position.
struct Follower {
    kp: f64,
    area: f64,
    ct: f64,
    dp_ka: f64,
}

impl Follower {
    fn new(p: &PlantParameters) -> Self {
        Self {
            kp: 250.0,
            area: p.piston_area,
            ct: p.leakage_coefficient,
            dp_ka: p.pump_displacement * p.control_gain,
        }
    }
    fn u(&self, xd: f64, vd: f64, y: f64, pl: f64) -> f64 {
        (self.area * vd + self.ct * pl) / self.dp_ka + self.kp * (xd - y)
    }
}

struct CycleLog {
    /// (time, new sign) of every p_L sign change with a +-0.1 MPa hysteresis.
    swaps: Vec<(f64, f64)>,
    max_abs_error: f64,
    max_pl: f64,
    min_pl: f64,
    max_tension: f64,
    max_check_flow: f64,
    min_low_pressure: f64,
}

fn run(params: PlantParameters, cycles: f64, dt: f64) -> CycleLog {
    let mut plant = Plant::new(params).unwrap();
    let reference = ReferenceTrajectory::default();
    let ctl = Follower::new(&params);
    let n = (cycles * 5.0 / dt).round() as usize;
    let mut sign = plant.outputs().load_pressure.signum();
    let mut log = CycleLog {
        swaps: Vec::new(),
        max_abs_error: 0.0,
        max_pl: f64::MIN,
        min_pl: f64::MAX,
        max_tension: 0.0,
        max_check_flow: 0.0,
        min_low_pressure: f64::MAX,
    };
    for _ in 0..n {
        let o = plant.outputs();
        let r = reference.sample(o.time);
        let u = ctl.u(r.position, r.velocity, o.measured_position, o.load_pressure);
        plant.advance(dt, u).unwrap();
        let o = plant.outputs();
        let pl = o.load_pressure;
        if sign > 0.0 && pl < -0.1e6 {
            sign = -1.0;
            log.swaps.push((o.time, sign));
        } else if sign < 0.0 && pl > 0.1e6 {
            sign = 1.0;
            log.swaps.push((o.time, sign));
        }
        if o.time > 5.0 {
            let e = o.position - reference.sample(o.time).position;
            log.max_abs_error = log.max_abs_error.max(e.abs());
            log.max_pl = log.max_pl.max(pl);
            log.min_pl = log.min_pl.min(pl);
            log.max_tension = log.max_tension.max(o.rope_tension);
            log.max_check_flow = log.max_check_flow.max(o.check_flow);
            log.min_low_pressure = log.min_low_pressure.min(o.pressure_a.min(o.pressure_b));
        }
    }
    log
}

#[test]
fn chambers_swap_twice_per_cycle_when_following_the_reference() {
    let log = run(PlantParameters::default(), 3.0, 1e-3);
    eprintln!("swaps (t, sign of p_L): {:?}", log.swaps);
    eprintln!(
        "max |e| = {:.4} m, p_L in [{:.3}, {:.3}] MPa, max rope tension {:.0} N, max make-up flow {:.3e} m^3/s, min chamber pressure {:.3} MPa",
        log.max_abs_error,
        log.min_pl / 1e6,
        log.max_pl / 1e6,
        log.max_tension,
        log.max_check_flow,
        log.min_low_pressure / 1e6
    );
    // Cycles 2 and 3 (after the start-up transient): at least two sign changes
    // each, one to positive during the rise and one to negative during the fall.
    for cycle in 1..3 {
        let t0 = cycle as f64 * 5.0;
        let in_cycle: Vec<_> = log
            .swaps
            .iter()
            .filter(|(t, _)| *t >= t0 && *t < t0 + 5.0)
            .collect();
        assert!(
            in_cycle.len() >= 2,
            "cycle {cycle}: expected >= 2 chamber swaps, got {in_cycle:?}"
        );
        assert!(in_cycle
            .iter()
            .any(|(t, s)| *s > 0.0 && (t - t0) > 0.5 && (t - t0) < 2.5));
        assert!(in_cycle
            .iter()
            .any(|(t, s)| *s < 0.0 && (t - t0) > 3.0 && (t - t0) < 5.0));
    }
    // The simple follower tracks within a few centimetres: the plant is sane.
    assert!(log.max_abs_error < 0.05, "max error {}", log.max_abs_error);
    // Load pressure swings between the slack-rope and hanging-load levels.
    assert!(log.max_pl > 1.0e6 && log.min_pl < -0.2e6);
}

#[test]
fn with_a_flushing_bleed_the_chambers_still_swap_twice_per_cycle() {
    // The harder variant: the low side sits on the make-up check valve.
    let p = PlantParameters {
        flushing_conductance: 2e-10,
        ..PlantParameters::default()
    };
    let log = run(p, 3.0, 1e-3);
    eprintln!(
        "flushing: swaps {:?}, max |e| = {:.4} m, min chamber pressure {:.3} MPa, max make-up flow {:.2e} m^3/s",
        log.swaps,
        log.max_abs_error,
        log.min_low_pressure / 1e6,
        log.max_check_flow
    );
    for cycle in 1..3 {
        let t0 = cycle as f64 * 5.0;
        let n = log
            .swaps
            .iter()
            .filter(|(t, _)| *t >= t0 && *t < t0 + 5.0)
            .count();
        assert!(n >= 2, "cycle {cycle}: {n} swaps");
    }
    assert!(log.max_check_flow > 0.0);
    assert!(log.min_low_pressure < 1.05 * p.charge_pressure);
}

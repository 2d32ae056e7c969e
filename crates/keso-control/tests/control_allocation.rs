//! The per-sample path allocates nothing: counted with a global allocator wrapper, per thread,
//! so that the test harness's own threads cannot make it fail.

use keso_control::{
    Controller, ControllerConfig, ControllerKind, Measurement, ObserverKind, Reference,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // A const-initialized Cell has no destructor: touching it never allocates, so the
    // allocator below may use it.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

// SAFETY: forwards every call unchanged to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_controller_sample_never_allocates() {
    for (controller, observer, prefilter) in [
        (ControllerKind::AdaptiveSmc, ObserverKind::Keso, None),
        (
            ControllerKind::FixedSmc,
            ObserverKind::LesoIntegratorChain,
            Some(10.0),
        ),
        (ControllerKind::Pid, ObserverKind::KesoDiscrete, None),
    ] {
        let mut cfg = ControllerConfig {
            controller,
            ..ControllerConfig::default()
        };
        cfg.observer.kind = observer;
        cfg.observer.prefilter_cutoff_hz = prefilter;
        let mut c = Controller::new(&cfg).unwrap();
        // Re-discretized for a communication step of 2 Ts (issue 11): that allocates, the
        // samples after it do not.
        c.set_period(2e-3).unwrap();
        let before = allocations();
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let y = if k == 500 { f64::NAN } else { 0.1 * t };
            let u = c.step(&Measurement {
                y,
                reference: Reference::position(0.1 * t + 1e-3),
                known_state: None,
            });
            std::hint::black_box(u);
        }
        let after = allocations();
        assert_eq!(after - before, 0, "{controller:?}/{observer:?} allocated");
    }
}

//! The per-sample path allocates nothing: counted with a global allocator wrapper.

use keso_asmc::control::{
    Controller, ControllerConfig, ControllerKind, Measurement, ObserverKind, Reference,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call unchanged to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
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
        let before = ALLOCATIONS.load(Ordering::Relaxed);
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
        let after = ALLOCATIONS.load(Ordering::Relaxed);
        assert_eq!(after - before, 0, "{controller:?}/{observer:?} allocated");
    }
}

//! Replays a recorded closed loop through keso_control on a Cortex-M, without std or a heap:
//! for each sample the recorded (y, x_ref) go into `Controller::step` with the recommended
//! configuration (`ControllerConfig::recommended()`, the KesoAsmc FMU's defaults), and u and
//! the diagnostics go out over semihosting, one line per sample, each f64 as the 16 hex digits of its bits:
//!
//!   k u position_estimate velocity_estimate acceleration_estimate disturbance_estimate
//!     sliding_variable switching_gain ticks
//!
//! `ticks` is the SysTick count the step took (QEMU with -icount: a count of instructions,
//! scripts/target.sh converts it). The run ends with a semihosting exit (status 0 on success).
#![no_std]
#![no_main]

use core::fmt::Write;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use keso_control::{Controller, ControllerConfig, Measurement, Reference};

/// (y, x_ref) per sample, little-endian f64 pairs.
static REPLAY: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/replay.bin"));

const SYST_CSR: *mut u32 = 0xE000_E010 as *mut u32;
const SYST_RVR: *mut u32 = 0xE000_E014 as *mut u32;
const SYST_CVR: *mut u32 = 0xE000_E018 as *mut u32;

fn word(bytes: &[u8]) -> f64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(bytes);
    f64::from_le_bytes(b)
}

#[entry]
fn main() -> ! {
    let Ok(mut out) = hio::hstdout() else { fail() };
    // SysTick free-running from the processor clock, counting down over 24 bits.
    // SAFETY: the SysTick registers of the Cortex-M system control space; nothing else here
    // uses them.
    unsafe {
        SYST_RVR.write_volatile(0x00FF_FFFF);
        SYST_CVR.write_volatile(0);
        SYST_CSR.write_volatile(0b101);
    }
    let Ok(mut controller) = Controller::new(&ControllerConfig::recommended()) else { fail() };
    for (k, sample) in REPLAY.chunks_exact(16).enumerate() {
        let (y, x_ref) = (word(&sample[..8]), word(&sample[8..]));
        // SAFETY: a read of the SysTick current value.
        let before = unsafe { SYST_CVR.read_volatile() };
        let u = controller.step(&Measurement {
            y,
            reference: Reference::position(x_ref),
            known_state: None,
        });
        // SAFETY: as above.
        let after = unsafe { SYST_CVR.read_volatile() };
        let ticks = before.wrapping_sub(after) & 0x00FF_FFFF;
        let d = controller.diagnostics();
        let line = writeln!(
            out,
            "{k} {:016x} {:016x} {:016x} {:016x} {:016x} {:016x} {:016x} {ticks}",
            u.to_bits(),
            d.position_estimate.to_bits(),
            d.velocity_estimate.to_bits(),
            d.acceleration_estimate.to_bits(),
            d.disturbance_estimate.to_bits(),
            d.sliding_variable.to_bits(),
            d.switching_gain.to_bits(),
        );
        if line.is_err() {
            fail();
        }
    }
    debug::exit(debug::EXIT_SUCCESS);
    loop {}
}

fn fail() -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {}
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    fail()
}

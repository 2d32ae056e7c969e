//! Specification: measurement noise of paper IV.B.2 — white Gaussian with
//! variance 1e-7 m^2 per sample plus 1e-4 sin(4 pi t) + 1e-5 sin(40 pi t);
//! seeded, switchable, bitwise reproducible; true states stay separate.

use core::f64::consts::PI;
use eha_plant::noise::splitmix64;
use eha_plant::{MeasurementNoise, NoiseParameters, Plant, PlantParameters, Xoshiro256PlusPlus};

fn white_only() -> NoiseParameters {
    NoiseParameters {
        enabled: true,
        harmonic1_amplitude: 0.0,
        harmonic2_amplitude: 0.0,
        ..NoiseParameters::default()
    }
}

#[test]
fn generators_match_their_reference_sequences() {
    let mut sm = 0u64;
    assert_eq!(splitmix64(&mut sm), 0xE220_A839_7B1D_CDAF);
    let mut x = Xoshiro256PlusPlus::from_state([1, 2, 3, 4]).unwrap();
    let expected: [u64; 10] = [
        41943041,
        58720359,
        3588806011781223,
        3591011842654386,
        9228616714210784205,
        9973669472204895162,
        14011001112246962877,
        12406186145184390807,
        15849039046786891736,
        10450023813501588000,
    ];
    for e in expected {
        assert_eq!(x.next_u64(), e);
    }
    assert!(Xoshiro256PlusPlus::from_state([0; 4]).is_none());
}

#[test]
fn white_noise_has_the_papers_variance_and_no_correlation() {
    const N: usize = 200_000;
    let mut src = MeasurementNoise::new(white_only());
    let mut xs = Vec::with_capacity(N);
    for k in 0..N {
        xs.push(src.sample(k as f64 * 1e-3));
    }
    let mean = xs.iter().sum::<f64>() / N as f64;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (N - 1) as f64;
    let lag1 = xs
        .windows(2)
        .map(|w| (w[0] - mean) * (w[1] - mean))
        .sum::<f64>()
        / ((N - 1) as f64 * var);
    let kurt = xs
        .iter()
        .map(|x| ((x - mean) / var.sqrt()).powi(4))
        .sum::<f64>()
        / N as f64;
    eprintln!("N = {N}: mean {mean:.3e} m, variance {var:.5e} m^2, lag-1 corr {lag1:.2e}, kurtosis {kurt:.3}");
    // Standard errors: mean 7.1e-7 m, variance 0.32 %, correlation 0.0022, kurtosis 0.011.
    assert!(mean.abs() < 5.0 * (1e-7f64 / N as f64).sqrt());
    assert!((var / 1e-7 - 1.0).abs() < 0.02, "variance {var}");
    assert!(lag1.abs() < 0.011);
    assert!((kurt - 3.0).abs() < 0.06, "kurtosis {kurt}");
}

#[test]
fn harmonics_have_the_papers_amplitudes_and_frequencies() {
    let p = NoiseParameters {
        enabled: true,
        white_variance: 0.0,
        ..NoiseParameters::default()
    };
    let mut src = MeasurementNoise::new(p);
    // Project 2 s (an integer number of periods of both) sampled at 1 kHz.
    let (mut c1, mut c2, mut rest) = (0.0, 0.0, 0.0);
    let n = 2000;
    for k in 0..n {
        let t = k as f64 * 1e-3;
        let y = src.sample(t);
        c1 += y * (4.0 * PI * t).sin();
        c2 += y * (40.0 * PI * t).sin();
        rest += (y - 1e-4 * (4.0 * PI * t).sin() - 1e-5 * (40.0 * PI * t).sin()).abs();
    }
    let (a1, a2) = (2.0 * c1 / n as f64, 2.0 * c2 / n as f64);
    assert!((a1 - 1e-4).abs() < 1e-12, "{a1}");
    assert!((a2 - 1e-5).abs() < 1e-12, "{a2}");
    assert!(rest < 1e-15);
}

#[test]
fn plant_output_is_true_position_plus_the_same_noise_sequence() {
    let noise = NoiseParameters {
        enabled: true,
        ..NoiseParameters::default()
    };
    let p = PlantParameters {
        noise,
        ..PlantParameters::default()
    };
    let mut plant = Plant::new(p).unwrap();
    let mut src = MeasurementNoise::new(noise);
    let mut t = 0.0;
    for k in 0..500 {
        let o = plant.outputs();
        assert_eq!(o.time, t);
        let n = src.sample(t);
        assert_eq!(o.measurement_noise.to_bits(), n.to_bits(), "sample {k}");
        assert_eq!(o.measured_position, o.position + n);
        assert_eq!(plant.measured_position(), o.measured_position);
        plant.advance(1e-3, 0.5).unwrap();
        t += 1e-3;
    }
    // A zero-length step is the same output instant: no new sample.
    let before = plant.outputs().measured_position;
    plant.advance(0.0, 0.5).unwrap();
    assert_eq!(plant.outputs().measured_position, before);
}

#[test]
fn noise_is_seeded_reproducible_and_switchable() {
    let on = |seed| PlantParameters {
        noise: NoiseParameters {
            enabled: true,
            seed,
            ..NoiseParameters::default()
        },
        ..PlantParameters::default()
    };
    let trace = |p: PlantParameters| {
        let mut plant = Plant::new(p).unwrap();
        let mut v = Vec::new();
        for _ in 0..200 {
            plant.advance(1e-3, 1.0).unwrap();
            let o = plant.outputs();
            v.push((o.measured_position.to_bits(), o.position.to_bits()));
        }
        v
    };
    let a = trace(on(7));
    assert_eq!(a, trace(on(7)));
    let b = trace(on(8));
    assert_ne!(a, b);
    // The noise never feeds back into the physics.
    assert!(a.iter().zip(&b).all(|(x, y)| x.1 == y.1));
    // Disabled: y is exactly the true position, and reset restarts the sequence.
    let off = trace(PlantParameters::default());
    assert!(off.iter().all(|(y, x)| y == x));
    let mut plant = Plant::new(on(7)).unwrap();
    plant.advance(0.1, 1.0).unwrap();
    plant.reset();
    let mut fresh = Plant::new(on(7)).unwrap();
    plant.advance(1e-3, 1.0).unwrap();
    fresh.advance(1e-3, 1.0).unwrap();
    assert_eq!(
        plant.outputs().measured_position.to_bits(),
        fresh.outputs().measured_position.to_bits()
    );
}

//! One observer bandwidth for the KESO: the knob a drive or the MATLAB ADRC block exposes,
//! mapped onto the only thing that sets the Kalman gain, Q/R (Theorem 1).
//!
//! The continuous KESO's error poles are the stable roots of the symmetric root locus
//! R D(s) D(-s) + Q b^2 = 0, with D(s) = s^2 (s^2 - a2 s - a1) the denominator of eq. (9) from
//! the disturbance's rate to y. Its constant term gives the product of the four poles'
//! magnitudes exactly: P(0)^2 = Q b^2 / R. So the bandwidth defined here, the geometric mean of
//! the pole magnitudes, is
//!
//! ```text
//! omega_o = (b^2 Q / R)^(1/8)        Q / R = omega_o^8 / b^2
//! ```
//!
//! independent of a1 and a2 (they move the poles, not their product). For the discrete KESO
//! (the Kalman gain for Ts) the relation holds for omega_o Ts << 1.

use crate::error::ConfigError;
use crate::math;
use crate::plant::NominalPlant;

/// The Q/R [V^2/(s m^2)] whose continuous KESO has the observer bandwidth `bandwidth` [rad/s]
/// (the geometric mean of its four pole magnitudes) on `plant`: omega_o^8 / b^2.
///
/// Refused: a bandwidth that is not finite, not > 0, or so large or small that Q/R overflows
/// to infinity or underflows to zero.
pub fn kalman_ratio_for_bandwidth(
    bandwidth: f64,
    plant: &NominalPlant,
) -> Result<f64, ConfigError> {
    const NAME: &str = "observer_bandwidth";
    if !bandwidth.is_finite() {
        return Err(ConfigError::NotFinite {
            name: NAME,
            value: bandwidth,
        });
    }
    if bandwidth <= 0.0 {
        return Err(ConfigError::NotPositive {
            name: NAME,
            value: bandwidth,
        });
    }
    let ratio = math::powi(bandwidth, 8) / (plant.b * plant.b);
    if !ratio.is_finite() || ratio == 0.0 {
        return Err(ConfigError::OutOfRange {
            name: NAME,
            value: bandwidth,
            reason: "Q/R = bandwidth^8 / b^2 is not a finite positive number",
        });
    }
    Ok(ratio)
}

/// The observer bandwidth [rad/s] of the continuous KESO with Q/R = `ratio` on `plant`:
/// (b^2 Q/R)^(1/8), the inverse of [`kalman_ratio_for_bandwidth`].
pub fn bandwidth_for_kalman_ratio(ratio: f64, plant: &NominalPlant) -> f64 {
    math::powf(plant.b * plant.b * ratio, 0.125)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ControllerConfig, ObserverKind};

    fn table_1() -> NominalPlant {
        ControllerConfig::default().plant.nominal().unwrap()
    }

    /// The geometric mean of the magnitudes of the error poles of the KESO built for `ratio`,
    /// from the characteristic polynomial's constant term: det(A - L C).
    fn pole_geometric_mean(ratio: f64) -> f64 {
        let config = ControllerConfig {
            observer: crate::ObserverConfig {
                kind: ObserverKind::Keso,
                process_noise_variance: ratio * 1e-9,
                measurement_noise_variance: 1e-9,
                ..ControllerConfig::default().observer
            },
            ..ControllerConfig::default()
        };
        let controller = crate::Controller::new(&config).unwrap();
        let [l1, l2, l3, l4] = controller.observer_gain();
        let p = controller.plant();
        // A - L C for x = [x1, x2, x3, d], y = x1 (eq. (9)); its determinant is the product of
        // the eigenvalues, all four with negative real parts: (+) the product of magnitudes.
        let m = nalgebra::Matrix4::new(
            -l1, 1.0, 0.0, 0.0, //
            -l2, 0.0, 1.0, 0.0, //
            -l3, p.a1, p.a2, p.b, //
            -l4, 0.0, 0.0, 0.0,
        );
        math::powf(m.determinant().abs(), 0.25)
    }

    #[test]
    fn the_bandwidth_is_the_geometric_mean_of_the_kesos_pole_magnitudes() {
        let plant = table_1();
        for bandwidth in [10.0, 30.0, 52.7, 100.0, 300.0] {
            let ratio = kalman_ratio_for_bandwidth(bandwidth, &plant).unwrap();
            let measured = pole_geometric_mean(ratio);
            assert!(
                (measured / bandwidth - 1.0).abs() < 1e-6,
                "{bandwidth} rad/s -> Q/R {ratio:e} -> poles' geometric mean {measured}"
            );
        }
    }

    #[test]
    fn the_papers_k1_tuning_is_about_53_rad_per_s() {
        // Q = 0.172, R = 1e-9 on Table 1 (the docs' tuning guide: w_eq 52.8).
        let w = bandwidth_for_kalman_ratio(0.172 / 1e-9, &table_1());
        assert!((w - 52.8).abs() < 0.05, "{w}");
        let back = kalman_ratio_for_bandwidth(w, &table_1()).unwrap();
        assert!((back / 1.72e8 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn an_impossible_bandwidth_is_a_typed_error_naming_it() {
        let plant = table_1();
        for (w, expect) in [
            (0.0, "must be > 0"),
            (-5.0, "must be > 0"),
            (f64::NAN, "finite"),
            (f64::INFINITY, "finite"),
            (1e300, "out of range"),
            (1e-300, "out of range"),
        ] {
            let e = kalman_ratio_for_bandwidth(w, &plant).unwrap_err();
            assert!(e.to_string().contains(expect), "{w}: {e}");
            assert_eq!(e.parameters().collect::<Vec<_>>(), ["observer_bandwidth"]);
        }
    }

    #[test]
    fn the_same_ratio_keeps_the_gain_whatever_q_and_r_are() {
        // Theorem 1, which the one knob rests on: Q and R scaled together give the same gain.
        let gain = |q: f64, r: f64| {
            let c = ControllerConfig {
                observer: crate::ObserverConfig {
                    process_noise_variance: q,
                    measurement_noise_variance: r,
                    ..ControllerConfig::default().observer
                },
                ..ControllerConfig::default()
            };
            crate::Controller::new(&c).unwrap().observer_gain()
        };
        let (a, b) = (gain(0.172, 1e-9), gain(17.2, 1e-7));
        for i in 0..4 {
            assert!((a[i] / b[i] - 1.0).abs() < 1e-6, "{a:?} {b:?}");
        }
    }
}

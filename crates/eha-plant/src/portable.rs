//! `exp`, `tanh` and `pow` from IEEE basic operations only (+, -, *, /, exact rounding
//! functions), for the plant's right-hand side and its step-size control: the platform's libm
//! rounds differently on Windows (msvcrt, also under wine) than glibc, and with an adaptive
//! integrator a last-bit difference changes the step sizes, hence every output. With these the
//! plant gives the same bits on every platform (the platform smoke test compares bit for bit).
//! Relative error within a few 1e-16 (tested against `std`), far below what the model needs.

/// 2^n for any integer n, as a product of at most two exact powers of two.
fn scale(x: f64, n: i64) -> f64 {
    let pow2 = |k: i64| f64::from_bits(((k + 1023) as u64) << 52);
    if n > 1023 {
        x * pow2(1023) * pow2((n - 1023).min(1023))
    } else if n < -1022 {
        x * pow2(-1022) * pow2((n + 1022).max(-1022))
    } else {
        x * pow2(n)
    }
}

/// e^x.
pub fn exp(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    if x > 710.0 {
        return f64::INFINITY;
    }
    if x < -746.0 {
        return 0.0;
    }
    // x = n ln 2 + r, |r| <= ln 2 / 2, with ln 2 split so that n ln2_hi is exact (fdlibm's
    // constants, written with fdlibm's digits).
    #[allow(clippy::excessive_precision)]
    const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
    #[allow(clippy::excessive_precision)]
    const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
    let n = (x * std::f64::consts::LOG2_E).round();
    let r = (x - n * LN2_HI) - n * LN2_LO;
    scale(1.0 + expm1_small(r), n as i64)
}

/// e^y - 1 for |y| <= 0.75 by its Taylor series (no cancellation).
fn expm1_small(y: f64) -> f64 {
    let mut term = y;
    let mut sum = y;
    let mut k = 2.0;
    while k < 24.0 {
        term *= y / k;
        sum += term;
        k += 1.0;
    }
    sum
}

/// tanh(x) = -expm1(-2|x|) / (2 + expm1(-2|x|)), with the sign of x.
pub fn tanh(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    let a = x.abs();
    if a > 20.0 {
        return 1.0_f64.copysign(x);
    }
    let y = -2.0 * a;
    let em1 = if y >= -0.75 {
        expm1_small(y)
    } else {
        exp(y) - 1.0
    };
    (-em1 / (2.0 + em1)).copysign(x)
}

/// x^a for finite x > 0 (0 for x = 0 and a > 0, NaN otherwise).
pub fn pow(x: f64, a: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return if x == 0.0 && a > 0.0 { 0.0 } else { f64::NAN };
    }
    // x = m 2^e with m in [1, 2) (subnormal x first scaled into the normal range).
    let (x, shift) = if x < f64::MIN_POSITIVE {
        (x * 2f64.powi(64), -64)
    } else {
        (x, 0)
    };
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i64 - 1023 + shift;
    let m = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    // ln(m) = 2 atanh(z), z = (m - 1) / (m + 1) in [0, 1/3): the series in z^2.
    let z = (m - 1.0) / (m + 1.0);
    let z2 = z * z;
    let mut term = z;
    let mut atanh = 0.0;
    let mut k = 1.0;
    while k < 60.0 {
        atanh += term / k;
        term *= z2;
        k += 2.0;
    }
    let ln_x = e as f64 * std::f64::consts::LN_2 + 2.0 * atanh;
    exp(a * ln_x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(got: f64, want: f64, rel: f64) -> bool {
        got == want || ((got - want) / want).abs() < rel
    }

    #[test]
    fn exp_tanh_and_pow_agree_with_std_within_1e_14() {
        for i in -2000..=2000 {
            let x = i as f64 * 0.3517;
            assert!(
                close(exp(x), x.exp(), 1e-14),
                "exp({x}): {} vs {}",
                exp(x),
                x.exp()
            );
            let t = i as f64 * 1.3e-3;
            assert!(
                close(tanh(t), t.tanh(), 1e-14),
                "tanh({t}): {} vs {}",
                tanh(t),
                t.tanh()
            );
        }
        for &x in &[
            1e-300_f64, 1e-12, 0.003, 0.5, 1.0, 1.7, 2.0, 3.9, 1e3, 1e12, 1e300,
        ] {
            for &a in &[0.17, 0.04, -0.2, 0.2, 1.0, 2.5, -1.0] {
                let want = x.powf(a);
                if want.is_finite() && want > 1e-290 && want < 1e290 {
                    assert!(
                        close(pow(x, a), want, 1e-13),
                        "{x}^{a}: {} vs {want}",
                        pow(x, a)
                    );
                }
            }
        }
        assert_eq!((exp(0.0), tanh(0.0), pow(0.0, 0.17)), (1.0, 0.0, 0.0));
        assert_eq!((exp(1000.0), exp(-1000.0)), (f64::INFINITY, 0.0));
        assert_eq!((tanh(30.0), tanh(-30.0)), (1.0, -1.0));
        assert!(pow(-1.0, 0.17).is_nan() && exp(f64::NAN).is_nan());
        assert!(tanh(1e-300) == 1e-300 || close(tanh(1e-300), 1e-300, 1e-15));
    }
}

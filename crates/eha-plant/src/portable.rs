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
    let (n, r) = reduce(x);
    scale(1.0 + expm1_reduced(r), n as i64)
}

/// ln 2 split so that n ln2_hi is exact for |n| < 2^11 (fdlibm's constants, written with
/// fdlibm's digits).
#[allow(clippy::excessive_precision)]
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
#[allow(clippy::excessive_precision)]
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;

/// x = n ln 2 + r with n an integer and |r| <= ln 2 / 2 (plus rounding).
#[inline(always)]
fn reduce(x: f64) -> (f64, f64) {
    // Round to the nearest integer by adding and removing 1.5 * 2^52 (exact for |t| < 2^51,
    // plain IEEE arithmetic: `f64::round` is a libm call on x86-64 and costs more here).
    const ROUNDER: f64 = 6_755_399_441_055_744.0;
    let n = (x * std::f64::consts::LOG2_E + ROUNDER) - ROUNDER;
    (n, (x - n * LN2_HI) - n * LN2_LO)
}

/// Terms of the Taylor series of e^r - 1 kept for |r| <= 0.35: 0.35^15 / 15! < 1e-19.
const TERMS: usize = 14;

/// 1/k! for k = 1..=TERMS, computed at compile time by exact IEEE operations (the same bits
/// on every platform).
const INVERSE_FACTORIALS: [f64; TERMS] = {
    let mut c = [0.0; TERMS];
    let mut f = 1.0;
    let mut k = 0;
    while k < TERMS {
        f *= (k + 1) as f64;
        c[k] = 1.0 / f;
        k += 1;
    }
    c
};

/// e^r - 1 for |r| <= 0.35 by its Taylor series in Horner form (no cancellation, no
/// division: the series' constant coefficients are precomputed).
#[inline(always)]
fn expm1_reduced(r: f64) -> f64 {
    let mut p = INVERSE_FACTORIALS[TERMS - 1];
    let mut k = TERMS - 1;
    while k > 0 {
        k -= 1;
        p = p * r + INVERSE_FACTORIALS[k];
    }
    p * r
}

/// e^y - 1 for finite y <= 0, accurate also near 0 (for tanh).
fn expm1_nonpositive(y: f64) -> f64 {
    let (n, r) = reduce(y);
    if n == 0.0 {
        expm1_reduced(r)
    } else {
        // |y| > 0.34 here, so e^y - 1 <= -0.29: the subtraction loses no relative accuracy.
        scale(1.0 + expm1_reduced(r), n as i64) - 1.0
    }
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
    let em1 = expm1_nonpositive(-2.0 * a);
    (-em1 / (2.0 + em1)).copysign(x)
}

/// Terms of the series of atanh(z)/z kept in [`ln`]: |z| <= 0.1716, so the next term,
/// z^22 / 23, is below 1e-18.
const ATANH_TERMS: usize = 11;

/// 1/(2k+1) for k = 0..ATANH_TERMS, at compile time.
const INVERSE_ODDS: [f64; ATANH_TERMS] = {
    let mut c = [0.0; ATANH_TERMS];
    let mut k = 0;
    while k < ATANH_TERMS {
        c[k] = 1.0 / (2 * k + 1) as f64;
        k += 1;
    }
    c
};

/// ln(x): -inf for x = 0, NaN for x < 0, NaN or +inf.
pub fn ln(x: f64) -> f64 {
    if x == 0.0 {
        return f64::NEG_INFINITY;
    }
    if !(x > 0.0 && x.is_finite()) {
        return f64::NAN;
    }
    // x = m 2^e with m in [1, 2) (subnormal x first scaled into the normal range).
    let (x, shift) = if x < f64::MIN_POSITIVE {
        (x * 2f64.powi(64), -64)
    } else {
        (x, 0)
    };
    let bits = x.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as i64 - 1023 + shift;
    let mut m = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    // Then m in [sqrt(1/2), sqrt(2)) (halving is exact), so |z| <= 0.1716 below.
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    // ln(m) = 2 atanh(z), z = (m - 1) / (m + 1): atanh(z) = z (1 + z^2/3 + z^4/5 + ...).
    let z = (m - 1.0) / (m + 1.0);
    let z2 = z * z;
    let mut series = INVERSE_ODDS[ATANH_TERMS - 1];
    let mut k = ATANH_TERMS - 1;
    while k > 0 {
        k -= 1;
        series = series * z2 + INVERSE_ODDS[k];
    }
    let e = e as f64;
    e * LN2_HI + (2.0 * z * series + e * LN2_LO)
}

/// x^a for finite x > 0 (0 for x = 0 and a > 0, NaN otherwise).
pub fn pow(x: f64, a: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return if x == 0.0 && a > 0.0 { 0.0 } else { f64::NAN };
    }
    exp(a * ln(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(got: f64, want: f64, rel: f64) -> bool {
        got == want || ((got - want) / want).abs() < rel
    }

    #[test]
    fn exp_and_tanh_agree_with_std_within_1e_15_and_pow_within_1e_13() {
        for i in -2000..=2000 {
            let x = i as f64 * 0.3517;
            assert!(
                close(exp(x), x.exp(), 1e-15),
                "exp({x}): {} vs {}",
                exp(x),
                x.exp()
            );
            let t = i as f64 * 1.3e-3;
            assert!(
                close(tanh(t), t.tanh(), 1e-15),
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
        for i in 1..=4000 {
            let x = i as f64 * 0.0137;
            assert!(
                (ln(x) - x.ln()).abs() <= 1e-15 * x.ln().abs().max(1.0),
                "ln({x}): {} vs {}",
                ln(x),
                x.ln()
            );
        }
        assert_eq!(
            (ln(1.0), ln(0.0), ln(1e-310).round()),
            (0.0, f64::NEG_INFINITY, -714.0)
        );
        assert!(ln(-1.0).is_nan() && ln(f64::INFINITY).is_nan());
        assert_eq!((exp(0.0), tanh(0.0), pow(0.0, 0.17)), (1.0, 0.0, 0.0));
        assert_eq!((exp(1000.0), exp(-1000.0)), (f64::INFINITY, 0.0));
        assert_eq!((tanh(30.0), tanh(-30.0)), (1.0, -1.0));
        assert!(pow(-1.0, 0.17).is_nan() && exp(f64::NAN).is_nan());
        assert!(tanh(1e-300) == 1e-300 || close(tanh(1e-300), 1e-300, 1e-15));
    }
}

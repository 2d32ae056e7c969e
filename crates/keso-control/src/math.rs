//! The scalar functions beyond + - * / of the control core, in one place: the set-up's powers
//! and roots (bandwidths, filter coefficients, the Riccati solver's determinant scaling, the
//! matrix exponential's choice of degree, eigenvalue moduli).
//!
//! With std they are std's (the platform's C library for `pow` and `hypot`); without std they
//! come from `libm` (a portable Rust port of musl's). The per-sample path needs none of them.
//! `sqrt` and `ceil` are exact everywhere (IEEE 754) and `powi` is the same repeated squaring
//! in both builds; `powf`, `log2` and `hypot` may differ in the last bit between the two.

/// Square root, correctly rounded.
#[cfg(feature = "std")]
pub fn sqrt(x: f64) -> f64 {
    x.sqrt()
}

#[cfg(not(feature = "std"))]
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}

/// sqrt(x^2 + y^2) without undue overflow.
#[cfg(feature = "std")]
pub fn hypot(x: f64, y: f64) -> f64 {
    x.hypot(y)
}

#[cfg(not(feature = "std"))]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// The least integer >= x (exact).
#[cfg(feature = "std")]
pub fn ceil(x: f64) -> f64 {
    x.ceil()
}

#[cfg(not(feature = "std"))]
pub fn ceil(x: f64) -> f64 {
    libm::ceil(x)
}

/// Base-2 logarithm.
#[cfg(feature = "std")]
pub fn log2(x: f64) -> f64 {
    x.log2()
}

#[cfg(not(feature = "std"))]
pub fn log2(x: f64) -> f64 {
    libm::log2(x)
}

/// x^y.
#[cfg(feature = "std")]
pub fn powf(x: f64, y: f64) -> f64 {
    x.powf(y)
}

#[cfg(not(feature = "std"))]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// x^n by repeated squaring, the algorithm of compiler-rt's `__powidf2` that `f64::powi` calls
/// (so the result is the same bits as std's `powi`): r *= x for each set bit of |n|, x *= x
/// between bits, 1/r for a negative n.
pub fn powi(x: f64, n: i32) -> f64 {
    let mut base = x;
    let mut exponent = n;
    let mut result = 1.0;
    loop {
        if exponent & 1 != 0 {
            result *= base;
        }
        exponent /= 2;
        if exponent == 0 {
            break;
        }
        base *= base;
    }
    if n < 0 {
        1.0 / result
    } else {
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powi_gives_the_bits_of_std_powi() {
        for &x in &[
            0.3,
            1.7,
            2.0 * core::f64::consts::PI * 17.0,
            100.0,
            1e-3,
            -2.5,
        ] {
            for n in -9..=9 {
                assert_eq!(powi(x, n).to_bits(), x.powi(n).to_bits(), "{x}^{n}");
            }
        }
    }

    #[test]
    fn sqrt_is_correctly_rounded_like_std() {
        for &x in &[2.0, 3.0, 1e-9, 12345.678, 0.172] {
            assert_eq!(sqrt(x).to_bits(), x.sqrt().to_bits());
        }
    }
}

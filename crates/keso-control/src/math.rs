//! The scalar functions beyond + - * / of the control core, in one place: the set-up's powers
//! and roots (bandwidths, filter coefficients, the Riccati solver's determinant scaling, the
//! matrix exponential's choice of degree, eigenvalue moduli).
//!
//! They come from `libm` (a portable Rust port of musl's) with std and without, so a
//! controller built for the FMUs and one built for a Cortex-M compute the same bits (and Linux,
//! Windows and aarch64 do not each bring their own C library's rounding). The per-sample path
//! needs none of them. `powi` is the repeated squaring of std's `powi`.

/// Square root, correctly rounded.
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}

/// sqrt(x^2 + y^2) without undue overflow.
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// The least integer >= x (exact).
pub fn ceil(x: f64) -> f64 {
    libm::ceil(x)
}

/// Base-2 logarithm.
pub fn log2(x: f64) -> f64 {
    libm::log2(x)
}

/// x^y.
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

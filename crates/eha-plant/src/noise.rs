//! Measurement noise on the displacement output (paper Section IV.B.2, Fig. 5).
//!
//! The measured displacement is
//!
//! ```text
//! y(t_k) = x_p(t_k) + n_k + 1e-4 sin(4 pi t_k) + 1e-5 sin(40 pi t_k)      [m]
//! ```
//!
//! where `n_k` is a zero-mean Gaussian white sequence with variance
//! `white_variance` (default 1e-7 m^2, i.e. a standard deviation of 0.316 mm),
//! drawn **once per output sample instant** `t_k` (per call of
//! [`crate::Plant::advance`] with `dt > 0`). The variance is therefore a
//! per-sample variance and does not depend on the sample period. If the sample
//! period is `Ts`, this discrete sequence is what a continuous white noise of
//! two-sided power spectral density `S = white_variance * Ts` [m^2 s] gives after
//! ideal averaging over one sample period; a continuous-time Kalman design
//! (the paper's eq. (10)) should use `R = white_variance * Ts` if it wants the
//! continuous intensity, or `white_variance` as the variance of a sampled
//! measurement.
//!
//! The random numbers come from xoshiro256++ (Blackman and Vigna) seeded through
//! SplitMix64, written here so that the generator state is four `u64` words that
//! can be exported and restored exactly. The integer stream is portable; the
//! Gaussian transform (Box-Muller, one value per pair, the second discarded so no
//! spare value needs saving) uses `ln`, `sqrt` and `cos` of the platform's math
//! library, so the samples are bitwise reproducible for the same build target.

use core::f64::consts::PI;

/// SplitMix64 step: used to expand a 64-bit seed into the xoshiro state.
#[inline]
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256++ pseudo-random generator (256-bit state, period 2^256 - 1).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Xoshiro256PlusPlus {
    s: [u64; 4],
}

impl Xoshiro256PlusPlus {
    /// Seeds the four state words from `seed` by SplitMix64 (never all zero).
    pub fn from_seed(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Self { s }
    }

    /// Restores a generator from its raw state. Returns `None` for the all-zero
    /// state, which xoshiro can never leave.
    pub fn from_state(s: [u64; 4]) -> Option<Self> {
        if s == [0; 4] {
            None
        } else {
            Some(Self { s })
        }
    }

    /// The raw state words.
    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform sample in (0, 1] with 53 random bits.
    #[inline]
    pub fn next_open01(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal sample (Box-Muller, cosine branch).
    #[inline]
    pub fn next_standard_normal(&mut self) -> f64 {
        let u1 = self.next_open01();
        let u2 = self.next_open01();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

/// Settings of the measurement noise (paper Section IV.B.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseParameters {
    /// Master switch. `false` makes the measured output equal the true position.
    /// Default `false`: the paper's noise-free scenarios (IV.B.1, IV.C) are the
    /// reference; switch on for IV.B.2 and IV.D.
    pub enabled: bool,
    /// Per-sample variance of the white Gaussian part [m^2]. Paper: 1e-7.
    pub white_variance: f64,
    /// Amplitude of the first harmonic \[m\]. Paper: 1e-4 (in 1e-4 sin(4 pi t)).
    pub harmonic1_amplitude: f64,
    /// Frequency of the first harmonic \[Hz\]. Paper: 2 Hz (4 pi rad/s).
    pub harmonic1_frequency: f64,
    /// Amplitude of the second harmonic \[m\]. Paper: 1e-5 (in 1e-5 sin(40 pi t)).
    pub harmonic2_amplitude: f64,
    /// Frequency of the second harmonic \[Hz\]. Paper: 20 Hz (40 pi rad/s).
    pub harmonic2_frequency: f64,
    /// Seed of the white-noise generator (SplitMix64-expanded into xoshiro256++).
    pub seed: u64,
}

impl Default for NoiseParameters {
    fn default() -> Self {
        Self {
            enabled: false,
            white_variance: 1e-7,
            harmonic1_amplitude: 1e-4,
            harmonic1_frequency: 2.0,
            harmonic2_amplitude: 1e-5,
            harmonic2_frequency: 20.0,
            seed: 0x4B45_534F_2024_0001,
        }
    }
}

impl NoiseParameters {
    /// The deterministic harmonic part at time `t` \[s\] (0 if disabled).
    #[inline]
    pub fn harmonic(&self, t: f64) -> f64 {
        if !self.enabled {
            return 0.0;
        }
        self.harmonic1_amplitude * (2.0 * PI * self.harmonic1_frequency * t).sin()
            + self.harmonic2_amplitude * (2.0 * PI * self.harmonic2_frequency * t).sin()
    }

    /// Draws the white part of one sample (0 if disabled; the generator is
    /// advanced only when enabled).
    #[inline]
    pub fn draw_white(&self, rng: &mut Xoshiro256PlusPlus) -> f64 {
        if !self.enabled || self.white_variance == 0.0 {
            return 0.0;
        }
        self.white_variance.sqrt() * rng.next_standard_normal()
    }
}

/// A stand-alone noise source: the same generator and formula the plant uses,
/// for users (and tests) that want the noise sequence without the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementNoise {
    params: NoiseParameters,
    rng: Xoshiro256PlusPlus,
}

impl MeasurementNoise {
    /// New source seeded with `params.seed`.
    pub fn new(params: NoiseParameters) -> Self {
        Self {
            rng: Xoshiro256PlusPlus::from_seed(params.seed),
            params,
        }
    }

    /// Noise value (white + harmonic) of the next sample, taken at time `t` \[s\].
    pub fn sample(&mut self, t: f64) -> f64 {
        self.params.draw_white(&mut self.rng) + self.params.harmonic(t)
    }

    /// Generator state, for exact save and restore.
    pub fn rng(&self) -> &Xoshiro256PlusPlus {
        &self.rng
    }
}

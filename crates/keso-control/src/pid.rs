//! The PID baseline of Section IV.D.2 (k_p = 62, k_i = 3900, k_d = 0.61) on the measured
//! displacement, with a filtered derivative and back-calculation anti-windup.

use super::config::PidConfig;
use super::error::{non_negative, positive, ConfigError};

impl PidConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        non_negative("pid_proportional", self.proportional)?;
        non_negative("pid_integral", self.integral)?;
        non_negative("pid_derivative", self.derivative)?;
        positive("pid_derivative_filter_time", self.derivative_filter_time)?;
        positive("pid_anti_windup_time", self.anti_windup_time)?;
        Ok(())
    }
}

/// Discrete PID: u = k_p e + I + D with e = x_d - y.
///
/// The derivative k_d s / (T_f s + 1) is discretized by backward Euler (stable for any T_f).
/// The integral is advanced after the command is limited, by back-calculation:
/// I += Ts (k_i e + (u_applied - u_unlimited) / T_t), so under saturation it stops growing
/// and unwinds with time constant T_t instead of accumulating error it cannot act on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    config: PidConfig,
    period: f64,
    integral: f64,
    derivative: f64,
    previous_error: f64,
    has_previous: bool,
    error: f64,
}

/// Number of f64 words of [`Pid`]'s dynamic state.
pub const PID_STATE_LEN: usize = 5;

impl Pid {
    pub fn new(config: &PidConfig, period: f64) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config: *config,
            period,
            integral: 0.0,
            derivative: 0.0,
            previous_error: 0.0,
            has_previous: false,
            error: 0.0,
        })
    }

    /// The unlimited command for tracking error `error` = x_d - y.
    #[inline]
    pub fn command(&mut self, error: f64) -> f64 {
        let c = &self.config;
        let increment = if self.has_previous {
            error - self.previous_error
        } else {
            0.0
        };
        self.derivative = (c.derivative_filter_time * self.derivative + c.derivative * increment)
            / (c.derivative_filter_time + self.period);
        self.previous_error = error;
        self.has_previous = true;
        self.error = error;
        c.proportional * error + self.integral + self.derivative
    }

    /// Advance the integral once the applied (limited) command is known.
    #[inline]
    pub fn integrate(&mut self, unlimited: f64, applied: f64) {
        let c = &self.config;
        self.integral +=
            self.period * (c.integral * self.error + (applied - unlimited) / c.anti_windup_time);
    }

    /// The integral term I [V].
    pub fn integral(&self) -> f64 {
        self.integral
    }

    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.has_previous = false;
        self.error = 0.0;
    }

    /// Skip derivative pairing across an interruption (fault).
    pub fn interrupt(&mut self) {
        self.has_previous = false;
    }

    pub fn export(&self) -> [f64; PID_STATE_LEN] {
        [
            self.integral,
            self.derivative,
            self.previous_error,
            f64::from(u8::from(self.has_previous)),
            self.error,
        ]
    }

    pub fn import(&mut self, w: [f64; PID_STATE_LEN]) {
        self.integral = w[0];
        self.derivative = w[1];
        self.previous_error = w[2];
        self.has_previous = w[3] != 0.0;
        self.error = w[4];
    }
}

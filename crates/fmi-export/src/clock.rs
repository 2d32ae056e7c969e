//! Sample instants of a sampled-data model inside arbitrary communication steps.
//!
//! Sample k is at `t_k = t0 + k * Ts` (computed by multiplication, never by accumulation).
//! A communication step from `t` to `t + h` runs every sample with
//! `t_k < t + h - tol`, `tol = SAMPLE_TOLERANCE * Ts`, that has not run yet. So a sample at
//! (or within `tol` of) a communication point `t` belongs to the step that *starts* at `t` and
//! uses the inputs set at `t`; each sample runs exactly once whatever the step sizes; a step
//! shorter than Ts may run none.
#![forbid(unsafe_code)]

/// Fraction of the sample period within which an instant counts as on a communication point.
pub const SAMPLE_TOLERANCE: f64 = 1e-6;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleClock {
    t0: f64,
    period: f64,
    next: u64,
}

impl SampleClock {
    /// First sample at `t0`, then every `period` (> 0, checked by the caller).
    pub fn new(t0: f64, period: f64) -> Self {
        Self {
            t0,
            period,
            next: 0,
        }
    }

    /// Rebuild from saved parts.
    pub fn from_parts(t0: f64, period: f64, next: u64) -> Self {
        Self { t0, period, next }
    }

    pub fn t0(&self) -> f64 {
        self.t0
    }
    pub fn period(&self) -> f64 {
        self.period
    }
    /// Index of the next sample to run (= number of samples run so far).
    pub fn next_index(&self) -> u64 {
        self.next
    }
    /// Time of the next sample to run.
    pub fn next_time(&self) -> f64 {
        self.t0 + self.next as f64 * self.period
    }

    /// If a sample is due before `end` (the end of the current communication step), return
    /// its time and count it as run.
    #[inline]
    pub fn take_due(&mut self, end: f64) -> Option<f64> {
        let t = self.next_time();
        if t < end - SAMPLE_TOLERANCE * self.period {
            self.next += 1;
            Some(t)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(clock: &mut SampleClock, t: f64, h: f64) -> Vec<u64> {
        let mut ran = Vec::new();
        while clock.take_due(t + h).is_some() {
            ran.push(clock.next_index() - 1);
        }
        ran
    }

    #[test]
    fn a_step_of_one_period_runs_the_sample_at_its_start() {
        let mut c = SampleClock::new(0.0, 1e-3);
        assert_eq!(run(&mut c, 0.0, 1e-3), vec![0]);
        assert_eq!(run(&mut c, 1e-3, 1e-3), vec![1]);
    }

    #[test]
    fn a_step_of_ten_periods_runs_ten_samples() {
        let mut c = SampleClock::new(0.0, 1e-3);
        assert_eq!(run(&mut c, 0.0, 1e-2), (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn steps_of_a_third_period_run_each_sample_once_in_the_step_that_starts_at_it() {
        let mut c = SampleClock::new(0.0, 1e-3);
        let h = 1e-3 / 3.0;
        let mut t = 0.0;
        let mut all = Vec::new();
        for i in 0..30 {
            let ran = run(&mut c, t, h);
            if i % 3 == 0 {
                assert_eq!(ran.len(), 1, "step {i} from {t}");
            } else {
                assert!(ran.is_empty(), "step {i} from {t} ran {ran:?}");
            }
            all.extend(ran);
            t += h;
        }
        assert_eq!(all, (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn accumulated_rounding_in_the_communication_points_does_not_skip_or_repeat_a_sample() {
        // 0.1 is not exact in binary; 1000 additions drift by ~1e-14, far below the tolerance.
        let mut c = SampleClock::new(0.0, 0.1);
        let mut t = 0.0;
        let mut n = 0;
        for _ in 0..1000 {
            n += run(&mut c, t, 0.1).len();
            t += 0.1;
        }
        assert_eq!(n, 1000);
    }
}

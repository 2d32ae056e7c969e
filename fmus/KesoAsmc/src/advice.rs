//! What KesoAsmc says about a sample beyond the sampling: the warning of a fault episode and
//! the diagnostics advisor's findings (`keso_control::advisor`) as log messages naming the
//! FMU's variables (the book's page `docs/src/guide/diagnostics.md`, "The diagnostics
//! advisor").
#![forbid(unsafe_code)]

use fmi_export::model::Values;
use keso_control::advisor::{Advisor, AdvisorLimits, Finding, Observation, ADVISOR_HYSTERESIS};
use keso_control::Controller;

use crate::model::{
    ADVISOR_ENABLED, ADVISOR_FRACTION, ADVISOR_GAIN_TIME, ADVISOR_OBSERVER_ERROR, ADVISOR_STROKE,
    DDDX_REF, DDX_REF, DX_REF, OBSERVE_ONLY, REFERENCE_SOURCE, SIGNAL_LIMIT, U, USE_KNOWN_STATE,
    U_APPLIED, X1_TRUE, X2_TRUE, X3_TRUE, X_REF, Y,
};
use crate::sampling::Said;

/// The warning of a fault episode's first sample: which inputs are bad and what happens.
#[cold]
#[inline(never)]
pub(crate) fn fault_message(values: &Values) -> String {
    let limit = values[SIGNAL_LIMIT];
    let mut bad: Vec<String> = Vec::new();
    let mut inputs = vec![("y", values[Y]), ("x_ref", values[X_REF])];
    if values[OBSERVE_ONLY] {
        inputs.push(("u_applied", values[U_APPLIED]));
    }
    if values[REFERENCE_SOURCE] == 2 {
        inputs.extend([
            ("dx_ref", values[DX_REF]),
            ("ddx_ref", values[DDX_REF]),
            ("dddx_ref", values[DDDX_REF]),
        ]);
    }
    if values[USE_KNOWN_STATE] {
        inputs.extend([
            ("x1_true", values[X1_TRUE]),
            ("x2_true", values[X2_TRUE]),
            ("x3_true", values[X3_TRUE]),
        ]);
    }
    for (name, x) in inputs {
        if !(x.is_finite() && x.abs() <= limit) {
            bad.push(format!("`{name}` = {x}"));
        }
    }
    format!(
        "faulty input signal ({}; non-finite or beyond signalLimit = {limit}): u held at {}, \
         `fault` raised; not reported again until the signals are good",
        if bad.is_empty() {
            "an input".to_string()
        } else {
            bad.join(", ")
        },
        values[U]
    )
}

/// The advisor's limits as the `advisor*` parameters in `values` set them.
pub(crate) fn advisor_limits(values: &Values) -> AdvisorLimits {
    AdvisorLimits {
        gain_time: values[ADVISOR_GAIN_TIME],
        fraction: values[ADVISOR_FRACTION],
        stroke: values[ADVISOR_STROKE],
        observer_error: values[ADVISOR_OBSERVER_ERROR],
    }
}

/// After the sample at `t` closing the interval `dt` (outputs written to `values`): the
/// advisor's findings that start at it as warnings, to `said` (formatted only then).
pub(crate) fn advise(
    advisor: &mut Advisor,
    values: &Values,
    c: &Controller,
    t: f64,
    dt: f64,
    said: &mut Said,
) {
    if !values[ADVISOR_ENABLED] {
        return;
    }
    let seen = Observation {
        time: t,
        interval: dt,
        y: values[Y],
        x_ref: values[X_REF],
        driving: !values[OBSERVE_ONLY],
    };
    let limits = advisor_limits(values);
    advisor.observe(c, &seen, &limits, |f| said.warn(message(&f, c, &limits)));
}

/// A finding of the advisor as the warning that names the FMU variables to check (out of
/// the per-sample path: formatted only when an episode starts).
#[cold]
#[inline(never)]
fn message(finding: &Finding, c: &Controller, limits: &AdvisorLimits) -> String {
    let config = c.config();
    let u_max = config.limits.max_command;
    let fraction = limits.fraction;
    match *finding {
        Finding::GainAtMax { since, held } => format!(
            "advisor: `k_s` has been at `k_max` = {} m/s3 for {held} s (since t = {since} s; \
             `advisorGainTime` = {} s): the adaptive switching gain asks for more than it \
             may have, so the disturbance it has to reject is larger than the model expects \
             (plant model `A_p`, `D_p`, `m_p`, `beta_e`, `V_c`, `K_a` or the units or sign of \
             `y` and `u` wrong?), or `k_max` is too low; not reported again until `k_s` \
             leaves `k_max`",
            config.adaptation.max_gain, limits.gain_time
        ),
        Finding::Saturated { fraction: measure } => format!(
            "advisor: `u` has been saturated (`saturated`; at `u_max` = {u_max} V or its \
             rate limit `du_max`) for {:.0} % of the last second (`advisorFraction` = {}): \
             a plant model, unit or sign mismatch (is `u` connected with the plant's sign, \
             `y` in metres?) or a reference faster than the actuator; not reported again \
             until it has been below {:.0} % for a while",
            100.0 * measure,
            fraction,
            100.0 * ADVISOR_HYSTERESIS * fraction
        ),
        Finding::DisturbanceAtLimit {
            disturbance: d,
            fraction: measure,
        } => format!(
            "advisor: `d_hat` = {d} V has been at +-`u_max` = {u_max} V for {:.0} % of the \
             last second (`advisorFraction` = {}): the observer attributes the whole command \
             range to a disturbance, which means a plant model mismatch (`A_p`, `D_p`, \
             `m_p`, `beta_e`, `V_c`, `K_a`), a unit mismatch of `y`, or `u` acting on the \
             plant with the opposite sign; not reported again until it has been below {:.0} \
             % for a while",
            100.0 * measure,
            fraction,
            100.0 * ADVISOR_HYSTERESIS * fraction
        ),
        Finding::BeyondStroke {
            position: y,
            reference: x_ref,
        } => format!(
            "advisor: `y` = {y} m, `x_ref` = {x_ref} m: beyond the plausible stroke \
             +-`advisorStroke` = {} m; positions are in metres (a stroke given in \
             millimetres is 1000 times too large): scale the signal by 0.001 (or raise \
             `advisorStroke` for a longer actuator); not reported again until both are \
             within it",
            limits.stroke
        ),
        Finding::ObserverError {
            error,
            fraction: measure,
        } => format!(
            "advisor: the observer's output error `y` - `x1_hat` = {error} m has been beyond \
             `advisorObserverError` = {} m for {:.0} % of the last second \
             (`advisorFraction` = {}): the observer cannot follow `y`, a plant model \
             mismatch (`A_p`, `D_p`, `m_p`, `beta_e`, `V_c`, `K_a`), `u_applied`/`u` not \
             the command the plant gets, or `R`, `Q`, `w0` far off; not reported again until \
             it has been below {:.0} % for a while",
            limits.observer_error,
            100.0 * measure,
            fraction,
            100.0 * ADVISOR_HYSTERESIS * fraction
        ),
    }
}

//! `preset`: named sets of values for the parameters that the design study and the paper set
//! differently (`Default`: the declared start values; `Paper`: the paper's printed settings;
//! `Legacy`: the values before the design study, `keso_control::ControllerConfig::default()`).
//!
//! The rule does not depend on the order of the sets, because importers differ there (Simulink
//! and Amesim set every parameter at initialization, often in value-reference order, which
//! would silently undo a preset applied at its own set): a covered parameter whose value is
//! its declared start takes the preset's value, one set to any other value keeps it. The
//! preset is applied whenever the controller is built from the variables ([`resolved`]), so
//! the value store keeps what the importer set.
#![forbid(unsafe_code)]

use std::borrow::Cow;

use fmi_export::model::{F64Var, Values};

use crate::model::{
    enums, BOUNDARY_LAYER, BOUNDARY_LAYER_PERIODS, K_B, K_MAX, K_MIN, LAMBDA, LAMBDA_AC, LAMBDA_KS,
    MODEL_INFO, PRESET, Q, R, UNCERTAINTY_ESTIMATE, W_REF, W_S,
};

/// The values a preset gives the parameters it covers (the same fields for every preset).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PresetValues {
    /// `boundaryLayer` [m/s^2] (0: sgn as printed, eq. (15)).
    pub boundary_layer: f64,
    /// `boundaryLayerPeriods` (0: no scaled layer).
    pub boundary_layer_periods: f64,
    /// `uncertaintyEstimate` of k_s0, eq. (19).
    pub uncertainty_estimate: enums::UncertaintyEstimate,
    /// `lambda` [1/s] of eq. (14) (0: from the nominal model, surfacePerMode sqrt(-a1)).
    pub lambda: f64,
    /// `Q` of eq. (9).
    pub q: f64,
    /// `R` of eq. (9) [m^2].
    pub r: f64,
    /// `k_b` of eq. (19) [m/s^3].
    pub k_b: f64,
    /// `k_min` [m/s^3].
    pub k_min: f64,
    /// `lambda_ks` of eq. (20) [m/s^4].
    pub lambda_ks: f64,
    /// `lambda_ac` of eq. (20) [1/s].
    pub lambda_ac: f64,
    /// `k_max` [m/s^3].
    pub k_max: f64,
    /// `w_s` [rad/s], the sliding-rate estimate's differentiator.
    pub w_s: f64,
    /// `w_ref` [rad/s], the reference differentiator.
    pub w_ref: f64,
}

/// `Paper`: what Lao & Chen print (Section IV.B: Q = 0.17, printed rounded, 0.172 reproduces
/// K1, with R = 1e-9; Section IV.C: sgn, k_b = 200, lambda_ks = 100, lambda_ac = 30; Section
/// IV.D.2: k_max = 8000). What the paper does not print is `Legacy`'s: lambda = 40 rad/s, the
/// sliding-rate estimate of (19) with w_s = 100 rad/s, k_min = k_b, w_ref = 500 rad/s.
pub const PAPER: PresetValues = PresetValues {
    boundary_layer: 0.0,
    ..LEGACY
};

/// `Legacy`: the values before the design study (`ControllerConfig::default()`), so that a
/// model built with them keeps its numbers.
pub const LEGACY: PresetValues = PresetValues {
    boundary_layer: 0.5,
    boundary_layer_periods: 0.0,
    uncertainty_estimate: enums::UncertaintyEstimate::SlidingRate,
    lambda: 40.0,
    q: 0.172,
    r: 1e-9,
    k_b: 200.0,
    k_min: 200.0,
    lambda_ks: 100.0,
    lambda_ac: 30.0,
    k_max: 8000.0,
    w_s: 100.0,
    w_ref: 500.0,
};

impl PresetValues {
    /// The covered Float64 parameters with this preset's values.
    fn floats(&self) -> [(F64Var, f64); 12] {
        [
            (BOUNDARY_LAYER, self.boundary_layer),
            (BOUNDARY_LAYER_PERIODS, self.boundary_layer_periods),
            (LAMBDA, self.lambda),
            (Q, self.q),
            (R, self.r),
            (K_B, self.k_b),
            (K_MIN, self.k_min),
            (LAMBDA_KS, self.lambda_ks),
            (LAMBDA_AC, self.lambda_ac),
            (K_MAX, self.k_max),
            (W_S, self.w_s),
            (W_REF, self.w_ref),
        ]
    }

    /// `Default`'s values: the declared start values of KesoAsmc.toml.
    pub fn declared() -> Self {
        let start = Values::start(&MODEL_INFO);
        let estimate = enums::UncertaintyEstimate::from_value(start[UNCERTAINTY_ESTIMATE])
            .expect("the declared start of uncertaintyEstimate is an item");
        Self {
            boundary_layer: start[BOUNDARY_LAYER],
            boundary_layer_periods: start[BOUNDARY_LAYER_PERIODS],
            uncertainty_estimate: estimate,
            lambda: start[LAMBDA],
            q: start[Q],
            r: start[R],
            k_b: start[K_B],
            k_min: start[K_MIN],
            lambda_ks: start[LAMBDA_KS],
            lambda_ac: start[LAMBDA_AC],
            k_max: start[K_MAX],
            w_s: start[W_S],
            w_ref: start[W_REF],
        }
    }

    /// The values of `preset`.
    pub fn of(preset: enums::Preset) -> Self {
        match preset {
            enums::Preset::Default => Self::declared(),
            enums::Preset::Paper => PAPER,
            enums::Preset::Legacy => LEGACY,
        }
    }
}

/// `values` with the selected preset applied: every covered parameter still at its declared
/// start takes the preset's value (`Default` changes nothing; an unknown `preset` value is
/// left for [`crate::model::Parameters::from_values`] to refuse).
pub fn resolved(values: &Values) -> Cow<'_, Values> {
    let preset = match enums::Preset::from_value(values[PRESET]) {
        None | Some(enums::Preset::Default) => return Cow::Borrowed(values),
        Some(p) => PresetValues::of(p),
    };
    let start = PresetValues::declared();
    let mut out = values.clone();
    for ((var, value), (_, declared)) in preset.floats().into_iter().zip(start.floats()) {
        // Bitwise: a value set to the start's own bits is "not set"; -0.0 is a set value.
        if out[var].to_bits() == declared.to_bits() {
            out[var] = value;
        }
    }
    if out[UNCERTAINTY_ESTIMATE] == start.uncertainty_estimate.value() {
        out[UNCERTAINTY_ESTIMATE] = preset.uncertainty_estimate.value();
    }
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{config_from, vr, KesoAsmcModel};
    use fmi_export::instance::Instance;
    use fmi_export::model::{Causality, Start};
    use keso_control::{ControllerConfig, SwitchingFunction, UncertaintyEstimate};

    fn with_preset(preset: enums::Preset) -> Values {
        let mut values = Values::start(&MODEL_INFO);
        values[PRESET] = preset.value();
        values
    }

    #[test]
    fn default_is_the_declared_start_values_and_changes_nothing() {
        assert_eq!(
            PresetValues::of(enums::Preset::Default),
            PresetValues::declared()
        );
        let values = with_preset(enums::Preset::Default);
        assert!(matches!(resolved(&values), Cow::Borrowed(_)));
    }

    #[test]
    fn legacy_gives_the_control_cores_defaults() {
        let values = with_preset(enums::Preset::Legacy);
        assert_eq!(config_from(&values).unwrap(), ControllerConfig::default());
    }

    #[test]
    fn paper_is_the_papers_printed_settings_and_legacy_for_the_rest() {
        let c = config_from(&with_preset(enums::Preset::Paper)).unwrap();
        assert_eq!(c.switching, SwitchingFunction::Sign);
        let (o, a) = (c.observer, c.adaptation);
        assert_eq!(
            (o.process_noise_variance, o.measurement_noise_variance),
            (0.172, 1e-9)
        );
        assert_eq!(
            (
                a.base_gain,
                a.rate_constant,
                a.rate_proportional,
                a.max_gain
            ),
            (200.0, 100.0, 30.0, 8000.0)
        );
        assert_eq!(a.uncertainty_estimate, UncertaintyEstimate::SlidingRate);
        let legacy = ControllerConfig::default();
        assert_eq!(
            ControllerConfig {
                switching: legacy.switching,
                ..c
            },
            legacy
        );
    }

    /// An instance with `sets` applied in their order, then initialized.
    fn initialized(sets: &[(u32, Start)]) -> Instance<KesoAsmcModel> {
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        for &(vr, value) in sets {
            match value {
                Start::Float64(x) => i.set_float64(&[vr], &[x]).unwrap(),
                Start::Int64(x) => i.set_int64(&[vr], &[x]).unwrap(),
                Start::Boolean(x) => i.set_boolean(&[vr], &[x]).unwrap(),
            };
        }
        i.enter_initialization_mode(None, 0.0, None).unwrap();
        i.exit_initialization_mode().unwrap();
        i
    }

    #[test]
    fn a_parameter_set_away_from_its_start_overrides_the_preset_in_either_order() {
        let paper = Start::Int64(enums::Preset::Paper.value());
        let a = initialized(&[(vr::PRESET, paper), (vr::LAMBDA_AC, Start::Float64(500.0))]);
        let b = initialized(&[(vr::LAMBDA_AC, Start::Float64(500.0)), (vr::PRESET, paper)]);
        let (ca, cb) = (
            config_from(a.values()).unwrap(),
            config_from(b.values()).unwrap(),
        );
        assert_eq!(ca, cb);
        assert_eq!(ca.adaptation.rate_proportional, 500.0);
        let mut expected = with_preset(enums::Preset::Paper);
        expected[LAMBDA_AC] = 500.0;
        assert_eq!(ca, config_from(&expected).unwrap());
    }

    /// Simulink and Amesim set every parameter at initialization, in value-reference order or
    /// another: the ones they set to their start values do not undo the preset.
    #[test]
    fn an_importer_setting_every_parameter_to_its_start_keeps_the_preset_in_any_order() {
        let mut sets: Vec<(u32, Start)> = MODEL_INFO
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .map(|v| {
                if v.vr == vr::PRESET {
                    (v.vr, Start::Int64(enums::Preset::Paper.value()))
                } else {
                    (v.vr, v.start.unwrap())
                }
            })
            .collect();
        sets.sort_by_key(|&(vr, _)| vr);
        let expected = config_from(&with_preset(enums::Preset::Paper)).unwrap();
        let ascending = initialized(&sets);
        assert_eq!(config_from(ascending.values()).unwrap(), expected);
        sets.reverse();
        let descending = initialized(&sets);
        assert_eq!(config_from(descending.values()).unwrap(), expected);
        // What the FMU computes follows the preset too.
        let mut paper = descending;
        let mut used = [0.0];
        paper.get_float64(&[vr::LAMBDA_IN_USE], &mut used).unwrap();
        assert_eq!(used[0], PAPER.lambda);
    }

    #[test]
    fn every_preset_initializes_and_an_unknown_one_is_refused_at_the_set() {
        for &p in enums::Preset::ITEMS {
            initialized(&[(vr::PRESET, Start::Int64(p.value()))]);
        }
        let mut i = Instance::<KesoAsmcModel>::new("t", None, false).unwrap();
        assert!(i.set_int64(&[vr::PRESET], &[7]).is_err());
    }
}

"""Plant scenarios: named sets of EhaPlant parameters applied by the main job to every run
(`--scenario NAME`), so that the effect of a modelling choice, above all the rope, is measured.

The FMU's own defaults (PlantParameters::default) are not changed by a scenario: a scenario is
a dict of plant parameters laid under `--plant` and each run's own plant parameters: the run's
win (as they do over `--plant`), then `--plant`, then the scenario.

- calibrated: the default plant (PlantParameters::default, the FMU's start values), the result of
  `python -m keso_asmc.paper calibrate` rounded to two or three digits: a 500 kg carriage partly
  counterweighting an 800 kg load on a long rope (5.1e5 N/m), the load landing on a soft spring
  buffer (1.33e5 N/m), so the load is taken up and set down gradually.
- long-rope: the default plant before the calibration (PlantParameters::long_rope), its values
  spelled out: a 200 kg carriage lifting an 1100 kg load on an elastic rope (1e6 N/m), the load
  resting on a stiff pad below the pick-up position (0.02 m), so the rope goes slack near the
  bottom and the chambers swap twice per cycle with an impact.
- no-rope: the long-rope plant with the load rigidly attached to the carriage: one mass of
  1300 kg (Table 1's m_p) at every position (loadMass = 0 removes the rope, the load and the floor
  contact). The static forces are those of the long-rope plant with the load hanging: the
  carriage's 200 kg pull along +x (carriageGravityFactor = 1) and the load's 1100 kg against it,
  i.e. a net weight of 900 kg against the lift, carriageGravityFactor = (200 - 1100) / 1300 on
  the 1300 kg.
"""
from __future__ import annotations

import dataclasses

CARRIAGE, LOAD = 200.0, 1100.0  # [kg] the long-rope plant (PlantParameters::long_rope)

# The long-rope plant: every parameter in which it differs from the calibrated default.
LONG_ROPE = {
    "deadVolume": 0.4 * 7.854e-3,
    "carriageMass": CARRIAGE,
    "loadMass": LOAD,
    "coulombFriction": 1000.0,
    "staticFriction": 1200.0,
    "viscousFriction": 2000.0,
    "ropeStiffness": 1e6,
    "ropeDamping": 2000.0,
    "ropePickupPosition": 0.02,
    "floorStiffness": 5e6,
    "floorDamping": 3e4,
}

SCENARIOS = {
    "calibrated": {},
    "long-rope": dict(LONG_ROPE),
    "no-rope": {
        **LONG_ROPE,
        "carriageMass": CARRIAGE + LOAD,
        "loadMass": 0.0,
        "carriageGravityFactor": (CARRIAGE - LOAD) / (CARRIAGE + LOAD),
    },
}
DEFAULT = "calibrated"

DESCRIPTIONS = {
    "calibrated": "the default plant, calibrated to the paper's numbers (keso_asmc/paper/calibrate.py): 500 kg "
    "carriage, 800 kg load on a 5.1e5 N/m rope, load on a soft 1.33e5 N/m buffer at the bottom",
    "long-rope": "the plant before the calibration: 200 kg carriage, 1100 kg load on a 1e6 N/m rope, load on a "
    "stiff pad below x = 0.02 m (rope slack)",
    "no-rope": "the long-rope plant with the load rigidly attached: one 1300 kg mass, net weight of 900 kg "
    "against the lift (loadMass = 0, carriageMass = 1300, carriageGravityFactor = -0.692)",
}

def parameters(name: str) -> dict:
    """The plant parameters of scenario `name` (KeyError names the known ones)."""
    try:
        return dict(SCENARIOS[name])
    except KeyError:
        raise KeyError(f"unknown plant scenario {name!r}; known: {', '.join(SCENARIOS)}") from None


def apply(specs, name: str, overrides: dict | None = None):
    """The specs with scenario `name` laid under `overrides` (--plant) and each run's own plant
    parameters: run > overrides > scenario."""
    base = parameters(name)
    over = dict(overrides or {})
    return [dataclasses.replace(s, plant={**base, **over, **s.plant}) for s in specs]

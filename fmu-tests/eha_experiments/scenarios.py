"""Plant scenarios: named sets of EhaPlant parameters applied by the main job to every run
(`--scenario NAME`), so that the effect of a modelling choice, above all the rope, is measured.

The FMU's own defaults (PlantParameters::default) are not changed by a scenario: a scenario is
a dict of plant parameters laid under `--plant` and each run's own plant parameters: the run's
win (as they do over `--plant`), then `--plant`, then the scenario.

- long-rope: today's default plant, unchanged: a 200 kg carriage lifting an 1100 kg load on a
  long, elastic rope (1e6 N/m), the load resting on its pad below the pick-up position (0.02 m),
  so the rope goes slack near the bottom and the chambers swap twice per cycle.
- no-rope: the load rigidly attached to the carriage: one mass of 1300 kg (Table 1's m_p) at
  every position (loadMass = 0 removes the rope, the load and the floor contact). The static
  forces are those of the long-rope plant with the load hanging: the carriage's 200 kg pull
  along +x (carriageGravityFactor = 1) and the load's 1100 kg against it, i.e. a net weight of
  900 kg against the lift, carriageGravityFactor = (200 - 1100) / 1300 on the 1300 kg.
"""
from __future__ import annotations

import dataclasses

CARRIAGE, LOAD = 200.0, 1100.0  # [kg] PlantParameters::default()

SCENARIOS = {
    "long-rope": {},
    "no-rope": {
        "carriageMass": CARRIAGE + LOAD,
        "loadMass": 0.0,
        "carriageGravityFactor": (CARRIAGE - LOAD) / (CARRIAGE + LOAD),
    },
}
DEFAULT = "long-rope"

DESCRIPTIONS = {
    "long-rope": "the default plant: 200 kg carriage, 1100 kg load on a 1e6 N/m rope, load on its pad "
    "below x = 0.02 m (rope slack)",
    "no-rope": "the load rigidly attached: one 1300 kg mass, net weight of 900 kg against the lift "
    "(loadMass = 0, carriageMass = 1300, carriageGravityFactor = -0.692)",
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

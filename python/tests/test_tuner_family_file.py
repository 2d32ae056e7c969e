"""python/keso_asmc/tuner/examples/paper_family.toml's members are the plant scenarios of the main job
(python/keso_asmc/paper/scenarios.py): the family study of issue 14 tunes over the same
plants the report shows."""
import pathlib
import tomllib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
from keso_asmc.paper import scenarios


def test_the_family_members_are_the_reports_plant_scenarios():
    family = tomllib.loads((ROOT / "python" / "keso_asmc" / "tuner" / "examples" / "paper_family.toml").read_text())
    members = family["members"]
    assert set(members) == set(scenarios.SCENARIOS)
    for name, params in members.items():
        want = scenarios.parameters(name)
        assert params.keys() == want.keys(), name
        for key, value in want.items():
            assert params[key] == pytest.approx(value, rel=1e-4), f"{name}.{key}"

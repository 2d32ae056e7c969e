"""The quickstart and the tuner's commands on a plant that is not EhaPlant (the foreign plant
foreign/PressCylinder.py: pump_command in, rod_position the true position, position_sensor
measured, Int32 noise_seed, Boolean sensor_noise_on), named with the shared options of
keso_asmc.options. Short runs (1 s, 2 trials) keep the module fast; what is asserted is that each
command runs on the plant's names, measures on its TRUE position and refuses a plant whose
position it would have to guess. After a tuner run, finished or interrupted, nothing of the
plant FMU is left in the temp directory."""
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from keso_asmc.tuner.outputs import write_ssv

ROOT = pathlib.Path(__file__).resolve().parents[2]
AREA, DEAD, CENTER = 5.1e-3, 0.8e-3, 0.6  # PressCylinder.py: bore_area, dead_volume, mid-stroke
# The controller's model parameters of the foreign plant (connect-your-plant.md's rules).
OWN = {"A_p": AREA, "D_p": 80e-6 / (2 * math.pi), "m_p": 900.0, "beta_e": 1.2e9, "C_t": 3e-12,
       "K_a": 200 * 2 * math.pi / 60, "V_c": DEAD + AREA * CENTER}
NAMES = ["--signal", "position=plant.rod_position", "--connect", "plant.position_sensor=controller.y",
         "--connect", "controller.u=plant.pump_command", "--plant-start", "position_start=0",
         "--plant-start", "noise_seed=5"]


@pytest.fixture(scope="module")
def own_parameters(tmp_path_factory):
    return write_ssv(str(tmp_path_factory.mktemp("ssv") / "own.ssv"), OWN, name="PressCylinderOwn")


def test_the_quickstart_refuses_a_plant_without_x_until_the_position_is_named(dist, quickstart, foreign_plant_fmu,
                                                                              capsys):
    with pytest.raises(SystemExit) as e:
        quickstart.main(["--fmu", f"plant={foreign_plant_fmu}", "--connect", "plant.position_sensor=controller.y",
                         "--connect", "controller.u=plant.pump_command", "--png", ""])
    assert "--signal position=plant.NAME" in str(e.value) and "rod_position" in str(e.value)


def test_the_quickstart_tracks_the_foreign_plant_on_its_true_position(dist, quickstart, foreign_plant_fmu,
                                                                      own_parameters, capsys):
    err = quickstart.main(["--fmu", f"plant={foreign_plant_fmu}", *NAMES, "--plant-start", "sensor_noise_on=true",
                           "--parameters", own_parameters, "--png", ""])
    out = capsys.readouterr().out
    assert "x: plant.rod_position" in out and "mean |x - x_ref|" in out
    # The cycle's full stroke tracked within a few mm (the measurement noise is not in the error).
    assert 0 < err < 5e-3
    r = quickstart.run_master(foreign_plant_fmu, "pump_command", "position_sensor", {"position_start": 0.0},
                              OWN, 2.0, x_name="rod_position")
    noisy = quickstart.run_master(foreign_plant_fmu, "pump_command", "position_sensor",
                                  {"position_start": 0.0, "noise_seed": 9}, OWN, 2.0, x_name="position_sensor")
    assert not np.array_equal(r["x"], noisy["x"])  # the Int32 seed reached the plant


def tuner(*args, env=None, check=True):
    p = subprocess.run([sys.executable, "-m", "keso_asmc.tuner", *args], capture_output=True, text=True,
                       env=env, cwd=ROOT, timeout=600)
    if check:
        assert p.returncode == 0, p.stderr[-3000:]
    return p


def test_tuner_tune_runs_on_the_foreign_plant_with_its_names(dist, foreign_plant_fmu, own_parameters, tmp_path):
    # 5 s, one cycle: with the controller's defaults the start-up on this plant holds k_s at k_max
    # for some 30-45 ms, 2.7-4.5 % of a 1 s run, over the tuner's 1 % limit on pinned samples.
    p = tuner("tune", "--fmu", f"plant={foreign_plant_fmu}", *NAMES, "--parameters", own_parameters,
              "--trials", "2", "--batch", "2", "--stop-time", "5", "--no-progress", "--out", str(tmp_path))
    best = json.loads(p.stdout)["best"]
    assert best is not None and best["feasible"] and math.isfinite(best["cost"])
    # The known-state wiring is dropped, and said so; the rewired u and y are not "dropped".
    assert "dropped plant.x -> controller.x1_true" in p.stderr and "controller.u -> plant.u" not in p.stderr
    assert (tmp_path / "best.ssv").exists()


def test_tuner_tune_refuses_the_foreign_plant_without_a_position_and_lists_its_outputs(dist, foreign_plant_fmu,
                                                                                        tmp_path):
    p = tuner("tune", "--fmu", f"plant={foreign_plant_fmu}", *NAMES[2:], "--no-progress", "--out", str(tmp_path),
              check=False)
    assert p.returncode == 2
    assert "--signal position=plant.NAME" in p.stderr and "rod_position, rod_velocity, position_sensor" in p.stderr


def test_a_misspelt_name_is_refused_before_the_first_task_with_a_suggestion(dist, foreign_plant_fmu, tmp_path):
    p = tuner("tune", "--fmu", f"plant={foreign_plant_fmu}", *NAMES, "--plant-start", "noise_sed=3",
              "--no-progress", "--out", str(tmp_path), check=False)
    assert p.returncode == 2 and "did you mean 'noise_seed'?" in p.stderr


def test_tuner_map_runs_on_the_foreign_plant(dist, foreign_plant_fmu, own_parameters, tmp_path):
    tuner("map", "--fmu", f"plant={foreign_plant_fmu}", *NAMES, "--plant-start", "sensor_noise_on=true",
          "--parameters", own_parameters, "--qr", "1.72e7,1.72e8", "--lambdas", "40", "--stop-time", "1",
          "--no-progress", "--out", str(tmp_path))
    d = json.loads((tmp_path / "map.json").read_text())
    assert len(d["points"]) == 2 and all("error" not in p for p in d["points"])
    assert d["plant_start"]["sensor_noise_on"] is True and "noiseEnabled" not in d["plant_start"]


VARIATIONS = """
seed = 3
samples = 2
[plant]
sensor_noise_on = true
[vary.mass]
dist = "uniform"
low = 0.8
high = 1.2
scale = ["load_mass"]
"""


def test_tuner_montecarlo_and_family_run_on_the_foreign_plant(dist, foreign_plant_fmu, own_parameters, tmp_path):
    var = tmp_path / "family.toml"
    var.write_text(VARIATIONS)
    common = ["--fmu", f"plant={foreign_plant_fmu}", *NAMES, "--parameters", own_parameters,
              "--variations", str(var), "--stop-time", "1", "--no-progress"]
    tuner("montecarlo", *common, "-n", "2", "--out", str(tmp_path / "mc"))
    report = (tmp_path / "mc" / "report.md").read_text()
    assert "runs: 2, errors: 0" in report
    p = tuner("family", *common, "--trials", "2", "--batch", "2", "--samples", "2", "-n", "2",
              "--out", str(tmp_path / "family"))
    verdict = json.loads((tmp_path / "family" / "family.json").read_text())
    assert math.isfinite(verdict["current_mean_MAE_mm"]) and math.isfinite(verdict["tuned_mean_MAE_mm"]), p.stdout


def test_tuner_identify_writes_a_parameter_set_the_quickstart_takes(dist, quickstart, foreign_plant_fmu, tmp_path,
                                                                    capsys):
    out = tmp_path / "identified.ssv"
    p = tuner("identify", "--fmu", f"plant={foreign_plant_fmu}", "--connect", "controller.u=plant.pump_command",
              "--signal", "position=plant.rod_position", "--center", str(CENTER), f"A_p={AREA}",
              f"D_p={OWN['D_p']}", "m_p=900", "beta_e=1.2e9", "--out", str(out))
    assert f"wrote {out}" in p.stdout
    from keso_asmc.options import read_parameter_set

    identified = read_parameter_set(str(out))
    # The oil column's stiffness A_p^2 beta_e / (m_p V_c) is what the fit sets V_c from.
    assert abs(identified["V_c"] / OWN["V_c"] - 1) < 0.15, identified
    err = quickstart.main(["--fmu", f"plant={foreign_plant_fmu}", *NAMES, "--parameters", str(out), "--png", ""])
    assert 0 < err < 5e-3


def test_tuner_identify_refuses_a_plant_without_x_until_the_position_is_named(dist, foreign_plant_fmu, tmp_path):
    p = tuner("identify", "--fmu", f"plant={foreign_plant_fmu}", "--connect", "controller.u=plant.pump_command",
              "--center", str(CENTER), "--out", str(tmp_path / "x.ssv"), check=False)
    assert p.returncode != 0 and "--signal position=plant.NAME" in p.stderr and "rod_position" in p.stderr


def _plant_copies(tmp):
    """What of a plant FMU is in the temp directory: run directories, FMU copies, unzipped
    PressCylinder trees (the foreign plant's build cache is the test's own, excluded)."""
    found = []
    for root, dirs, files in os.walk(tmp):
        dirs[:] = [d for d in dirs if d != "keso-asmc-foreign-plant"]
        found += [os.path.join(root, n) for n in dirs + files
                  if n.startswith(("keso-asmc-run-", "keso-tuner-")) or n.endswith(".fmu") or "PressCylinder" in n]
    return found


@pytest.mark.parametrize("interrupt", [False, True])
def test_nothing_of_the_plant_is_left_in_the_temp_directory(dist, foreign_plant_fmu, own_parameters, tmp_path,
                                                            interrupt):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    args = [sys.executable, "-m", "keso_asmc.tuner", "tune", "--fmu", f"plant={foreign_plant_fmu}", *NAMES,
            "--parameters", own_parameters, "--trials", "40" if interrupt else "2", "--batch", "2",
            "--stop-time", "1", "--no-progress", "--out", str(tmp_path / "out")]
    proc = subprocess.Popen(args, env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if interrupt:
        deadline = time.time() + 120
        while time.time() < deadline and not any(n.endswith(".fmu") for n in
                                                 (f for _r, _d, fs in os.walk(tmp) for f in fs)):
            time.sleep(0.2)
        assert _plant_copies(tmp), "the run never copied the plant into its temp directory"
        proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=300)
    if not interrupt:
        assert proc.returncode == 0, err[-2000:]
    assert _plant_copies(tmp) == []


def test_keep_temp_keeps_the_run_directory_and_says_where(dist, foreign_plant_fmu, own_parameters, tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    p = tuner("tune", "--fmu", f"plant={foreign_plant_fmu}", *NAMES, "--parameters", own_parameters,
              "--trials", "1", "--batch", "1", "--stop-time", "0.5", "--no-progress", "--keep-temp",
              "--out", str(tmp_path / "out"), env={**os.environ, "TMPDIR": str(tmp)})
    kept = [d for d in os.listdir(tmp) if d.startswith("keso-asmc-run-")]
    assert len(kept) == 1 and str(tmp / kept[0]) in p.stderr


def designs_file(path):
    """Two designs of the foreign plant in its own names (one to tune on, one held out)."""
    from keso_asmc.identify import nominal

    lines = ['noise_switch = "sensor_noise_on"']
    for name, role, mass in (("press-900", "training", 900.0), ("press-1500", "held-out", 1500.0)):
        own = {**OWN, "m_p": mass, "u_max": 15.0}  # KesoAsmc's default u_max, as the quickstart runs it
        a1, a2, b = nominal(own)
        lines += [f"[designs.{name}]", f'role = "{role}"', f"[designs.{name}.plant]", f"load_mass = {mass}",
                  f"[designs.{name}.controller]", *(f"{k} = {v!r}" for k, v in own.items()),
                  f"[designs.{name}.model]", f"a1 = {a1!r}", f"a2 = {a2!r}", f"b = {b!r}"]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_tuner_family_designs_runs_on_the_foreign_plant_without_the_known_state_runs(dist, foreign_plant_fmu,
                                                                                     tmp_path):
    designs = designs_file(tmp_path / "designs.toml")
    p = tuner("family", "--designs", str(designs), "--fmu", f"plant={foreign_plant_fmu}", *NAMES, "--cycles", "0.2",
              "--no-progress", "--out", str(tmp_path / "designs"))
    from keso_asmc.tuner import family

    d = family.load((tmp_path / "designs" / "design-family.json").read_text())
    # the plant has no acceleration output: the known-state runs (Fig. 8) are left out, said so
    assert d["runs_per_member"] == ["noisy_asmc", "noisy_smc", "noisy_td"], p.stderr
    for name in ("press-900", "press-1500"):
        for s in ("old", "new"):
            row = d["rows"][name][s]
            assert not row["failed"] and row["fig8"] is None, (name, s, row)
            assert 0 < row["noisy_asmc"] < 5.0  # mm, on the true rod position
    assert "not measured" in p.stdout and "| press-1500 | held-out |" in p.stdout

"""The measurements behind the V_c and m_p rules of docs/src/guide/connect-your-plant.md:
KesoAsmc.fmu (its defaults but the model parameters) in closed loop with a plant FMU following
TrapezoidReference.fmu's default cycle, for several choices of V_c and m_p.

    python docs/tools/plant_rules.py [FOREIGN_PLANT.fmu]

For each case: max |e| and mean |e| over the second 5 s cycle (e = true position - x_ref) and
the rms of the observer's lumped disturbance estimate d_hat over that cycle (what the
observer has to absorb beyond the nominal model (4): the smaller, the better the model). The
loop is the quickstart's fmpy master (examples/quickstart.py, run_master). The foreign plant
(python/tests/foreign/PressCylinder.py) is built with python/tests/foreign/build.py when no
path is given; its rod starts at the bottom stop here (position_start = 0) because the default
reference starts at 0.
"""
import datetime
import importlib.util
import math
import pathlib
import platform
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
A_P = 7.854e-3
# EhaPlant's long-rope variant (PlantParameters::long_rope): the load rests on a stiff pad with
# the rope slack below x = 0.02 m and is picked up early in every rise.
LONG_ROPE = {"deadVolume": 0.4 * A_P, "carriageMass": 200.0, "loadMass": 1100.0,
             "coulombFriction": 1000.0, "staticFriction": 1200.0, "viscousFriction": 2000.0,
             "ropeStiffness": 1e6, "ropeDamping": 2000.0, "ropePickupPosition": 0.02,
             "floorStiffness": 5e6, "floorDamping": 3e4}


def load(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def cases(foreign):
    dead, half = 3.8e-3, 0.6  # EhaPlant: deadVolume, half stroke (V_A = V_B at mid-stroke)
    v_side = dead + A_P * half
    eha = str(ROOT / "dist" / "EhaPlant.fmu")
    out = [
        ("EhaPlant", "V_c = 0.5 A_p (Table 1)", eha, "y", {}, {"V_c": 0.5 * A_P}),
        ("EhaPlant", "V_c = V_A V_B / (V_A + V_B) at mid-stroke (0.542 A_p)", eha, "y", {},
         {"V_c": v_side / 2}),
        ("EhaPlant", "V_c = V_A at mid-stroke, one chamber (1.084 A_p)", eha, "y", {},
         {"V_c": v_side}),
        ("EhaPlant", "m_p = 1300 kg (carriage + load)", eha, "y", {}, {"m_p": 1300.0}),
        ("EhaPlant", "m_p = 500 kg (carriage only)", eha, "y", {}, {"m_p": 500.0}),
        ("EhaPlant long rope", "m_p = 1300 kg (carriage + load)", eha, "y", LONG_ROPE,
         {"m_p": 1300.0, "V_c": 0.5 * A_P}),
        ("EhaPlant long rope", "m_p = 200 kg (carriage only)", eha, "y", LONG_ROPE,
         {"m_p": 200.0, "V_c": 0.5 * A_P}),
    ]
    area, dead_f, center = 5.1e-3, 0.8e-3, 0.6
    own = {"A_p": area, "D_p": 80e-6 / (2 * math.pi), "m_p": 900.0, "beta_e": 1.2e9,
           "C_t": 3e-12, "K_a": 200 * 2 * math.pi / 60}
    v_high = dead_f + area * center
    plant = {"position_start": 0.0}
    out += [
        ("PressCylinder", "its parameters, V_c = V_A at mid-stroke (the high chamber)", foreign,
         "rod_position", plant, {**own, "V_c": v_high}),
        ("PressCylinder", "its parameters, V_c = V_A V_B / (V_A + V_B) at mid-stroke", foreign,
         "rod_position", plant, {**own, "V_c": v_high / 2}),
        ("PressCylinder", "Table 1 (KesoAsmc's defaults)", foreign, "rod_position", plant, {}),
    ]
    return out


def measure(foreign):
    quickstart = load(ROOT / "examples" / "quickstart.py", "quickstart")
    rows = []
    for plant_name, label, fmu, position, plant, controller in cases(foreign):
        u_name = "u" if plant_name.startswith("EhaPlant") else "pump_command"
        r = quickstart.run_master(fmu, u_name=u_name, y_name=position, plant_parameters=plant,
                                  controller_parameters=controller, stop_time=10.0)
        second = r["t"] >= 5.0
        e = np.abs(r["x"] - r["x_ref"])[second]
        rows.append((plant_name, label, 1e3 * e.max(), 1e3 * e.mean(),
                     float(np.sqrt(np.mean(r["d_hat"][second] ** 2)))))
    return rows


def main():
    if len(sys.argv) > 1:
        foreign = sys.argv[1]
    else:
        build = load(ROOT / "python" / "tests" / "foreign" / "build.py", "foreign_build")
        foreign = build.build_foreign_plant()
    rows = measure(foreign)
    print(f"`python docs/tools/plant_rules.py`, {platform.processor() or platform.machine()}, "
          f"{datetime.date.today().isoformat()} (CPU-independent: no timing, no noise)")
    print("| plant | controller's model | max abs(e) [mm] | mean abs(e) [mm] | rms d_hat [V] |")
    print("|---|---|---|---|---|")
    for plant, label, emax, emean, dhat in rows:
        print(f"| {plant} | {label} | {emax:.3f} | {emean:.3f} | {dhat:.3f} |")


if __name__ == "__main__":
    main()

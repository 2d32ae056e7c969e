"""Quickstart: KesoAsmc.fmu in a closed loop with a plant, in fmpy.

Three ways to close the loop (the guide: docs/src/guide/fmpy.md):

    python examples/quickstart.py                       # 1. the shipped loop dist/KesoAsmcLoop.ssp
    python examples/quickstart.py --plant my_plant.fmu  # 2. your plant FMU in a short fmpy master
        [--u-name u] [--y-name y] [--u-gain 1] [--y-gain 1]
        [--set plant.NAME=VALUE] [--set controller.NAME=VALUE]
    python examples/quickstart.py --swap-plant my_plant-fmi2.fmu --ssp-out my_loop.ssp
                                                        # 3. your FMI 2.0 plant swapped into the SSP

Each prints max |x - x_ref| (tracking error over the run, with x the plant's measured y
unless the plant has a true position `x`) and max |u|, and writes a PNG of x, x_ref and u
(default out/quickstart.png). The model parameters of the controller (A_p, D_p, m_p, beta_e,
C_t, V_c, K_a) must describe your plant: pass them with --set controller.A_p=... (see
docs/src/guide/connect-your-plant.md).

Needs the package keso_asmc (`pip install -e python`: fmpy, numpy, matplotlib for the PNG; the
venv .venv that ./scripts/run.sh and ./scripts/test.sh make has it); run from the repository
root after `cargo run -p xtask -- fmu` has written dist/.
"""
import argparse
import pathlib
import xml.etree.ElementTree as ET
import zipfile

import numpy as np

from keso_asmc import metrics
from keso_asmc.cosim import CONTROLLER_OUTPUTS, sequential
from keso_asmc.fmus import FmuArchive, Instance, Workdir

ROOT = pathlib.Path(__file__).resolve().parent.parent
DIST = ROOT / "dist"
TS = 1e-3  # the controller's sample period Ts (KesoAsmc.toml default), used as communication step


# ---------------------------------------------------------------------------------------
# 1. The shipped loop: dist/KesoAsmcLoop.ssp (three FMI 2.0 FMUs) in fmpy's SSP master
# ---------------------------------------------------------------------------------------


def run_ssp(ssp=DIST / "KesoAsmcLoop.ssp", stop_time=5.0):
    """Simulate the SSP with fmpy. fmpy ignores the SSD's step size and parameter values
    (it uses the FMUs' start values, which the shipped SSD repeats) and steps all FMUs from
    t_k before passing outputs on (Jacobi: u reaches the plant one step later)."""
    from fmpy.ssp.simulation import simulate_ssp

    r = simulate_ssp(str(ssp), stop_time=stop_time, step_size=TS)
    # Each row holds the outputs after the step from r["time"], i.e. at time + TS.
    return {
        "t": r["time"] + TS,
        "x": r["plant.x"] if "plant.x" in r.dtype.names else r["plant.y"],
        "x_ref": r["reference.x_ref"],
        "u": r["controller.u"],
        "k_s": r["controller.k_s"],
        "d_hat": r["controller.d_hat"],
    }


# ---------------------------------------------------------------------------------------
# 2. Your plant FMU (FMI 2.0 or 3.0) in a short fmpy master
# ---------------------------------------------------------------------------------------


# ANCHOR: master
def run_master(plant_fmu, u_name="u", y_name="y", plant_parameters=None,
               controller_parameters=None, stop_time=5.0, u_gain=1.0, y_gain=1.0):
    """KesoAsmc.fmu + TrapezoidReference.fmu + your plant, in the sequential order of
    docs/src/coupling.md (keso_asmc.cosim.sequential, the main job's loop): at each t_k the
    controller samples y(t_k), its u is applied by the plant over [t_k, t_k + Ts). u_gain
    converts the controller's volts into your plant's command (-1 if positive commands retract
    it); y_gain converts your plant's position output into metres (1e-3 for mm). Values are
    set with the setter of each variable's declared type (keso_asmc.fmus)."""
    with Workdir() as workdir:
        ref = Instance(FmuArchive.load(DIST / "TrapezoidReference.fmu", workdir, "reference"), "reference")
        ctl = Instance(FmuArchive.load(DIST / "KesoAsmc.fmu", workdir, "controller"), "controller")
        plant = Instance(FmuArchive.load(plant_fmu, workdir, "plant"), "plant")
        try:
            x_name = "x" if "x" in plant.vars else y_name  # true position if the plant has one
            ref.start(0.0)
            plant.set_parameters(plant_parameters or {})
            plant.start(0.0)
            # The observer starts at the y set before initialization: give it the plant's position.
            ctl.set_parameters({"y": y_gain * plant.value(y_name), "x_ref": ref.value("x_ref"),
                                **(controller_parameters or {})})
            ctl.start(0.0)
            n = int(round(stop_time / TS))
            outputs = list(dict.fromkeys([y_name, x_name]))
            rec = sequential(ref, ctl, plant, n, TS, ref_outputs=["x_ref"], plant_outputs=outputs,
                             controller_inputs=[("x_ref", "reference", "x_ref", 1.0), ("y", "plant", y_name, y_gain)],
                             u_input=u_name, u_gain=u_gain)
            # The last point t_n: the reference and the plant after the last step.
            x_ref = np.append(rec.reference[:, 0], ref.value("x_ref"))
            x = y_gain * np.append(rec.plant[:, outputs.index(x_name)], plant.value(x_name))
        finally:
            for s in (ref, ctl, plant):
                s.free()
    out = {"t": np.arange(n + 1) * TS, "x": x, "x_ref": x_ref}
    for name in ("u", "k_s", "d_hat", "s_hat"):  # the controller's outputs, held at t_n
        column = rec.controller[:, CONTROLLER_OUTPUTS.index(name)]
        out[name] = np.append(column, column[-1])
    return out
# ANCHOR_END: master


# ---------------------------------------------------------------------------------------
# 3. Your FMI 2.0 plant swapped into the SSP
# ---------------------------------------------------------------------------------------

SSD_NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
          "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


def swap_plant(plant_fmu, ssp_out, ssp_in=DIST / "KesoAsmcLoop.ssp", u_name="u", y_name="y"):
    """Write a copy of the SSP whose component `plant` is your FMU: its connectors become
    your FMU's u input and y output, the connections y -> controller.y and controller.u -> u,
    its parameter set is dropped (your FMU's start values apply)."""
    for prefix, uri in SSD_NS.items():
        ET.register_namespace(prefix, uri)
    with zipfile.ZipFile(ssp_in) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
        others = {n: z.read(n) for n in z.namelist()
                  if n != "SystemStructure.ssd" and not n.endswith("EhaPlant-fmi2.fmu")}
    s = "{%s}" % SSD_NS["ssd"]
    comp = next(c for c in root.iter(s + "Component") if c.get("name") == "plant")
    source = "resources/" + pathlib.Path(plant_fmu).name
    comp.set("source", source)
    for tag in ("Connectors", "ParameterBindings"):
        for child in comp.findall(s + tag):
            comp.remove(child)
    connectors = ET.SubElement(comp, s + "Connectors")
    for name, kind in ((u_name, "input"), (y_name, "output")):
        c = ET.SubElement(connectors, s + "Connector", name=name, kind=kind)
        ET.SubElement(c, "{%s}Real" % SSD_NS["ssc"])
    conns = root.find(f"{s}System/{s}Connections")
    for c in list(conns):
        if "plant" in (c.get("startElement"), c.get("endElement")):
            conns.remove(c)
    ET.SubElement(conns, s + "Connection", startElement="plant", startConnector=y_name,
                  endElement="controller", endConnector="y")
    ET.SubElement(conns, s + "Connection", startElement="controller", startConnector="u",
                  endElement="plant", endConnector=u_name)
    with zipfile.ZipFile(ssp_out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ET.tostring(root, xml_declaration=True, encoding="UTF-8"))
        for name, data in others.items():
            z.writestr(name, data)
        z.write(plant_fmu, source)
    return ssp_out


# ---------------------------------------------------------------------------------------


def summarize(r, png=None):
    e = r["x"] - r["x_ref"]
    err = np.abs(e)
    whole = metrics.tracking(e, TS)  # Table 3's MAAE, MAE, IAE (keso_asmc.metrics)
    last = metrics.tracking(e[r["t"] >= r["t"][-1] - 1.0], TS)
    print(f"max |x - x_ref| = {whole['MAAE']:.3f} mm at t = {r['t'][np.argmax(err)]:.3f} s "
          f"of {r['t'][-1]:.3f} s "
          f"(last second: {last['MAAE']:.3f} mm); "
          f"max |u| = {np.abs(r['u']).max():.2f} V; max k_s = {r['k_s'].max():.0f} m/s3")
    if png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (a, b, c) = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
        a.plot(r["t"], r["x_ref"], label="x_ref")
        a.plot(r["t"], r["x"], "--", label="x")
        a.set_ylabel("position [m]")
        a.legend()
        b.plot(r["t"], 1e3 * (r["x"] - r["x_ref"]))
        b.set_ylabel("x - x_ref [mm]")
        c.plot(r["t"], r["u"])
        c.set_ylabel("command u [V]")
        c.set_xlabel("time [s]")
        fig.tight_layout()
        pathlib.Path(png).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(png, dpi=100)
        print(f"wrote {png}")
    return err.max()


def _pairs(items, prefix):
    out = {}
    for item in items:
        name, value = item.split("=", 1)
        if name.startswith(prefix + "."):
            out[name[len(prefix) + 1:]] = value
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--plant", help="your plant FMU (FMI 2.0 or 3.0) for the fmpy master")
    p.add_argument("--swap-plant", help="your FMI 2.0 plant FMU to put into the SSP")
    p.add_argument("--ssp-out", default="out/my_loop.ssp", help="the SSP written by --swap-plant")
    p.add_argument("--u-name", default="u", help="the plant's command input (1 V = K_a rad/s)")
    p.add_argument("--y-name", default="y", help="the plant's measured position output [m]")
    p.add_argument("--u-gain", type=float, default=1.0, help="plant command per volt of u (-1: opposite sign)")
    p.add_argument("--y-gain", type=float, default=1.0, help="metres per unit of the plant's y (1e-3 for mm)")
    p.add_argument("--set", action="append", default=[], metavar="plant.NAME=VALUE")
    p.add_argument("--stop-time", type=float, default=5.0)
    p.add_argument("--png", default="out/quickstart.png")
    a = p.parse_args(argv)
    if a.plant:
        r = run_master(a.plant, a.u_name, a.y_name, _pairs(a.set, "plant"),
                       _pairs(a.set, "controller"), a.stop_time, a.u_gain, a.y_gain)
    elif a.swap_plant:
        pathlib.Path(a.ssp_out).parent.mkdir(parents=True, exist_ok=True)
        r = run_ssp(swap_plant(a.swap_plant, a.ssp_out, u_name=a.u_name, y_name=a.y_name), a.stop_time)
    else:
        r = run_ssp(stop_time=a.stop_time)
    return summarize(r, a.png or None)


if __name__ == "__main__":
    main()

"""Quickstart: KesoAsmc.fmu in a closed loop with a plant, in fmpy.

Three ways to close the loop (the guide: docs/src/guide/fmpy.md):

    python examples/quickstart.py                       # 1. the shipped loop dist/KesoAsmcLoop.ssp
    python examples/quickstart.py --fmu plant=my_plant.fmu  # 2. your plant FMU in a short fmpy master
        [--signal position=plant.NAME] [--connect plant.NAME=controller.y]
        [--connect controller.u=plant.NAME] [--u-gain 1] [--y-gain 1]
        [--plant-start NAME=VALUE] [--parameters identified.ssv] [--set controller.NAME=VALUE]
    python examples/quickstart.py --swap-plant my_plant-fmi2.fmu --ssp-out my_loop.ssp
                                                        # 3. your FMI 2.0 plant swapped into the SSP

The plant's names are options (keso_asmc.options, the same as the tuner's): --signal
position=plant.NAME is its TRUE position, which the error is measured on (default plant.x; a
plant without x is refused until you name it: the noisy measurement would misreport the error);
--connect names its measured output (into controller.y) and its command input (from
controller.u). Each run prints max and mean |x - x_ref| and max |u|, and writes a PNG of x,
x_ref and u (default out/quickstart.png). The model parameters of the controller (A_p, D_p,
m_p, beta_e, C_t, V_c, K_a) must describe your plant: pass them with --parameters FILE.ssv
(written by `python -m keso_asmc.tuner identify`) or --set controller.A_p=... (see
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

from keso_asmc import metrics, options
from keso_asmc.cosim import CONTROLLER_OUTPUTS, sequential
from keso_asmc.fmus import FmuArchive, Instance, Workdir

ROOT = pathlib.Path(__file__).resolve().parent.parent
DIST = ROOT / "dist"
TS = 1e-3  # the controller's sample period Ts (KesoAsmc.toml default), used as communication step


# ---------------------------------------------------------------------------------------
# 1. The shipped loop: dist/KesoAsmcLoop.ssp (three FMI 2.0 FMUs) in fmpy's SSP master
# ---------------------------------------------------------------------------------------


def run_ssp(ssp=DIST / "KesoAsmcLoop.ssp", stop_time=10.0, position="plant.x"):
    """Simulate the SSP with fmpy. fmpy ignores the SSD's step size and parameter values
    (it uses the FMUs' start values, which the shipped SSD repeats) and steps all FMUs from
    t_k before passing outputs on (Jacobi: u reaches the plant one step later)."""
    from fmpy.ssp.simulation import simulate_ssp

    r = simulate_ssp(str(ssp), stop_time=stop_time, step_size=TS)
    if position not in r.dtype.names:
        raise SystemExit(f"{ssp}: the run recorded no {position} (recorded: {', '.join(r.dtype.names[1:])}); "
                         "name the plant's true position with --signal position=plant.NAME")
    # Each row holds the outputs after the step from r["time"], i.e. at time + TS.
    return {
        "t": r["time"] + TS,
        "x": r[position],
        "x_ref": r["reference.x_ref"],
        "u": r["controller.u"],
        "k_s": r["controller.k_s"],
        "d_hat": r["controller.d_hat"],
    }


# ---------------------------------------------------------------------------------------
# 2. Your plant FMU (FMI 2.0 or 3.0) in a short fmpy master
# ---------------------------------------------------------------------------------------


def _check_names(archive, u_name, y_name, x_name):
    """The plant's names exist (with a did-you-mean), before anything runs; the true position
    defaults to x and is refused, not guessed, when the plant has none. Returns x_name."""
    variables = archive.variables
    outputs = [v.name for v in archive.md.modelVariables if v.causality == "output"]
    inputs = [v.name for v in archive.md.modelVariables if v.causality == "input"]
    if x_name is None:
        try:
            x_name = options.position_signal("plant", variables, outputs).split(".", 1)[1]
        except options.OptionError as e:
            raise SystemExit(f"error: {e}") from None
    for role, name, names, option in (("true position", x_name, outputs, "--signal position=plant.NAME"),
                                      ("measured output", y_name, outputs, "--connect plant.NAME=controller.y"),
                                      ("command input", u_name, inputs, "--connect controller.u=plant.NAME")):
        if name not in variables:
            raise SystemExit(f"error: the plant has no {role} {name!r}{options.did_you_mean(name, variables)}: "
                             f"name it with {option} (the plant's {role.split()[-1]}s: {', '.join(names)})")
    return x_name


# ANCHOR: master
def run_master(plant_fmu, u_name="u", y_name="y", plant_parameters=None,
               controller_parameters=None, stop_time=10.0, u_gain=1.0, y_gain=1.0, x_name=None):
    """KesoAsmc.fmu + TrapezoidReference.fmu + your plant, in the sequential order of
    docs/src/coupling.md (keso_asmc.cosim.sequential, the main job's loop): at each t_k the
    controller samples y(t_k), its u is applied by the plant over [t_k, t_k + Ts). u_gain
    converts the controller's volts into your plant's command (-1 if positive commands retract
    it); y_gain converts your plant's position output into metres (1e-3 for mm). Values are
    set with the setter of each variable's declared type (keso_asmc.fmus). x_name is the
    plant's true position (default x; refused when the plant has none: options.position_signal)."""
    with Workdir() as workdir:
        archive = FmuArchive.load(plant_fmu, workdir, "plant")
        x_name = _check_names(archive, u_name, y_name, x_name)
        ref = Instance(FmuArchive.load(DIST / "TrapezoidReference.fmu", workdir, "reference"), "reference")
        ctl = Instance(FmuArchive.load(DIST / "KesoAsmc.fmu", workdir, "controller"), "controller")
        plant = Instance(archive, "plant")
        try:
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
    out = {"t": np.arange(n + 1) * TS, "x": x, "x_ref": x_ref, "position": x_name}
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


def swap_plant(plant_fmu, ssp_out, ssp_in=DIST / "KesoAsmcLoop.ssp", u_name="u", y_name="y", x_name="x"):
    """Write a copy of the SSP whose component `plant` is your FMU: its connectors become
    your FMU's u input, y output and true position x_name, the connections y -> controller.y
    and controller.u -> u, its parameter set is dropped (your FMU's start values apply)."""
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
    for name, kind in dict.fromkeys(((u_name, "input"), (y_name, "output"), (x_name, "output"))):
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


def summarize(r, png=None, position="x"):
    e = r["x"] - r["x_ref"]
    err = np.abs(e)
    whole = metrics.tracking(e, TS)  # Table 3's MAAE, MAE, IAE (keso_asmc.metrics)
    last = metrics.tracking(e[r["t"] >= r["t"][-1] - 1.0], TS)
    print(f"max |x - x_ref| = {whole['MAAE']:.3f} mm at t = {r['t'][np.argmax(err)]:.3f} s "
          f"of {r['t'][-1]:.3f} s "
          f"(last second: {last['MAAE']:.3f} mm); mean |x - x_ref| = {whole['MAE']:.3f} mm; "
          f"max |u| = {np.abs(r['u']).max():.2f} V; max k_s = {r['k_s'].max():.0f} m/s3 "
          f"(x: plant.{position})")
    if png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (a, b, c) = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
        a.plot(r["t"], r["x_ref"], label="x_ref")
        a.plot(r["t"], r["x"], "--", label=f"x (plant.{position})")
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
        name, sep, value = item.partition("=")
        if not sep or "." not in name:
            raise SystemExit(f"--set takes COMPONENT.NAME=VALUE (plant. or controller.), not {item!r}")
        if name.startswith(prefix + "."):
            out[name[len(prefix) + 1:]] = value
    return out


def _wiring(connections, u_name, y_name):
    """The plant's command input and measured output from --connect (the master's coupling is
    fixed otherwise: reference -> controller, plant -> controller.y, controller.u -> plant)."""
    for a, b in connections:
        if a == "controller.u" and b.startswith("plant."):
            u_name = b.split(".", 1)[1]
        elif b == "controller.y" and a.startswith("plant."):
            y_name = a.split(".", 1)[1]
        else:
            raise SystemExit(f"--connect {a}={b}: the quickstart connects only controller.u=plant.INPUT and "
                             "plant.OUTPUT=controller.y (the tuner takes any wiring)")
    return u_name, y_name


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--plant", help="your plant FMU (FMI 2.0 or 3.0) for the fmpy master (= --fmu plant=PATH)")
    p.add_argument("--swap-plant", help="your FMI 2.0 plant FMU to put into the SSP")
    p.add_argument("--ssp-out", default="out/my_loop.ssp", help="the SSP written by --swap-plant")
    options.add_plant_options(p, fmu_help="your plant FMU as plant=PATH (the same as --plant PATH)")
    p.add_argument("--u-name", default="u", help="the plant's command input (1 V = K_a rad/s); "
                   "the same as --connect controller.u=plant.NAME")
    p.add_argument("--y-name", default="y", help="the plant's measured position output [m]; "
                   "the same as --connect plant.NAME=controller.y")
    p.add_argument("--u-gain", type=float, default=1.0, help="plant command per volt of u (-1: opposite sign)")
    p.add_argument("--y-gain", type=float, default=1.0, help="metres per unit of the plant's y (1e-3 for mm)")
    p.add_argument("--set", action="append", default=[], metavar="plant.NAME=VALUE",
                   help="a start value of plant. or controller. (repeat)")
    p.add_argument("--stop-time", type=float, default=10.0,
                   help="simulated seconds (default 10: two cycles of the reference, as the tuner and its map)")
    p.add_argument("--png", default="out/quickstart.png")
    a = p.parse_args(argv)
    try:
        o = options.plant_options(a)
    except options.OptionError as e:
        p.error(str(e))
    unknown = set(o["fmus"]) - {"plant"}
    if unknown:
        p.error(f"--fmu: the quickstart takes your plant only (plant=PATH), not {', '.join(sorted(unknown))}")
    plant_fmu = a.plant or o["fmus"].get("plant")
    position = o["signals"].pop("position", None)
    if o["signals"]:
        p.error("--signal: the quickstart takes position=plant.NAME only")
    if position is not None and not position.startswith("plant."):
        p.error(f"--signal position={position}: the position is a plant variable (plant.NAME)")
    x_name = position.split(".", 1)[1] if position else None
    u_name, y_name = _wiring(o["connections"], a.u_name, a.y_name)
    plant_parameters = {**_pairs(a.set, "plant"), **o["plant_start"]}
    controller_parameters = {**o["parameters"], **_pairs(a.set, "controller")}
    if plant_fmu:
        r = run_master(plant_fmu, u_name, y_name, plant_parameters, controller_parameters, a.stop_time,
                       a.u_gain, a.y_gain, x_name)
    elif a.swap_plant:
        if plant_parameters or controller_parameters:
            p.error("--swap-plant runs the SSP with the FMUs' start values (fmpy's SSP master ignores "
                    "parameter sets): use --fmu plant=PATH to set values")
        pathlib.Path(a.ssp_out).parent.mkdir(parents=True, exist_ok=True)
        x_name = x_name or "x"
        r = run_ssp(swap_plant(a.swap_plant, a.ssp_out, u_name=u_name, y_name=y_name, x_name=x_name),
                    a.stop_time, f"plant.{x_name}")
    else:
        x_name = x_name or "x"
        r = run_ssp(stop_time=a.stop_time, position=f"plant.{x_name}")
    return summarize(r, a.png or None, r.get("position") or x_name)


if __name__ == "__main__":
    main()

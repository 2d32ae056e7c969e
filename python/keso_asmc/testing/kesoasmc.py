"""KesoAsmc.fmu driven on its own: the runs that fmu-tests/test_kesoasmc.py and the golden
fingerprints share."""
import math
import random

import numpy as np

TS = 1e-3  # default sample period Ts (parameter "Ts" start value)
OUTPUTS = ["u", "x1_hat", "x2_hat", "x3_hat", "d_hat", "s_hat", "k_s", "k_s0", "e"]


def start(fmu, t0=0.0):
    fmu.enterInitializationMode(startTime=t0)
    fmu.exitInitializationMode()


class NominalPlant:
    """x''' = a1 x' + a2 x'' + b (u + d), integrated with RK4 under a zero-order-hold u."""

    def __init__(self, a1, a2, b, d=0.0):
        self.a1, self.a2, self.b, self.d = a1, a2, b, d
        self.x = np.zeros(3)

    def f(self, x, u):
        return np.array([x[1], x[2], self.a1 * x[1] + self.a2 * x[2] + self.b * (u + self.d)])

    def advance(self, u, h, substeps=10):
        dt = h / substeps
        for _ in range(substeps):
            x = self.x
            k1 = self.f(x, u)
            k2 = self.f(x + dt / 2 * k1, u)
            k3 = self.f(x + dt / 2 * k2, u)
            k4 = self.f(x + dt * k3, u)
            self.x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def reference(t):
    """A smooth 20 mm move over 1 s (1 - cos), then hold."""
    return 0.02 * 0.5 * (1 - math.cos(math.pi * min(t, 1.0)))


def drive(f, vr, k0, n):
    """n steps of h = Ts from sample k0 with a fixed synthetic input; returns every output bit."""
    out = []
    for k in range(k0, k0 + n):
        t = k * TS
        f.setFloat64([vr["x_ref"], vr["y"]], [0.01 * math.sin(7 * t), 0.009 * math.sin(7 * t - 0.2)])
        f.doStep(t, TS)
        out.append(tuple(f.getFloat64([vr[n] for n in OUTPUTS])) + tuple(f.getBoolean([vr["saturated"], vr["fault"]])))
    return out
WINDOW = 10  # inputs change only every 10 samples, so every step pattern sees the same inputs


def window_input(t):
    w = int(math.floor(t / (WINDOW * TS) + 1e-9))
    return [0.01 * math.sin(0.7 * w), 0.009 * math.sin(0.7 * w - 0.3)]


def run_pattern(f, vr, points, ts=None):
    """Step through communication points; return {time: outputs} at multiples of 10 Ts.
    ts: the parameter Ts to set first (default: its start value, 1 ms)."""
    if ts is not None:
        f.setFloat64([vr["Ts"]], [ts])
    start(f)
    seen = {}
    for t, t_next in zip(points[:-1], points[1:]):
        f.setFloat64([vr["x_ref"], vr["y"]], window_input(t))
        f.doStep(t, t_next - t)
        k = round(t_next / TS)
        if abs(t_next - k * TS) < 1e-12 and k % WINDOW == 0:
            seen[k] = tuple(f.getFloat64([vr[n] for n in OUTPUTS]))
    return seen


def pattern_points(kind, n_windows=30):
    end = n_windows * WINDOW
    if kind == "Ts":
        return [k * TS for k in range(end + 1)]
    if kind == "Ts/3":
        return [j * TS / 3 for j in range(3 * end)] + [end * TS]
    if kind == "10Ts":
        return [k * WINDOW * TS for k in range(n_windows + 1)]
    rng = random.Random(42)  # jittered: 1 to 25 random points inside each window
    pts = []
    for w in range(n_windows):
        t0 = w * WINDOW * TS
        inner = sorted(rng.uniform(0.0, WINDOW * TS) for _ in range(rng.randint(1, 25)))
        pts += [t0] + [t0 + x for x in inner if 1e-9 < x < WINDOW * TS - 1e-9]
    return pts + [n_windows * WINDOW * TS]

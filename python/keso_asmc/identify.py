"""Model identification: the nominal third-order model of the paper's eq. (4),

    x''' = a1 x' + a2 x'' + b u + F,

fitted to a plant FMU, and the KesoAsmc start values consistent with it as an SSP parameter set.

The experiment (`Experiment`): the plant runs in a proportional position loop (it integrates u,
so open loop it drifts), whose reference moves slowly and steadily through mid-stroke, with a
multisine added to the command. The steady motion keeps the velocity on one side of zero, so
Coulomb friction is a constant force (part of F) and not a switch; the amplitude is scaled down
until the velocity's excursion stays within `velocity_margin` of the drift speed, so the
multisine never reverses the motion. Then a step is added to the command for the validation.

The fit (`fit`): a state-variable-filter least-squares estimate (linear in a1, a2, b, F and a
position term a0 x), then an output-error refinement (Gauss-Newton on a1, a2, b, F, a0 and the
initial velocity and acceleration) of the model run in the same P loop with the same reference and excitation,
discretized exactly for the zero-order-held command. The position term takes a spring between
the carriage and the frame (a force -k x: with leakage it enters the third-order equation as
a2 k/m x, which a constant F cannot absorb over the span, and biased a2 and b without it); it is
not part of eq. (4) and not in the parameter set. Optionally with a first-order lag of the
motor's speed loop in front of b, known or fitted (motor_lag=None): eq. (2) is ω = K_a u, a real
drive lags, and a lag of a few ms left out of the model biases a1 and b by tens of percent (it
sits in the band that identifies them).

The plant is driven by `run_plant_loop`, the one function here that talks to an FMU.

Pure numpy.
"""
from __future__ import annotations

import dataclasses
import math
import os

import numpy as np

from . import options

# ---------------------------------------------------------------------------------------------
# The experiment
# ---------------------------------------------------------------------------------------------


@dataclasses.dataclass
class Experiment:
    """How the plant is excited; every length in m, time in s, command in V.

    The span is short because V_c changes with the position: where the low side is held (V_c =
    the high chamber, proportional to its length of oil) a1 and b change by about 15 % over
    0.1 m of a 1.2 m cylinder, which already costs the fit accuracy on a lightly damped plant;
    the series compliance of two floating chambers is flat at mid-stroke. The drift speed keeps
    the velocity's sign with room for the multisine (velocity_margin)."""

    center: float  # the stroke position the excitation is centred on (mid-stroke)
    span: float = 0.1  # the piston travels this far during the excitation, centred on `center`
    velocity: float = 0.05  # the steady drift speed of the reference during the excitation
    gain: float = 100.0  # the P loop: u = gain (x_ref - y) + excitation [V/m]
    amplitude: float = 0.5  # rms of the multisine [V] (scaled down if the motion would reverse)
    band: tuple = (1.0, 30.0)  # multisine lines from .. to [Hz], 1 Hz apart (period 1 s)
    approach_time: float = 1.5  # the smooth move from the start position to the span's start
    settle_time: float = 0.5  # steady drift before the excitation starts
    step: float = 1.0  # the validation step added to the command [V]
    step_time: float = 0.3  # how long the step is held (the plant keeps drifting)
    step_size: float = 1e-3  # the communication step h (the controller's Ts)
    velocity_margin: float = 0.6  # the velocity may deviate from `velocity` by this fraction

    def excitation_time(self) -> float:
        return self.span / self.velocity

    def schedule(self, start_position: float, amplitude: float):
        """Arrays over the run (one entry per communication step): time, reference position,
        the added command, and the index ranges of the fit and validation windows."""
        h = self.step_size
        t_exc = self.excitation_time()
        lo = self.center - 0.5 * self.span
        # Phases: approach (cosine move to the ramp's start point minus the settle distance),
        # settle (steady drift), excitation, step.
        settle_start = lo - self.velocity * self.settle_time
        n_app = int(round(self.approach_time / h))
        n_set = int(round(self.settle_time / h))
        n_exc = int(round(t_exc / h))
        n_step = int(round(self.step_time / h))
        n = n_app + n_set + n_exc + n_step
        t = np.arange(n) * h
        x_ref = np.empty(n)
        s = np.arange(n_app) / n_app
        # A move whose velocity rises smoothly from 0 and ends at the drift speed: a cosine
        # blend of the start position and the drifting line.
        line = settle_start + self.velocity * (t[:n_app] - t[n_app])
        w = 0.5 - 0.5 * np.cos(np.pi * s)
        x_ref[:n_app] = (1 - w) * start_position + w * line
        x_ref[n_app:] = settle_start + self.velocity * (t[n_app:] - t[n_app])
        exc = np.zeros(n)
        i0 = n_app + n_set
        exc[i0:i0 + n_exc] = multisine(n_exc, h, self.band, amplitude)
        exc[i0 + n_exc:] = self.step
        return t, x_ref, exc, (i0, i0 + n_exc), (i0 + n_exc, n)


def multisine(n: int, h: float, band, rms: float) -> np.ndarray:
    """Lines 1 Hz apart over `band` [Hz] with Schroeder phases (a low crest factor), period 1 s,
    scaled to `rms`; it starts and ends each period at a zero crossing of its envelope."""
    f = np.arange(math.ceil(band[0]), math.floor(band[1]) + 1, 1.0)
    k = np.arange(1, len(f) + 1)
    phase = -np.pi * k * (k - 1) / len(f)
    t = np.arange(n) * h
    s = np.sin(2 * np.pi * np.outer(t, f) + phase).sum(axis=1)
    return s * (rms / np.sqrt(np.mean(s ** 2)))


# ---------------------------------------------------------------------------------------------
# The plant in the P loop (the one function that talks to an FMU)
# ---------------------------------------------------------------------------------------------


def run_plant_loop(fmu: str, command: str, position: str, x_ref, excitation, gain: float,
                   step_size: float, start_values: dict | None = None,
                   command_gain: float = 1.0, position_gain: float = 1.0) -> dict:
    """Runs the plant FMU with u_k = gain_k (x_ref_k - y_k) + excitation_k held over step k
    (gain a number or one per step);
    returns {"y": position at t_k, "u": the command applied over [t_k, t_k + h), "y0": the start
    position}. y_k is the plant's `position` output (times position_gain, to metres) before the
    step; the plant sees command_gain u.

    The package's loader (keso_asmc.fmus: typed start values, batched float reads and writes);
    not its co-simulation master, which couples FMUs: the P controller here is Python.
    """
    from .fmus import FmuArchive, Instance, Workdir

    with Workdir() as workdir:
        archive = FmuArchive.load(fmu, workdir, "plant")
        for name in (command, position, *(start_values or {})):
            if name not in archive.variables:
                raise KeyError(f"the plant has no variable {name!r}{options.did_you_mean(name, archive.variables)}")
        inst = Instance(archive, "plant")
        try:
            inst.set_parameters(start_values or {})
            inst.start(0.0)
            read, write, step = inst.float_reader([position]), inst.float_writer([command]), inst.stepper()
            n = len(x_ref)
            gains = np.broadcast_to(np.asarray(gain, dtype=float), (n,))
            y, u = np.empty(n), np.empty(n)
            for k in range(n):
                y[k] = read()[0] * position_gain
                u[k] = gains[k] * (x_ref[k] - y[k]) + excitation[k]
                write((command_gain * u[k],))
                step(k * step_size, step_size)
        finally:
            inst.free()
    return {"y": y, "u": u, "y0": float(y[0])}


# ---------------------------------------------------------------------------------------------
# The model and its exact discretization
# ---------------------------------------------------------------------------------------------


def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring with a Taylor series (small matrices)."""
    norm = np.abs(a).sum(axis=1).max()
    s = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    a = a / 2.0 ** s
    e = np.eye(len(a))
    term = np.eye(len(a))
    for k in range(1, 18):
        term = term @ a / k
        e = e + term
    for _ in range(s):
        e = e @ e
    return e


def continuous_model(a1: float, a2: float, b: float, motor_lag: float = 0.0, a0: float = 0.0):
    """(A, B_u, B_F) of eq. (5) for the state [x, x', x''] (plus ω/K_a when motor_lag > 0:
    τ w' = u - w and b w in place of b u); a0 x: a force that grows with the position (a spring
    to the frame, which eq. (4) lacks), fitted as a nuisance term like F."""
    if motor_lag > 0:
        A = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [a0, a1, a2, b], [0, 0, 0, -1 / motor_lag]])
        Bu = np.array([0, 0, 0, 1 / motor_lag])
        Bf = np.array([0, 0, 1, 0])
    else:
        A = np.array([[0, 1, 0], [0, 0, 1], [a0, a1, a2]], dtype=float)
        Bu = np.array([0, 0, b])
        Bf = np.array([0, 0, 1])
    return A.astype(float), Bu.astype(float), Bf.astype(float)


def discretize(A, Bu, Bf, h: float):
    """Exact zero-order-hold discretization of x' = A x + Bu u + Bf F."""
    n = len(A)
    m = np.zeros((n + 2, n + 2))
    m[:n, :n] = A
    m[:n, n] = Bu
    m[:n, n + 1] = Bf
    e = expm(m * h)
    return e[:n, :n], e[:n, n], e[:n, n + 1]


def simulate_loop(theta, x_ref, exc, gain, h, y0, motor_lag=0.0, w0=0.0, a0=0.0):
    """The model in the P loop: u_k = gain (x_ref_k - x_k) + exc_k; returns x_k (the position
    before step k), as run_plant_loop records y_k. theta = (a1, a2, b, F, v0, acc0); w0 the
    lagged command at the start (with motor_lag)."""
    a1, a2, b, F, v0, acc0 = theta
    Ad, Bd, Fd = discretize(*continuous_model(a1, a2, b, motor_lag, a0), h)
    n = len(Ad)
    # The loop closed on the discrete model, x_{k+1} = Acl x_k + Bd d_k + F Fd with the drive
    # d = gain x_ref + exc, solved in the closed loop's modes (a convolution instead of a
    # Python loop over the samples: the fit runs it thousands of times).
    C = np.zeros(n)
    C[0] = 1.0
    Acl = Ad - gain * np.outer(Bd, C)
    state = np.zeros(n)
    state[:3] = (y0, v0, acc0)
    if n == 4:
        state[3] = w0
    drive = gain * np.asarray(x_ref, dtype=float) + np.asarray(exc, dtype=float)
    N = len(drive)
    lam, V = np.linalg.eig(Acl)
    Vi = np.linalg.inv(V)
    cv = C @ V
    k = np.arange(N)
    powers = lam[None, :] ** k[:, None]  # lam_i^k
    free = (powers * (cv * (Vi @ state))).sum(axis=1)
    markov = (powers * (cv * (Vi @ Bd))).sum(axis=1)  # C Acl^m Bd
    # sum_{j<k} lam^(k-1-j) = (1 - lam^k) / (1 - lam), or k for a mode at 1 (the integrator,
    # gain = 0)
    one = np.abs(1 - lam) < 1e-12
    denominator = np.where(one, 1.0, 1 - lam)
    geometric = np.where(one[None, :], k[:, None], (1 - powers) / denominator[None, :])
    constant = (geometric * (cv * (Vi @ (Fd * F)))).sum(axis=1)
    size = 1 << (2 * N - 1).bit_length()
    conv = np.fft.irfft(np.fft.rfft(markov.real, size) * np.fft.rfft(drive, size), size)
    forced = np.zeros(N)
    forced[1:] = conv[:N - 1]
    return (free + constant).real + forced



# ---------------------------------------------------------------------------------------------
# The fit
# ---------------------------------------------------------------------------------------------


@dataclasses.dataclass
class Fit:
    a1: float
    a2: float
    b: float
    F: float
    vaf: float  # variance accounted for on the fit window [%], on y - x_ref
    validation_vaf: float  # the same on the step window
    step_plant: np.ndarray  # y - y(step start) over the validation step
    step_model: np.ndarray
    initial: tuple  # the state-variable-filter estimate (a1, a2, b, F)
    amplitude: float  # the multisine rms that was used [V]
    motor_lag: float
    a0: float = 0.0  # the position term's coefficient [1/s^3] (a spring to the frame), not part of eq. (4)


def state_variable_filter(y, u, h, bandwidth):
    """x_f, x_f', x_f'', x_f''' of y and u_f, 1_f through λ^4/(s+λ)^4 (signals held over each
    step): the derivatives of the filtered signals without differentiating noise."""
    lam = bandwidth
    # Controllable canonical form of λ^4 / (s + λ)^4: states are the filtered signal and its
    # first three derivatives.
    c = [lam ** 4, 4 * lam ** 3, 6 * lam ** 2, 4 * lam]
    A = np.zeros((4, 4))
    A[0, 1] = A[1, 2] = A[2, 3] = 1.0
    A[3] = [-c[0], -c[1], -c[2], -c[3]]
    B = np.array([0, 0, 0, lam ** 4])
    Ad, Bd, _ = discretize(A, B, np.zeros(4), h)

    def run(sig):
        out = np.empty((len(sig), 4))
        s = np.zeros(4)
        s[0] = sig[0]  # start at rest at the first value (less transient)
        for k, v in enumerate(sig):
            out[k] = s
            s = Ad @ s + Bd * v
        return out

    return run(y), run(u), run(np.ones(len(y)))


def gauss_newton(residual, theta, scale, iterations: int = 30):
    """Minimises |residual(theta)|^2 by Gauss-Newton with Levenberg damping and a forward
    difference Jacobian (step 1e-6 of `scale` per parameter); returns (theta, residual)."""
    theta = np.asarray(theta, dtype=float)
    r = residual(theta)
    cost = r @ r
    mu = 1e-3
    for _ in range(iterations):
        J = np.empty((len(r), len(theta)))
        for j in range(len(theta)):
            tp = theta.copy()
            tp[j] += 1e-6 * scale[j]
            J[:, j] = (residual(tp) - r) / (1e-6 * scale[j])
        Js = J * scale
        g = Js.T @ r
        H = Js.T @ Js
        improved = False
        for _ in range(8):
            damped = H + mu * np.diag(np.diag(H)) + 1e-12 * np.trace(H) * np.eye(len(H))
            step = -np.linalg.lstsq(damped, g, rcond=None)[0] * scale
            trial = theta + step
            rt = residual(trial)
            ct = rt @ rt
            if np.isfinite(ct) and ct < cost:
                theta, r, cost = trial, rt, ct
                mu = max(mu / 3, 1e-9)
                improved = True
                break
            mu *= 10
        if not improved or np.all(np.abs(step) < 1e-9 * scale):
            break
    return theta, r


#: Motor lags [s] tried as starting points when the lag is fitted (the output error has local
#: minima in the lag: the search starts from the best of these).
LAG_GRID = (0.0, 1e-3, 2e-3, 3e-3, 5e-3, 8e-3)


def fit(y, u, x_ref, exc, gain, h, window, validation, amplitude=float("nan"),
        motor_lag: float | None = 0.0, filter_bandwidth: float = 250.0,
        iterations: int = 30) -> Fit:
    """Fits (a1, a2, b, F) to a record of run_plant_loop over the index range `window`;
    `validation` is the range of the step (checked, not fitted). motor_lag: the known lag of
    the motor's speed loop [s], or None to fit it."""
    i0, i1 = window
    # 1. State-variable filter, least squares: x_f^(3) = a1 x_f' + a2 x_f'' + b u_f + F 1_f.
    yf, uf, onef = state_variable_filter(y, u, h, filter_bandwidth)
    skip = i0 + int(round(0.1 / h))  # the filter's start transient (10 time constants)
    sl = slice(skip, i1)
    # The position term a0 x_f (a spring) is fitted beside F and dropped from the result.
    reg = np.column_stack([yf[sl, 1], yf[sl, 2], uf[sl, 0], onef[sl, 0], yf[sl, 0]])
    initial5, *_ = np.linalg.lstsq(reg, yf[sl, 3], rcond=None)
    initial, a0_initial = initial5[:4], initial5[4]
    # 2. Output error in the P loop, from the filter's velocity and acceleration at i0.
    target = y[i0:i1]
    ref, ex = x_ref[i0:i1], exc[i0:i1]
    theta0 = np.array([*initial, yf[i0, 1], yf[i0, 2], a0_initial])
    scale6 = np.maximum(np.abs(theta0), [1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-2, 1.0])

    def run(th, r_, e_, lag=None):
        if lag is None:
            lag = max(th[7], 0.0) if len(th) == 8 else motor_lag
        return simulate_loop(th[:6], r_, e_, gain, h, y[i0], lag, lagged_command(u, i0, lag, h), a0=th[6])

    if motor_lag is None:
        # The lag: a short fit at each lag of the grid, then all seven from the best.
        starts = []
        for lag in LAG_GRID:
            th, r = gauss_newton(lambda t6, lag=lag: run(t6, ref, ex, lag) - target,
                                 theta0, scale6, 8)
            starts.append((r @ r, np.append(th, lag)))
        th_start = min(starts, key=lambda c: c[0])[1]
        theta, r = gauss_newton(lambda th: run(th, ref, ex) - target, th_start,
                                np.append(scale6, 1e-3), iterations)
    else:
        theta, r = gauss_newton(lambda th: run(th, ref, ex) - target, theta0, scale6, iterations)
    e_plant = target - ref
    vaf = 100.0 * (1 - np.var(r) / np.var(e_plant))
    # 3. Validation: the model continues through the step window from the fitted run (its state
    # at the window's end continues; simulated over window + validation and cut).
    j0, j1 = validation
    full = run(theta, x_ref[i0:j1], exc[i0:j1])
    # The response to the step: the deviation from the drifting reference, from its value at
    # the step.
    e_model = full[j0 - i0:] - x_ref[j0:j1]
    e_val = y[j0:j1] - x_ref[j0:j1]
    validation_vaf = 100.0 * (1 - np.var(e_val - e_model) / np.var(e_val))
    return Fit(a1=theta[0], a2=theta[1], b=theta[2], F=theta[3], vaf=vaf,
               validation_vaf=validation_vaf, step_plant=e_val - e_val[0],
               step_model=e_model - e_model[0], initial=tuple(initial),
               amplitude=amplitude,
               motor_lag=max(theta[7], 0.0) if len(theta) == 8 else motor_lag, a0=theta[6])


def lagged_command(u, i0: int, lag: float, h: float) -> float:
    """The state of the lag tau w' = u - w at step i0, the recorded commands (held over each
    step) run through it from w = u[0]."""
    if lag <= 0 or i0 == 0:
        return float(u[i0])
    a = math.exp(-h / lag)
    weights = (1 - a) * a ** np.arange(i0 - 1, -1, -1)
    return float(weights @ np.asarray(u[:i0]) + a ** i0 * u[0])


def velocity_excursion(y, h, window, drift):
    """Largest |x' - drift| over the window / drift, x' from the state-variable filter."""
    yf, _, _ = state_variable_filter(y, np.zeros(len(y)), h, 250.0)
    i0, i1 = window
    v = yf[i0 + int(round(0.1 / h)):i1, 1]
    return float(np.abs(v - drift).max() / abs(drift))


def identify(fmu: str, command: str, position: str, experiment: Experiment,
             start_values: dict | None = None, motor_lag: float | None = None, tries: int = 4,
             runner=run_plant_loop) -> Fit:
    """Runs the experiment on the plant FMU and fits eq. (4). The multisine's amplitude is
    reduced (up to `tries` runs) until the velocity stays within the experiment's margin of the
    drift speed; ValueError if it does not."""
    amplitude = experiment.amplitude
    start = None
    for _ in range(tries):
        if start is None:  # a two-step run reads the plant's start position
            probe = runner(fmu, command, position, np.zeros(2), np.zeros(2), 0.0,
                           experiment.step_size, start_values)
            start = probe["y0"]
        t, x_ref, exc, window, validation = experiment.schedule(start, amplitude)
        rec = runner(fmu, command, position, x_ref, exc, experiment.gain, experiment.step_size,
                     start_values)
        excursion = velocity_excursion(rec["y"], experiment.step_size, window, experiment.velocity)
        if excursion <= experiment.velocity_margin:
            return fit(rec["y"], rec["u"], x_ref, exc, experiment.gain, experiment.step_size,
                       window, validation, amplitude=amplitude, motor_lag=motor_lag)
        amplitude *= 0.8 * experiment.velocity_margin / excursion
    raise ValueError(f"the velocity still deviates {excursion:.0%} from the drift speed at a "
                     f"multisine of {amplitude:.3g} V rms: the plant is too lightly damped or "
                     f"too noisy for this experiment (lower --amplitude or raise --velocity)")


# ---------------------------------------------------------------------------------------------
# Physical parameters and the parameter set
# ---------------------------------------------------------------------------------------------

#: Table 1 (KesoAsmc's start values): the parameters a user usually knows from a datasheet.
TABLE1 = {"A_p": 7.854e-3, "D_p": 1.7e-5, "m_p": 1300.0, "beta_e": 900e6, "C_t": 4e-10,
          "V_c": 3.927e-3, "K_a": 25.13}


def nominal(p: dict) -> tuple:
    """(a1, a2, b) of eq. (4) from the seven physical parameters."""
    a, beta, m, vc = p["A_p"], p["beta_e"], p["m_p"], p["V_c"]
    return (-a * a * beta / (m * vc), -p["C_t"] * beta / vc, beta * a * p["D_p"] * p["K_a"] / (m * vc))


def physical_parameters(a1: float, a2: float, b: float, known: dict | None = None) -> dict:
    """The seven KesoAsmc parameters consistent with (a1, a2, b): A_p, D_p, m_p, beta_e as
    known (Table 1 where not given), V_c from a1, C_t from a2 (0 if the fit's a2 >= 0), and K_a
    from b. `nominal()` of the result gives back a1, a2 (unless clamped) and b."""
    p = dict(TABLE1)
    p.update(known or {})
    a, beta, m = p["A_p"], p["beta_e"], p["m_p"]
    if a1 >= 0 or b <= 0:
        raise ValueError(f"a1 = {a1:.4g} (must be < 0) and b = {b:.4g} (must be > 0): the fit "
                         f"is not an EHA of eq. (4) (check the sign of the command)")
    p["V_c"] = a * a * beta / (-a1 * m)
    p["C_t"] = max(-a2 * p["V_c"] / beta, 0.0)
    p["K_a"] = b * m * p["V_c"] / (beta * a * p["D_p"])
    return p


def write_parameter_set(path: str, params: dict, description: str = "") -> str:
    """The KesoAsmc start values as an SSP 1.0 parameter set (.ssv), validated against the XSD."""
    from .tuner.outputs import validate_ssv, write_ssv

    write_ssv(path, params, name="KesoAsmcIdentified", description=description)
    validate_ssv(path)
    return path


def report(fit: Fit, params: dict, true: tuple | None = None, h: float = 1e-3) -> str:
    """The fit as text: a1, a2, b (and against `true` if given), VAF, the step response."""
    lines = [f"nominal model (4) fitted: a1 = {fit.a1:.5g} 1/s^2, a2 = {fit.a2:.5g} 1/s, "
             f"b = {fit.b:.5g} m/(s^3 V), F = {fit.F:.4g} m/s^3"]
    if true is not None:
        for name, got, want in zip(("a1", "a2", "b"), (fit.a1, fit.a2, fit.b), true):
            lines.append(f"  {name}: {got:.5g} vs {want:.5g} ({100 * (got / want - 1):+.1f} %)")
    lines.append(f"variance accounted for (y - x_ref): {fit.vaf:.2f} % on the fit, "
                 f"{fit.validation_vaf:.2f} % on the validation step "
                 f"(multisine {fit.amplitude:.3g} V rms)")
    lines.append("step response to the validation step (y - x_ref from the step) [mm]: time, plant, fit")
    n = len(fit.step_plant)
    for ms in (5, 10, 20, 50, 100, 200, 300):
        k = int(round(ms * 1e-3 / h))
        if k < n:
            lines.append(f"  {ms:4d} ms {1e3 * fit.step_plant[k]:9.3f} {1e3 * fit.step_model[k]:9.3f}")
    lines.append("KesoAsmc parameters: " + ", ".join(f"{k} = {v:.6g}" for k, v in params.items()))
    return "\n".join(lines)


def add_plant_arguments(ap):
    """The options that name the plant FMU, its signals and its start values (identify and
    plantcheck): keso_asmc.options's, as in the quickstart and the tuner, and the experiment's
    centre and motor lag."""
    options.add_plant_options(ap, fmu_help="your plant FMU (FMI 3.0 or 2.0): plant=PATH", required_fmu=True,
                              keep_temp=False)
    ap.add_argument("--center", type=float, required=True, help="mid-stroke position [m]")
    ap.add_argument("--motor-lag", type=float, default=None,
                    help="the drive's speed-loop lag [s] if known (fitted otherwise)")


def plant_arguments(args) -> tuple:
    """(fmu, command, position, plant start values, the options as a dict) of parsed
    add_plant_arguments; OptionError for a bad or missing name."""
    from .tuner.loop import read_fmu

    o = options.plant_options(args)
    fmu = options.plant_fmu(o)
    try:
        with open(fmu, "rb") as f:
            model = read_fmu("plant", f.read(), fmu)
    except OSError as e:
        raise options.OptionError(f"--fmu plant={fmu}: {e.strerror}") from None
    command, position = options.plant_fmu_names(o, model.variables)
    return fmu, command, position, o["plant_start"], o


def add_arguments(ap):
    """All options of the identification (python -m keso_asmc.identify, tuner identify)."""
    add_plant_arguments(ap)
    ap.add_argument("--span", type=float, default=Experiment.span)
    ap.add_argument("--velocity", type=float, default=Experiment.velocity)
    ap.add_argument("--amplitude", type=float, default=Experiment.amplitude)
    ap.add_argument("--out", default="identified.ssv", help="the parameter set written (for --parameters)")
    ap.add_argument("known", nargs="*", metavar="NAME=VALUE",
                    help="what you know of A_p, D_p, m_p, beta_e (Table 1 otherwise)")


def run_arguments(args) -> int:
    """The identification of parsed add_arguments: the fit, its report, the parameter set."""
    try:
        fmu, command, position, start_values, _o = plant_arguments(args)
        known = options.name_values(args.known, ("A_p", "D_p", "m_p", "beta_e"))
    except options.OptionError as e:
        raise SystemExit(f"error: {e}") from None
    experiment = Experiment(center=args.center, span=args.span, velocity=args.velocity,
                            amplitude=args.amplitude)
    result = identify(fmu, command, position, experiment, start_values=start_values, motor_lag=args.motor_lag)
    params = physical_parameters(result.a1, result.a2, result.b, known)
    print(report(result, params, h=experiment.step_size))
    print(f"motor lag: {1e3 * result.motor_lag:.3f} ms ({'given' if args.motor_lag is not None else 'fitted'})")
    write_parameter_set(args.out, params, f"identified from {os.path.basename(str(fmu))} (VAF {result.vaf:.2f} %)")
    print(f"wrote {args.out}")
    return 0


def main(argv=None) -> int:
    """python -m keso_asmc.identify --fmu plant=PLANT.fmu [--connect controller.u=plant.NAME]
    [--signal position=plant.NAME] --center X [--plant-start NAME=VALUE ...] [--motor-lag S]
    [--out FILE.ssv] [A_p=... D_p=... m_p=... beta_e=...] (also python -m keso_asmc.tuner identify)"""
    import argparse

    ap = argparse.ArgumentParser(prog="keso_asmc.identify",
                                 description="Fit the nominal model (4) to a plant FMU and write "
                                             "the KesoAsmc parameters as an SSP parameter set")
    add_arguments(ap)
    return run_arguments(ap.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())

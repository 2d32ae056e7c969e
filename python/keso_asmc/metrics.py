"""Table 3's metrics (Lao & Chen 2024, Section IV.D) and the command's activity, once for the
main job, the tuner and the quickstart.

The tracking error is e = x - x_ref with the plant's TRUE position x where the plant has one
(the controller's own `e` output is the measured y - x_ref), sampled every h at t_k = k h.
"""
from __future__ import annotations

import numpy as np


def tracking(error, h: float) -> dict:
    """MAAE = max |e| [mm], MAE = mean |e| [mm], IAE = sum |e| h [mm s] of the samples `error` [m]."""
    ae = np.abs(error) * 1e3
    return {"MAAE": float(ae.max()), "MAE": float(ae.mean()), "IAE": float(ae.sum() * h)}


def command_noise(u) -> float:
    """Std of the sample-to-sample change of u [V]: the high-frequency content of the command."""
    return float(np.std(np.diff(u)))


def command_activity(u, h: float) -> float:
    """Mean |du/dt| [V/s] over the samples of u (0 for a single sample)."""
    return float(np.abs(np.diff(u)).sum() / (h * max(len(u) - 1, 1)))

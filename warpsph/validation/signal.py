"""Signal helpers shared by the validations."""
from __future__ import annotations

import numpy as np


def _integral_to(t: np.ndarray, v: np.ndarray, csum: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Exact integral of the piecewise-linear interpolant of v from t[0] to x (clamped to the record)."""
    x = np.clip(x, t[0], t[-1])
    k = np.clip(np.searchsorted(t, x, side="right") - 1, 0, t.size - 2)
    dx = x - t[k]
    slope = (v[k + 1] - v[k]) / np.maximum(t[k + 1] - t[k], 1e-300)
    return csum[k] + v[k] * dx + 0.5 * slope * dx * dx


def moving_average(t, v, width: float, at=None) -> np.ndarray:
    """Centred moving average of the piecewise-linear interpolant of v over a time window,
    evaluated at the sample times or at the times ``at``.

    Works on unevenly sampled series (a run samples every step, a digitised reference where its
    author put the points); near the ends the window is cut to the record."""
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    at = t if at is None else np.asarray(at, dtype=float)
    csum = np.concatenate([[0.0], np.cumsum((v[1:] + v[:-1]) * 0.5 * np.diff(t))])
    lo_t = np.maximum(at - 0.5 * width, t[0])
    hi_t = np.minimum(at + 0.5 * width, t[-1])
    span = np.clip(hi_t - lo_t, 1e-12, None)
    return (_integral_to(t, v, csum, hi_t) - _integral_to(t, v, csum, lo_t)) / span

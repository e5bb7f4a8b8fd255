"""Dam-break validation metrics against the stored reference data (see shared/reference/README.md).

Two benchmarks:

* MARIN dam break (Zhou, De Kat & Buchner 1999; Buchner 2002; numerical delta-SPH of Marrone et al.
  2011, CMAME 200:1526): column L = 2H x H against the left wall, impacted wall at x = 5.366 H.
  Pressure at the impacted wall 0.16 m (= 0.2667 H) above the floor, water levels at
  x = 3.713 H and 4.542 H. Dimensionless time t* = t sqrt(g/H), pressure P* = p/(rho g H).
* Martin & Moyce (1952, Phil. Trans. R. Soc. A 244:312) column collapse: front Z = x/a against
  T = n t sqrt(g/a) (n^2 = h0/a), residual height H* = eta/(n^2 a) against tau = t sqrt(g/a).

All functions take plain numpy arrays of a simulation's time history [s from release] and return
JSON-serialisable dicts (NaN becomes None). Reference curves are read with
:mod:`warpsph.validation.reference`; a missing file raises :class:`MissingReferenceError`.

Conventions chosen here (and why):

* Physical gate: no water can reach a point at distance d from the column face before
  t* = d / (2H), the dry-bed Ritter front speed 2 sqrt(gH) being an upper bound on the real front
  speed. Threshold crossings are only searched after that time, because the Zhou pressure
  digitisation carries signal noise of up to P* = 0.16 at t* < 1.6 (long before any water can
  arrive) that a bare 0.05 threshold would take for the impact.
* Threshold crossings are interpolated linearly between samples (sub-sample timing).
* Time averages and RMS differences are computed on the piecewise-linear interpolants over a
  uniform grid, so densely digitised stretches of a reference curve do not dominate.
* Gauge heights: the Zhou water levels sit on a 4-6 mm (0.007-0.009 H) baseline before the water
  arrives (plot baseline / sensor offset). Each gauge signal, simulated or reference, is therefore
  measured from its own pre-arrival baseline (median before the Ritter gate; 0 if no samples).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from warpsph.plotting import new_figure
from warpsph.validation.signal import moving_average

__all__ = [
    "MissingReferenceError",
    "zhou_metrics",
    "martin_moyce_metrics",
    "plot_zhou",
    "plot_martin_moyce",
    "ritter_earliest_arrival",
]

# --- MARIN / Zhou set-up and the acceptance criteria of the validation issue -------------------
MARIN_L_OVER_H = 2.0
MARIN_WALL_OVER_H = 5.366
IMPACT_THRESHOLD = 0.05  # P* defining the first impact
PEAK_WINDOW = 1.5  # t* after the first impact searched for the first peak
PLATEAU = (3.0, 5.5)  # t* range of the quasi-static plateau (before the second impact ~5.6)
GAUGE_THRESHOLD = 0.01  # h/H above the pre-arrival baseline that marks gauge arrival
GAUGE_T_MAX = 6.0  # gauge RMS over t* < 6 (before the reflected wave complicates the signal)
GAUGE_SHIFT_RANGE = (-0.5, 0.5)  # water-level time origin uncertain by ~0.1 s = 0.4 in t*
GRID_STEP = 0.005  # t* step of the uniform evaluation grid
# The first peak is picked on a 0.05 t* moving average (12 ms at H = 0.6 m), applied alike to
# the run and to the references: the digitised experimental curves have a point every 0.02-0.06
# t* around the peak and so do not resolve the acoustic spikes (period ~0.01 t*) that a weakly
# compressible run carries at first contact. The raw maximum is reported beside it.
PEAK_FILTER = 0.05
# Probe of the sensor face placed with its top edge at 0.16 m instead of its centre: the
# placement Greco (2001) found to agree better with these measurements, which Adami et al.
# (2012, JCP 231:7057) and TrixiParticles.jl use against the same Buchner curve. Reported beside
# the nominal sensor, never instead of it.
SENSOR_TOP_AT_016 = "p_wall_016_top"
TOL_IMPACT = 0.15  # absolute, in t*: the first impact against Buchner is a criterion
# Buchner's first peak and plateau at 0.16 m were criteria (+-30 %, +-15 %) until the issue's
# owner decided (issue item 11) to report them instead: the converged incompressible delta-SPH of
# De Courcy et al. (2024) gives a plateau of 0.35 at the centred height against the measured 0.54,
# as warpsph does; only Marrone's delta-SPH curve and a face with its top edge at 0.16 m read the
# experiment's value, so a miss there does not measure this solver's error. The wall-pressure
# profile is scored against that ISPH at all four heights over DECOURCY_WINDOW instead: the mean
# within 10 %, and the RMS of the PEAK_FILTER averages within 0.05 "at 80 per H". The filtered RMS
# falls with resolution (0.07-0.12 at 40 per H, 0.02-0.05 at 80) while the mean does not, so the
# RMS bound is a criterion at 80 per H and finer; a coarser run is reported against the same
# bound, not failed by it. A caller that gives no resolution gets the bound as stated.
TOL_ISPH_MEAN = 0.10  # relative
TOL_ISPH_RMS_FILTERED = 0.05  # P*
ISPH_RMS_RESOLUTION_PER_H = 80.0

ZHOU_PRESSURE = "zhou1999_pressure_wall_y0.16m_openmps.csv"
BUCHNER_P1 = "buchner2002_pressure_P1_y0.16m_trixi.csv"
BUCHNER_P2 = "buchner2002_pressure_P2_y0.584m_trixi.csv"
MARRONE_P1 = "marrone2011_deltaSPH_P1_trixi.csv"
# Incompressible delta-SPH of De Courcy et al. (2024, CMAME 420:116700) at H/dx = 400 with shifting,
# same tank and column, far-wall sensors centred 6, 30, 60 and 160 mm above the floor at H = 0.6 m
# (TrixiParticles' P1-P4): a converged numerical solution at the nominal 0.16 m height and below
# it, beside Marrone's. Probe name -> (height / H, file).
DECOURCY_P4 = "decourcy2024_isph_P4_y160mm_trixi.csv"
DECOURCY_SENSORS = {
    "p_wall_y006mm": (0.01, "decourcy2024_isph_P1_y6mm_trixi.csv"),
    "p_wall_y030mm": (0.05, "decourcy2024_isph_P2_y30mm_trixi.csv"),
    "p_wall_y060mm": (0.10, "decourcy2024_isph_P3_y60mm_trixi.csv"),
    "p_wall_016": (0.2667, DECOURCY_P4),
}
DECOURCY_WINDOW = (2.5, 5.5)  # t*: from the bore's arrival to the end of the plateau
# Probe name -> (gauge position x/H, Zhou water-level file at that position).
ZHOU_GAUGES = {
    "gauge_x3713": (3.713, "zhou1999_waterlevel_x2.228m_openmps.csv"),
    "gauge_x4542": (4.542, "zhou1999_waterlevel_x2.725m_openmps.csv"),
}

# --- Martin & Moyce ---------------------------------------------------------------------------
MM_FILES = {
    1: {
        "front": "mm1952_n2-1_front_2dp.csv",
        "front_secondary": "mm1952_n2-1_front_digitized_trixi.csv",
        "residual": "mm1952_n2-1_residual_height.csv",
    },
    2: {
        "front": "mm1952_n2-2_a2.25in_front_table2_lethe.csv",
        "front_secondary": "mm1952_n2-2_a2.25in_front_table2_universe-status.csv",
        "residual": "mm1952_n2-2_a2.25in_residual_height_table6.csv",
    },
}
MM_T_MAX = 3.0
MM_SHIFT_RANGE = (-0.6, 0.6)
TOL_MM_FRONT = 0.05  # shifted RMS of the relative front error


class MissingReferenceError(FileNotFoundError):
    """A reference CSV needed for a metric is absent (message names the file and directory)."""


# ----------------------------------------------------------------------------------------------
# Reference loading
# ----------------------------------------------------------------------------------------------
def _load_reference(name: str) -> dict[str, np.ndarray]:
    """Read reference CSV `name`, turning every "not there" into MissingReferenceError."""
    from warpsph.validation import reference  # lazy: keeps this module importable on its own

    try:
        directory = reference.reference_dir()
    except FileNotFoundError as exc:
        raise MissingReferenceError(
            f"reference file {name!r} is needed but no reference directory was found: {exc}"
        ) from exc
    if not (Path(directory) / name).is_file():
        raise MissingReferenceError(
            f"reference file {name!r} not found in directory {str(directory)!r} "
            f"(set {reference.ENV_VAR} to the folder holding the reference CSVs)"
        )
    return reference.load_csv(name)


def reference_curve(name: str, t_col: str, v_col: str) -> tuple[np.ndarray, np.ndarray]:
    """(t, v) columns of a reference file, sorted by t, without NaN rows."""
    data = _load_reference(name)
    for col in (t_col, v_col):
        if col not in data:
            raise KeyError(f"reference file {name!r} has no column {col!r}; columns: {list(data)}")
    return _sorted_curve(data[t_col], data[v_col])


def _sorted_curve(t, v) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    keep = np.isfinite(t) & np.isfinite(v)
    order = np.argsort(t[keep], kind="stable")
    return t[keep][order], v[keep][order]


# ----------------------------------------------------------------------------------------------
# Signal helpers (all on piecewise-linear interpolants)
# ----------------------------------------------------------------------------------------------
def ritter_earliest_arrival(x_over_H: float, L_over_H: float = MARIN_L_OVER_H) -> float:
    """Earliest possible arrival time t* = t sqrt(g/H) of water at x: the dry-bed dam-break front
    (Ritter 1892) moves at 2 sqrt(gH), faster than any real front, so t* >= (x - L) / (2H)."""
    return max(0.0, (x_over_H - L_over_H) / 2.0)


def first_crossing(t: np.ndarray, v: np.ndarray, threshold: float, t_min: float = -np.inf) -> float:
    """First time at or after t_min where v exceeds threshold, interpolated between samples;
    NaN if it never does."""
    t, v = np.asarray(t, float), np.asarray(v, float)
    idx = np.flatnonzero((t >= t_min) & (v > threshold))
    if idx.size == 0:
        return math.nan
    i = idx[0]
    if i == 0 or t[i - 1] < t_min or v[i - 1] > threshold:
        return float(t[i])
    frac = (threshold - v[i - 1]) / (v[i] - v[i - 1])
    return float(t[i - 1] + frac * (t[i] - t[i - 1]))


def window_peak(t: np.ndarray, v: np.ndarray, t0: float, width: float) -> tuple[float, float]:
    """(time, value) of the maximum of v over [t0, t0 + width]; NaNs if t0 is NaN or no sample."""
    if not math.isfinite(t0):
        return math.nan, math.nan
    sel = (t >= t0) & (t <= t0 + width)
    if not sel.any():
        return math.nan, math.nan
    i = np.argmax(np.where(sel, v, -np.inf))
    return float(t[i]), float(v[i])


def _grid(t0: float, t1: float, step: float = GRID_STEP) -> np.ndarray:
    n = max(2, int(math.ceil((t1 - t0) / step)) + 1)
    return np.linspace(t0, t1, n)


def time_average(t: np.ndarray, v: np.ndarray, t0: float, t1: float) -> float:
    """Mean of the linear interpolant of v over [t0, t1]; NaN if the samples do not cover it."""
    if t.size < 2 or t[0] > t0 or t[-1] < t1:
        return math.nan
    knots = np.concatenate(([t0], t[(t > t0) & (t < t1)], [t1]))
    values = np.interp(knots, t, v)
    # Trapezoid rule by hand: np.trapezoid is numpy >= 2 only, np.trapz is gone in numpy 2.x.
    integral = np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(knots))
    return float(integral / (t1 - t0))


def _rms_difference(t_a, v_a, t_b, v_b, t0: float, t1: float, shift: float = 0.0) -> float:
    """RMS of a(t + shift) - b(t) on a uniform grid over [t0, t1] (both interpolated linearly)."""
    if t1 <= t0:
        return math.nan
    grid = _grid(t0, t1)
    diff = np.interp(grid + shift, t_a, v_a) - np.interp(grid, t_b, v_b)
    return float(np.sqrt(np.mean(diff**2)))


def _minimise_shift(cost: Callable[[float], float], lo: float, hi: float, step: float = 0.002) -> float:
    """Global minimiser of a 1-D cost on [lo, hi]: grid search, then golden-section refinement
    inside the best grid cell (the cost of piecewise-linear curves is V-shaped, not smooth)."""
    shifts = np.linspace(lo, hi, max(3, int(round((hi - lo) / step)) + 1))
    costs = np.array([cost(s) for s in shifts])
    i = int(np.nanargmin(costs))
    a, b = shifts[max(i - 1, 0)], shifts[min(i + 1, shifts.size - 1)]
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = cost(c), cost(d)
    for _ in range(60):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = cost(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = cost(d)
    best = 0.5 * (a + b)
    return float(best if cost(best) <= costs[i] else shifts[i])


def _baseline(t: np.ndarray, v: np.ndarray, t_gate: float) -> float:
    """Median of v before water can arrive (t < t_gate); 0 if there are no such samples."""
    pre = v[t < t_gate]
    return float(np.median(pre)) if pre.size else 0.0


def _compare(reference: float, simulated: float, tolerance: float | None, relative: bool) -> dict:
    """One metric: reference and simulated value, (relative) error and pass flag."""
    if relative:
        error = (simulated - reference) / reference if reference else math.nan
    else:
        error = simulated - reference
    passed = None
    if tolerance is not None:
        passed = bool(math.isfinite(error) and abs(error) <= tolerance)
    return {
        "reference": reference,
        "simulated": simulated,
        "error": error,
        "error_kind": "relative" if relative else "absolute",
        "tolerance": tolerance,
        "pass": passed,
    }


def _json_clean(obj):
    """numpy scalars -> Python, NaN/inf -> None, recursively: strict-JSON output."""
    if isinstance(obj, dict):
        return {str(k): _json_clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_clean(v) for v in obj]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    return obj


# ----------------------------------------------------------------------------------------------
# MARIN / Zhou dam break
# ----------------------------------------------------------------------------------------------
def _impact_summary(t_star, p_star, t_gate) -> dict:
    """First impact, first peak (of the PEAK_FILTER average, the raw maximum beside it) and
    plateau mean of one wall-pressure curve."""
    t_imp = first_crossing(t_star, p_star, IMPACT_THRESHOLD, t_min=t_gate)
    # The average is evaluated on the samples and on a uniform grid, so a sparse digitised curve
    # and a densely sampled run are treated alike.
    at = np.union1d(t_star, _grid(t_star[0], t_star[-1]))
    t_peak, p_peak = window_peak(at, moving_average(t_star, p_star, PEAK_FILTER, at), t_imp, PEAK_WINDOW)
    return {
        "first_impact_tstar": t_imp,
        "peak_tstar": t_peak,
        "peak_Pstar": p_peak,
        "peak_Pstar_unfiltered": window_peak(t_star, p_star, t_imp, PEAK_WINDOW)[1],
        "plateau_mean_Pstar": time_average(t_star, p_star, *PLATEAU),
    }


# metric key in the result -> (key in _impact_summary, relative error?, tolerance as a criterion)
SENSOR_METRICS = {
    "first_impact_tstar": ("first_impact_tstar", False, TOL_IMPACT),
    "first_peak_Pstar": ("peak_Pstar", True, None),
    "plateau_mean_Pstar": ("plateau_mean_Pstar", True, None),
}
IMPACT_EXPERIMENT = "buchner2002"  # the first-impact criterion's reference
TOP_EDGE_REASON = "the face's top edge at 0.16 m: a sensitivity to the sensor's placement, not a criterion"


def _reported(entry: dict, reason: str) -> dict:
    """An entry shown with its deviation and why it is not pass/fail; it never decides `pass`."""
    return {**entry, "pass": None, "role": "reported", "reason": reason}


def _sensor_scores(sim: dict, experiments: dict, reason_for: Callable[[str, str], str | None]) -> dict:
    """SENSOR_METRICS of one simulated sensor against each experiment. reason_for(key, experiment)
    is None where the entry is a criterion (only a metric with a tolerance can be one), else the
    reason it is reported."""
    out: dict = {}
    for key, (metric, relative, tolerance) in SENSOR_METRICS.items():
        out[key] = {}
        for name, ref in experiments.items():
            reason = reason_for(key, name)
            if reason is None:
                assert tolerance is not None, f"{key} has no tolerance to be a criterion with"
                out[key][name] = {**_compare(ref[metric], sim[metric], tolerance, relative), "role": "criterion"}
            else:
                out[key][name] = _reported(_compare(ref[metric], sim[metric], None, relative), reason)
    return out


def _centred_sensor_reasons(isph: dict) -> Callable[[str, str], str | None]:
    """Why each entry of the nominal sensor but the first impact against Buchner is only reported;
    `isph` is the converged ISPH's summary at the same height, quoted as the evidence."""
    levels = {"first_peak_Pstar": ("first peak", "peak_Pstar"), "plateau_mean_Pstar": ("plateau", "plateau_mean_Pstar")}

    def reason(key: str, experiment: str) -> str | None:
        if key == "first_impact_tstar":
            if experiment == IMPACT_EXPERIMENT:
                return None
            return "a second digitisation of the same experiment; the criterion uses Buchner's"
        what, metric = levels[key]
        return (f"the converged ISPH misses the experiment's {what} at the centred height too: "
                f"it gives {isph[metric]:.2f}")

    return reason


def _criteria(result: dict) -> dict[str, bool]:
    """The flags that decide `pass` (issue item 11): the first impact against Buchner, and at
    each of the four ISPH heights the mean and (at 80 per H or finer) the filtered RMS. A sensor
    missing from the run fails its criteria: the profile is scored at all four heights."""
    flags = {f"first_impact_vs_{IMPACT_EXPERIMENT}": bool(result["first_impact_tstar"][IMPACT_EXPERIMENT]["pass"])}
    profile = result["decourcy2024_ISPH_profile"]
    for key in DECOURCY_SENSORS:
        entry = profile.get(key)
        flags[f"isph_mean_{key}"] = bool(entry and entry["mean_check"]["pass"])
        if entry is None or entry["rms_filtered_check"]["role"] == "criterion":
            flags[f"isph_rms_filtered_{key}"] = bool(entry and entry["rms_filtered_check"]["pass"])
    return flags


def marrone_curves() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The delta-SPH curves of Marrone et al. 2011 at P1, keyed by resolution label ("H40", ...)."""
    data = _load_reference(MARRONE_P1)
    prefix = "P_star_dSPH_"
    return {
        key[len(prefix):]: _sorted_curve(data["t_star"], data[key])
        for key in data
        if key.startswith(prefix)
    }


def _gauge_metrics(t_star, h_over_H, x_over_H, ref_file, L_over_H) -> dict:
    """Arrival time and RMS height error of one water-level gauge against Zhou et al. (1999)."""
    t_ref, h_ref = reference_curve(ref_file, "t_star", "h_over_H")
    gate = ritter_earliest_arrival(x_over_H, L_over_H)
    sim = h_over_H - _baseline(t_star, h_over_H, gate)
    ref = h_ref - _baseline(t_ref, h_ref, gate)
    arrival = _compare(
        first_crossing(t_ref, ref, GAUGE_THRESHOLD, gate),
        first_crossing(t_star, sim, GAUGE_THRESHOLD, gate),
        None,
        relative=False,
    )
    t0 = max(0.0, t_star[0], t_ref[0])
    t1 = min(GAUGE_T_MAX, t_star[-1], t_ref[-1])
    rms = _rms_difference(t_star, sim, t_ref, ref, t0, t1)

    def cost(shift: float) -> float:
        return _rms_difference(t_star, sim, t_ref, ref, t0, t1, shift)

    shift = _minimise_shift(cost, *GAUGE_SHIFT_RANGE) if t1 > t0 else math.nan
    return {
        "reference_file": ref_file,
        "x_over_H": x_over_H,
        "arrival_threshold_h_over_H": GAUGE_THRESHOLD,
        "arrival_tstar": arrival,
        "rms_h_over_H": rms,
        "rms_window_tstar": [t0, t1],
        # Informational: the Zhou water-level time origin is uncertain by ~0.4 in t* (README).
        "best_shift_tstar": shift,
        "rms_h_over_H_shifted": cost(shift) if math.isfinite(shift) else math.nan,
        "criterion": "none in the validation issue (informational)",
    }


def zhou_metrics(
    time,
    probes: Mapping[str, np.ndarray],
    H: float,
    rho: float = 1000.0,
    g: float = 9.81,
    *,
    L: float | None = None,
    x_wall: float | None = None,
    resolution_per_H: float | None = None,
) -> dict:
    """Validation metrics of a MARIN dam-break run against Buchner (2002), Zhou et al. (1999) and
    the converged ISPH of De Courcy et al. (2024).

    Args:
        time: sample times [s from release], increasing.
        probes: ``p_wall_016`` (required; pressure [Pa] on the impacted wall, sensor face centred
            0.2667 H above the floor), ``p_wall_y006mm`` / ``p_wall_y030mm`` / ``p_wall_y060mm``
            (the ISPH's lower sensors; a run without them fails their criteria), optional
            ``p_wall_016_top`` (the face with its top edge there, see SENSOR_TOP_AT_016),
            ``p_wall_058`` (0.9733 H, compared with Buchner's P2, informational), ``gauge_x3713`` /
            ``gauge_x4542`` (water height [m] at x = 3.713 H / 4.542 H).
        H: column height [m]; rho, g: density and gravity used for P* = p / (rho g H).
        L, x_wall: column width and impacted-wall position [m] (default 2H and 5.366 H), used only
            for the physical earliest-arrival gate.
        resolution_per_H: particles per H of the run; below 80 the bound on the filtered RMS is
            reported, not applied (see TOL_IMPACT's comment); None applies it.

    Returns:
        JSON-serialisable dict: ``first_impact_tstar``, ``first_peak_Pstar``,
        ``plateau_mean_Pstar`` of the nominal sensor (each keyed by experiment, with
        reference/simulated/error, ``role`` "criterion" or "reported" and, if reported, the
        ``reason``); ``decourcy2024_ISPH_profile`` (per sensor: mean over t* 2.5-5.5 and RMS, with
        ``mean_check`` and ``rms_filtered_check``); ``criteria`` (name -> flag) and ``pass`` (all
        of them). Criteria: first impact within +-0.15 in t* of Buchner's; at each ISPH height the
        mean within 10 % and the RMS of the 0.05 t* averages <= 0.05 (at 80 per H). Reported
        beside them: Buchner's and Zhou's peak and plateau, Marrone et al. (2011) and the ISPH
        summaries at 0.16 m, ``sensor_top_at_016`` (with ``p_wall_016_top``), ``upper_sensor``
        and ``gauges``.
    """
    if "p_wall_016" not in probes:
        raise KeyError("probes must contain 'p_wall_016' (wall pressure at 0.16 m, Pa)")
    L_over_H = MARIN_L_OVER_H if L is None else L / H
    wall_over_H = MARIN_WALL_OVER_H if x_wall is None else x_wall / H
    t_star = np.asarray(time, dtype=float) * math.sqrt(g / H)
    scale = rho * g * H
    wall_gate = ritter_earliest_arrival(wall_over_H, L_over_H)

    def p_star(key: str) -> np.ndarray:
        return np.asarray(probes[key], float) / scale

    sim = _impact_summary(t_star, p_star("p_wall_016"), wall_gate)
    experiments = {
        "buchner2002": _impact_summary(*reference_curve(BUCHNER_P1, "t_star", "P_star"), wall_gate),
        "zhou1999": _impact_summary(*reference_curve(ZHOU_PRESSURE, "t_star", "P_star"), wall_gate),
    }
    isph_at_016 = _impact_summary(*reference_curve(DECOURCY_P4, "t_star", "P_star"), wall_gate)
    result: dict = {
        "inputs": {
            "H": H, "rho": rho, "g": g, "L_over_H": L_over_H, "x_wall_over_H": wall_over_H,
            "resolution_per_H": resolution_per_H,
            "impact_threshold_Pstar": IMPACT_THRESHOLD, "earliest_arrival_gate_tstar": wall_gate,
            "peak_window_tstar": PEAK_WINDOW, "peak_filter_tstar": PEAK_FILTER, "plateau_tstar": list(PLATEAU),
            "tolerance_first_impact_tstar": TOL_IMPACT, "tolerance_isph_mean_rel": TOL_ISPH_MEAN,
            "bound_isph_rms_filtered_Pstar": TOL_ISPH_RMS_FILTERED,
            "bound_isph_rms_applies_from_per_H": ISPH_RMS_RESOLUTION_PER_H,
        },
        "simulated": sim,
        **_sensor_scores(sim, experiments, _centred_sensor_reasons(isph_at_016)),
    }
    result["first_peak_tstar"] = {name: ref["peak_tstar"] for name, ref in experiments.items()}
    if SENSOR_TOP_AT_016 in probes:
        # The face whose top edge is at 0.16 m (Greco 2001; Adami et al. 2012): a sensitivity.
        sim_top = _impact_summary(t_star, p_star(SENSOR_TOP_AT_016), wall_gate)
        result["sensor_top_at_016"] = {"probe": SENSOR_TOP_AT_016, "simulated": sim_top,
                                       **_sensor_scores(sim_top, experiments, lambda *_: TOP_EDGE_REASON)}
    result["marrone2011_deltaSPH"] = {
        label: _impact_summary(t, v, wall_gate) for label, (t, v) in marrone_curves().items()
    }
    result["decourcy2024_ISPH_H400_y160mm"] = isph_at_016
    # informational: the nominal sensor's curve against the experiment, beside its RMS against the
    # converged numerical solution at the same height (in the profile below)
    result["centred_sensor_curve_rms_Pstar"] = {
        "window_tstar": list(DECOURCY_WINDOW),
        "vs_buchner2002": _rms_difference(t_star, p_star("p_wall_016"),
                                          *reference_curve(BUCHNER_P1, "t_star", "P_star"), *DECOURCY_WINDOW),
    }
    result["decourcy2024_ISPH_profile"] = {
        key: _isph_sensor_metrics(t_star, p_star(key), y_over_H, fname, resolution_per_H)
        for key, (y_over_H, fname) in DECOURCY_SENSORS.items()
        if key in probes
    }
    if "p_wall_058" in probes:
        result["upper_sensor"] = _upper_sensor_metrics(t_star, p_star("p_wall_058"))
    result["gauges"] = {
        key: _gauge_metrics(t_star, np.asarray(probes[key], float) / H, x, fname, L_over_H)
        for key, (x, fname) in ZHOU_GAUGES.items()
        if key in probes
    }
    result["criteria"] = _criteria(result)
    result["pass"] = all(result["criteria"].values())
    return _json_clean(result)


def _isph_sensor_metrics(t_star, p_star, y_over_H: float, ref_file: str, resolution_per_H: float | None) -> dict:
    """One far-wall sensor against De Courcy et al.'s ISPH at the same height: its mean (a
    criterion) and its RMS, raw (informational) and of the PEAK_FILTER averages (bounded)."""
    t_ref, p_ref = reference_curve(ref_file, "t_star", "P_star")
    grid = _grid(*DECOURCY_WINDOW)
    mean_isph = time_average(t_ref, p_ref, *DECOURCY_WINDOW)
    mean_sim = time_average(t_star, p_star, *DECOURCY_WINDOW)
    # both curves on the PEAK_FILTER average: without the weakly compressible run's acoustic
    # ringing (period ~0.01-0.05 t*), which the incompressible reference does not have
    rms_filtered = float(np.sqrt(np.mean((moving_average(t_star, p_star, PEAK_FILTER, grid)
                                          - moving_average(t_ref, p_ref, PEAK_FILTER, grid)) ** 2)))
    return {
        "reference_file": ref_file,
        "y_over_H": y_over_H,
        "window_tstar": list(DECOURCY_WINDOW),
        "mean_Pstar_isph": mean_isph,
        "mean_Pstar_simulated": mean_sim,
        "rms_Pstar": _rms_difference(t_star, p_star, t_ref, p_ref, *DECOURCY_WINDOW),
        "rms_Pstar_filtered": rms_filtered,
        "mean_check": {**_compare(mean_isph, mean_sim, TOL_ISPH_MEAN, relative=True), "role": "criterion"},
        "rms_filtered_check": _rms_bound_check(rms_filtered, resolution_per_H),
    }


def _rms_bound_check(rms: float, resolution_per_H: float | None) -> dict:
    """The filtered RMS against its bound: a criterion at ISPH_RMS_RESOLUTION_PER_H or finer,
    reported against the same bound below it (the RMS falls with resolution)."""
    within = bool(math.isfinite(rms) and rms <= TOL_ISPH_RMS_FILTERED)
    entry = {"reference": None, "simulated": rms, "error": None, "error_kind": "bound",
             "tolerance": TOL_ISPH_RMS_FILTERED, "within_bound": within, "pass": within, "role": "criterion"}
    if resolution_per_H is not None and resolution_per_H < ISPH_RMS_RESOLUTION_PER_H * (1 - 1e-9):
        return _reported(entry, f"at {resolution_per_H:g} per H; the bound is stated at "
                                f"{ISPH_RMS_RESOLUTION_PER_H:g} per H and the RMS falls with resolution")
    return entry


def _upper_sensor_metrics(t_star, p_star) -> dict:
    """Maximum P* at 0.9733 H against Buchner's P2 (0.584 m) over the record up to t* = 7.
    Informational: the P2 signal is small (max P* ~ 0.24) and its sensor height is uncertain."""
    t_ref, p_ref = reference_curve(BUCHNER_P2, "t_star", "P_star")

    def peak(t, v):
        return window_peak(t, v, 0.0, 7.0)

    t_sim_peak, p_sim_peak = peak(t_star, p_star)
    t_ref_peak, p_ref_peak = peak(t_ref, p_ref)
    return {
        "reference_file": BUCHNER_P2,
        "peak_Pstar": _compare(p_ref_peak, p_sim_peak, None, relative=True),
        "peak_tstar": _compare(t_ref_peak, t_sim_peak, None, relative=False),
        "criterion": "none in the validation issue (informational)",
    }


# ----------------------------------------------------------------------------------------------
# Martin & Moyce (1952)
# ----------------------------------------------------------------------------------------------
def _front_fit(T_sim, Z_sim, ref_file: str) -> dict:
    """Relative RMS of the front against one MM list, unshifted and after the best time shift.

    The shift dT means sim(T) ~ ref(T - dT): dT > 0 is a simulation that lags the experiment
    (the experimental release instant is the usual suspect). Reference points are fixed (T <= 3
    and within the run, T = 0 excluded as it is the initial state); the admissible positive
    shift shrinks if the run does not extend far enough past the last point.
    """
    T_ref, Z_ref = reference_curve(ref_file, "T", "Z")
    keep = (T_ref > 0) & (T_ref <= min(MM_T_MAX, T_sim[-1]))
    T_ref, Z_ref = T_ref[keep], Z_ref[keep]
    if T_ref.size < 3:
        raise ValueError(f"simulation covers too few points of {ref_file!r} (T_end = {T_sim[-1]:.3f})")

    def rms(shift: float) -> float:
        rel = (np.interp(T_ref + shift, T_sim, Z_sim) - Z_ref) / Z_ref
        return float(np.sqrt(np.mean(rel**2)))

    lo, hi = MM_SHIFT_RANGE[0], min(MM_SHIFT_RANGE[1], T_sim[-1] - T_ref[-1])
    shift = _minimise_shift(rms, lo, hi)
    return {
        "reference_file": ref_file,
        "n_points": int(T_ref.size),
        "T_range": [float(T_ref[0]), float(T_ref[-1])],
        "rms_rel_Z_unshifted": rms(0.0),
        "shift_range_T": [lo, hi],
        "best_shift_T": shift,
        "rms_rel_Z_shifted": rms(shift),
        "tolerance": TOL_MM_FRONT,
        "pass": rms(shift) <= TOL_MM_FRONT,
    }


def _residual_fit(tau_sim, H_sim, ref_file: str, shift_tau: float) -> dict:
    """RMS (absolute, H* is already O(1)) of the residual column height against MM, unshifted and
    with the front's time shift converted to tau (tau = T / n)."""
    tau_ref, H_ref = reference_curve(ref_file, "tau", "H")
    keep = (tau_ref > 0) & (tau_ref <= tau_sim[-1])
    tau_ref, H_ref = tau_ref[keep], H_ref[keep]
    if tau_ref.size == 0:
        raise ValueError(f"simulation too short for {ref_file!r} (tau_end = {tau_sim[-1]:.3f})")

    def rms(shift: float) -> float:
        return float(np.sqrt(np.mean((np.interp(tau_ref + shift, tau_sim, H_sim) - H_ref) ** 2)))

    return {
        "reference_file": ref_file,
        "n_points": int(tau_ref.size),
        "tau_range": [float(tau_ref[0]), float(tau_ref[-1])],
        "rms_H_unshifted": rms(0.0),
        "shift_tau": shift_tau,
        "rms_H_with_front_shift": rms(shift_tau),
        "criterion": "none in the validation issue (informational)",
    }


def _mm_scaled(time, front_x, column_height, a, n2, g):
    """(T, Z, tau, H*) of a run, in the Martin & Moyce scalings."""
    if n2 not in MM_FILES:
        raise ValueError(f"Martin & Moyce reference data exist for n2 = 1 or 2, not {n2}")
    t = np.asarray(time, dtype=float)
    tau = t * math.sqrt(g / a)
    return math.sqrt(n2) * tau, np.asarray(front_x, float) / a, tau, np.asarray(column_height, float) / (n2 * a)


def martin_moyce_metrics(time, front_x, column_height, a: float, n2: float = 1.0, g: float = 9.81) -> dict:
    """Front and residual-height metrics of a column collapse against Martin & Moyce (1952).

    Args:
        time: sample times [s from release], increasing (time[0] = 0: before release the front is
            taken at its initial position when a shift asks for earlier times).
        front_x: surge-front position from the back wall [m] (front_x = a at t = 0).
        column_height: water height on the back wall [m] (n2 * a at t = 0).
        a: column width [m]; n2: n^2 = height / width (1 or 2); g: gravity [m/s^2].

    Returns:
        JSON-serialisable dict with ``front`` (primary table and a second transcription: relative
        RMS of Z for T <= 3, unshifted and after the best shift dT in [-0.6, 0.6]),
        ``residual_height`` and ``pass`` (primary shifted RMS <= 5 %). T = n t sqrt(g/a), while
        the residual height uses tau = t sqrt(g/a) with no factor n (MM 1952; README).
    """
    n2_key = int(round(n2))
    if abs(n2 - n2_key) > 1e-9:
        raise ValueError(f"Martin & Moyce reference data exist for n2 = 1 or 2, not {n2}")
    T, Z, tau, Hs = _mm_scaled(time, front_x, column_height, a, n2_key, g)
    files = MM_FILES[n2_key]
    primary = _front_fit(T, Z, files["front"])
    secondary = _front_fit(T, Z, files["front_secondary"])
    residual = _residual_fit(tau, Hs, files["residual"], primary["best_shift_T"] / math.sqrt(n2_key))
    return _json_clean({
        "n2": n2_key,
        "a": a,
        "front": {"primary": primary, "secondary": secondary},
        "residual_height": residual,
        "pass": primary["pass"],
    })


# ----------------------------------------------------------------------------------------------
# Plots (matplotlib is optional: imported only here)
# ----------------------------------------------------------------------------------------------
def _figure(nrows: int, ncols: int, size: tuple[float, float]):
    fig = new_figure(size)
    return fig, fig.subplots(nrows, ncols, squeeze=False)


def plot_zhou(time, probes: Mapping[str, np.ndarray], H: float, path, rho: float = 1000.0, g: float = 9.81) -> Path:
    """PNG of the simulated wall pressures and water levels against Buchner (2002), Zhou et al.
    (1999) and Marrone et al. (2011) delta-SPH, in t* = t sqrt(g/H), P* = p/(rho g H), h/H."""
    t_star = np.asarray(time, float) * math.sqrt(g / H)
    fig, axes = _figure(2, 2, (11.0, 7.5))
    ax = axes[0, 0]
    ax.plot(*reference_curve(BUCHNER_P1, "t_star", "P_star"), "k.", ms=3, label="Buchner 2002 (exp.)")
    ax.plot(*reference_curve(ZHOU_PRESSURE, "t_star", "P_star"), "x", color="0.5", ms=3, label="Zhou 1999 (exp.)")
    marrone = marrone_curves()
    if "H320" in marrone:
        ax.plot(*marrone["H320"], "g--", lw=1, label=r"Marrone 2011 $\delta$-SPH H/dx=320")
    ax.plot(*reference_curve(DECOURCY_P4, "t_star", "P_star"), "m:", lw=1,
            label=r"De Courcy 2024 ISPH H/dx=400, centred at 0.2667 H")
    if "p_wall_016" in probes:
        ax.plot(t_star, np.asarray(probes["p_wall_016"]) / (rho * g * H), "r-", lw=1.0,
                label="simulation, sensor centred at 0.2667 H")
    if SENSOR_TOP_AT_016 in probes:
        ax.plot(t_star, np.asarray(probes[SENSOR_TOP_AT_016]) / (rho * g * H), "b-", lw=0.8, alpha=0.8,
                label="simulation, sensor top at 0.2667 H")
    # the acoustic spikes at first contact would otherwise set the scale
    ax.set(title="wall pressure at y = 0.2667 H", ylabel=r"$P^* = p/(\rho g H)$", ylim=(-0.3, 1.5))
    ax = axes[0, 1]
    ax.plot(*reference_curve(BUCHNER_P2, "t_star", "P_star"), "k.", ms=3, label="Buchner 2002 P2 (exp.)")
    if "p_wall_058" in probes:
        ax.plot(t_star, np.asarray(probes["p_wall_058"]) / (rho * g * H), "r-", lw=1.2, label="simulation")
    ax.set(title="wall pressure at y = 0.9733 H", ylabel=r"$P^* = p/(\rho g H)$")
    for ax, (key, (x, fname)) in zip(axes[1], ZHOU_GAUGES.items()):
        ax.plot(*reference_curve(fname, "t_star", "h_over_H"), "k.", ms=3, label="Zhou 1999 (exp.)")
        if key in probes:
            ax.plot(t_star, np.asarray(probes[key]) / H, "r-", lw=1.2, label="simulation")
        ax.set(title=f"water level at x = {x} H", ylabel="h / H")
    for ax in axes.flat:
        ax.set(xlabel=r"$t^* = t\sqrt{g/H}$", xlim=(0.0, 8.0))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path


def plot_isph_profile(time, probes: Mapping[str, np.ndarray], H: float, path, rho: float = 1000.0,
                      g: float = 9.81) -> Path:
    """PNG of the far-wall sensors against De Courcy et al.'s (2024) ISPH at the same heights."""
    t_star = np.asarray(time, float) * math.sqrt(g / H)
    fig, axes = _figure(2, 2, (11.0, 7.5))
    for ax, (key, (y_over_H, fname)) in zip(axes.flat, DECOURCY_SENSORS.items()):
        ax.plot(*reference_curve(fname, "t_star", "P_star"), "m-", lw=1, label="De Courcy 2024 ISPH H/dx=400")
        if key == "p_wall_016":
            ax.plot(*reference_curve(BUCHNER_P1, "t_star", "P_star"), "k.", ms=3, label="Buchner 2002 (exp.)")
        if key in probes:
            ax.plot(t_star, np.asarray(probes[key]) / (rho * g * H), "r-", lw=0.8, label=f"simulation, {key}")
        ax.axvspan(*DECOURCY_WINDOW, color="0.9", zorder=0)
        ax.set(title=f"wall pressure at y = {y_over_H:g} H", xlabel=r"$t^* = t\sqrt{g/H}$",
               ylabel=r"$P^* = p/(\rho g H)$", xlim=(2.0, 7.0), ylim=(-0.3, 2.0))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path


def plot_martin_moyce(
    time, front_x, column_height, a: float, path, n2: float = 1.0, g: float = 9.81, shift_T: float | None = None
) -> Path:
    """PNG of the front Z(T) and residual height H*(tau) against Martin & Moyce (1952); with
    ``shift_T`` the simulated front is also drawn shifted by -shift_T (as fitted by
    :func:`martin_moyce_metrics`)."""
    n2_key = int(round(n2))
    T, Z, tau, Hs = _mm_scaled(time, front_x, column_height, a, n2_key, g)
    files = MM_FILES[n2_key]
    fig, axes = _figure(1, 2, (11.0, 4.5))
    ax = axes[0, 0]
    ax.plot(*reference_curve(files["front"], "T", "Z"), "ko", ms=4, label=f"MM 1952 ({files['front']})")
    ax.plot(*reference_curve(files["front_secondary"], "T", "Z"), "s", mfc="none", color="0.4", ms=4,
            label=f"MM 1952 ({files['front_secondary']})")
    ax.plot(T, Z, "r-", lw=1.2, label="simulation")
    if shift_T is not None:
        ax.plot(T - shift_T, Z, "r--", lw=1, label=f"simulation, shifted by {-shift_T:+.3f}")
    ax.set(xlabel=r"$T = n t \sqrt{g/a}$", ylabel="Z = x / a", xlim=(0.0, 3.5),
           title=f"surge front, $n^2$ = {n2_key}")
    ax = axes[0, 1]
    ax.plot(*reference_curve(files["residual"], "tau", "H"), "ko", ms=4, label=f"MM 1952 ({files['residual']})")
    ax.plot(tau, Hs, "r-", lw=1.2, label="simulation")
    ax.set(xlabel=r"$\tau = t \sqrt{g/a}$", ylabel=r"$H^* = \eta / (n^2 a)$", title="residual column height")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path

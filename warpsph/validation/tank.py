"""Still water against the hydrostatic pressure of the model's own Tait equation of state.

A still tank has an exact answer: p(d) of the Tait EOS (paper eq. 9) in hydrostatic balance,
`eos_hydrostatic_pressure`, which is within 1 % of rho g d here. Each probe is scored by its mean
over the last sqrt(H/g) (the drift a weak wall, a wrong mass or a wrong EOS leaves) and by its
oscillation, half the peak-to-peak after the first sqrt(H/g) (the acoustic ringing the start
leaves; the paper's Fig. 4 shows 0.1-0.5 %).
"""
from __future__ import annotations

import math

import numpy as np

from ..initial import eos_hydrostatic_pressure

# the bound of the speed issue for a profile: the paper model reaches 0.09 % at 40 /m
MEAN_TOLERANCE = 0.002


def hydrostat_metrics(time: np.ndarray, probes: dict, scene: dict) -> dict:
    """Per probe and worst: mean error and oscillation, relative to the Tait hydrostat."""
    f, g = scene["fluid"], scene["numerics"]["gravity"]
    t = np.asarray(time)
    t_ref = math.sqrt(f["depth"] / g)
    per_probe = {}
    for probe in scene["probes"]:
        if probe["kind"] != "pressure":
            continue
        ref = eos_hydrostatic_pressure(f["depth"] - probe["y"], f["density"], f["sound_speed"], f["gamma"], g)
        series = np.asarray(probes[probe["name"]])
        late = series[t >= t[-1] - t_ref]
        settled = series[t >= min(t_ref, 0.5 * t[-1])]
        per_probe[probe["name"]] = {"reference_Pa": float(ref), "mean_rel_error": float(late.mean() / ref - 1.0),
                                    "oscillation_rel": float(0.5 * np.ptp(settled) / ref)}
    if not per_probe:
        raise ValueError("the scene has no pressure probes to compare with the hydrostat")
    worst_mean = max(abs(p["mean_rel_error"]) for p in per_probe.values())
    return {"probes": per_probe, "worst_mean_rel_error": worst_mean,
            "worst_oscillation_rel": max(p["oscillation_rel"] for p in per_probe.values()),
            "mean_tolerance": MEAN_TOLERANCE, "pass": bool(worst_mean <= MEAN_TOLERANCE)}

"""Why the nominal 0.16 m sensor reads low: the far-wall pressure profile of the MARIN dam break.

    python tools/dambreak_wall_profile.py --resolution 20 --variant base --variant mirror ...
    python tools/dambreak_wall_profile.py --resolution 40

Adds point pressure probes on the impacted wall (x = 5.366 H) at several heights to the
`dambreak` scene and runs it to t* = t sqrt(g/H) = 5.6, once per numerical variant. For each run
the table gives, beside wall time and speed:

* the mean P* = p/(rho g H) over the plateau t* = 3-5.5 at each height, and at the scene's two
  0.16 m sensor faces (centred at 0.2667 H, and with the top edge there);
* the water height at the gauge 0.82 H from the wall (x = 4.542 H) as the bore arrives
  (t* = 2.2, 2.4, 2.6), with the Zhou et al. (1999) values at the same t*;
* the mean P* of the nominal sensor over t* = 2.6-3.0, just after the first impact.

Buchner (2002) gives P* = 0.54 over the plateau at 0.2667 H and the delta-SPH runs of Marrone et
al. (2011) 0.556 at H/dx = 40; both are printed in the last rows for comparison. The rows go into
the study table tools/results/dambreak_wall_profile.csv: a row replaces the row of the same variant
and resolution, and the table's other rows stay. Each run's files stay in --work, and a completed
run found there is re-used.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from convergence import run_unless_complete
from tables import update_table
from warpsph.config import read_scene_data, scene_from_dict
from warpsph.io.hdf5 import read_probes
from warpsph.scenes import scene_path
from warpsph.validation.dambreak import (BUCHNER_P1, PLATEAU, reference_curve, marrone_curves, time_average)

RESULTS = Path(__file__).parent / "results"
HEIGHTS = (0.03, 0.08, 0.13, 0.19, 0.2667, 0.34, 0.45)  # y / H on the impacted wall
GAUGE = ("gauge_x4542", "zhou1999_waterlevel_x2.725m_openmps.csv")
ARRIVAL_TSTAR = (2.2, 2.4, 2.6)
AFTER_IMPACT = (2.6, 3.0)  # t* window just after the first impact
VARIANTS = {
    "base": [],
    "mirror_ghosts": ["numerics.ghost_pressure=mirror"],
    "alpha_0.01": ["numerics.alpha=0.01"],
    "alpha_0.1": ["numerics.alpha=0.1"],
    "no_reinit": ["numerics.reinit_every=0"],
    "delta_0.1": ["numerics.delta=0.1"],
    # the delta-SPH of Marrone et al. (2011): renormalised gradients, no MLS re-initialisation
    "delta_0.1_renormalised": ["numerics.delta=0.1", "numerics.delta_form=renormalised"],
    "delta_0.1_renormalised_no_reinit": ["numerics.delta=0.1", "numerics.delta_form=renormalised",
                                         "numerics.reinit_every=0"],
    "wendland_h2": ["numerics.smoothing=wendland", "numerics.h_over_dx=2.0"],
    "c0_40": ["fluid.sound_speed=40*sqrt(g*H)"],
    "verlet": ["numerics.integrator=verlet"],
    "h_1.6dx": ["numerics.h_over_dx=1.6"],
    "hydrostatic_start": ["fluid.initial_pressure=hydrostatic"],
}


def probe_name(y: float) -> str:
    return f"wall_y{round(1000 * y):04d}"


def scene_with_wall_probes(sets: list[str], extra_heights: tuple = ()):
    data = read_scene_data(scene_path("dambreak"))
    data["probes"] = data.get("probes", []) + [
        {"name": probe_name(y), "kind": "pressure", "x": "5.366 * H", "y": f"{y} * H"}
        for y in (*HEIGHTS, *extra_heights)]
    return scene_from_dict(data, sets)


def summarise(out: Path, H: float, g: float, rho: float) -> dict:
    data = read_probes(out / "run.h5")
    series, attrs = data["probes"], data["attrs"]
    t = series["time"] * math.sqrt(g / H)
    wall_s, steps, n = attrs["wall_time_s"], int(attrs["steps"]), int(attrs["particle_count"])
    p_star = {k: v / (rho * g * H) for k, v in series.items() if k.startswith(("wall_y", "p_wall"))}
    row = {"wall_s": round(float(wall_s), 1), "particle_steps_per_s": round(n * steps / wall_s)}
    for y in HEIGHTS:
        row[f"plateau_P*_y{y:g}H"] = round(time_average(t, p_star[probe_name(y)], *PLATEAU), 3)
    row["plateau_P*_sensor_centred"] = round(time_average(t, p_star["p_wall_016"], *PLATEAU), 3)
    row["plateau_P*_sensor_top_at_016"] = round(time_average(t, p_star["p_wall_016_top"], *PLATEAU), 3)
    gauge = series[GAUGE[0]] / H
    for ts in ARRIVAL_TSTAR:
        row[f"h/H_gauge4542_t*{ts:g}"] = round(float(np.interp(ts, t, gauge)), 3)
    row["P*_sensor_centred_t*2.6-3"] = round(time_average(t, p_star["p_wall_016"], *AFTER_IMPACT), 3)
    return row


def reference_row() -> dict:
    t, p = reference_curve(BUCHNER_P1, "t_star", "P_star")
    row = {"variant": "experiment (Buchner 2002; Zhou 1999 gauge)",
           "plateau_P*_sensor_centred": round(time_average(t, p, *PLATEAU), 3),
           "P*_sensor_centred_t*2.6-3": round(time_average(t, p, *AFTER_IMPACT), 3)}
    tg, hg = reference_curve(GAUGE[1], "t_star", "h_over_H")
    for ts in ARRIVAL_TSTAR:
        row[f"h/H_gauge4542_t*{ts:g}"] = round(float(np.interp(ts, tg, hg)), 3)
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--resolution", type=float, default=20.0, help="particles per H")
    ap.add_argument("--variant", action="append", choices=sorted(VARIANTS),
                    help="numerical variants to run (default: all)")
    ap.add_argument("--work", type=Path, default=RESULTS / "runs")
    args = ap.parse_args(argv)
    rows = []
    for name in args.variant or list(VARIANTS):
        sets = [f"numerics.resolution={args.resolution} / H", "run.t_end=5.6 * sqrt(H / g)", "run.frame_rate=0",
                *VARIANTS[name]]
        scene = scene_with_wall_probes(sets)
        out = args.work / f"dambreak_wall_profile_{name}_r{args.resolution:g}"
        run_unless_complete(scene, out)
        H = scene.fluid.depth
        row = {"variant": name, "resolution_per_H": args.resolution,
               **summarise(out, H, scene.numerics.gravity, scene.fluid.density)}
        rows.append(row)
        print(row, flush=True)
    rows.append(reference_row())
    marrone = marrone_curves()
    for label, (t, p) in marrone.items():
        rows.append({"variant": f"delta-SPH {label} (Marrone 2011)",
                     "plateau_P*_sensor_centred": round(time_average(t, p, *PLATEAU), 3),
                     "P*_sensor_centred_t*2.6-3": round(time_average(t, p, *AFTER_IMPACT), 3)})
    update_table(rows, RESULTS / "dambreak_wall_profile.csv", key=("variant", "resolution_per_H"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

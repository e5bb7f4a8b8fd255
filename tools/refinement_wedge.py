"""Wedges with a refined box that follows them (warpsph/levels.py), beside uniform runs at the coarse
and at the fine resolution, each run as `warpsph scene` runs it and scored by `warpsph validate`:
the free drop's peak deceleration and its time against the MLM (5 ms average), the deceleration
curve's RMS against it, and P1 / P2 / P3 against the MLM's history at each sensor through the same
0.1 and 0.5 ms moving averages; the constant-speed entry's median peak Cp against Wagner and
F/(rho V^3 t) against the MLM. The slam only: a free drop starts 25 mm above the water and ends
45 ms after impact, a constant-speed entry ends 30 ms after impact.

    python tools/refinement_wedge.py                                   # wedge15, 100 /m: 4 runs
    python tools/refinement_wedge.py --scene wedge15_cv --scene wedge25_cv --case fine --case refined
    python tools/refinement_wedge.py --case refined --set numerics.shifting=3
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

from tables import cpu_model, update_study

from warpsph.config import load_scene_file
from warpsph.levels import RATIO
from warpsph.runner import run
from warpsph.scenes import scene_path
from warpsph.validate import validate_run

RESULTS = Path(__file__).parent / "results"
SLAM_ONLY = {"free_drop": ["parameters.gap=0.025", "parameters.after_impact=0.045", "run.frame_rate=0"],
             "prescribed": ["parameters.after_impact=0.03", "run.frame_rate=0"]}
CASES = {"coarse": None, "fine": None, "refined": "per_level", "refined_global": "global"}


def refinement_sets(scene) -> list[str]:
    """The box of scenes/wedge15_refined.toml, relative to the apex: from the symmetry plane to 7 cm
    past the chine, from 8 cm below the apex to 5 cm above the chine."""
    wedge = scene.bodies[0]
    chine_height = 0.5 * wedge.beam * math.tan(math.radians(wedge.deadrise))
    return [f"refinement.box=[0, {0.5 * wedge.beam + 0.07:.4g}, -0.08, {chine_height + 0.05:.4g}]",
            f"refinement.follows={wedge.name}"]


def run_scored(name: str, sets: list[str], out: Path):
    """The named scene with `sets`, run into `out` as `warpsph scene` runs it (no USD), and scored
    as `warpsph validate` scores it: (the run's result, its metrics)."""
    result = run(load_scene_file(scene_path(name), sets), out, progress=False, overwrite=True, usd=False)
    metrics, _rows = validate_run(name, out, plots=False)
    return result, metrics


def scores(metrics: dict) -> dict:
    if "free_drop" in metrics:
        mlm = metrics["free_drop"]["mlm"]
        out = {"peak_decel_err": round(mlm["peak_deceleration_rel_error"], 4),
               "t_peak_err": round(mlm["t_peak_rel_error"], 4), "curve_rms_rel": round(mlm["curve_rms_rel"], 4)}
        for name, sensor in metrics["sensors"].items():
            for window in ("0.1ms", "0.5ms"):
                out[f"{name}_err_{window}"] = round(sensor[f"avg_{window}"]["rel_error"], 4)
            out[f"{name}_kPa_0.5ms"] = round(sensor["avg_0.5ms"]["peak_kPa"], 2)
        return out
    cs = metrics["constant_speed"]
    return {"Cp_ratio_to_Wagner": round(cs["Cp_peak_median_ratio_to_Wagner"], 4),
            "Cp_like_with_like_0.5ms": round(cs["like_with_like"]["avg_0.5ms"]["ratio"], 4),
            "F_ratio_to_MLM": round(cs["force_ratio_to_MLM"], 4)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", action="append", choices=["wedge15", "wedge25", "wedge15_cv", "wedge25_cv"],
                    help="default: wedge15")
    ap.add_argument("--resolution", type=float, default=100.0, help="the coarse level's particles per metre")
    ap.add_argument("--case", action="append", choices=list(CASES),
                    help="default: all (refined: the fine level at its own dt; refined_global: both at it)")
    ap.add_argument("--set", action="append", default=[], help="a scene override for every run")
    ap.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "warpsph-refinement")
    args = ap.parse_args(argv)
    rows = []
    for name in args.scene or ["wedge15"]:
        for case in args.case or list(CASES):
            res = args.resolution * (RATIO if case == "fine" else 1)
            base = load_scene_file(scene_path(name))
            sets = [*SLAM_ONLY[base.bodies[0].motion], f"numerics.resolution={res}", *args.set]
            if CASES[case]:
                sets += [*refinement_sets(base), f"refinement.time_step={CASES[case]}"]
            result, metrics = run_scored(name, sets, args.work / f"{name}_{case}_{res:g}")
            label = f"{res:g} / {RATIO * res:g}" if CASES[case] else f"{res:g}"
            row = {"scene": name, "case": case, "resolution": label, "sets": " ".join(args.set),
                   "particles": result.particle_count, "steps": result.steps, "wall_s": round(result.wall_time_s, 1),
                   "particle_steps_per_s": round(result.particle_steps_per_s), **scores(metrics), "cpu": cpu_model()}
            print(row, flush=True)
            rows.append(row)
    update_study(rows, RESULTS / "refinement_wedge", ("scene", "case", "resolution", "sets"),
                 "Wedges with a refined box that follows them (tools/refinement_wedge.py)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Where the water touches a mirror body: numerics.body_contact = "reach" (the paper: every fluid
particle within the support radius of a face has a ghost, so the body feels water up to about a
particle spacing before it touches it) against "touch" (ghosts only where the water's kernel
coverage of the face says it touches it; warpsph/neighbours.py, CONTACT_*), each run as
`warpsph scene` runs it and scored by `warpsph validate`, the slam only (tools/refinement_wedge.py):
the constant-speed entry's spray root (the peak's position over Wagner's c / cos(beta)), median peak
Cp against Wagner, F/(rho V^3 t) against the MLM and the pressure integral's force over the
exchanged momentum's; the free drop's peak deceleration, its time and P1 / P2 / P3 against the MLM
like with like. Body reflections (particles put back out of the body) beside each.

    python tools/contact_study.py                          # wedge15_cv 50/100/150, wedge15 100/150, wedge15_refined 100,
                                                           # wedge25_cv and wedge25 100/150
    python tools/contact_study.py --scene wedge15_cv --resolution 100 --contact touch
    python tools/contact_study.py --contact touch --wet 0.42     # another full-wall coverage
    python tools/contact_study.py --scene wedge15 --set numerics.delta=0.1
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from refinement_wedge import SLAM_ONLY, run_scored, scores
from tables import cpu_model, update_study

from warpsph import neighbours
from warpsph.config import load_scene_file
from warpsph.scenes import scene_path

RESULTS = Path(__file__).parent / "results"
DEFAULT_RUNS = {"wedge15_cv": (50.0, 100.0, 150.0), "wedge15": (100.0, 150.0), "wedge15_refined": (100.0,),
                "wedge25_cv": (100.0, 150.0), "wedge25": (100.0, 150.0)}


def contact_scores(metrics: dict) -> dict:
    out = scores(metrics)
    cs = metrics.get("constant_speed")
    if cs is not None:
        out["root_over_Wagner"] = round(cs["peak_position_over_Wagner_median"], 4)
        out["F_pressure_over_momentum"] = round(metrics["force_pressure_over_momentum"], 3)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", action="append", choices=list(DEFAULT_RUNS), help="default: both")
    ap.add_argument("--resolution", action="append", type=float, help="default: per scene, see DEFAULT_RUNS")
    ap.add_argument("--contact", action="append", choices=["reach", "touch"], help="default: both")
    ap.add_argument("--dry", type=float, default=neighbours.CONTACT_DRY, help="touch: the coverage of no wall")
    ap.add_argument("--wet", type=float, default=neighbours.CONTACT_WET, help="touch: the coverage of the full wall")
    ap.add_argument("--set", action="append", default=[], help="a scene override for every run")
    ap.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "warpsph-contact")
    args = ap.parse_args(argv)
    # read by the neighbour pipeline at every build (this process only)
    neighbours.CONTACT_DRY, neighbours.CONTACT_WET = args.dry, args.wet
    rows = []
    for name in args.scene or list(DEFAULT_RUNS):
        base = load_scene_file(scene_path(name))
        for res in args.resolution or DEFAULT_RUNS[name]:
            for contact in args.contact or ["reach", "touch"]:
                sets = [*SLAM_ONLY[base.bodies[0].motion], f"numerics.resolution={res}",
                        f"numerics.body_contact={contact}", *args.set]
                result, metrics = run_scored(name, sets, args.work / f"{name}_{contact}_{res:g}")
                row = {"scene": name, "contact": contact,
                       "dry_wet": f"{args.dry:g} / {args.wet:g}" if contact == "touch" else "",
                       "sets": " ".join(args.set), "resolution": f"{res:g}",
                       "particles": result.particle_count, "steps": result.steps,
                       "wall_s": round(result.wall_time_s, 1), "particle_steps_per_s": round(result.particle_steps_per_s),
                       **contact_scores(metrics), "body_reflections": result.body_reflections, "cpu": cpu_model()}
                print(row, flush=True)
                rows.append(row)
    update_study(rows, RESULTS / "body_contact", ("scene", "contact", "dry_wet", "sets", "resolution"),
                 "Where the water touches the body: numerics.body_contact reach and touch (tools/contact_study.py)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

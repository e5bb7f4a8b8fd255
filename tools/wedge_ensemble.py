"""The free-drop wedge's figures as an ensemble: the same run with the water's rest density moved
by parts in a million, so that round-off alone tells how far one run's P1 / P2 / P3 and peak
deceleration are from the next (docs/report.md, "The contact line": from 150 /m on a part in a
million moves P3 by tens of points). Each member runs as `warpsph scene` runs it, the slam only
(tools/refinement_wedge.py's SLAM_ONLY), and is scored by `warpsph validate` (like with like against
the MLM); the summary row of a setting and resolution (member "mean") gives each figure's mean, its
sample standard deviation and its range over the members.

    python tools/wedge_ensemble.py --resolution 100 --resolution 150               # 4 members each
    python tools/wedge_ensemble.py --resolution 150 --label touch_abody10 \\
        --set numerics.body_contact=touch --set numerics.alpha_body_factor=10
    python tools/wedge_ensemble.py --scene wedge25 --resolution 100 --members 3
    python tools/wedge_ensemble.py --table-only                                     # the .md from the .csv

Rows go into tools/results/wedge_ensemble.csv (a member's row and a summary row replace the rows of
the same scene, label, resolution and member); the .md holds the summaries.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

from refinement_wedge import SLAM_ONLY, run_scored, scores
from tables import cpu_model, markdown_table, read_table, update_table

from warpsph.config import load_scene_file
from warpsph.scenes import scene_path

RESULTS = Path(__file__).parent / "results"
KEY = ("scene", "label", "resolution", "member")
# the members' rest densities, in parts in a million of the scene's: member 0 is the scene itself
OFFSETS_PPM = (0, 1, -1, 2, -2, 3, -3, 4)
FIGURES = ("peak_decel_err", "t_peak_err", "curve_rms_rel", "P1_err_0.1ms", "P1_err_0.5ms", "P2_err_0.1ms",
           "P2_err_0.5ms", "P3_err_0.1ms", "P3_err_0.5ms")


def summary(members: list[dict]) -> dict:
    """Each figure's mean, sample standard deviation and range over the members."""
    out = {}
    for k in FIGURES:
        values = [float(m[k]) for m in members]
        out[k] = round(statistics.fmean(values), 4)
        out[f"{k}_sd"] = round(statistics.stdev(values), 4) if len(values) > 1 else ""
        out[f"{k}_range"] = f"{min(values):.3f} to {max(values):.3f}"
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="wedge15", choices=["wedge15", "wedge25", "wedge15_refined"])
    ap.add_argument("--resolution", action="append", type=float, help="default: 100")
    ap.add_argument("--members", type=int, default=4, help=f"runs per resolution (at most {len(OFFSETS_PPM)})")
    ap.add_argument("--label", default="default", help="the setting's name in the table")
    ap.add_argument("--set", action="append", default=[], help="a scene override for every member")
    ap.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "warpsph-ensemble")
    ap.add_argument("--out", type=Path, default=RESULTS / "wedge_ensemble", help="table path without suffix")
    ap.add_argument("--table-only", action="store_true", help="only rewrite the .md from the .csv")
    args = ap.parse_args(argv)
    if not 1 <= args.members <= len(OFFSETS_PPM):
        ap.error(f"--members: 1 to {len(OFFSETS_PPM)}")
    if not args.table_only:
        run_ensembles(args)
    write_markdown(args.out)
    return 0


def run_ensembles(args) -> None:
    rows = []
    for res in args.resolution or [100.0]:
        base = load_scene_file(scene_path(args.scene), args.set)
        members = []
        for member, ppm in enumerate(OFFSETS_PPM[:args.members]):
            rho0 = base.fluid.density * (1.0 + ppm * 1e-6)
            sets = [*SLAM_ONLY[base.bodies[0].motion], f"numerics.resolution={res}", *args.set,
                    f"fluid.density={rho0!r}"]
            result, metrics = run_scored(args.scene, sets, args.work / f"{args.scene}_{args.label}_{res:g}_{member}")
            row = {"scene": args.scene, "label": args.label, "sets": " ".join(args.set), "resolution": f"{res:g}",
                   "member": str(member), "rho0_ppm": ppm, "wall_s": round(result.wall_time_s, 1),
                   **scores(metrics), "cpu": cpu_model()}
            print(row, flush=True)
            members.append(row)
        rows += members
        rows.append({"scene": args.scene, "label": args.label, "sets": " ".join(args.set), "resolution": f"{res:g}",
                     "member": "mean", "members": len(members), **summary(members), "cpu": cpu_model()})
    update_table(rows, Path(f"{args.out}.csv"), KEY)


def write_markdown(out: Path) -> None:
    _columns, table = read_table(Path(f"{out}.csv"))
    shown = [r for r in table if r["member"] == "mean"]
    columns = ["scene", "label", "resolution", "members", *[c for k in FIGURES for c in (k, f"{k}_sd")]]
    Path(f"{out}.md").write_text(
        "# The free-drop wedge as an ensemble over round-off (tools/wedge_ensemble.py)\n\n"
        "Each figure's mean over the members (rho0 moved by 0, +1, -1, +2, ... parts in a million) and its "
        "sample standard deviation (`_sd`); the members and the ranges are in the CSV.\n\n"
        + markdown_table(shown, columns))
    print(f"wrote {out}.md")


if __name__ == "__main__":
    sys.exit(main())

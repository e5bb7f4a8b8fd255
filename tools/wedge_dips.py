"""Where the free-drop deceleration first dips: apex depth in particle spacings at the first dip.

    python tools/wedge_dips.py                      # every free-drop wedge run in tools/results/runs
    python tools/wedge_dips.py --run tools/results/runs/wedge25_r150 --run ...

For each completed free-drop run (its files as `tools/convergence.py` leaves them) the body
acceleration is averaged over the same 5 ms as in `warpsph validate` and divided by momentum
theory's deceleration at the same time, while theory is above half its peak. The first dip is
the first sample at which both the averaged deceleration and that ratio are more than
DIP_FRACTION below their largest values so far. The
table gives its time after impact and the apex depth below the undisturbed surface then, in mm
and in particle spacings dx, beside the apex depth at theory's peak time: a run whose first dip
comes before theory's peak has its peak time decided by the dip. Written to
tools/results/wedge_dips.csv (with --run: wedge_dips_selected.csv, unless --out says).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from tables import write_table
from warpsph.io.hdf5 import read_probes
from warpsph.validate import ACCEL_FILTER_S
from warpsph.validation.signal import moving_average
from warpsph.validation.wedge import free_drop_theory

RESULTS = Path(__file__).parent / "results"
DIP_FRACTION = 0.25


def first_dip(tau: np.ndarray, decel: np.ndarray, theory_tau: np.ndarray, theory_decel: np.ndarray) -> int | None:
    """Index of the first sample, while theory's deceleration is at least half its peak, at which
    the simulated deceleration is more than DIP_FRACTION below its own largest value so far and
    its ratio to theory's is too below the ratio's largest value so far: the first condition
    leaves out a ratio that falls only because the simulated rise led theory's, the second
    theory's own decay. None if there is no such sample."""
    theory_at = np.interp(tau, theory_tau, theory_decel, left=0.0, right=0.0)
    window = theory_at >= 0.5 * theory_decel.max()
    ratio = np.where(window, decel / np.where(window, theory_at, 1.0), -np.inf)
    falls = (ratio < (1.0 - DIP_FRACTION) * np.maximum.accumulate(ratio)) & (
        decel < (1.0 - DIP_FRACTION) * np.maximum.accumulate(np.where(window, decel, -np.inf)))
    hits = np.flatnonzero(window & falls)
    return int(hits[0]) if hits.size else None


def dip_row(run_dir: Path) -> dict | None:
    h5 = run_dir / "run.h5"
    metrics_path = run_dir / "metrics.json"
    if not (h5.exists() and metrics_path.exists()):
        return None
    data = read_probes(h5)
    scene = data["attrs"]["scene"]
    metrics = json.loads(metrics_path.read_text())
    if "free_drop" not in metrics or data["attrs"].get("status") != "completed":
        return None
    (spec,) = scene["bodies"]
    body = data["bodies"][spec["name"]]
    dx = 1.0 / scene["numerics"]["resolution"]
    fd = metrics["free_drop"]
    t = body["time"]
    tau = t - metrics["t_impact"]
    decel = moving_average(t, body["acceleration"][:, 1], ACCEL_FILTER_S)  # y up: > 0 slows the fall
    apex_depth = scene["fluid"]["depth"] - body["position"][:, 1]  # the position is the apex's
    theory = free_drop_theory(fd["beta_deg"], fd["mass_per_length"], fd["V0"], fd["beam"], fd["rho"], fd["g"],
                              include_gravity=fd["include_gravity"])
    k = first_dip(tau, decel, np.asarray(theory.t), -np.asarray(theory.acceleration))
    depth_at_theory_peak = float(np.interp(theory.t_peak, tau, apex_depth))
    row = {"run": run_dir.name, "deadrise": fd["beta_deg"], "resolution": scene["numerics"]["resolution"],
           "sound_speed": scene["fluid"]["sound_speed"], "reinit_every": scene["numerics"]["reinit_every"],
           "delta": scene["numerics"]["delta"], "alpha": scene["numerics"]["alpha"],
           "t_peak_theory_ms": round(1e3 * theory.t_peak, 1),
           "apex_depth_at_theory_peak_dx": round(depth_at_theory_peak / dx, 2),
           "t_first_dip_ms": "", "apex_depth_at_dip_mm": "", "apex_depth_at_dip_dx": "",
           "t_peak_rel_err": round(fd["t_peak_rel_error"], 3)}
    if k is not None:
        row.update({"t_first_dip_ms": round(1e3 * tau[k], 1), "apex_depth_at_dip_mm": round(1e3 * apex_depth[k], 1),
                    "apex_depth_at_dip_dx": round(apex_depth[k] / dx, 2)})
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", type=Path, action="append", help="a run directory (default: all under --work)")
    ap.add_argument("--work", type=Path, default=RESULTS / "runs")
    ap.add_argument("--out", type=Path,
                    help="table path without suffix (default: wedge_dips, or wedge_dips_selected with --run)")
    args = ap.parse_args(argv)
    # a table of a few chosen runs must not replace the table of them all
    out = args.out or RESULTS / ("wedge_dips_selected" if args.run else "wedge_dips")
    dirs = args.run or sorted(p for p in args.work.glob("wedge*") if p.is_dir())
    rows = [row for row in map(dip_row, dirs) if row is not None]
    if not rows:
        print(f"no completed free-drop wedge runs found in {args.work}", file=sys.stderr)
        return 1
    for row in rows:
        print(json.dumps(row))
    write_table(rows, out, markdown=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())

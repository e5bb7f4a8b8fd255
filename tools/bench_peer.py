"""warpsph beside PySPH on PySPH's own 2D dam break, on this machine, in one invocation.

The case is pysph.examples.dam_break_2d (Gomez-Gesteira et al. 2010): a column 1 m wide and 2 m
high at the left wall of a 4 m tank, c0 = 10 sqrt(2 g 2 m) = 62.64 m/s, dx = 0.03 m, to
t = 0.5 s. warpsph runs it with its own model (the profile's kernel and integrator; here, without
a profile, Wendland C2 at h = 1.3 dx like PySPH's quintic), ghost walls, MLS every 20 steps and
the peer's artificial viscosity alpha = 0.1. PySPH's walls are particles at rest that enter its
continuity and momentum equations (WCSPHScheme: sources = fluid and walls), so its artificial
viscosity brakes the water along them; warpsph's ghosts do the same with tank.ghost_velocity =
"no_slip" (u_g = -u), which the case sets ("mirror", the free-slip ghosts of the paper, is one
--set away; its front runs ahead a little more at Z = 2). The error
reported beside the speed is the surge front against Martin & Moyce (n^2 = 2) as T at Z = 2, 3
(T = t sqrt(2 g / L)), next to PySPH's own front (shared/peers/pysph/summary.md).

    python tools/bench_peer.py                                   # warpsph only
    python tools/bench_peer.py --pysph-python /tmp/pysph-venv/bin/python   # and the peer, same run
(the PySPH venv: `bash ../shared/peers/pysph/run.sh` builds it, see its README)
Writes tools/results/bench_peer.csv.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from tables import write_table
from warpsph.config import scene_from_dict
from warpsph.io.hdf5 import read_probes
from warpsph.runner import run

RESULTS = Path(__file__).parent / "results"
# the peer's driver scripts (../shared/peers/pysph beside the checkout; $WARPSPH_PYSPH_PEER overrides)
PEER = Path(os.environ.get("WARPSPH_PYSPH_PEER", Path(__file__).resolve().parents[1].parent / "shared" / "peers" / "pysph"))


def peer_scene(dx: float, t_end: float, threads: int, integrator: str | None = None) -> dict:
    """PySPH's case; with an integrator, also PySPH's kernel, h/dx and warpsph's CFL 0.25 (else
    the numerics fields are left to the profile a caller sets)."""
    numerics = {"resolution": 1.0 / dx, "alpha": 0.1, "cpu_threads": threads}
    if integrator is not None:
        numerics.update(smoothing="wendland", h_over_dx=1.3, integrator=integrator, cfl=0.25)
    return {
        "name": "pysph_dam_break_2d", "description": "PySPH's dam_break_2d case",
        "tank": {"length": 4.0, "height": 4.0, "walls": ["left", "right", "floor"],
                 "ghost_velocity": "no_slip"},  # like the peer's wall particles at rest
        "fluid": {"width": 1.0, "depth": 2.0, "sound_speed": 10 * math.sqrt(2 * 9.81 * 2.0),
                  "initial_pressure": "dam_break"},
        "numerics": numerics,
        "run": {"t_end": t_end, "probe_every": 10, "output_interval": 0.1, "frame_rate": 0},
        "probes": [{"name": "front_x", "kind": "front"}],
    }


def front_T(times, front, L=1.0, g=9.81):
    T = np.asarray(times) * math.sqrt(2 * g / L)
    Z = np.asarray(front) / L
    return {z: float(np.interp(z, np.maximum.accumulate(Z), T)) for z in (2.0, 3.0)}


def run_pysph(python: str, dx: float, t_end: float, threads: int, work: Path, fix_res: bool = False) -> dict:
    """PySPH's dam_break_2d, timed by ../shared/peers/pysph/bench_db2d.py; `fix_res` corrects the
    example's masses at a dx other than its 0.03 (as shipped it segfaults at 0.015)."""
    out_csv = work / f"pysph_{threads}_{dx}.csv"
    env = {**os.environ, "OMP_NUM_THREADS": str(threads), "HOME": str(work / "home")}
    args = [python, str(PEER / "bench_db2d.py"), "--label", f"omp{threads}", "--csv", str(out_csv), "--",
            "--dx", str(dx), "--tf", str(t_end), "--disable-output", "-q", "-d", str(work / f"out{threads}")]
    if threads > 1:
        args.insert(args.index("--disable-output"), "--openmp")
    if fix_res:
        args.insert(args.index("--"), "--fix-res")
    subprocess.run(args, check=True, env=env, cwd=work, capture_output=True)
    with open(out_csv) as fh:
        row = list(csv.DictReader(fh))[-1]
    return {"code": "PySPH 1.0b2 WCSPH (this run)", "threads": threads, "particles": int(row["n_total"]),
            "steps": int(row["steps"]), "wall_s": float(row["solve_s"]),
            "particle_steps_per_s": float(row["particle_steps_per_s"])}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, default=0.03)
    ap.add_argument("--t-end", type=float, default=0.5)
    ap.add_argument("--pysph-python", help="python of a PySPH venv: run the peer in the same invocation")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for integrator in ("pec", "predictor_corrector"):  # Verlet is unstable over the no-slip ghosts
            for threads in (1, 2):
                scene = scene_from_dict(peer_scene(args.dx, args.t_end, threads, integrator))
                res = run(scene, work / f"w_{integrator}_{threads}", progress=False, usd=False)
                p = read_probes(res.out_dir / "run.h5")["probes"]
                fronts = front_T(p["time"], p["front_x"])
                rows.append({"code": f"warpsph ({integrator})", "threads": threads, "particles": res.particle_count,
                             "steps": res.steps, "wall_s": round(res.wall_time_s, 2),
                             "particle_steps_per_s": round(res.particle_steps_per_s),
                             "T_at_Z2": round(fronts[2.0], 3), "T_at_Z3": round(fronts[3.0], 3)})
                print(rows[-1], flush=True)
        if args.pysph_python:
            for threads in (1, 2):
                rows.append(run_pysph(args.pysph_python, args.dx, args.t_end, threads, work))
                print(rows[-1], flush=True)
    # PySPH's front and Martin & Moyce at Z = 2, 3 (shared/peers/pysph/summary.md, same machine kind)
    rows.append({"code": "PySPH WCSPH dx 0.03 front (peer summary)", "T_at_Z2": 1.490, "T_at_Z3": 2.303})
    rows.append({"code": "Martin & Moyce a = 2.25 in (PySPH's digitisation)", "T_at_Z2": 1.719, "T_at_Z3": 2.551})
    peers = [r for r in rows if r["code"].startswith("PySPH 1.0b2")]
    for r in rows:
        if r["code"].startswith("warpsph"):
            same = [p for p in peers if p["threads"] == r["threads"]]
            if same:
                # PySPH counts its wall particles in particle-steps and warpsph only fluid, so the
                # like-for-like figure is the wall time of the same case (same dx, same t_end)
                r["pysph_wall_over_warpsph_wall"] = round(same[0]["wall_s"] / r["wall_s"], 3)
                r["particle_steps_ratio_vs_pysph"] = round(r["particle_steps_per_s"] / same[0]["particle_steps_per_s"], 3)
    write_table(rows, RESULTS / "bench_peer", markdown=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())

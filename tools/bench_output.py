"""What the output files cost: the same run with probes only, with HDF5 frames, and with HDF5
frames plus USD (the default), with the error it reached beside each (the output must not
change the physics: the probe series are compared with the probes-only run).

    python tools/bench_output.py                  # wedge15 at its default resolution, 30 ms after impact
    python tools/bench_output.py --scene tank --set run.t_end=1.0
Writes tools/results/bench_output.csv and .md.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from tables import write_table
from warpsph.config import load_scene_file
from warpsph.io.hdf5 import read_probes
from warpsph.runner import run
from warpsph.scenes import scene_path

RESULTS = Path(__file__).parent / "results"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="wedge15")
    ap.add_argument("--set", dest="sets", action="append", default=None)
    args = ap.parse_args(argv)
    sets = args.sets if args.sets is not None else (["parameters.after_impact=0.03"] if args.scene.startswith("wedge") else [])
    variants = [("probes only", ["run.frame_rate=0"], False),
                ("+ HDF5 frames", [], False),
                ("+ HDF5 frames + USD", [], True)]
    rows, reference = [], None
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra, usd in variants:
            scene = load_scene_file(scene_path(args.scene), [*sets, *extra])
            out = Path(tmp) / label.replace(" ", "_").replace("+", "p")
            result = run(scene, out, progress=False, usd=usd)
            probes = read_probes(out / "run.h5")["probes"]
            if reference is None:
                reference = probes
            diff = max(float(np.max(np.abs(probes[k] - reference[k]))) for k in probes if k != "time") if probes else 0.0
            files = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())  # frames/ included
            row = {"scene": args.scene, "output": label, "frame_rate": scene.run.frame_rate, "particles": result.particle_count,
                   "steps": result.steps, "wall_s": round(result.wall_time_s, 2),
                   "particle_steps_per_s": round(result.particle_steps_per_s), "files_MB": round(files / 1e6, 2),
                   "max_probe_difference_vs_probes_only": diff}
            rows.append(row)
            print(row, flush=True)
    base = rows[0]["wall_s"]
    for r in rows:
        r["overhead_pct"] = round(100 * (r["wall_s"] / base - 1), 1)
    write_table(rows, RESULTS / "bench_output")
    return 0


if __name__ == "__main__":
    sys.exit(main())

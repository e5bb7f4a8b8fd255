"""The MARIN dam break beside PySPH: far-wall pressure and the arriving bore, both codes, one run.

    python tools/peer_marin.py --pysph-python /tmp/pysph-venv/bin/python
(the PySPH venv: `bash ../shared/peers/pysph/run.sh` builds it, see its README)

PySPH runs its own example pysph.examples.dam_break.db_2d_buchner unmodified (WCSPH, Wendland
quintic, h = 1.3 dx, dummy wall particles, c0 = 10 sqrt(2 g H), alpha = 0.1) at the example's
dx = 0.03 H (other dx need a mass fix the example lacks), to t* = t sqrt(g/H) = 5.64; its probes
are read by tools/pysph_marin_probes.py under the PySPH python. warpsph runs the `dambreak` scene
at the same dx (33.3 per H) with point probes on the wall at the same heights
(tools/dambreak_wall_profile.py). The table gives, per code, the plateau P* (t* = 3-5.5) at each
height (PySPH's also where its example samples it, x = 5.366 H, inside its wall particles), the
water height 0.82 H from the wall as the bore arrives (t* = 2.2, 2.4, 2.6) and wall
time, with Buchner (2002) and Zhou et al. (1999) beside them. Writes tools/results/peer_marin.csv.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from dambreak_wall_profile import ARRIVAL_TSTAR, GAUGE, HEIGHTS, probe_name, reference_row, scene_with_wall_probes
from tables import write_table
from warpsph.io.hdf5 import read_probes
from warpsph.runner import run
from warpsph.validation.dambreak import PLATEAU, time_average

RESULTS = Path(__file__).parent / "results"
DX_OVER_H = 0.03  # the example's spacing (H = 1 m there)
T_STAR_END = 5.64
PEER_HEIGHTS = (0.19, 0.2, 0.2667)  # 0.2 H: where PySPH's example samples its Buchner comparison
GAUGE_X = 4.542


def run_pysph(python: str, work: Path) -> tuple[dict, float]:
    env = {**os.environ, "HOME": str(work / "home"), "OMP_NUM_THREADS": "2"}
    out = work / "pysph"
    t0 = time.perf_counter()
    proc = subprocess.run([python, "-m", "pysph.examples.dam_break.db_2d_buchner", "--tf", str(T_STAR_END / math.sqrt(9.81)),
                           "--pfreq", "20", "--openmp", "-d", str(out)], env=env, cwd=work, capture_output=True, text=True)
    wall = time.perf_counter() - t0  # its post-processing needs matplotlib; the run itself is complete
    if not list(out.glob("*.hdf5")):
        raise RuntimeError(f"PySPH wrote no output:\n{proc.stderr[-2000:]}")
    series_csv = work / "pysph.csv"
    subprocess.run([python, str(Path(__file__).parent / "pysph_marin_probes.py"), str(out), str(series_csv),
                    "--dx", str(DX_OVER_H), "--heights", *map(str, PEER_HEIGHTS), "--gauges", str(GAUGE_X)],
                   env=env, check=True, capture_output=True)
    with open(series_csv) as fh:
        rows = list(csv.DictReader(fh))
    series = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    return series, wall


def summary(t, pressure: dict, gauge, example_x: dict | None = None) -> dict:
    row = {f"plateau_P*_y{y:g}H": round(time_average(t, pressure[y], *PLATEAU), 3) for y in PEER_HEIGHTS}
    for y, series in (example_x or {}).items():
        row[f"plateau_P*_y{y:g}H_at_x5.366H"] = round(time_average(t, series, *PLATEAU), 3)
    row.update({f"h/H_gauge4542_t*{ts:g}": round(float(np.interp(ts, t, gauge)), 3) for ts in ARRIVAL_TSTAR})
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pysph-python", required=True, help="python of a PySPH venv")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        series, wall = run_pysph(args.pysph_python, work)
        # the whole PySPH process, its kernel compilation included: not a speed figure
        rows.append({"code": "PySPH 1.0b2 db_2d_buchner (dx = 0.03 H)", "process_s_incl_compile": round(wall, 1),
                     **summary(series["t_star"], {y: series[f"P_star_y{y:g}H"] for y in PEER_HEIGHTS},
                               series[f"h_over_H_x{GAUGE_X:g}H"],
                               {y: series[f"P_star_example_x_y{y:g}H"] for y in PEER_HEIGHTS})})
        print(rows[-1], flush=True)
        scene = scene_with_wall_probes([f"numerics.resolution={1.0 / DX_OVER_H} / H",
                                        f"run.t_end={T_STAR_END} * sqrt(H / g)", "run.frame_rate=0"],
                                       extra_heights=tuple(y for y in PEER_HEIGHTS if y not in HEIGHTS))
        res = run(scene, work / "warpsph", progress=False, usd=False)
        p = read_probes(res.out_dir / "run.h5")["probes"]
        g, H, rho = scene.numerics.gravity, scene.fluid.depth, scene.fluid.density
        t = p["time"] * math.sqrt(g / H)
        rows.append({"code": "warpsph (dambreak scene, 33.3 per H)", "wall_s": round(res.wall_time_s, 1),
                     **summary(t, {y: p[probe_name(y)] / (rho * g * H) for y in PEER_HEIGHTS}, p[GAUGE[0]] / H)})
        print(rows[-1], flush=True)
    ref = reference_row()
    rows.append({"code": ref["variant"], "plateau_P*_y0.2667H": ref["plateau_P*_sensor_centred"],
                 **{k: v for k, v in ref.items() if k.startswith("h/H")}})
    write_table(rows, RESULTS / "peer_marin", markdown=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())

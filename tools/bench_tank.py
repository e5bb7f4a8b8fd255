"""Run time vs error of the still-water tank: smoothing function x h/dx x integrator x resolution.

For each setting it runs `tank` for 12 sqrt(H/g) (or --t-end) and reports particle-steps per
second and wall time beside the error reached: the worst probe's mean pressure over the last
sqrt(H/g) against the model's own EOS hydrostatic pressure, the worst oscillation amplitude
(half peak-to-peak after the first sqrt(H/g)), and particles outside the tank.

    python tools/bench_tank.py                    # the default matrix at 40 /m
    python tools/bench_tank.py --resolution 20 --resolution 40 --t-end 1.0
Writes tools/results/bench_tank.csv (or --out DIR).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path


from tables import write_table
from warpsph.config import load_scene_file
from warpsph.io.hdf5 import read_probes
from warpsph.validation.tank import hydrostat_metrics
from warpsph.runner import run
from warpsph.scenes import scene_path

SETTINGS = [  # (smoothing, h/dx, integrator)
    ("gaussian", 1.33, "predictor_corrector"),
    ("gaussian", 1.33, "verlet"),
    ("wendland", 1.33, "predictor_corrector"),
    ("wendland", 2.0, "predictor_corrector"),
    ("wendland", 2.0, "verlet"),
]


def tank_errors(run_dir: Path):
    """Worst probe mean error and oscillation against the Tait hydrostat (warpsph.validation.tank),
    and the particles outside the tank."""
    data = read_probes(run_dir / "run.h5")
    m = hydrostat_metrics(data["probes"]["time"], data["probes"], data["attrs"]["scene"])
    return m["worst_mean_rel_error"], m["worst_oscillation_rel"], int(data["attrs"].get("particles_outside", -1))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--resolution", type=float, action="append", help="particles per metre (repeatable)")
    ap.add_argument("--t-end", type=float, default=None, help="simulated seconds [default: scene's 12 sqrt(H/g)]")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    ap.add_argument("--only", type=int, action="append", help="indices into the settings matrix")
    args = ap.parse_args(argv)
    resolutions = args.resolution or [40.0]
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    settings = [SETTINGS[i] for i in args.only] if args.only else SETTINGS
    for res in resolutions:
        for smoothing, h_over_dx, integrator in settings:
            sets = [f"numerics.resolution={res}", f"numerics.smoothing='{smoothing}'",
                    f"numerics.h_over_dx={h_over_dx}", f"numerics.integrator='{integrator}'"]
            if args.t_end:
                sets.append(f"run.t_end={args.t_end}")
            scene = load_scene_file(scene_path("tank"), sets)
            with tempfile.TemporaryDirectory() as tmp:
                result = run(scene, Path(tmp) / "tank", progress=False)
                mean_err, osc, outside = tank_errors(result.out_dir)
            row = {"resolution": res, "smoothing": smoothing, "h_over_dx": h_over_dx, "integrator": integrator,
                   "particles": result.particle_count, "steps": result.steps,
                   "sim_time_s": round(result.sim_time, 4), "wall_s": round(result.wall_time_s, 2),
                   "particle_steps_per_s": round(result.particle_steps_per_s),
                   "worst_mean_error_pct": round(100 * mean_err, 4), "worst_oscillation_pct": round(100 * osc, 4),
                   "particles_outside": outside}
            rows.append(row)
            print(" | ".join(f"{k}={v}" for k, v in row.items()), flush=True)
    write_table(rows, args.out / "bench_tank", markdown=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())

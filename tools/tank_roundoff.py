"""How much of the still tank's error is round-off: the same tank, rho0 moved by 1e-6 relative.

The still tank's worst probe mean against the Tait hydrostat is the speed issue's bound for a
profile (0.2 %). A change of rho0 by one part in a million changes the physics by far less than
that, but it changes every float32 rounding of the run; the spread of the errors over such runs
is the noise floor of the criterion: two versions whose tank errors differ by less cannot be told
apart by it.

    python tools/tank_roundoff.py                       # fast and paper, 40 /m, 4 runs each
    python tools/tank_roundoff.py --profile fast --runs 3
Writes tools/results/tank_roundoff.csv (a row per run) and prints the spread per profile.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from tables import cpu_model, update_table
from warpsph.config import load_scene_file
from warpsph.io.hdf5 import read_probes
from warpsph.runner import run
from warpsph.scenes import scene_path
from warpsph.validation.tank import hydrostat_metrics

RESULTS = Path(__file__).parent / "results"
RELATIVE_STEP = 1.0e-6  # of rho0: far below any physical effect, enough to change every rounding


def tank_run(profile: str, resolution: float, k: int, work: Path) -> dict:
    density = load_scene_file(scene_path("tank")).fluid.density * (1.0 + k * RELATIVE_STEP)
    scene = load_scene_file(scene_path("tank"), [f"numerics.profile={profile}", f"numerics.resolution={resolution}",
                                                 "run.frame_rate=0", f"fluid.density={density!r}"])
    out = work / f"{profile}_{k}"
    res = run(scene, out, progress=False, usd=False)
    data = read_probes(out / "run.h5")
    m = hydrostat_metrics(data["probes"]["time"], data["probes"], data["attrs"]["scene"])
    return {"profile": profile, "resolution": resolution, "rho0_shift": k * RELATIVE_STEP, "density": density,
            "steps": res.steps, "wall_s": round(res.wall_time_s, 1),
            "worst_mean_error_pct": round(100 * m["worst_mean_rel_error"], 4),
            "worst_oscillation_pct": round(100 * m["worst_oscillation_rel"], 4), "cpu": cpu_model()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", action="append", help="numerics.profile (repeatable) [default: fast, paper]")
    ap.add_argument("--resolution", type=float, default=40.0)
    ap.add_argument("--runs", type=int, default=4, help="runs per profile: rho0 x (1 + k 1e-6), k = 0..runs-1")
    ap.add_argument("--out", type=Path, default=RESULTS / "tank_roundoff.csv")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for profile in args.profile or ["fast", "paper"]:
            for k in range(args.runs):
                row = tank_run(profile, args.resolution, k, Path(tmp))
                rows.append(row)
                print(f"{profile} rho0 x (1 + {row['rho0_shift']:.0e}): mean {row['worst_mean_error_pct']} %, "
                      f"oscillation {row['worst_oscillation_pct']} %, {row['wall_s']} s", flush=True)
    update_table(rows, args.out, key=("profile", "resolution", "rho0_shift"))
    for profile in sorted({r["profile"] for r in rows}):
        errs = [r["worst_mean_error_pct"] for r in rows if r["profile"] == profile]
        print(f"{profile}: worst mean error {min(errs)} to {max(errs)} % over {len(errs)} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())

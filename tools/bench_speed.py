"""Speed beside error, against an earlier commit run in the same invocation: each setting runs
`warpsph validate` in a subprocess, once with this checkout and once with a baseline commit
checked out beside it (a git worktree), alternating, so both see the same machine.

    python tools/bench_speed.py                                  # wedge15 at 100 /m vs cad36aa
    python tools/bench_speed.py --baseline cad36aa --setting pec=numerics.integrator=pec
    python tools/bench_speed.py --scene wedge15_cv --after-impact 0.03

Each row: wall time, particle-steps per second (fluid particles x steps / wall, compile excluded),
and the errors the run reached (free drop: peak deceleration and its time against the MLM, the
P1/P2 peaks against the MLM; constant speed: Cp against Wagner and the force against the MLM).
The ratio column divides a row's particle-steps/s by the baseline's. Writes
tools/results/bench_speed.csv and .md, with the CPU model and thread count in every row:
machines of this kind differ by 2x in absolute speed, so compare ratios from one invocation.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from tables import cpu_model, write_table

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results"


def baseline_checkout(rev: str, where: Path) -> Path:
    path = where / f"baseline-{rev}"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(path), rev], check=True,
                   capture_output=True)
    return path


def validate(source: Path, scene: str, sets: list[str], out: Path) -> dict:
    """`warpsph validate` of one setting with the package at `source` (run from `out`'s parent,
    so that `python -m` imports the source given, not an installed copy)."""
    # one copy of the reference data for both: the baseline may predate the packaged copy
    env = {**os.environ, "PYTHONPATH": str(source), "WARPSPH_REFERENCE": str(ROOT / "warpsph" / "data" / "reference")}
    cmd = [sys.executable, "-m", "warpsph", "validate", scene, "--out", str(out), "--no-plots", "-q",
           *[a for s in sets for a in ("--set", s)]]
    done = subprocess.run(cmd, env=env, cwd=out.parent, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{done.stderr[-2000:]}")
    return json.loads((out / "metrics.json").read_text())


def errors(metrics: dict) -> dict:
    if "free_drop" in metrics:
        mlm, sensors = metrics["free_drop"]["mlm"], metrics.get("sensors", {})
        row = {"peak_decel_err_vs_MLM": round(mlm["peak_deceleration_rel_error"], 4),
               "t_peak_err_vs_MLM": round(mlm["t_peak_rel_error"], 4)}
        for name in ("P1", "P2"):
            if name in sensors:
                s = sensors[name]
                row[f"{name}_kPa"] = round(s["peak_kPa"], 2)
                row[f"{name}_err_vs_MLM"] = round(s["peak_kPa"] / s["peak_kPa_MLM"] - 1, 4)
        return row
    cs = metrics["constant_speed"]
    return {"Cp_over_Wagner": round(cs["Cp_peak_median_ratio_to_Wagner"], 4),
            "F_over_MLM": round(cs["force_ratio_to_MLM"], 4)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="wedge15")
    ap.add_argument("--resolution", type=float, default=100.0)
    ap.add_argument("--after-impact", type=float, default=None, help="s simulated after contact (wedge scenes)")
    ap.add_argument("--baseline", default="cad36aa", help="the commit to compare against")
    ap.add_argument("--setting", action="append", default=[],
                    help="LABEL=KEY=VALUE[,KEY=VALUE]: a setting run with this checkout only (repeatable)")
    ap.add_argument("--out", default=str(RESULTS / "bench_speed"))
    args = ap.parse_args(argv)
    common = [f"numerics.resolution={args.resolution}"]
    if args.after_impact is not None:
        common.append(f"parameters.after_impact={args.after_impact}")
    settings = [("paper", [])]
    for text in args.setting:
        label, _, assignments = text.partition("=")
        settings.append((label, assignments.split(",")))
    cpu, rows = cpu_model(), []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        base = baseline_checkout(args.baseline, tmp)
        try:
            runs = [(args.baseline, base, "paper", [])] + [("this checkout", ROOT, label, sets)
                                                           for label, sets in settings]
            for version, source, label, sets in runs:
                out = tmp / f"{version.replace(' ', '_')}-{label}" / "run"
                out.parent.mkdir(parents=True)
                m = validate(source, args.scene, [*common, *sets], out)
                run = m["run"]
                rows.append({"scene": args.scene, "resolution": args.resolution, "version": version,
                             "setting": label, "sets": " ".join(sets), "particles": run["particle_count"],
                             "steps": run["steps"], "wall_s": round(run["wall_time_s"], 1),
                             "particle_steps_per_s": round(run["particle_count"] * run["steps"] / run["wall_time_s"]),
                             **errors(m), "cpu": cpu, "cores": os.cpu_count()})
                print(rows[-1], flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)], check=False)
    base_rate = rows[0]["particle_steps_per_s"]
    for row in rows:
        row["speed_ratio_vs_baseline"] = round(row["particle_steps_per_s"] / base_rate, 2)
    write_table(rows, Path(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())

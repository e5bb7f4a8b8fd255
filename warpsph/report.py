"""Looking at a run directory: summary, plots of every series, snapshots of the particles."""
from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from .io.hdf5 import read_probes
from .plotting import new_figure


def summary(run_dir: Path) -> dict:
    data = read_probes(Path(run_dir) / "run.h5")
    a, p = data["attrs"], data["probes"]
    with h5py.File(Path(run_dir) / "run.h5", "r") as f:
        frames = len(f["frames"]) if "frames" in f else 0
    series = {name: (float(np.nanmin(v)), float(np.nanmax(v)), data["probes"][name].size)
              for name, v in p.items() if name != "time" and v.size}
    return {"scene": a["scene"]["name"], "status": a.get("status"), "particles": int(a["particle_count"]),
            "steps": int(a["steps"]), "sim_time_s": float(a.get("sim_time_s", p["time"][-1] if p["time"].size else 0.0)),
            "wall_time_s": float(a["wall_time_s"]), "compile_time_s": float(a["compile_time_s"]),
            "resolution": a["scene"]["numerics"]["resolution"], "smoothing": a["scene"]["numerics"]["smoothing"],
            "frames": frames, "probes": series, "bodies": list(data["bodies"]),
            "wall_reflections": int(a.get("wall_reflections", 0)),
            "body_reflections": int(a.get("body_reflections", 0))}


def plot_run(run_dir: Path) -> list[Path]:
    """One PNG per probe and one per body (position, velocity, acceleration, force)."""
    run_dir = Path(run_dir)
    data = read_probes(run_dir / "run.h5")
    p = data["probes"]
    written = []
    units = {}
    with h5py.File(run_dir / "run.h5", "r") as f:
        units = {k: f["probes"][k].attrs.get("units", "") for k in f["probes"]}
    for name, v in p.items():
        if name == "time":
            continue
        fig = new_figure((8, 4.5))
        ax = fig.add_subplot()
        ax.plot(p["time"], v, lw=0.8)
        ax.set(xlabel="t [s]", ylabel=f"{name} [{units.get(name, '')}]", title=name)
        ax.grid(alpha=0.3)
        path = run_dir / f"probe_{name}.png"
        fig.savefig(path, dpi=110)
        written.append(path)
    for body, b in data["bodies"].items():
        fig = new_figure((8, 8))
        for i, (key, unit) in enumerate((("position", "m"), ("velocity", "m/s"), ("acceleration", "m/s^2"),
                                         ("force", "N/m"))):
            ax = fig.add_subplot(4, 1, i + 1)
            ax.plot(b["time"], b[key][:, 1], lw=0.8, label="y")
            if key == "force":
                ax.plot(b["time"], b["force_pressure"][:, 1], lw=0.8, label="y, pressure integral")
            ax.set(ylabel=f"{key} [{unit}]")
            ax.grid(alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        ax.set(xlabel="t [s]")
        path = run_dir / f"body_{body}.png"
        fig.savefig(path, dpi=110)
        written.append(path)
    return written


def snapshot(run_dir: Path, time: float, out: Path | None = None) -> Path:
    """Particles of the frame nearest `time`, coloured by pressure, with walls and bodies."""
    run_dir = Path(run_dir)
    data = read_probes(run_dir / "run.h5")
    scene = data["attrs"]["scene"]
    with h5py.File(run_dir / "run.h5", "r") as f:
        if "frames" not in f or not len(f["frames"]):
            raise FileNotFoundError(f"{run_dir / 'run.h5'} has no frames (run.frame_rate = 0?)")
        keys = sorted(f["frames"])
        times = np.array([f["frames"][k].attrs["time"] for k in keys])
        k = keys[int(np.argmin(np.abs(times - time)))]
        g = f["frames"][k]
        x, pressure, t_frame = g["position"][()], g["pressure"][()], float(g.attrs["time"])
    fig = new_figure((9, 5))
    ax = fig.add_subplot()
    # a few spray particles in tension or a slam spike should not wash out the colour scale
    lo, hi = np.percentile(pressure, [1, 99])
    sc = ax.scatter(x[:, 0], x[:, 1], c=pressure, s=2, cmap="viridis", linewidths=0, vmin=lo, vmax=hi)
    fig.colorbar(sc, ax=ax, label="pressure [Pa]")
    L, H = scene["tank"]["length"], scene["tank"]["height"]
    for w in scene["tank"]["walls"]:
        seg = {"left": ([0, 0], [0, H]), "right": ([L, L], [0, H]), "floor": ([0, L], [0, 0])}[w]
        symmetry = w == "left" and scene["tank"].get("symmetric")
        ax.plot(*seg, color="k", lw=1 if symmetry else 2, ls="--" if symmetry else "-")
    for b in data["bodies"].values():
        if "vertices" not in b:  # a run.h5 written before body polygons were stored
            continue
        i = int(np.argmin(np.abs(b["time"] - t_frame)))
        poly = np.vstack([b["vertices"], b["vertices"][:1]]) + b["position"][i]
        ax.fill(poly[:, 0], poly[:, 1], color="0.6", ec="k")
    ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title=f"{scene['name']}: t = {t_frame:.4f} s (frame {k})")
    out = out or run_dir / f"snapshot_{t_frame:.4f}.png"
    fig.savefig(out, dpi=130)
    return out

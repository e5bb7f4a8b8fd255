"""`warpsph validate NAME`: compare a run of a named scene with its reference data.

Each validated scene has one function here: it reads DIR/run.h5, computes the metrics with
warpsph.validation.*, writes DIR/metrics.json and the PNGs, and returns table rows to print.
"""
from __future__ import annotations

import json
from pathlib import Path

from .io.hdf5 import read_probes


def _row(label, entry, fmt="{:.3f}"):
    def f(v):
        return "-" if v is None else fmt.format(v)

    ok = entry.get("pass")
    return (label, f(entry.get("reference")), f(entry.get("simulated")),
            f(entry.get("error")) + (" (rel)" if entry.get("error_kind") == "relative" else ""),
            "-" if ok is None else ("pass" if ok else "FAIL"))


def validate_dambreak(data: dict, run_dir: Path, plots: bool) -> tuple[dict, list]:
    from .validation.dambreak import plot_zhou, zhou_metrics

    scene, p = data["attrs"]["scene"], data["probes"]
    H, g, rho = scene["fluid"]["depth"], scene["numerics"]["gravity"], scene["fluid"]["density"]
    metrics = zhou_metrics(p["time"], p, H, rho, g, L=scene["fluid"]["width"], x_wall=scene["tank"]["length"])
    rows = []
    for key, label in (("first_impact_tstar", "first impact t*"), ("first_peak_Pstar", "first peak P*"),
                       ("plateau_mean_Pstar", "plateau mean P* (t* 3-5.5)")):
        for ref, entry in metrics[key].items():
            rows.append(_row(f"{label} vs {ref}", entry))
    for label, summary in metrics["marrone2011_deltaSPH"].items():
        rows.append((f"delta-SPH {label} (Marrone 2011): first peak P*", "-",
                     f"{summary['peak_Pstar']:.3f}" if summary.get("peak_Pstar") is not None else "-", "-", "-"))
    for key, gauge in metrics.get("gauges", {}).items():
        for name, entry in gauge.items():
            if isinstance(entry, dict) and "simulated" in entry:
                rows.append(_row(f"{key}: {name}", entry))
    if "front_x" in p and "column_height" in p:
        from .validation.dambreak import martin_moyce_metrics

        try:
            mm = martin_moyce_metrics(p["time"], p["front_x"], p["column_height"], a=scene["fluid"]["width"],
                                      n2=scene["fluid"]["depth"] / scene["fluid"]["width"], g=g)
            metrics["martin_moyce"] = mm
        except ValueError as exc:  # n^2 = 1/2 has no Martin & Moyce data
            metrics["martin_moyce"] = {"skipped": str(exc)}
    if plots:
        plot_zhou(p["time"], p, H, run_dir / "dambreak_zhou.png", rho, g)
    return metrics, rows


def validate_dambreak_square(data: dict, run_dir: Path, plots: bool) -> tuple[dict, list]:
    from .validation.dambreak import martin_moyce_metrics, plot_martin_moyce

    scene, p = data["attrs"]["scene"], data["probes"]
    a, g = scene["fluid"]["width"], scene["numerics"]["gravity"]
    n2 = scene["fluid"]["depth"] / a
    metrics = martin_moyce_metrics(p["time"], p["front_x"], p["column_height"], a=a, n2=n2, g=g)
    rows = []
    for which, fit in metrics["front"].items():
        rows.append((f"front Z RMS, unshifted ({which}: {fit['reference_file']})", "-",
                     f"{fit['rms_rel_Z_unshifted']:.2%}", "-", "-"))
        rows.append((f"front Z RMS after best shift dT = {fit['best_shift_T']:+.3f}", "<= 5%",
                     f"{fit['rms_rel_Z_shifted']:.2%}", "-", "pass" if fit["pass"] else "FAIL"))
    r = metrics["residual_height"]
    rows.append(("residual height H* RMS, unshifted", "-", f"{r['rms_H_unshifted']:.3f}", "-", "-"))
    rows.append((f"residual height H* RMS, front shift (dtau = {r['shift_tau']:+.3f})", "-",
                 f"{r['rms_H_with_front_shift']:.3f}", "-", "-"))
    if plots:
        plot_martin_moyce(p["time"], p["front_x"], p["column_height"], a, run_dir / "martin_moyce.png", n2=n2, g=g,
                          shift_T=metrics["front"]["primary"]["best_shift_T"])
    return metrics, rows


VALIDATIONS = {
    "dambreak": validate_dambreak,
    "dambreak_square": validate_dambreak_square,
}


def validate_run(name: str, run_dir: Path, plots: bool = True) -> tuple[dict, list]:
    run_dir = Path(run_dir)
    data = read_probes(run_dir / "run.h5")
    metrics, rows = VALIDATIONS[name](data, run_dir, plots)
    attrs = data["attrs"]
    metrics["run"] = {k: (v.item() if hasattr(v, "item") else v) for k, v in attrs.items() if k != "scene"}
    metrics["run"]["resolution"] = attrs["scene"]["numerics"]["resolution"]
    metrics["run"]["smoothing"] = attrs["scene"]["numerics"]["smoothing"]
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics, rows

"""Stability stress tests: long still tanks (30 and 100 sqrt(H/g)), perturbed lattice, coarse and
fine dt, impacts three and four times faster than the wedge scenes' design speed, and the
perturbed lattice and the 3x impact again with particle shifting, under the predictor-corrector
and under Verlet.
For each: non-finite values, particles outside the tank, wall reflections (impermeability
safeguard), the density range and the wall time. Tanks: the drift of the total energy (kinetic +
gravitational potential + the Tait compression energy), in all and per sqrt(H/g) (a line fitted
to one energy frame per sqrt(H/g)), and the pressure error; the 100 sqrt(H/g) tank also the drift
of every probe's mean between the first and the last 10 sqrt(H/g). Wedges: particles inside the
body and the peak deceleration against the MLM free drop at that speed (information).
Each case is checked: no blow-up, no non-finite value, no particle outside the tank; the 100
sqrt(H/g) tank every probe's drift under 1 % of the Tait hydrostat; wedges no particle inside
the body.

    python tools/stress.py                            # the whole set (28 minutes on 2 shared cores,
                                                      # 13 of them the 100 sqrt(H/g) tank)
    python tools/stress.py --case tank100 --case wedge15_4x   # these cases; their rows replace
                                                      # (or join) those of the existing table
Writes tools/results/stress.csv and .md (with the CPU model).
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tables import cpu_model, write_table
from warpsph.bodies import inside_polygon
from warpsph.config import load_scene_file
from warpsph.initial import eos_hydrostatic_pressure
from warpsph.scenes import scene_path
from warpsph.simulation import BlowUpError, Simulation
from warpsph.theory.wedge import free_drop_mlm
from warpsph.validate import ACCEL_FILTER_S
from warpsph.validation.signal import moving_average

RESULTS = Path(__file__).parent / "results"
T = math.sqrt(1.0 / 9.81)  # sqrt(H/g) of the 1 m deep tank
CHECK_EVERY = 50  # steps between health checks, density range and tank probe samples
DRIFT_WINDOW = 10 * T  # the long tank's probe means: first and last window
DRIFT_LIMIT = 0.01  # of the Tait hydrostat
SOUND_SPEED_OVER_V = 10.0  # the design's floor on c0 / (largest flow speed)


@dataclass(frozen=True)
class Case:
    key: str
    label: str
    scene: str
    sets: tuple[str, ...]
    t_end: float | None = None  # None: the scene's own run.t_end
    probe_drift: bool = False  # the long tank's first-vs-last-window drift criterion


WEDGE_3X = ("numerics.resolution=50", "parameters.V=4.5", "parameters.after_impact=0.05")
CASES = [
    Case("tank30", "long still tank, 30 sqrt(H/g)", "tank", ("numerics.resolution=20",), 30 * T),
    Case("tank100", "long still tank, 100 sqrt(H/g)", "tank", ("numerics.resolution=20", "numerics.cpu_threads=1"),
         100 * T, probe_drift=True),
    Case("jitter", "perturbed lattice (0.2 dx)", "tank", ("numerics.resolution=20", "fluid.jitter=0.2"), 6 * T),
    Case("cfl04", "coarse dt (CFL 0.4)", "tank", ("numerics.resolution=20", "numerics.cfl=0.4"), 6 * T),
    Case("cfl01", "fine dt (CFL 0.1)", "tank", ("numerics.resolution=20", "numerics.cfl=0.1"), 6 * T),
    Case("verlet", "Verlet, CFL 0.3", "tank",
         ("numerics.resolution=20", "numerics.integrator=verlet", "numerics.cfl=0.3"), 6 * T),
    Case("wedge15_3x", "wedge15 at 3x the impact speed (4.5 m/s)", "wedge15", WEDGE_3X),
    # 4 x 1.5 m/s; the scene's c0 = 80 V follows the speed (480 m/s), so SOUND_SPEED_OVER_V holds
    Case("wedge15_4x", "wedge15 at 4x the impact speed (6 m/s)", "wedge15",
         ("numerics.resolution=50", "parameters.V=6.0", "parameters.after_impact=0.05")),
    Case("jitter_shift", "perturbed lattice (0.2 dx), particle shifting A = 6", "tank",
         ("numerics.resolution=20", "fluid.jitter=0.2", "numerics.shifting=6"), 6 * T),
    Case("wedge15_3x_shift", "wedge15 at 4.5 m/s, particle shifting A = 6", "wedge15",
         (*WEDGE_3X, "numerics.shifting=6")),
    # Verlet's v^(n-1) is not carried along by the shift (only its periodic Euler step realigns it).
    Case("jitter_verlet_shift", "perturbed lattice (0.2 dx), Verlet, particle shifting A = 6", "tank",
         ("numerics.resolution=20", "fluid.jitter=0.2", "numerics.integrator=verlet", "numerics.shifting=6"), 6 * T),
    Case("wedge15_3x_verlet_shift", "wedge15 at 4.5 m/s, Verlet, particle shifting A = 6", "wedge15",
         (*WEDGE_3X, "numerics.integrator=verlet", "numerics.shifting=6")),
]


# ----------------------------------------------------------------------------------------------
# Energy
# ----------------------------------------------------------------------------------------------
def energy_parts(sim) -> tuple[float, float, float]:
    """Kinetic, gravitational potential (above the floor y = 0) and Tait compression energy of
    the fluid per unit length [J/m]."""
    f = sim.scene.fluid
    x, v = sim.state.x.numpy().astype(np.float64), sim.state.v.numpy().astype(np.float64)
    rho = sim.state.rho.numpy().astype(np.float64)
    m, b, g_ = sim.model.mass, sim.model.eos.b, f.gamma
    # Tait internal energy per unit mass: integral of P/rho^2 drho from rho0
    e_int = b / f.density * ((rho / f.density) ** (g_ - 1) / (g_ - 1) + f.density / rho - g_ / (g_ - 1))
    return (float(np.sum(m * 0.5 * np.sum(v**2, axis=1))), float(np.sum(m * sim.scene.numerics.gravity * x[:, 1])),
            float(np.sum(m * e_int)))


def energy(sim) -> float:
    return sum(energy_parts(sim))


class EnergyFrames:
    """The total energy at one frame per sqrt(H/g), for a drift per sqrt(H/g) from a line fit
    (a frame-to-frame difference would mostly measure the tank's sloshing phase). The frames are
    the particle state in memory at the frame times: the stress loop drives Simulation itself
    and writes no run.h5."""

    def __init__(self, sim):
        self.potential0 = energy_parts(sim)[1]
        self.frames = [(0.0, energy(sim))]

    def after_step(self, sim) -> None:
        if sim.state.time >= len(self.frames) * T:
            self.frames.append((sim.state.time, energy(sim)))

    def at_check(self, sim) -> None:
        pass

    def figures(self, sim) -> tuple[dict, list[str]]:
        t, e = np.array(self.frames).T
        slope = np.polyfit(t / T, e, 1)[0] if t.size > 1 else math.nan
        return {"energy_drift_pct_of_potential": round(float(100 * (energy(sim) - e[0]) / abs(e[0])), 4),
                "energy_frames": int(t.size),
                "energy_drift_per_sqrt_H_g_pct_of_potential": round(float(100 * slope / self.potential0), 5)}, []


# ----------------------------------------------------------------------------------------------
# Tank probes
# ----------------------------------------------------------------------------------------------
class TankProbes:
    """Probe samples at every health check: the worst probe's mean over the last sqrt(H/g)
    against the Tait hydrostat and, for the long tank, each probe's drift between the means over
    the first and the last DRIFT_WINDOW (the criterion: under DRIFT_LIMIT of the hydrostat)."""

    def __init__(self, sim, probe_drift: bool):
        self.probe_drift = probe_drift
        values = sim.sample_probes()
        self.samples = [(sim.probe_time, *values)]
        scene, f = sim.scene, sim.scene.fluid
        self.names = [p.name for p in scene.probes]
        # the model's own hydrostatic pressure, the state the tank starts in and must keep
        self.hydrostat = np.array([eos_hydrostatic_pressure(f.depth - p.y, f.density, f.sound_speed, f.gamma,
                                                            scene.numerics.gravity) for p in scene.probes])

    def after_step(self, sim) -> None:
        pass

    def at_check(self, sim) -> None:
        values = sim.sample_probes()
        self.samples.append((sim.probe_time, *values))

    def figures(self, sim) -> tuple[dict, list[str]]:
        s = np.array(self.samples)
        t, p = s[:, 0], s[:, 1:]
        late = t > t[-1] - T
        out = {"worst_probe_error_pct": round(100 * float(np.max(np.abs(p[late].mean(axis=0) / self.hydrostat - 1))), 4)}
        if not self.probe_drift:
            return out, []
        first, last = p[t <= DRIFT_WINDOW].mean(axis=0), p[t >= t[-1] - DRIFT_WINDOW].mean(axis=0)
        drift = np.abs(last - first) / self.hydrostat
        for name, p_first, p_last, d in zip(self.names, first, last, drift):
            print(f"  {name}: mean over the first / last {DRIFT_WINDOW / T:g} sqrt(H/g) {p_first:.1f} / "
                  f"{p_last:.1f} Pa, drift {100 * d:.3f} % of the hydrostat")
        worst = int(np.argmax(drift))
        out.update({"worst_probe_drift_pct": round(100 * float(drift[worst]), 4),
                    "worst_drift_probe": self.names[worst],
                    "probe_drift_pct": " ".join(f"{n}:{100 * d:.3f}" for n, d in zip(self.names, drift))})
        failed = [] if drift[worst] < DRIFT_LIMIT else [f"probe drift {100 * drift[worst]:.2f} % >= 1 %"]
        return out, failed


# ----------------------------------------------------------------------------------------------
# Wedge drop
# ----------------------------------------------------------------------------------------------
def design_speed(scene_name: str) -> float:
    return float(load_scene_file(scene_path(scene_name)).parameters["V"])


class WedgeDrop:
    """Body acceleration at every step and fluid particles inside the body at every health check;
    the peak deceleration against the MLM free drop at the scene's impact speed V (information).
    The impact's time scales with 1/V (and so do the acoustic periods, c0 following V), so the
    body acceleration is averaged over validate's ACCEL_FILTER_S scaled by design V / V."""

    def __init__(self, sim):
        self.V = float(sim.scene.parameters["V"])
        self.filter_s = ACCEL_FILTER_S * design_speed(sim.scene.name) / self.V
        self.t, self.a = [], []
        self.inside = 0

    def after_step(self, sim) -> None:
        self.t.append(sim.state.time)
        self.a.append(float(sim.solver.body_accel.numpy()[0, 1]))  # upward: a deceleration

    def at_check(self, sim) -> None:
        self.inside = max(self.inside, particles_inside_bodies(sim))

    def figures(self, sim) -> tuple[dict, list[str]]:
        self.at_check(sim)
        spec = sim.scene.bodies[0]
        mlm = free_drop_mlm(spec.deadrise, spec.mass, self.V, spec.beam, sim.scene.fluid.density,
                            sim.scene.numerics.gravity)
        peak = float(np.max(moving_average(np.array(self.t), np.array(self.a), self.filter_s)))
        out = {"impact_speed_m_s": self.V, "c0_m_s": sim.scene.fluid.sound_speed, "inside_body": self.inside,
               "accel_filter_ms": round(1e3 * self.filter_s, 3), "peak_decel_m_s2": round(peak, 1),
               "peak_decel_MLM_m_s2": round(mlm.peak_deceleration, 1),
               "peak_decel_vs_MLM": round(peak / mlm.peak_deceleration - 1, 4)}
        return out, ([f"{self.inside} particles inside the body"] if self.inside else [])


def particles_inside_bodies(sim) -> int:
    """Fluid particles inside a body polygon (the impermeability safeguard should leave none)."""
    x = sim.state.x.numpy().astype(np.float64)
    pos = sim.state.body.pos.numpy().astype(np.float64)
    return int(sum(inside_polygon(x, v + pos[k]).sum() for k, v in enumerate(sim.model.bodies.vertices)))


def wedge_sets(scene_name: str, sets: list[str]) -> list[str]:
    """The sets with c0 raised to SOUND_SPEED_OVER_V times the impact speed where the scene's c0
    would be below it (the design's floor; the wedge scenes' c0 = 80 V already follows V)."""
    scene = load_scene_file(scene_path(scene_name), sets)
    floor = SOUND_SPEED_OVER_V * float(scene.parameters["V"])
    if scene.fluid.sound_speed >= floor:
        return sets
    print(f"  c0 = {scene.fluid.sound_speed:g} m/s is below {SOUND_SPEED_OVER_V:g} V: raised to {floor:g} m/s")
    return [*sets, f"fluid.sound_speed={floor}"]


# ----------------------------------------------------------------------------------------------
# One case
# ----------------------------------------------------------------------------------------------
def watchers_for(case: Case, sim) -> list:
    if case.scene == "tank":
        return [EnergyFrames(sim), TankProbes(sim, case.probe_drift)]
    return [WedgeDrop(sim)]


def step_to_end(sim, watchers, t_end: float) -> dict:
    """Advance to t_end; health, density range and the watchers every CHECK_EVERY steps."""
    run = {"status": "stable", "rho_lo": np.inf, "rho_hi": -np.inf, "outside": 0}
    try:
        while sim.state.time < t_end:
            sim.advance()
            for w in watchers:
                w.after_step(sim)
            if sim.state.step % CHECK_EVERY == 0:
                run["outside"] = max(run["outside"], sim.check_health()["outside"])
                rho = sim.state.rho.numpy()
                run["rho_lo"], run["rho_hi"] = min(run["rho_lo"], float(rho.min())), max(run["rho_hi"], float(rho.max()))
                for w in watchers:
                    w.at_check(sim)
    except BlowUpError as exc:
        run["status"] = f"blew up at t = {sim.state.time:.4g} s: {exc}"
    return run


def run_case(case: Case, cpu: str) -> dict:
    sets = list(case.sets) if case.scene == "tank" else wedge_sets(case.scene, list(case.sets))
    scene = load_scene_file(scene_path(case.scene), sets)
    t_end = scene.run.t_end if case.t_end is None else case.t_end
    sim = Simulation(scene)
    watchers = watchers_for(case, sim)
    t0 = time.perf_counter()
    run = step_to_end(sim, watchers, t_end)
    wall = time.perf_counter() - t0
    h = sim.solver.health(sim.state.x, sim.state.v, sim.state.rho)
    outside = max(run["outside"], h["outside"])
    row = {"case": case.label, "scene": case.scene, "settings": " ".join(sets), "t_end_s": round(t_end, 3),
           "steps": sim.state.step, "status": run["status"], "nonfinite": h["nonfinite"], "outside": outside,
           "wall_reflections": h["wall_reflections"], "body_reflections": h["body_reflections"],
           "rho_min": round(run["rho_lo"], 2), "rho_max": round(run["rho_hi"], 2)}
    failed = [msg for bad, msg in ((run["status"] != "stable", "blew up"), (h["nonfinite"], "non-finite values"),
                                   (outside, f"{outside} particles outside")) if bad]
    for w in watchers:
        figures, problems = w.figures(sim)
        row.update(figures)
        failed += problems
    row.update({"check": "pass" if not failed else "FAIL: " + "; ".join(failed), "wall_s": round(wall, 1),
                "threads": scene.numerics.cpu_threads, "cpu": cpu})
    print(row, flush=True)
    return row


# ----------------------------------------------------------------------------------------------
# Table
# ----------------------------------------------------------------------------------------------
def merged_rows(new_rows: list[dict], stem: Path) -> list[dict]:
    """The existing table's rows with those of the cases just run replaced or added, in CASES order."""
    old = []
    if Path(f"{stem}.csv").is_file():
        with open(f"{stem}.csv", newline="") as fh:
            old = list(csv.DictReader(fh))
    by_label = {r["case"]: r for r in old} | {r["case"]: r for r in new_rows}
    order = [c.label for c in CASES]
    return sorted(by_label.values(), key=lambda r: order.index(r["case"]) if r["case"] in order else len(order))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", action="append", choices=[c.key for c in CASES],
                    help="run only these cases (repeatable); the others keep their rows in the table")
    args = ap.parse_args(argv)
    cpu = cpu_model()
    chosen = [c for c in CASES if args.case is None or c.key in args.case]
    rows = [run_case(case, cpu) for case in chosen]
    stem = RESULTS / "stress"
    write_table(rows if args.case is None else merged_rows(rows, stem), stem)
    return 0 if all(r["check"] == "pass" for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())

"""Stability stress tests: long still tank, perturbed lattice, coarse and fine dt, an impact three
times faster than the wedge scenes' design speed, and the last two again with particle shifting,
under the predictor-corrector and under Verlet.
For each: non-finite values, particles outside the tank, wall reflections (impermeability
safeguard), the density range, the drift of the total energy (kinetic + potential + the Tait
compression energy) and the tank's pressure error.

    python tools/stress.py            # the whole set (about 3 minutes on 2 cores)
Writes tools/results/stress.csv and .md.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from tables import write_table
from warpsph.config import load_scene_file
from warpsph.initial import eos_hydrostatic_pressure
from warpsph.scenes import scene_path
from warpsph.simulation import BlowUpError, Simulation

RESULTS = Path(__file__).parent / "results"


def energy(sim) -> float:
    """Kinetic + potential + compression energy of the fluid per unit length [J/m]."""
    f = sim.scene.fluid
    x, v, rho = sim.state.x.numpy(), sim.state.v.numpy(), sim.state.rho.numpy().astype(np.float64)
    m = sim.model.mass
    b = sim.model.eos.b
    # Tait internal energy per unit mass: integral of P/rho^2 drho from rho0
    g_ = f.gamma
    e_int = b / f.density * ((rho / f.density) ** (g_ - 1) / (g_ - 1) + f.density / rho - g_ / (g_ - 1))
    return float(np.sum(m * (0.5 * np.sum(v.astype(np.float64) ** 2, axis=1) + sim.scene.numerics.gravity * x[:, 1] + e_int)))


def run_case(label: str, scene_name: str, sets: list[str], t_end: float) -> dict:
    scene = load_scene_file(scene_path(scene_name), sets)
    sim = Simulation(scene)
    e0 = energy(sim)
    rho_lo, rho_hi, status, samples = np.inf, -np.inf, "stable", []
    try:
        while sim.state.time < t_end:
            sim.advance()
            if sim.state.step % 50 == 0:
                h = sim.check_health()
                rho = sim.state.rho.numpy()
                rho_lo, rho_hi = min(rho_lo, float(rho.min())), max(rho_hi, float(rho.max()))
                if scene_name == "tank":
                    samples.append((sim.state.time, *sim.sample_probes()))
    except BlowUpError as exc:
        status = f"blew up at t = {sim.state.time:.4g} s: {exc}"
    h = sim.solver.health(sim.state.x, sim.state.v, sim.state.rho)
    row = {"case": label, "scene": scene_name, "settings": " ".join(sets), "t_end_s": round(t_end, 3),
           "steps": sim.state.step, "status": status, "nonfinite": h["nonfinite"], "outside": h["outside"],
           "wall_reflections": h["wall_reflections"], "body_reflections": h["body_reflections"],
           "rho_min": round(rho_lo, 2), "rho_max": round(rho_hi, 2)}
    if scene_name == "tank":
        row["energy_drift_pct_of_potential"] = round(100 * (energy(sim) - e0) / abs(e0), 4)
        s = np.array(samples)
        late = s[:, 0] > s[-1, 0] - math.sqrt(scene.fluid.depth / 9.81)
        errs = []
        for k, p in enumerate(scene.probes):
            ref = eos_hydrostatic_pressure(scene.fluid.depth - p.y, scene.fluid.density, scene.fluid.sound_speed,
                                           scene.fluid.gamma, scene.numerics.gravity)
            errs.append(abs(s[late, k + 1].mean() / ref - 1))
        row["worst_probe_error_pct"] = round(100 * max(errs), 4)
    print(row, flush=True)
    return row


def main():
    T = math.sqrt(1.0 / 9.81)
    cases = [
        ("long still tank, 30 sqrt(H/g)", "tank", ["numerics.resolution=20"], 30 * T),
        ("perturbed lattice (0.2 dx)", "tank", ["numerics.resolution=20", "fluid.jitter=0.2"], 6 * T),
        ("coarse dt (CFL 0.4)", "tank", ["numerics.resolution=20", "numerics.cfl=0.4"], 6 * T),
        ("fine dt (CFL 0.1)", "tank", ["numerics.resolution=20", "numerics.cfl=0.1"], 6 * T),
        ("Verlet, CFL 0.3", "tank", ["numerics.resolution=20", "numerics.integrator=verlet", "numerics.cfl=0.3"], 6 * T),
        ("wedge15 at 3x the impact speed (4.5 m/s)", "wedge15",
         ["numerics.resolution=50", "parameters.V=4.5", "parameters.after_impact=0.05"], None),
        ("perturbed lattice (0.2 dx), particle shifting A = 6", "tank",
         ["numerics.resolution=20", "fluid.jitter=0.2", "numerics.shifting=6"], 6 * T),
        ("wedge15 at 4.5 m/s, particle shifting A = 6", "wedge15",
         ["numerics.resolution=50", "parameters.V=4.5", "parameters.after_impact=0.05", "numerics.shifting=6"], None),
        # Verlet's v^(n-1) is not carried along by the shift (only its periodic Euler step realigns it).
        ("perturbed lattice (0.2 dx), Verlet, particle shifting A = 6", "tank",
         ["numerics.resolution=20", "fluid.jitter=0.2", "numerics.integrator=verlet", "numerics.shifting=6"], 6 * T),
        ("wedge15 at 4.5 m/s, Verlet, particle shifting A = 6", "wedge15",
         ["numerics.resolution=50", "parameters.V=4.5", "parameters.after_impact=0.05", "numerics.integrator=verlet",
          "numerics.shifting=6"], None),
    ]
    rows = []
    for label, name, sets, t_end in cases:
        if t_end is None:
            t_end = load_scene_file(scene_path(name), sets).run.t_end
        rows.append(run_case(label, name, sets, t_end))
    write_table(rows, RESULTS / "stress")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""A viscous shear layer over a no-slip floor decays as the analytic Stokes mode.

A layer of depth D, no gravity, floor at y = 0 (no-slip) and a free surface at y = D (stress-free),
started with u = U sin(k y), k = pi / (2 D): far from the layer's free ends the flow is the 1D
diffusion problem du/dt = nu d2u/dy2, whose solution keeps its shape and decays as
exp(-nu k^2 t) (Batchelor 1967, sec. 4.3; the lowest mode of a layer with one fixed and one
free boundary). Artificial viscosity is off, so the decay is the laminar term's alone.
"""
import numpy as np
import pytest

from warpsph.config import scene_from_dict
from warpsph.simulation import Simulation
from sph_fixtures import tank_dict

D, L, U, NU = 0.1, 1.0, 0.05, 0.01


def _decay(no_slip: bool, t_end: float = 0.3):
    scene = scene_from_dict(tank_dict(
        tank__length=L, tank__height=2 * D, tank__walls=["floor"], tank__no_slip=no_slip,
        fluid__width=L, fluid__depth=D, fluid__sound_speed=1.0, fluid__viscosity=NU,
        numerics__resolution=160.0, numerics__alpha=0.0, numerics__gravity=0.0))
    sim = Simulation(scene)
    k = np.pi / (2 * D)
    x = sim.state.x.numpy()
    mode = np.sin(k * x[:, 1])
    sim.state.v.assign(np.column_stack([U * mode, np.zeros(len(x))]).astype(np.float32))
    middle = np.abs(x[:, 0] - 0.5 * L) < 0.15 * L  # the particles far from the free ends
    ids = np.flatnonzero(middle)
    times, amplitudes = [], []
    while sim.state.time < t_end:
        sim.advance()
        if sim.state.step % 10 == 0:
            xs, vs = sim.state.x.numpy()[ids], sim.state.v.numpy()[ids]
            s = np.sin(k * xs[:, 1])
            times.append(sim.state.time)
            amplitudes.append(float(np.sum(vs[:, 0] * s) / np.sum(s * s)))  # projection on the mode
    return np.array(times), np.array(amplitudes), k, sim


def test_stokes_mode_decays_at_the_analytic_rate():
    t, amp, k, sim = _decay(no_slip=True)
    expected = U * np.exp(-NU * k * k * t)
    assert expected[-1] < 0.55 * U  # a real decay: the mode loses half its amplitude
    # 16 particles over the depth: within 0.9 % over the run (the kernel truncation at the free
    # surface and the lattice sum of the Laplacian)
    np.testing.assert_allclose(amp, expected, rtol=0.015)
    # the viscous time-step limit 0.125 h^2 / nu, not the acoustic one, sets dt here
    assert sim.solver.dt_viscous < sim.scene.numerics.cfl * sim.model.h / sim.scene.fluid.sound_speed


def test_free_slip_floor_does_not_hold_the_layer():
    """The same layer over a free-slip floor: the ghosts mirror u, the floor exerts no stress, and
    the mode (which needs u = 0 there) decays far more slowly than with the no-slip floor."""
    t, amp, k, _sim = _decay(no_slip=False)
    assert amp[-1] > U * np.exp(-NU * k * k * t[-1]) * 1.3

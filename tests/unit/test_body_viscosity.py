"""numerics.alpha_body_factor: the artificial viscosity (eq. 12) between the water and a mirror
body's ghosts, as a multiple of alpha (kernels/rates.py)."""
import numpy as np
import pytest

from warpsph.config import SceneError, scene_from_dict
from warpsph.simulation import Simulation
from sph_fixtures import tank_dict

DX = 0.02
UP = 0.5  # m/s: all the water rises towards the box's bottom face


def _accelerations(factor: float):
    """The rates of a tank's water, all rising at UP, round a fixed box whose bottom face it
    approaches; far from it, by the left wall, the water also converges onto the wall (its own
    pairs and those with the wall's ghosts approach), the rest moves as one."""
    d = tank_dict(numerics__resolution=1.0 / DX, numerics__alpha=0.1, numerics__alpha_body_factor=factor)
    d["tank"].update(length=1.2, height=1.0)
    d["fluid"].update(width=1.2, depth=0.6)
    d["bodies"] = [{"name": "box", "shape": "polygon", "position": [0.61, 0.3], "motion": "fixed", "carve": True,
                    "vertices": [[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]]}]
    sim = Simulation(scene_from_dict(d))
    st = sim.state
    n = st.v.shape[0]
    v = np.tile([0.0, UP], (n, 1))
    x = st.x.numpy()[:, 0]
    v[:, 0] = np.where(x < 0.25, -0.3 * x, 0.0)  # far from the box, water converging onto the left wall
    st.v.assign(v.astype(np.float32))
    sim.solver.eval_rates(st.x, st.v, st.rho, st.body)
    mass = sim.solver.neighbours.masses.numpy()[:n].astype(np.float64)
    return st.x.numpy()[:, :2], mass, sim.solver.accel.numpy().astype(np.float64), sim.solver.body_force.numpy()[0, 1]


def test_the_body_viscosity_acts_on_the_water_at_the_body_only_and_in_proportion():
    """With the factor 0, 1 and 10 the accelerations differ only within a support radius (3h) of
    the box (under its bottom face and where the water turns round its top corners), there by the
    viscous term, which grows with the factor tenfold against the factor 1's; it pushes the water
    under the box down, away from the face, and the box up by what the water loses. Caught (each
    seen failing): the factor applied to every pair or to the tank's ghosts (the water converging
    onto the left wall would change), or not at all, or the body left without its share."""
    x, mass, a0, f0 = _accelerations(0.0)
    _, _, a1, f1 = _accelerations(1.0)
    _, _, a10, f10 = _accelerations(10.0)
    radius = 3 * 1.33 * DX
    # within a support radius of the box (x = 0.46-0.76, y = 0.15-0.45)
    gap = np.hypot(np.clip(np.abs(x[:, 0] - 0.61) - 0.15, 0.0, None), np.clip(np.abs(x[:, 1] - 0.3) - 0.15, 0.0, None))
    near = gap < radius
    under = near & (x[:, 1] < 0.15)
    assert under.sum() > 50
    np.testing.assert_allclose(a1[~near], a0[~near], atol=1e-4)
    np.testing.assert_allclose(a10[~near], a0[~near], atol=1e-4)
    viscous1, viscous10 = a1[near] - a0[near], a10[near] - a0[near]
    assert (a1 - a0)[under, 1].min() < -0.5  # m/s^2: the water approaching the bottom face is braked
    np.testing.assert_allclose(viscous10, 10 * viscous1, atol=1e-3 * np.abs(viscous10).max())
    np.testing.assert_allclose(f10 - f0, -(mass * (a10 - a0)[:, 1]).sum(), rtol=1e-3)
    assert f10 - f0 > 0


def test_the_factor_is_checked():
    d = tank_dict(numerics__alpha_body_factor=-1.0)
    with pytest.raises(SceneError, match="numerics.alpha_body_factor"):
        scene_from_dict(d)

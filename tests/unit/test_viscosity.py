"""Laminar viscosity (Morris et al. 1997) and no-slip walls."""
import numpy as np
import pytest
import warp as wp

from warpsph.config import SceneError, scene_from_dict
from warpsph.initial import lattice
from warpsph.kernels.smoothing import SMOOTHING_FUNCTIONS
from warpsph.kernels.viscosity import laminar_viscosity_kernel
from warpsph.simulation import Simulation
from sph_fixtures import neighbour_set, tank_dict

NU = 1.0e-3


@pytest.mark.parametrize("name, h_over_dx", [("gaussian", 1.33), ("wendland", 2.0)])
def test_laminar_term_is_nu_times_the_laplacian_of_a_quadratic_field(name, h_over_dx):
    """u = (y^2, x^2): nu lap(u) = (2 nu, 2 nu) inside a lattice (no walls). The lattice sum of
    the second moment of grad W falls 0.9 % (Gaussian) and 1.6 % (Wendland at 2 dx; 3.2 % at
    1.33 dx) short of the integral, independent of dx."""
    sm = SMOOTHING_FUNCTIONS[name]
    dx = 0.01
    h = h_over_dx * dx
    radius = sm.support * h
    x = lattice(0, 0.3, 0, 0.3, dx)
    v = np.column_stack([x[:, 1] ** 2, x[:, 0] ** 2])
    rho = np.full(len(x), 1000.0)
    nb, _grid = neighbour_set(x, v=v, rho=rho, m=rho * dx * dx, radius=radius)
    acc = wp.zeros(len(x), dtype=wp.vec2)
    none = wp.zeros(0, dtype=wp.vec2)
    wp.launch(laminar_viscosity_kernel(sm, no_slip=False), dim=len(x),
              inputs=[nb, h, radius, 0.01, NU, none, none, wp.zeros(0, dtype=int), acc, 0])
    inside = np.all((x > 0.1) & (x < 0.2), axis=1)
    np.testing.assert_allclose(acc.numpy()[inside], 2.0 * NU, rtol=0.02)


def _viscous_accel(no_slip: bool, velocity, ghost_velocity: str = "mirror") -> tuple[np.ndarray, np.ndarray]:
    """Acceleration of the tank's fluid from the laminar term alone (rates with nu minus without)."""
    accel = []
    for nu in (NU, 0.0):
        scene = scene_from_dict(tank_dict(fluid__viscosity=nu, tank__no_slip=no_slip and nu > 0,
                                          tank__ghost_velocity=ghost_velocity,
                                          numerics__gravity=0.0, fluid__initial_pressure="hydrostatic"))
        sim = Simulation(scene)
        st = sim.state
        x = st.x.numpy()
        st.v.assign(velocity(x).astype(np.float32))
        sim.solver.eval_rates(st.x, st.v, st.rho)
        accel.append(sim.solver.accel.numpy().astype(np.float64))
    return x, accel[0] - accel[1]


def _floor_rows(x, dx, rows):
    """Particles of the first `rows` lattice rows above the floor, away from the side walls and the
    free surface reach."""
    return (x[:, 1] < rows * dx) & (x[:, 0] > 0.3) & (x[:, 0] < 0.7)


def test_no_slip_floor_continues_a_couette_profile():
    """u = (gamma y, 0) vanishes on the floor: a no-slip ghost continues it linearly, so the shear
    flow is steady (lap u = 0) right down to the first row; a free-slip ghost folds it into |y|."""
    gamma = 2.0
    dx = 0.05
    for no_slip, expect_steady in ((True, True), (False, False)):
        x, a = _viscous_accel(no_slip, lambda x: np.column_stack([gamma * x[:, 1], 0.0 * x[:, 1]]))
        first = _floor_rows(x, dx, 1)
        scale = NU * gamma / dx  # the viscous acceleration of a kink of slope gamma over dx
        if expect_steady:
            assert np.abs(a[first]).max() < 1e-3 * scale
        else:
            assert a[first, 0].min() > 0.5 * scale  # |y| is convex: the mirrored fluid drags it on


def test_no_slip_floor_brakes_a_uniform_stream_and_free_slip_does_not():
    U = 0.4
    dx = 0.05
    for no_slip in (True, False):
        x, a = _viscous_accel(no_slip, lambda x: np.column_stack([np.full(len(x), U), np.zeros(len(x))]))
        first = _floor_rows(x, dx, 1)
        scale = NU * U / dx**2
        if no_slip:
            assert a[first, 0].max() < -0.5 * scale  # held back by the wall
            assert np.abs(a[first, 1]).max() < 1e-3 * scale
        else:
            assert np.abs(a[first]).max() < 1e-3 * scale


def test_no_slip_ghosts_give_the_laminar_term_the_no_slip_wall():
    """With tank.ghost_velocity = 'no_slip' the ghosts already carry -u, so the laminar term reads
    them as they are and gives what tank.no_slip gives over mirror ghosts (which it recovers the
    no-slip velocity for): the same accelerations, for a shear flow with both components."""
    def flow(x):
        return np.column_stack([0.4 * x[:, 1] + 0.1, 0.2 * x[:, 0]])
    x, recovered = _viscous_accel(True, flow)
    _, stored = _viscous_accel(False, flow, ghost_velocity="no_slip")
    _, free = _viscous_accel(False, flow)
    near = x[:, 1] < 0.1
    assert np.abs(recovered[near] - free[near]).max() > 0.1 * np.abs(recovered[near]).max()  # the walls matter here
    np.testing.assert_allclose(stored, recovered, rtol=1e-4, atol=1e-5 * np.abs(recovered).max())


def test_no_slip_needs_a_viscosity_and_viscosity_no_body():
    with pytest.raises(SceneError, match="tank.no_slip"):
        scene_from_dict(tank_dict(tank__no_slip=True))
    with pytest.raises(SceneError, match="scene field 'tank.no_slip': with tank.ghost_velocity = 'no_slip'"):
        scene_from_dict(tank_dict(tank__no_slip=True, fluid__viscosity=NU, tank__ghost_velocity="no_slip"))
    with pytest.raises(SceneError, match="scene field 'tank.ghost_velocity': 'no_slip' with numerics.integrator = 'verlet'"):
        scene_from_dict(tank_dict(tank__ghost_velocity="no_slip", numerics__integrator="verlet"))
    d = tank_dict(fluid__viscosity=1e-6)
    d["bodies"] = [{"name": "w", "shape": "wedge", "position": [0.5, 0.55]}]
    with pytest.raises(SceneError, match="fluid.viscosity"):
        scene_from_dict(d)

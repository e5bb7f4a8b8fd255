"""The dam break's front and residual column (kernels/probes.py connected_extreme), read from the
set in cell order, against a brute-force search over every pair."""
import numpy as np
import warp as wp

from warpsph.kernels import probes as probe_kernels
from warpsph.kernels.neighbours import OWNER_WALL
from sph_fixtures import in_cell_order, neighbour_set


def _brute_extreme(x, n_fluid, lo, hi, axis, connect):
    best = -np.inf
    fluid = x[:n_fluid]
    for a, xa in enumerate(fluid):
        if np.any(xa < lo) or np.any(xa > hi):
            continue
        d2 = np.sum((fluid - xa) ** 2, axis=1)
        d2[a] = np.inf
        if d2.min() < connect * connect:
            best = max(best, xa[axis])
    return best


def test_front_is_the_farthest_connected_water_in_the_band_and_ignores_droplets_and_ghosts():
    """A jittered sheet of water on the floor with a lone droplet ahead of it in the band, a
    connected pair above the band ahead of both, and wall ghosts packed beyond them all: the
    front is the sheet's farthest particle, as a search over every pair finds it, for the front
    (axis x in a floor band) and the column (axis y in a wall band). Catches a droplet counted
    (the particle's own distance, zero, taken as a neighbour), ghosts taken as water, the band
    ignored, and runs that miss neighbours in the next grid row or column."""
    rng = np.random.default_rng(11)
    dx = 0.02
    radius = 2.66 * dx
    gx, gy = np.meshgrid(np.arange(40) * dx, np.arange(3) * dx)
    sheet = np.column_stack([gx.ravel(), gy.ravel()]) + rng.uniform(-0.2, 0.2, (gx.size, 2)) * dx
    droplet = [[40 * dx + 3 * dx, 0.5 * dx]]  # in the band, 3 dx beyond the sheet: not connected
    airborne = [[46 * dx, 3.0 * radius], [46 * dx + dx, 3.0 * radius]]  # connected, above the band
    fluid = np.vstack([sheet, droplet, airborne])
    ghosts = np.column_stack([np.arange(50, 56) * dx, np.full(6, 0.3 * dx)])  # dense, in the band
    x = np.vstack([fluid, ghosts])
    n_fluid = len(fluid)
    nb, _grid = neighbour_set(x, radius=radius)
    owner = np.full(len(x), -1, dtype=np.int32)
    owner[n_fluid:] = int(OWNER_WALL)
    nb.owner = wp.array(owner, dtype=int)
    cs = in_cell_order(nb, x, radius, n_fluid=n_fluid)
    big = 1.0e30
    cases = [  # (box lo, box hi, axis): the front in a floor band, the column in a wall band
        ((-big, -big), (big, radius), 0),
        ((-big, -big), (radius, big), 1),
    ]
    for lo, hi, axis in cases:
        out = wp.full(1, -big, dtype=float)
        wp.launch(probe_kernels.connected_extreme, dim=n_fluid,
                  inputs=[cs, wp.vec2(*lo), wp.vec2(*hi), axis, 1.5 * dx, out])
        expected = _brute_extreme(x, n_fluid, np.array(lo), np.array(hi), axis, 1.5 * dx)
        assert np.isclose(out.numpy()[0], expected, rtol=1e-6), (axis, out.numpy()[0], expected)
    front = _brute_extreme(x, n_fluid, np.array(cases[0][0]), np.array(cases[0][1]), 0, 1.5 * dx)
    assert np.isclose(front, sheet[:, 0].max())  # the sheet's edge: neither the droplet nor the pair

"""The neighbour set in cell order (kernels/cells.py): the counting sort behind every pair loop."""
import numpy as np
import warp as wp

from warpsph.neighbours import cell_sizes
from warpsph.kernels.neighbours import OWNER_WALL
from sph_fixtures import in_cell_order, neighbour_set


def test_cell_order_is_a_stable_sort_by_cell_with_the_fluid_first():
    """index is a permutation of the set; the fluid takes positions [0, n_fluid) and the ghosts
    the rest; within each part the cells (row-major, clamped to the grid) do not decrease, a
    cell's particles keep their order, and start[k] is the first position of bucket k. The
    grid is smaller than the points (they spill past every side) so that clamping is
    exercised. Catches an unstable or off-by-one scatter, start offsets left shifted by a
    bucket, ghosts mixed into the fluid's positions, and a copy that reads the wrong particle."""
    rng = np.random.default_rng(5)
    n, n_ghost, radius = 300, 80, 0.06
    x = rng.uniform(0.0, 1.0, (n + n_ghost, 2))
    rho, p = 1000.0 + rng.uniform(-5, 5, len(x)), rng.uniform(0, 100, len(x))
    v, m = rng.normal(0, 1, (len(x), 2)), rng.uniform(0.5, 1.5, len(x))
    nb, _grid = neighbour_set(x, v=v, rho=rho, m=m, p=p, radius=radius)
    owner = np.full(len(x), -1, dtype=np.int32)
    owner[n:] = int(OWNER_WALL)
    nb.owner = wp.array(owner, dtype=int)
    face = np.arange(len(x), dtype=np.int32)  # a label per particle, to follow each through the copy
    nb.face = wp.array(face, dtype=int)
    # a grid three cells short of the points on every side; the set's first n are fluid
    cs = in_cell_order(nb, x, radius, cells_margin=-3, n_fluid=n)
    index = cs.index.numpy()[:len(x)]
    assert sorted(index) == list(range(len(x)))
    assert np.all(index[:n] < n) and np.all(index[n:] >= n)
    size = np.array(cell_sizes(radius))
    origin = cs.origin
    raw = np.floor((x[index] - [origin[0], origin[1]]) / size).astype(int)
    for axis, cells in ((0, cs.nx), (1, cs.ny)):  # points beyond the grid on both sides of each axis
        assert (raw[:, axis] < 0).any() and (raw[:, axis] >= cells).any()
    ix = np.clip(raw[:, 0], 0, cs.nx - 1)
    iy = np.clip(raw[:, 1], 0, cs.ny - 1)
    cell = iy * cs.nx + ix
    n_cells = cs.nx * cs.ny
    key = cell + np.where(np.arange(len(x)) >= n, n_cells, 0)
    assert np.all(np.diff(key) >= 0)
    for k in np.unique(key):  # stable: a bucket's particles in the set's order
        assert np.all(np.diff(index[key == k]) > 0)
    start = cs.start.numpy()
    np.testing.assert_array_equal(start, np.searchsorted(key, np.arange(2 * n_cells + 1)))
    motion, state = cs.motion.numpy()[:len(x)], cs.state.numpy()[:len(x)]
    np.testing.assert_allclose(motion["x"], x[index], rtol=1e-6)
    np.testing.assert_allclose(motion["v"], v[index], rtol=1e-6)
    np.testing.assert_allclose(state["m"], m[index], rtol=1e-6)
    np.testing.assert_array_equal(cs.owner.numpy()[:len(x)], owner[index])
    np.testing.assert_array_equal(cs.face.numpy()[:len(x)], face[index])
    np.testing.assert_allclose(state["rho"], rho[index], rtol=1e-6)
    np.testing.assert_allclose(cs.p.numpy()[:len(x)], p[index], rtol=1e-6)
    np.testing.assert_allclose(state["p_over_rho2"], p[index] / rho[index] ** 2, rtol=1e-5)


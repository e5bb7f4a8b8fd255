"""The neighbour set in cell order, for the pair loop of the rates (kernels/rates.py).

A HashGrid query walks its candidates through an iterator and an index array, so each candidate
is a branchy step and a scattered read. Here the set is copied in the order of a uniform grid of
cells (row-major, side `radius / CELLS_PER_RADIUS`): the fluid first, by cell, then the ghosts,
by cell. The cells of one grid row that a particle's support can reach are then one contiguous
run of positions, for the fluid and for the ghosts, and the pair loop reads them in order. A
fluid pair is evaluated once, by its lower position: for the fluid runs this is a lower bound
on the run, not a test per candidate.

Cells of half the support radius: a particle's 5 x 5 cells cover 6.25 r^2 against the 9 r^2 of
3 x 3 cells of one radius (fewer candidates per neighbour), and a row is still one run. A
particle outside the grid (a splash above the tank, a ghost beyond a wall) is counted in the
nearest cell of the border: the runs of any particle within reach of it still include that cell,
so no neighbour is lost, and the distance test rejects the rest.
"""
import warp as wp

from .eos import TaitEOS, tait_sound_speed_of_state
from .neighbours import NeighbourSet, planar

CELLS_PER_RADIUS = wp.constant(2)


@wp.struct
class Motion:
    """A particle's position and velocity, side by side: the pair loops read both of a
    neighbour through one address computation (with PairState, the rates pass 2-3 % shorter than
    from six arrays, measured: docs/report.md)."""

    x: wp.vec2
    v: wp.vec2


@wp.struct
class PairState:
    """What a pair term reads of a particle besides its motion, side by side for the same
    reason: mass, density, P / rho^2 and the sound speed c (eq. 11, 12; the last two per particle,
    so that the pair loop needs no power or division for them)."""

    m: float
    rho: float
    p_over_rho2: float
    c: float


@wp.struct
class CellOrderedSet:
    """Positions [0, n_fluid) hold the fluid, the rest the ghosts. start[k] is the first fluid
    position of cell k, start[n_cells + k] the first ghost position of cell k (n_cells = nx * ny,
    start has 2 n_cells + 1 entries). index[j]: the particle's index in the NeighbourSet (for the
    fluid, its index in the state arrays)."""

    origin: wp.vec2  # corner of cell (0, 0)
    inv_size: float  # 1 / cell side
    nx: int
    ny: int
    start: wp.array(dtype=int)
    index: wp.array(dtype=int)
    motion: wp.array(dtype=Motion)
    state: wp.array(dtype=PairState)
    p: wp.array(dtype=float)
    owner: wp.array(dtype=int)
    face: wp.array(dtype=int)


@wp.func
def cell_of(cs: CellOrderedSet, x: wp.vec2):
    """(column, row) of the cell holding x, clamped to the grid."""
    ix = wp.clamp(int(wp.floor((x[0] - cs.origin[0]) * cs.inv_size)), 0, cs.nx - 1)
    iy = wp.clamp(int(wp.floor((x[1] - cs.origin[1]) * cs.inv_size)), 0, cs.ny - 1)
    return ix, iy


@wp.func
def reach_rows(cs: CellOrderedSet, iy: int):
    """[first, end) of the grid rows within a support radius of row iy. A pass over a point's
    neighbours walks, for the fluid (ghosts = 0) and then the ghosts (ghosts = 1), each of these
    rows' run (`row_run`)."""
    return wp.max(iy - CELLS_PER_RADIUS, 0), wp.min(iy + CELLS_PER_RADIUS, cs.ny - 1) + 1


@wp.func
def row_run(cs: CellOrderedSet, ghosts: int, row: int, ix: int):
    """[first, end) positions of the fluid (ghosts = 0) or ghosts (ghosts = 1) in the cells of
    `row` within reach of column ix."""
    base = ghosts * cs.nx * cs.ny + row * cs.nx
    x0 = wp.max(ix - CELLS_PER_RADIUS, 0)
    x1 = wp.min(ix + CELLS_PER_RADIUS, cs.nx - 1)
    return cs.start[base + x0], cs.start[base + x1 + 1]


@wp.func
def row_run_after(cs: CellOrderedSet, ghosts: int, row: int, ix: int, a: int):
    """row_run for the passes that evaluate a fluid pair once, by its lower position (the other
    particle's share going into a row): the fluid of the run after position a, and every ghost."""
    run_first, run_end = row_run(cs, ghosts, row, ix)
    if ghosts == 0:
        run_first = wp.max(run_first, a + 1)
    return run_first, run_end


@wp.kernel
def bucket_counts(nb: NeighbourSet, cs: CellOrderedSet, n_fluid: int, keys: wp.array(dtype=int),
                  counts: wp.array(dtype=int)):
    """The bucket of each particle of the set, its cell offset by n_cells for a ghost, and
    counts[k] += 1 for each particle of bucket k (counts zeroed before): an inclusive scan of
    counts then gives each bucket's end (a counting sort's offsets). On the CPU a launch runs on
    one thread; on CUDA the atomic adds across threads."""
    i = wp.tid()
    ix, iy = cell_of(cs, planar(nb.x[i]))
    key = iy * cs.nx + ix
    if i >= n_fluid:
        key += cs.nx * cs.ny
    keys[i] = key
    wp.atomic_add(counts, key, 1)


@wp.kernel
def scatter_by_bucket(keys: wp.array(dtype=int), count: int, start: wp.array(dtype=int),
                      index: wp.array(dtype=int)):
    """index (position -> particle) of a stable counting sort by key, `start` holding each
    bucket's end and left holding its first position. One thread, from the last particle to the
    first, each placed just before the bucket's last placed one: that keeps the sort stable, so
    the pair loops sum in the same order on any device and thread count."""
    for r in range(count):
        i = count - 1 - r
        k = keys[i]
        j = start[k] - 1
        index[j] = i
        start[k] = j


@wp.kernel
def copy_in_cell_order(nb: NeighbourSet, eos: TaitEOS, cs: CellOrderedSet, first: int):
    """The set in cell order, with each particle's P/rho^2 and sound speed (every particle's
    (rho, P) is Tait-consistent: the fluid's P comes from its rho, a ghost's rho from its P).
    Launches may cover the positions from `first` on (one per CPU thread)."""
    j = wp.tid() + first
    i = cs.index[j]
    motion = Motion()
    motion.x = planar(nb.x[i])
    motion.v = nb.v[i]
    cs.motion[j] = motion
    rho = nb.rho[i]
    p = nb.p[i]
    state = PairState()
    state.m = nb.m[i]
    state.rho = rho
    state.p_over_rho2 = p / (rho * rho)
    state.c = tait_sound_speed_of_state(eos, rho, p)
    cs.state[j] = state
    cs.p[j] = p
    cs.owner[j] = nb.owner[i]
    cs.face[j] = nb.face[i]

"""The neighbour pipeline: fluid state -> neighbour set (fluid copy + ghosts) -> cell order, HashGrid.

Every pass over neighbours (rates, MLS, shifting, laminar viscosity, probes) reads the set this
pipeline builds: the fluid first, then the bodies' boundary: their fixed boundary particles
(kernels/boundary.py) and the mirror ghosts of convex bodies (paper section 2.6, extended to
moving bodies, kernels/bodies.py), then the ghosts of the walls, which also image the body
ghosts (kernels/ghosts.py). The rates, the MLS re-initialisation, particle shifting and the
probes (pressure, the dam break's front and residual column) read a copy of the set in cell order
with each particle's P/rho^2 and sound speed (`cell_ordered`, kernels/cells.py); the other passes
(laminar viscosity, boundary particles) query a HashGrid over the set (`nb`), which is built only
when one of them asks for it, so a scene that runs no such pass does not pay for it. A build from the same state
arrays as the last one can be skipped once (`reuse_once`): a probe sample builds the set of the
state the next evaluation starts from.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from .bodies import BodyState, face_bins
from .kernels import bodies as body_kernels
from .kernels import boundary, cells, gather, ghosts
from .kernels.eos import BOUNDARY, WATER, phase_table
from .kernels.neighbours import OWNER_FLUID, NeighbourSet
from .launches import LaunchCache, host_filler, host_reader, inclusive_scan, run_slices, slices

GHOST_GROWTH = 1.5
# numerics.body_contact = "touch" (kernels/bodies.py, update_contact): the water's kernel coverage
# of a mirror body's wall bin is 1/2 where a lattice touches the face, 0.41 with a gap of 0.2 dx and
# 0.29 with 0.5 dx; a wetted face stands at 0.43-0.46. A bin's ghosts have no mass up to CONTACT_DRY
# (a gap of 0.35 dx and more: air between) and their full mass from CONTACT_WET (a gap of about
# 0.1 dx), and keep the most they had until the coverage falls under CONTACT_RELEASE (the water
# leaves the face). tools/contact_study.py measures them (docs/report.md, "Where the water touches
# the body").
CONTACT_DRY = 0.35
CONTACT_WET = 0.45
CONTACT_RELEASE = 0.2


@dataclass
class Walls:
    """The static walls on the device: lines (point, inward normal), the corners where two of
    them meet (double mirrors), and which walls hold the fluid (tank.no_slip, tank.ghost_velocity).
    `interior_lo`, `interior_hi`: a box whose points are farther than a support radius from
    every wall (kernels/ghosts.py: they neither emit a ghost nor need a safeguard)."""
    point: wp.array
    normal: wp.array
    corner_first: wp.array
    corner_second: wp.array
    no_slip: wp.array
    interior_lo: wp.vec2
    interior_hi: wp.vec2

    @classmethod
    def of(cls, model) -> "Walls":
        dev = model.device
        lo, hi = interior_box(model.plane_point, model.plane_normal, model.radius)
        return cls(point=wp.array(model.plane_point, dtype=wp.vec2, device=dev),
                   normal=wp.array(model.plane_normal, dtype=wp.vec2, device=dev),
                   corner_first=wp.array(model.corners[:, 0].copy(), dtype=int, device=dev),
                   corner_second=wp.array(model.corners[:, 1].copy(), dtype=int, device=dev),
                   no_slip=wp.array(model.plane_no_slip, dtype=int, device=dev),
                   interior_lo=wp.vec2(*lo), interior_hi=wp.vec2(*hi))

    def __len__(self) -> int:
        return self.point.shape[0]


def interior_box(points, normals, radius: float) -> tuple:
    """(lo, hi) of the box of points farther than `radius` from every wall line (point, inward
    normal), for walls along the axes; any other wall leaves it empty (lo > hi: no point inside).
    It is shrunk by a relative 1e-5 so that no float32 rounding of the walls' own distance test,
    d = (x - p) . n < radius, can disagree with it."""
    big = 1.0e30
    lo, hi = np.full(2, -big), np.full(2, big)
    for p, n in zip(np.asarray(points, dtype=np.float64).reshape(-1, 2), np.asarray(normals, dtype=np.float64).reshape(-1, 2)):
        axis = int(np.argmax(np.abs(n)))
        if abs(n[1 - axis]) > 0.0:
            return (big, big), (-big, -big)
        margin = radius + 1.0e-5 * (abs(p[axis]) + radius)
        if n[axis] > 0.0:
            lo[axis] = max(lo[axis], p[axis] + margin)
        else:
            hi[axis] = min(hi[axis], p[axis] - margin)
    return tuple(lo), tuple(hi)


class NeighbourPipeline:
    def __init__(self, model, walls: Walls, body_faces, body_accel: wp.array | None = None, team=None):
        """`body_accel`: the bodies' accelerations of the last evaluation (boundary particles
        extrapolate their pressure with it). `team`: a ThreadTeam that shares the copy of the set
        in cell order (one slice per thread)."""
        self.model = model
        self.team = team
        self.walls = walls
        self.body_faces = body_faces
        self.n_fluid = model.n_fluid
        hydrostatic = model.scene.numerics.ghost_pressure == "hydrostatic"
        self.wall_ghost_kernel = ghosts.wall_ghost_kernel(hydrostatic, no_slip=model.scene.tank.ghost_velocity == "no_slip")
        geom, dev = model.bodies, model.device
        self.body_ghost_kernel = self.coverage_kernel = None
        if geom is not None and geom.has_mirror:
            touch = model.scene.numerics.body_contact == "touch"
            self.body_ghost_kernel = body_kernels.body_ghost_kernel(hydrostatic, touch)
            # contact "touch": the water's coverage of each wall bin, measured every build, and
            # each bin's contact weight (carried from build to build, and in checkpoints); "reach"
            # passes the ghost kernel an empty one it does not read
            bins = face_bins(geom, model.dx)[2] if touch else 0
            self.contact_weight = wp.zeros(bins, dtype=float, device=dev)
            if touch:
                self.water_coverage = wp.zeros(bins, dtype=float, device=dev)
                self._clear_water_coverage = host_filler(self.water_coverage)
                self.coverage_kernel = body_kernels.water_coverage_kernel(model.smoothing)
        self.boundary = model.boundary_particles
        self.n_boundary = len(self.boundary) if self.boundary is not None else 0
        if geom is not None:
            self.boundary_kind = wp.array(geom.boundary, dtype=int, device=dev)
        if self.n_boundary:
            self.boundary_local = wp.array(self.boundary.local.astype(np.float32), dtype=wp.vec2, device=dev)
            self.boundary_body = wp.array(self.boundary.body, dtype=int, device=dev)
            self.boundary_face = wp.array(self.boundary.face, dtype=int, device=dev)
            self.boundary_pressure_kernel = boundary.boundary_pressure_kernel(model.smoothing)
            self.body_accel = body_accel
        self.phase_eos = phase_table(*model.phase_eos, device=dev)  # indexed by phase (kernels/eos.py)
        self.boundary_phase = int(BOUNDARY if len(model.phase_eos) > 1 else WATER)
        self.grid = wp.HashGrid(*model.grid_dims, device=model.device)
        self._grid_current = False
        # cells over the tank and the ghost layer around it; what lies beyond counts in the border cells
        self.cell_dims = cell_dims((model.scene.tank.length + 2 * model.radius, model.scene.tank.height + 2 * model.radius),
                                   model.radius)
        self.launch = LaunchCache(model.device)
        self.ghost_counter = wp.zeros(1, dtype=int, device=model.device)
        self._read_ghost_counter = host_reader(self.ghost_counter)
        self._clear_ghost_counter = host_filler(self.ghost_counter)
        self.n_ghost = 0
        self.n_body_ghost = 0
        self.builds = 0
        self._allocate(self._ghost_estimate())
        self._last_build = (None, None, None, None)
        self._reuse_next_build = False

    @property
    def total(self) -> int:
        """Fluid particles and ghosts of the current set."""
        return self.n_fluid + self.n_ghost

    def _ghost_estimate(self) -> int:
        m = self.model
        layers = int(np.ceil(m.radius / m.dx)) + 1
        perimeter = 2 * (m.scene.tank.length + m.scene.tank.height)
        if m.bodies is not None:
            perimeter += sum(float(np.linalg.norm(np.roll(v, -1, 0) - v, axis=1).sum()) for v in m.bodies.vertices)
        return int(GHOST_GROWTH * (perimeter / m.dx * layers + 4 * layers * layers + self.n_boundary)) + 64

    def _allocate(self, ghost_capacity: int) -> None:
        m, dev, n = self.model, self.model.device, self.n_fluid
        total = n + ghost_capacity
        self.ghost_capacity = ghost_capacity
        nb = NeighbourSet()
        nb.grid = self.grid.id
        nb.x = wp.zeros(total, dtype=wp.vec3, device=dev)
        nb.v = wp.zeros(total, dtype=wp.vec2, device=dev)
        nb.rho = wp.zeros(total, dtype=float, device=dev)
        nb.p = wp.zeros(total, dtype=float, device=dev)
        masses = np.zeros(total, dtype=np.float32)
        masses[:n] = m.mass
        nb.m = wp.array(masses, dtype=float, device=dev)
        nb.owner = wp.array(np.full(total, int(OWNER_FLUID), dtype=np.int32), dtype=int, device=dev)
        nb.face = wp.full(total, -1, dtype=int, device=dev)
        phases = np.zeros(total, dtype=np.int32)
        phases[:n] = m.phase
        nb.phase = wp.array(phases, dtype=int, device=dev)
        self._nb = nb
        self._cell_ordered = cell_ordered_set(self.cell_dims, self.model.radius, -self.model.radius, total, dev)
        self.cell_sort = CellSort(self._cell_ordered, total)

    @property
    def nb(self) -> NeighbourSet:
        """The set of the last build, with its HashGrid (built here if this set has none yet)."""
        if not self._grid_current:
            self.grid.build(points=self._nb.x[:self.total], radius=self.model.radius)
            self._grid_current = True
        return self._nb

    def carried_arrays(self) -> dict:
        """What the pipeline carries from one build to the next, which a checkpoint must keep:
        the wall bins' contact weights (body_contact = "touch")."""
        return {"contact_weight": self.contact_weight} if self.coverage_kernel is not None else {}

    @property
    def masses(self) -> wp.array:
        """The particles' masses, the fluid's at [0, n_fluid) (needs no grid)."""
        return self._nb.m

    @property
    def phases(self) -> wp.array:
        """The particles' phases (kernels/eos.py), the fluid's at [0, n_fluid) (needs no grid)."""
        return self._nb.phase

    @property
    def cell_ordered(self) -> cells.CellOrderedSet:
        """The set of the last build in cell order (kernels/cells.py): the rates' pair loop."""
        return self._cell_ordered

    def build(self, x: wp.array, v: wp.array, rho: wp.array, body: BodyState | None = None,
              unchanged: bool = False) -> None:
        """The neighbour set of this fluid (and body) state, in `nb` and `cell_ordered`.
        `unchanged`: the caller knows these arrays have not changed since they were last built
        from, so that set may be kept."""
        key = (x, v, rho, body)
        reuse, self._reuse_next_build = self._reuse_next_build, False
        if (reuse or unchanged) and all(a is b for a, b in zip(key, self._last_build)):
            return
        self._last_build = key
        self.builds += 1
        self._grid_current = False
        m, nb = self.model, self._nb
        self.launch(gather.gather_fluid, self.n_fluid, [x, v, rho, self.phase_eos, nb])
        while True:
            if self.n_boundary:
                self._place_boundary_particles(body)
            n_body = self.n_boundary
            n_body += self._mirror_bodies(body) if self.body_ghost_kernel is not None else 0
            n_wall = self._mirror_walls(n_body) if len(self.walls) else 0
            if n_body + n_wall <= self.ghost_capacity:
                break
            self._grow(int((n_body + n_wall) * GHOST_GROWTH))
        self.n_body_ghost = n_body
        self.n_ghost = n_body + n_wall
        if self.n_boundary:
            # eq. 27 of Adami et al. needs the fluid around each boundary particle (`nb`: with the grid)
            self.launch(self.boundary_pressure_kernel, self.n_ghost,
                        [self.nb, self.boundary_kind, self.body_accel, m.gravity, m.h, m.radius, m.eos, self.n_fluid])
        self._order_by_cell()

    def _order_by_cell(self) -> None:
        order_by_cell(self._nb, self.total, self.n_fluid, self.phase_eos, self._cell_ordered, self.cell_sort,
                      self.launch, self.team)

    def reuse_once(self) -> None:
        """The arrays of the last build have not changed since (a probe sample just built the set
        from the state): the next build from the same arrays, the first evaluation of the next
        step, keeps the set instead of rebuilding an identical one."""
        self._reuse_next_build = True

    def _place_boundary_particles(self, body: BodyState) -> None:
        """The boundary particles take the first ghost slots, a fixed count (kernels/boundary.py)."""
        m = self.model
        self.launch(boundary.place_boundary_particles, self.n_boundary,
                    [self.boundary_local, self.boundary_body, self.boundary_face, body.pos, body.vel,
                     float(m.scene.fluid.density * m.dx * m.dx), float(m.scene.fluid.density), self.boundary_phase,
                     self.n_fluid, self._nb])

    def _mirror_bodies(self, body: BodyState) -> int:
        m = self.model
        if self.coverage_kernel is not None:
            self._clear_water_coverage(0.0)
            self.launch(self.coverage_kernel, self.n_fluid,
                        [self._nb, self.body_faces, self.boundary_kind, body.pos, self.walls.point, self.walls.normal,
                         m.h, m.radius, self.water_coverage])
            self.launch(body_kernels.update_contact, self.water_coverage.shape[0],
                        [self.water_coverage, CONTACT_DRY, CONTACT_WET, CONTACT_RELEASE, self.contact_weight])
        self._clear_ghost_counter(0)
        first = self.n_fluid + self.n_boundary
        self.launch(self.body_ghost_kernel, self.n_fluid,
                    [self._nb, self.body_faces, self.boundary_kind, body.pos, body.vel, m.radius, self.phase_eos, m.gravity,
                     first, self.ghost_counter, self.ghost_capacity - self.n_boundary, self.contact_weight])
        return int(self._read_ghost_counter()[0])

    def _mirror_walls(self, n_body: int) -> int:
        m, w = self.model, self.walls
        room = self.ghost_capacity - n_body
        if room < 0:
            return 0
        sources = self.n_fluid + n_body
        self._clear_ghost_counter(0)
        self.launch(self.wall_ghost_kernel, sources,
                    [self._nb, sources, w.point, w.normal, w.no_slip, w.corner_first, w.corner_second, w.interior_lo,
                     w.interior_hi, m.radius, self.phase_eos, m.gravity, self.ghost_counter, room])
        return int(self._read_ghost_counter()[0])

    def _grow(self, ghost_capacity: int) -> None:
        old = self._nb
        self._allocate(ghost_capacity)
        # the fluid part was gathered already; keep it
        for name in ("x", "v", "rho", "p"):
            wp.copy(getattr(self._nb, name), getattr(old, name), count=self.n_fluid)


def cell_sizes(radius: float) -> tuple:
    """(width, height) of the cells of a CellOrderedSet for the support radius `radius`."""
    return radius / int(cells.CELL_COLUMNS_PER_RADIUS), radius / int(cells.CELL_ROWS_PER_RADIUS)


def cell_dims(extent, radius: float) -> tuple:
    """(nx, ny) cells of cell_sizes(radius) covering a box of `extent` (width, height) from its
    corner, with one to spare."""
    return tuple(int(np.ceil(e / size)) + 1 for e, size in zip(extent, cell_sizes(radius)))


def cell_ordered_set(dims: tuple, radius: float, origin, capacity: int, device) -> cells.CellOrderedSet:
    """An empty CellOrderedSet for up to `capacity` particles over dims = (nx, ny) cells for the
    support radius `radius` (cell_sizes), cell (0, 0) with its corner at `origin` (a number: on
    the diagonal, or (x, y))."""
    cs = cells.CellOrderedSet()
    cs.origin = wp.vec2(*np.broadcast_to(np.asarray(origin, dtype=float), 2))
    width, height = cell_sizes(radius)
    cs.inv_width, cs.height, cs.inv_height, cs.radius = 1.0 / width, height, 1.0 / height, radius
    cs.nx, cs.ny = int(dims[0]), int(dims[1])
    cs.start = wp.zeros(2 * cs.nx * cs.ny + 1, dtype=int, device=device)
    cs.index = wp.zeros(capacity, dtype=int, device=device)
    for name, dtype in (("motion", cells.Motion), ("state", cells.PairState), ("p", float), ("owner", int),
                        ("face", int), ("phase", int)):
        setattr(cs, name, wp.zeros(capacity, dtype=dtype, device=device))
    return cs


class CellSort:
    """The counting sort's scratch for a CellOrderedSet `cs` of up to `capacity` particles: each
    particle's bucket (`keys`), the buckets' sizes (`counts`), and the reset of the counts and
    their scan into cs.start prepared once (launches.host_filler, inclusive_scan)."""

    def __init__(self, cs: cells.CellOrderedSet, capacity: int):
        self.keys = wp.zeros(capacity, dtype=int, device=cs.start.device)
        self.counts = wp.zeros_like(cs.start)
        self.clear_counts = host_filler(self.counts)
        self.scan_counts = inclusive_scan(self.counts, cs.start)


def order_by_cell(nb: NeighbourSet, count: int, n_fluid: int, phase_eos, cs: cells.CellOrderedSet, sort: CellSort,
                  launch: LaunchCache | None = None, team=None) -> None:
    """Copy the first `count` particles of nb (the fluid [0, n_fluid), then ghosts) into cs in
    cell order, with their P/rho^2 and sound speed of their phase's equation of state
    (`phase_eos`, kernels/eos.py: phase_table). `sort`: the CellSort of cs;
    `launch`: a LaunchCache; `team`: a ThreadTeam that shares the copy (the keys and the sort
    take too little time to gain from a hand-off).

    The sort is a counting sort by cell: the buckets' sizes, their offsets by Warp's native
    prefix sum (array_scan; the buckets cover the whole tank, most of them empty where the water
    is a column in a large tank, so a one-thread kernel's loop over them cost more than the rest
    of the sort), which gives their ends, then one stable scatter from the last particle back,
    which leaves their first positions in cs.start."""
    launch = launch if launch is not None else LaunchCache(cs.start.device)
    sort.clear_counts(0)
    launch(cells.bucket_counts, count, [nb, cs, n_fluid, sort.keys, sort.counts])
    sort.scan_counts()  # each bucket's end
    launch(cells.scatter_by_bucket, 1, [sort.keys, count, cs.start, cs.index])  # and now its first position
    run_slices(launch, team, cells.copy_in_cell_order, slices(count, team.threads if team is not None else 1),
               [nb, phase_eos, cs])

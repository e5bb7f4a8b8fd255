"""The neighbour pipeline: fluid state -> neighbour set (fluid copy + ghosts) -> HashGrid.

Every pass over neighbours (rates, MLS, shifting, laminar viscosity, probes) reads the set this
pipeline builds: the fluid first, then the bodies' boundary: their fixed boundary particles
(kernels/boundary.py) and the mirror ghosts of convex bodies (paper section 2.6, extended to
moving bodies, kernels/bodies.py), then the ghosts of the walls, which also image the body
ghosts (kernels/ghosts.py); per-particle P/rho^2 and sound speed (kernels/gather.py); and the
HashGrid over all of them. A build from the same state arrays as the last one can be skipped once
(`reuse_once`): a probe sample builds the set of the state the next evaluation starts from.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from .bodies import BodyState
from .kernels import bodies as body_kernels
from .kernels import boundary, gather, ghosts
from .kernels.neighbours import OWNER_FLUID, NeighbourSet
from .launches import LaunchCache

GHOST_GROWTH = 1.5


@dataclass
class Walls:
    """The static walls on the device: lines (point, inward normal), the corners where two of
    them meet (double mirrors), and which walls hold the fluid (no-slip laminar viscosity)."""
    point: wp.array
    normal: wp.array
    corner_first: wp.array
    corner_second: wp.array
    no_slip: wp.array

    @classmethod
    def of(cls, model) -> "Walls":
        dev = model.device
        return cls(point=wp.array(model.plane_point, dtype=wp.vec2, device=dev),
                   normal=wp.array(model.plane_normal, dtype=wp.vec2, device=dev),
                   corner_first=wp.array(model.corners[:, 0].copy(), dtype=int, device=dev),
                   corner_second=wp.array(model.corners[:, 1].copy(), dtype=int, device=dev),
                   no_slip=wp.array(model.plane_no_slip, dtype=int, device=dev))

    def __len__(self) -> int:
        return self.point.shape[0]


class NeighbourPipeline:
    def __init__(self, model, walls: Walls, body_faces, body_accel: wp.array | None = None):
        """`body_accel`: the bodies' accelerations of the last evaluation (boundary particles
        extrapolate their pressure with it)."""
        self.model = model
        self.walls = walls
        self.body_faces = body_faces
        self.n_fluid = model.n_fluid
        hydrostatic = model.scene.numerics.ghost_pressure == "hydrostatic"
        self.wall_ghost_kernel = ghosts.wall_ghost_kernel(hydrostatic)
        geom, dev = model.bodies, model.device
        self.body_ghost_kernel = body_kernels.body_ghost_kernel(hydrostatic) if geom is not None and geom.has_mirror else None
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
        self.grid = wp.HashGrid(*model.grid_dims, device=model.device)
        self.launch = LaunchCache(model.device)
        self.ghost_counter = wp.zeros(1, dtype=int, device=model.device)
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
        nb.p_over_rho2 = wp.zeros(total, dtype=float, device=dev)
        nb.c = wp.zeros(total, dtype=float, device=dev)
        masses = np.zeros(total, dtype=np.float32)
        masses[:n] = m.mass
        nb.m = wp.array(masses, dtype=float, device=dev)
        nb.owner = wp.array(np.full(total, int(OWNER_FLUID), dtype=np.int32), dtype=int, device=dev)
        nb.face = wp.full(total, -1, dtype=int, device=dev)
        self.nb = nb

    def build(self, x: wp.array, v: wp.array, rho: wp.array, body: BodyState | None = None,
              unchanged: bool = False) -> NeighbourSet:
        """The neighbour set of this fluid (and body) state. `unchanged`: the caller knows these
        arrays have not changed since they were last built from, so that set may be kept."""
        key = (x, v, rho, body)
        reuse, self._reuse_next_build = self._reuse_next_build, False
        if (reuse or unchanged) and all(a is b for a, b in zip(key, self._last_build)):
            return self.nb
        self._last_build = key
        self.builds += 1
        m = self.model
        self.launch(gather.gather_fluid, self.n_fluid, [x, v, rho, m.eos, self.nb])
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
        self.grid.build(points=self.nb.x[:self.total], radius=m.radius)
        if self.n_boundary:
            # eq. 27 of Adami et al. needs the fluid around each boundary particle: after the grid
            self.launch(self.boundary_pressure_kernel, self.n_ghost,
                        [self.nb, self.boundary_kind, self.body_accel, m.gravity, m.h, m.radius, m.eos, self.n_fluid])
        self.launch(gather.particle_terms, self.n_ghost, [m.eos, self.nb, self.n_fluid])
        return self.nb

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
                     float(m.scene.fluid.density * m.dx * m.dx), float(m.scene.fluid.density), self.n_fluid, self.nb])

    def _mirror_bodies(self, body: BodyState) -> int:
        m = self.model
        self.ghost_counter.zero_()
        first = self.n_fluid + self.n_boundary
        self.launch(self.body_ghost_kernel, self.n_fluid,
                    [self.nb, self.body_faces, self.boundary_kind, body.pos, body.vel, m.radius, m.eos, m.gravity,
                     first, self.ghost_counter, self.ghost_capacity - self.n_boundary])
        return int(self.ghost_counter.numpy()[0])

    def _mirror_walls(self, n_body: int) -> int:
        m, w = self.model, self.walls
        room = self.ghost_capacity - n_body
        if room < 0:
            return 0
        sources = self.n_fluid + n_body
        self.ghost_counter.zero_()
        self.launch(self.wall_ghost_kernel, sources,
                    [self.nb, sources, w.point, w.normal, w.corner_first, w.corner_second, m.radius, m.eos,
                     m.gravity, self.ghost_counter, room])
        return int(self.ghost_counter.numpy()[0])

    def _grow(self, ghost_capacity: int) -> None:
        old = self.nb
        self._allocate(ghost_capacity)
        # the fluid part was gathered already; keep it
        for name in ("x", "v", "rho", "p", "p_over_rho2", "c"):
            wp.copy(getattr(self.nb, name), getattr(old, name), count=self.n_fluid)

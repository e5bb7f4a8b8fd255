"""The SPH right-hand side assembled from a scene: neighbour set, ghosts, rates, re-initialisation.

One evaluation: fluid state -> neighbour set (fluid copy + ghosts) -> HashGrid -> one fused pass
for the density rate and acceleration (plus a laminar-viscosity pass where the scene has a
physical viscosity). Each physics term has a thin launcher here beside the kernel it runs; terms
a scene does not use are not compiled in (artificial viscosity, density diffusion) or never
launched (walls, laminar viscosity, shifting, re-initialisation).
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import warp as wp

from .bodies import BodyState, device_faces, empty_faces, face_bins
from .kernels import bodies as body_kernels
from .kernels import gather, ghosts, mls, rates, reduce, shifting, viscosity
from .kernels.neighbours import OWNER_FLUID, NeighbourSet
from .model import Model

GHOST_GROWTH = 1.5
REFLECTION_COUNTERS = ("wall_reflections", "body_reflections")


def _slices(n: int, parts: int):
    """(first, count) of `parts` contiguous ranges covering [0, n)."""
    parts = max(1, min(parts, n))
    edges = np.linspace(0, n, parts + 1).astype(int)
    return [(int(a), int(b - a)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


class Solver:
    def __init__(self, model: Model):
        self.model = model
        dev = model.device
        n = model.n_fluid
        self.n_fluid = n
        sm = model.smoothing
        self.has_walls = len(model.plane_point) > 0
        self.has_bodies = model.bodies is not None
        self.n_bodies = len(model.bodies.names) if self.has_bodies else 0
        hydrostatic = model.scene.numerics.ghost_pressure == "hydrostatic"
        self.rates_kernel = rates.continuity_momentum_kernel(sm, model.artificial_viscosity,
                                                             body_coupling=self.has_bodies,
                                                             diffusion=model.scene.numerics.delta > 0.0)
        self.wall_ghost_kernel = ghosts.wall_ghost_kernel(hydrostatic)
        self.body_faces = empty_faces(dev)
        self.wall_force = wp.zeros(1, dtype=wp.vec2, device=dev)
        self.no_body_pos = wp.zeros(1, dtype=wp.vec2, device=dev)
        if self.has_bodies:
            self.body_ghost_kernel = body_kernels.body_ghost_kernel(hydrostatic)
            self.body_faces = device_faces(model.bodies, dev, bin_width=model.dx)
            self.wall_force = wp.zeros(face_bins(model.bodies, model.dx)[2], dtype=wp.vec2, device=dev)
            self.body_motion = wp.array(model.bodies.motion, dtype=int, device=dev)
            self.body_mass = wp.array(model.bodies.mass, dtype=float, device=dev)
            self.body_force_total = wp.zeros(self.n_bodies, dtype=wp.vec2, device=dev)
            self.body_accel = wp.zeros(self.n_bodies, dtype=wp.vec2, device=dev)
            self.body_impulse = wp.zeros(self.n_bodies, dtype=wp.vec2, device=dev)
        self.nu = model.scene.fluid.viscosity
        if self.nu > 0.0:
            self.laminar_kernel = viscosity.laminar_viscosity_kernel(sm, no_slip=bool(model.plane_no_slip.any()))
            # explicit diffusion limit of the laminar term, dt <= 0.125 h^2 / nu (Morris et al. 1997)
            self.dt_viscous = 0.125 * model.h * model.h / self.nu
        self.mls_kernel = mls.mls_density_kernel(sm)
        self.has_shifting = model.scene.numerics.shifting > 0.0
        if self.has_shifting:
            self.shifting_kernel = shifting.shifting_kernel(sm)
            self.w_at_dx = float(sm.w(model.dx, model.h))  # the anti-clumping reference W(dx)

        self.grid = wp.HashGrid(*model.grid_dims, device=dev)
        self.plane_point = wp.array(model.plane_point, dtype=wp.vec2, device=dev)
        self.plane_normal = wp.array(model.plane_normal, dtype=wp.vec2, device=dev)
        self.corner_first = wp.array(model.corners[:, 0].copy(), dtype=int, device=dev)
        self.corner_second = wp.array(model.corners[:, 1].copy(), dtype=int, device=dev)
        self.plane_no_slip = wp.array(model.plane_no_slip, dtype=int, device=dev)
        self.ghost_counter = wp.zeros(1, dtype=int, device=dev)
        self.n_ghost = 0

        self.drho_dt = wp.zeros(n, dtype=float, device=dev)
        self.accel = wp.zeros(n, dtype=wp.vec2, device=dev)
        self.mu_max = wp.zeros(n, dtype=float, device=dev)
        self.body_force = wp.zeros(max(self.n_bodies, 1), dtype=wp.vec2, device=dev)
        # Warp's CPU launches run on one thread and release the GIL, so the neighbour passes are split
        # over threads in disjoint particle ranges. Every particle writes only its own rates; the
        # body and face-bin force sums, which all particles add to, get one row per thread
        # (kernels/rates.py) and are reduced after the launch.
        threads = model.scene.numerics.cpu_threads if wp.get_device(dev).is_cpu else 1
        self.slices = _slices(n, threads)
        self.pool = ThreadPoolExecutor(len(self.slices)) if len(self.slices) > 1 else None
        self.body_force_rows = wp.zeros((len(self.slices), self.body_force.shape[0]), dtype=wp.vec2, device=dev)
        self.wall_force_rows = wp.zeros((len(self.slices), self.wall_force.shape[0]), dtype=wp.vec2, device=dev)
        self.dt_min = wp.zeros(1, dtype=float, device=dev)
        self.rho_scratch = wp.zeros(n, dtype=float, device=dev)
        self.used_shepard = wp.zeros(n, dtype=int, device=dev)
        self.health_counts = wp.zeros(3, dtype=int, device=dev)
        # impermeability safeguard counters (see enforce_impermeability), one per kind of boundary
        self.wall_reflections = wp.zeros(1, dtype=int, device=dev)
        self.body_reflections = wp.zeros(1, dtype=int, device=dev)

        self._allocate_neighbours(self._ghost_estimate())
        self._last_build = (None, None, None, None)
        self._reuse_next_build = False
        self.neighbour_builds = 0

    # -- neighbour set --------------------------------------------------------------------------
    def _ghost_estimate(self) -> int:
        m = self.model
        layers = int(np.ceil(m.radius / m.dx)) + 1
        perimeter = 2 * (m.scene.tank.length + m.scene.tank.height)
        if m.bodies is not None:
            perimeter += sum(float(np.linalg.norm(np.roll(v, -1, 0) - v, axis=1).sum()) for v in m.bodies.vertices)
        return int(GHOST_GROWTH * (perimeter / m.dx * layers + 4 * layers * layers)) + 64

    def _allocate_neighbours(self, ghost_capacity: int):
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
        owner = np.full(total, int(OWNER_FLUID), dtype=np.int32)
        nb.owner = wp.array(owner, dtype=int, device=dev)
        nb.face = wp.full(total, -1, dtype=int, device=dev)
        self.nb = nb

    def build_neighbours(self, x: wp.array, v: wp.array, rho: wp.array, body: BodyState | None = None) -> None:
        """Copy the fluid into the neighbour set, add the ghosts (bodies first, then walls, which
        also image the body ghosts), rebuild the HashGrid."""
        key = (x, v, rho, body)
        reuse, self._reuse_next_build = self._reuse_next_build, False
        if reuse and all(a is b for a, b in zip(key, self._last_build)):
            return
        self._last_build = key
        self.neighbour_builds += 1
        m = self.model
        wp.launch(gather.gather_fluid, dim=self.n_fluid, inputs=[x, v, rho, m.eos, self.nb], device=m.device)
        while True:
            n_body = self._mirror_bodies(body) if self.has_bodies else 0
            n_wall = self._mirror_walls(n_body) if self.has_walls else 0
            if n_body + n_wall <= self.ghost_capacity:
                break
            self._grow_neighbours(int((n_body + n_wall) * GHOST_GROWTH))
        self.n_body_ghost = n_body
        self.n_ghost = n_body + n_wall
        total = self.n_fluid + self.n_ghost
        wp.launch(gather.particle_terms, dim=total, inputs=[m.eos, self.nb], device=m.device)
        self.grid.build(points=self.nb.x[:total], radius=m.radius)

    def reuse_neighbours_once(self) -> None:
        """The arrays of the last build have not changed since (a probe sample just built the set
        from the state): the next build from the same arrays, the first evaluation of the next
        step, keeps the set instead of rebuilding an identical one."""
        self._reuse_next_build = True

    def _mirror_bodies(self, body: BodyState) -> int:
        m = self.model
        self.ghost_counter.zero_()
        wp.launch(self.body_ghost_kernel, dim=self.n_fluid,
                  inputs=[self.nb, self.body_faces, body.pos, body.vel, m.radius, m.eos, m.gravity,
                          self.n_fluid, self.ghost_counter, self.ghost_capacity], device=m.device)
        return int(self.ghost_counter.numpy()[0])

    def _mirror_walls(self, n_body: int) -> int:
        m = self.model
        room = self.ghost_capacity - n_body
        if room < 0:
            return 0
        sources = self.n_fluid + n_body
        self.ghost_counter.zero_()
        wp.launch(self.wall_ghost_kernel, dim=sources,
                  inputs=[self.nb, sources, self.plane_point, self.plane_normal,
                          self.corner_first, self.corner_second, m.radius, m.eos, m.gravity,
                          self.ghost_counter, room], device=m.device)
        return int(self.ghost_counter.numpy()[0])

    def _grow_neighbours(self, ghost_capacity: int):
        old = self.nb
        self._allocate_neighbours(ghost_capacity)
        # the fluid part was gathered already; keep it
        n = self.n_fluid
        for name in ("x", "v", "rho", "p"):
            wp.copy(getattr(self.nb, name), getattr(old, name), count=n)

    # -- rates ----------------------------------------------------------------------------------
    def eval_rates(self, x: wp.array, v: wp.array, rho: wp.array, body: BodyState | None = None) -> None:
        """drho/dt (eq. 8) and du/dt (eq. 11-13) of the given fluid state into self.drho_dt,
        self.accel; with bodies, the fluid force on each body and its acceleration too."""
        m = self.model
        num = m.scene.numerics
        self.build_neighbours(x, v, rho, body)
        if self.has_bodies:
            self.body_force_rows.zero_()
            self.wall_force_rows.zero_()
        inputs = [self.nb, m.eos, m.h, m.radius, num.alpha, num.beta, num.eps, num.delta, m.gravity,
                  self.drho_dt, self.accel, self.mu_max, self.body_force_rows, self.body_faces,
                  body.pos if body is not None else self.no_body_pos, self.wall_force_rows]
        self._launch_sliced(self.rates_kernel, inputs, slot=True)
        if self.has_bodies:
            for rows, total in ((self.body_force_rows, self.body_force), (self.wall_force_rows, self.wall_force)):
                wp.launch(reduce.sum_rows, dim=total.shape[0], inputs=[rows, total], device=m.device)
        if self.nu > 0.0:
            self._launch_sliced(self.laminar_kernel, [self.nb, m.h, m.radius, num.eps, self.nu, self.plane_point,
                                                      self.plane_normal, self.plane_no_slip, self.accel])
        if self.has_bodies:
            wp.launch(body_kernels.body_acceleration, dim=self.n_bodies,
                      inputs=[self.body_motion, self.body_mass, self.body_force, m.gravity, wp.vec2(*m.force_factor),
                              self.body_force_total, self.body_accel], device=m.device)

    def _launch_sliced(self, kernel, inputs, slot: bool = False) -> None:
        """One launch per slice of the fluid, on the thread pool; a kernel with `slot` also gets
        the slice's index, the row of its partial sums."""
        dev = self.model.device

        def args(index: int, first: int) -> list:
            return [*inputs, index, first] if slot else [*inputs, first]

        if self.pool is None:
            wp.launch(kernel, dim=self.n_fluid, inputs=args(0, 0), device=dev)
            return
        futures = [self.pool.submit(wp.launch, kernel, dim=count, inputs=args(i, first), device=dev)
                   for i, (first, count) in enumerate(self.slices)]
        for f in futures:
            f.result()

    def time_step(self, rho: wp.array) -> float:
        """Adaptive dt from the rates of the last evaluation (CFL x min of force and acoustic limits)."""
        m = self.model
        self.dt_min.fill_(1.0e30)
        wp.launch(reduce.time_step_limit, dim=self.n_fluid,
                  inputs=[self.accel, self.mu_max, rho, m.eos, m.h, self.dt_min], device=m.device)
        dt = m.scene.numerics.cfl * float(self.dt_min.numpy()[0])
        if self.nu > 0.0:
            dt = min(dt, self.dt_viscous)
        return min(dt, m.scene.numerics.dt_max)

    # -- density re-initialisation (eq. 14) ---------------------------------------------------------
    def reinit_density(self, x: wp.array, v: wp.array, rho: wp.array, body: BodyState | None = None) -> int:
        """MLS density re-initialisation in place; returns how many particles fell back to Shepard."""
        m = self.model
        self.build_neighbours(x, v, rho, body)
        self._launch_sliced(self.mls_kernel, [self.nb, m.h, m.radius, self.rho_scratch, self.used_shepard])
        wp.copy(rho, self.rho_scratch)
        return int(self.used_shepard.numpy().sum())

    # -- particle shifting (not in the paper) ------------------------------------------------------
    def shift_particles(self, x: wp.array, v: wp.array, rho: wp.array, dt: float) -> None:
        """Move the fluid down its concentration gradient and carry v and rho along
        (kernels/shifting.py), computed on the neighbour set of the last evaluation: the
        corrector's half step (predictor-corrector) or the step's start (Verlet), so no extra
        neighbour build is needed."""
        m = self.model
        self._launch_sliced(self.shifting_kernel,
                            [self.nb, m.h, m.radius, self.w_at_dx, m.scene.numerics.shifting, dt, x, v, rho])

    def enforce_impermeability(self, x: wp.array, v: wp.array, body: BodyState | None = None) -> None:
        """Mirror back any particle that ended a step behind a tank wall or inside a body
        (counted in wall_reflections and body_reflections)."""
        if self.has_walls:
            wp.launch(ghosts.reflect_through_walls, dim=self.n_fluid,
                      inputs=[x, v, self.plane_point, self.plane_normal, self.wall_reflections],
                      device=self.model.device)
        if self.has_bodies:
            m = self.model
            self.body_impulse.zero_()
            wp.launch(body_kernels.reflect_out_of_bodies, dim=self.n_fluid,
                      inputs=[x, v, self.body_faces, body.pos, body.vel, self.nb.m, self.body_impulse,
                              self.body_reflections], device=m.device)
            wp.launch(body_kernels.apply_body_impulse, dim=self.n_bodies,
                      inputs=[self.body_motion, self.body_mass, self.body_impulse, wp.vec2(*m.force_factor),
                              body.vel], device=m.device)

    def reflection_counts(self) -> dict:
        """How often the impermeability safeguard fired so far, by kind of boundary."""
        return {name: int(getattr(self, name).numpy()[0]) for name in REFLECTION_COUNTERS}

    # -- health ---------------------------------------------------------------------------------
    def health(self, x: wp.array, v: wp.array, rho: wp.array) -> dict:
        m = self.model
        rho0 = m.scene.fluid.density
        self.health_counts.zero_()
        wp.launch(reduce.health_check, dim=self.n_fluid,
                  inputs=[x, v, rho, wp.vec2(*m.box_lo), wp.vec2(*m.box_hi), 0.5 * rho0, 2.0 * rho0,
                          self.health_counts], device=m.device)
        c = self.health_counts.numpy()
        return {"nonfinite": int(c[0]), "outside": int(c[1]), "density_out_of_range": int(c[2]),
                **self.reflection_counts()}

"""The SPH right-hand side assembled from a scene: rates, re-initialisation, shifting, safeguards.

One evaluation: fluid state -> neighbour set (warpsph/neighbours.py: fluid copy + ghosts, in
cell order) -> one fused pass for the density rate and acceleration (plus a laminar-viscosity pass
where the scene has a physical viscosity). Each physics term has a thin launcher here beside the kernel it runs; terms
a scene does not use are not compiled in (artificial viscosity, density diffusion) or never
launched (walls, laminar viscosity, shifting, re-initialisation).
"""
from __future__ import annotations

import math

import warp as wp

from .bodies import BodyState, device_faces, empty_faces, face_bins
from .kernels import bodies as body_kernels
from .kernels import coupling, ghosts, mls, rates, reduce, shifting, smoothing, viscosity
from .kernels import diffusion as diffusion_kernels
from .kernels.neighbours import NeighbourSet
from .launches import LaunchCache, ThreadTeam, host_filler, host_reader, run_slices, slices
from .model import Model
from .neighbours import NeighbourPipeline, Walls

REFLECTION_COUNTERS = ("wall_reflections", "body_reflections")
# CPU: the fluid's slices, each with its row of partial sums; more than the threads of a laptop, so
# that the result does not depend on the thread count (and the pool balances the slices' work)
SUM_SLICES = 8
# the health check's bounds on a particle's density, in its phase's rest densities (water, air): a
# water particle beyond them has blown up; air is compressed tenfold only in a cushion at 25 bar
DENSITY_RANGE = ((0.5, 2.0), (0.1, 10.0))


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
        # the rates pass's terms; the pass itself is specialised per evaluation (_rates_kernel)
        self.multiphase = len(model.phase_eos) > 1  # air beside the water (warpsph/phases.py)
        diffusion = model.scene.numerics.delta > 0.0
        self.renormalised = diffusion and model.scene.numerics.delta_form == "renormalised"
        self._rate_terms = dict(viscosity=model.artificial_viscosity, body_coupling=self.has_bodies,
                                diffusion=diffusion, multiphase=self.multiphase, renormalised=self.renormalised)
        self.body_faces = empty_faces(dev)
        self.wall_force = wp.zeros(1, dtype=wp.vec2, device=dev)
        self.no_body_pos = wp.zeros(1, dtype=wp.vec2, device=dev)
        if self.has_bodies:
            self.body_faces = device_faces(model.bodies, dev, bin_width=model.dx)
            self.wall_force = wp.zeros(face_bins(model.bodies, model.dx)[2], dtype=wp.vec2, device=dev)
            self.body_motion = wp.array(model.bodies.motion, dtype=int, device=dev)
            self.body_mass = wp.array(model.bodies.mass, dtype=float, device=dev)
            self.body_force_total = wp.zeros(self.n_bodies, dtype=wp.vec2, device=dev)
            self.body_accel = wp.zeros(self.n_bodies, dtype=wp.vec2, device=dev)
            self.body_impulse = wp.zeros(self.n_bodies, dtype=wp.vec2, device=dev)
            self._clear_body_impulse = host_filler(self.body_impulse)
            self.force_factor = wp.vec2(*model.force_factor)
        self.nu = model.scene.fluid.viscosity
        if self.nu > 0.0:
            self.laminar_kernel = viscosity.laminar_viscosity_kernel(sm, no_slip=model.scene.tank.no_slip)
            # explicit diffusion limit of the laminar term, dt <= 0.125 h^2 / nu (Morris et al. 1997)
            self.dt_viscous = 0.125 * model.h * model.h / self.nu
        self.exp_table = wp.array(smoothing.exp_table(), dtype=float, device=dev)  # the rates pass's exp(-q^2)
        # delta-SPH's renormalised density gradients, in cell order (kernels/diffusion.py), or a placeholder
        self.density_gradient = wp.zeros(n if self.renormalised else 1, dtype=wp.vec2, device=dev)
        if self.renormalised:
            self.density_gradient_kernel = diffusion_kernels.renormalised_density_gradient_kernel(sm)
            e = model.eos
            self.hydrostatic_density_gradient = wp.vec2(*(e.rho0 / (e.c0 * e.c0) * model.gravity[i] for i in range(2)))
        self.mls_kernel = mls.mls_density_kernel(sm, multiphase=self.multiphase)
        self.has_shifting = model.scene.numerics.shifting > 0.0
        self.inv_w_at_dx = 0.0
        if self.has_shifting:
            self.inv_w_at_dx = 1.0 / float(sm.w(model.dx, model.h))  # the anti-clumping reference 1 / W(dx)
        self._shifting_sums_taken = False

        self.walls = Walls.of(model)
        self.launch = LaunchCache(dev)
        # Warp's CPU launches run on one thread and release the GIL, so the neighbour passes are split
        # into slices, disjoint particle ranges, run by a team of threads (ThreadTeam). The rates, body and
        # face-bin sums that a pair adds to another particle go into one row per slice
        # (kernels/rates.py), reduced after the launch. The slicing is fixed (SUM_SLICES) whatever
        # the thread count, so every sum is taken in the same order: 1, 2 or 8 threads give the
        # same bits. On CUDA one launch covers the fluid and the atomics add across its threads.
        is_cpu = wp.get_device(dev).is_cpu
        threads = model.scene.numerics.cpu_threads if is_cpu else 1
        self.slices = slices(n, max(SUM_SLICES, threads) if is_cpu else 1)
        self.team = ThreadTeam(threads) if threads > 1 else None
        self.neighbours = NeighbourPipeline(model, self.walls, self.body_faces,
                                            self.body_accel if self.has_bodies else None, self.team)

        self.drho_dt = wp.zeros(n, dtype=float, device=dev)
        self.accel = wp.zeros(n, dtype=wp.vec2, device=dev)
        self.body_force = wp.zeros(max(self.n_bodies, 1), dtype=wp.vec2, device=dev)
        rows = len(self.slices)
        self.rate_rows = wp.zeros((rows, n), dtype=wp.vec3, device=dev)  # (drho/dt, du/dt) per slice
        self.signal_speed = wp.zeros(n, dtype=float, device=dev)  # in cell order (kernels/rates.py)
        self.row_first = wp.array([first for first, _ in self.slices], dtype=int, device=dev)
        self.written_end = wp.zeros(rows, dtype=int, device=dev)
        self._clear_written_end = host_filler(self.written_end)
        self.body_force_rows = wp.zeros((rows, self.body_force.shape[0]), dtype=wp.vec2, device=dev)
        self.wall_force_rows = wp.zeros((rows, self.wall_force.shape[0]), dtype=wp.vec2, device=dev)
        self._clear_force_rows = [host_filler(a) for a in (self.body_force_rows, self.wall_force_rows)]
        self.dt_min = wp.zeros(1, dtype=float, device=dev)
        self.dt_limit = math.inf  # the last time_step()'s own limit
        self.dt_cap = math.inf
        self.forced_dt: float | None = None
        # a level's buffer particles and the rates another level gives them (warpsph/levels.py)
        self.driven: tuple[wp.array, wp.array] | None = None
        self._read_dt_min = host_reader(self.dt_min)
        self._reset_dt_min = host_filler(self.dt_min)
        # the shifting's rows (kernels/shifting.py), a placeholder where the scene has no shifting
        self.shifting_sums = shifting.shifting_sums(rows, n if self.has_shifting else 1, dev)
        self.rho_scratch = wp.zeros(n, dtype=float, device=dev)
        self.used_shepard = wp.zeros(n, dtype=int, device=dev)
        self.health_counts = wp.zeros(3, dtype=int, device=dev)
        self.density_range = wp.array([(low * e.rho0, high * e.rho0) for (low, high), e in zip(DENSITY_RANGE, model.phase_eos)],
                                      dtype=wp.vec2, device=dev)  # the fluid's phases
        # impermeability safeguard counters (see enforce_impermeability), one per kind of boundary
        self.wall_reflections = wp.zeros(1, dtype=int, device=dev)
        self.body_reflections = wp.zeros(1, dtype=int, device=dev)

    # -- what the probes read --------------------------------------------------------------------
    @property
    def nb(self) -> NeighbourSet:
        """The current neighbour set (fluid first, then ghosts), with its HashGrid."""
        return self.neighbours.nb

    def neighbours_of(self, state, unchanged: bool = False) -> NeighbourPipeline:
        """The neighbours of a state (the pipeline, whose `cell_ordered` and `nb` hold its set),
        built, or kept where the last build was of the same arrays and they are `unchanged` since
        (see also NeighbourPipeline.reuse_once)."""
        self.neighbours.build(state.x, state.v, state.rho, state.body, unchanged=unchanged)
        return self.neighbours

    def body_loads(self) -> dict:
        """What the last evaluation gave the bodies, as device arrays: `force` (the whole body's
        fluid force from the momentum exchanged with its ghosts), `accel` (the body's acceleration)
        and `wall_force` (that force binned along the faces, one bin per dx: the wall pressure)."""
        return {"force": self.body_force_total, "accel": self.body_accel, "wall_force": self.wall_force}

    # -- rates ----------------------------------------------------------------------------------
    def eval_rates(self, x: wp.array, v: wp.array, rho: wp.array, body: BodyState | None = None,
                   last_of_step: bool = False, takes_time_step: bool = True) -> None:
        """drho/dt (eq. 8) and du/dt (eq. 11-13) of the given fluid state into self.drho_dt,
        self.accel; with bodies, the fluid force on each body and its acceleration too.
        `last_of_step`: the step's last evaluation (the integrator says which), whose pass also
        takes the sums of the particle shifting where the scene has it (shift_particles).
        `takes_time_step`: whether this evaluation takes the time step's limit (time_step() reads it);
        the predictor-corrector's corrector does not, its step's time step being the predictor's
        (the limit left is then the last evaluation's that took one)."""
        m = self.model
        num = m.scene.numerics
        self.neighbours.build(x, v, rho, body)
        self._clear_written_end(0)  # the rate rows themselves are cleared by sum_rate_rows
        if self.has_bodies:
            for clear in self._clear_force_rows:
                clear(0)
        cell_ordered = self.neighbours.cell_ordered
        if self.renormalised:
            self._launch_sliced(self.density_gradient_kernel, [cell_ordered, m.h, m.radius, self.exp_table,
                                                               self.hydrostatic_density_gradient, self.density_gradient])
        inputs = [cell_ordered, m.eos, m.h, m.radius, num.alpha, num.beta, num.eps, num.delta, m.gravity,
                  self.rate_rows, self.signal_speed, self.written_end, self.body_force_rows, self.body_faces,
                  body.pos if body is not None else self.no_body_pos, self.wall_force_rows, self.shifting_sums,
                  self.inv_w_at_dx, self.exp_table, self.density_gradient, num.alpha * num.alpha_body_factor]
        with_shifting = self.has_shifting and last_of_step
        self._launch_sliced(self._rates_kernel(with_shifting, takes_time_step), inputs, slot=True)
        self._shifting_sums_taken = with_shifting
        self.launch(reduce.running_max, 1, [self.written_end])
        # one thread: split over two, this pass (bound by memory traffic) was not faster
        if takes_time_step:
            self._reset_dt_min(1.0e30)
        self.launch(rates.sum_rate_rows, self.n_fluid,
                    [self.rate_rows, self.row_first, self.written_end, cell_ordered.index, m.gravity,
                     self.signal_speed, m.h, self.drho_dt, self.accel, self.dt_min, int(takes_time_step)])
        if self.has_bodies:
            for rows, total in ((self.body_force_rows, self.body_force), (self.wall_force_rows, self.wall_force)):
                self.launch(reduce.sum_rows, total.shape[0], [rows, total], key=id(total))
        if self.nu > 0.0:
            self._launch_sliced(self.laminar_kernel, [self.nb, m.h, m.radius, num.eps, self.nu, self.walls.point,
                                                      self.walls.normal, self.walls.no_slip, self.accel])
        if self.driven is not None:
            driven, rates_in = self.driven
            self.launch(coupling.drive_rates, driven.shape[0], [driven, rates_in, self.drho_dt, self.accel])
        if self.has_bodies:
            self.launch(body_kernels.body_acceleration, self.n_bodies,
                        [self.body_motion, self.body_mass, self.body_force, m.gravity, self.force_factor,
                         self.body_force_total, self.body_accel])

    def _rates_kernel(self, shifting: bool, time_step: bool):
        """The rates pass with the shifting's sums (the step's last evaluation, where the scene has
        shifting) and with the time step's limit, or without them (kernels/rates.py). The factory
        keeps each specialisation, and Warp compiles it at its first launch, so a scene builds
        only those its integrator runs."""
        return rates.continuity_momentum_kernel(self.model.smoothing, shifting=shifting, time_step=time_step,
                                                **self._rate_terms)

    def _launch_sliced(self, kernel, inputs, slot: bool = False) -> None:
        """One launch per slice of the fluid, by the thread team; a kernel with `slot` also gets
        the slice's index, the row of its partial sums (a kernel without writes only its own
        particles, so on one thread it runs as one launch)."""
        ranges = self.slices if slot or self.team is not None else [(0, self.n_fluid)]
        run_slices(self.launch, self.team, kernel, ranges, inputs, slot)

    def time_step(self) -> float:
        """Adaptive dt from the last evaluation (CFL x min of its force and acoustic limits, taken
        with its rates: kernels/rates.py, sum_rate_rows), left in dt_limit. A level of a refined
        scene (warpsph/levels.py) steps at a dt its levels agree on: `forced_dt` where set, else
        the limit capped at `dt_cap`."""
        m = self.model
        dt = m.scene.numerics.cfl * float(self._read_dt_min()[0])
        if self.nu > 0.0:
            dt = min(dt, self.dt_viscous)
        self.dt_limit = min(dt, m.scene.numerics.dt_max)
        if self.forced_dt is not None:
            return self.forced_dt
        return min(self.dt_limit, self.dt_cap)

    # -- density re-initialisation (eq. 14) ---------------------------------------------------------
    def reinit_density(self, x: wp.array, v: wp.array, rho: wp.array, body: BodyState | None = None) -> int:
        """MLS density re-initialisation in place; returns how many particles fell back to Shepard."""
        m = self.model
        self.neighbours.build(x, v, rho, body)
        self._launch_sliced(self.mls_kernel, [self.neighbours.cell_ordered, m.h, m.radius, self.rho_scratch,
                                              self.used_shepard])
        wp.copy(rho, self.rho_scratch)
        return int(self.used_shepard.numpy().sum())

    # -- particle shifting (not in the paper) ------------------------------------------------------
    def shift_particles(self, x: wp.array, v: wp.array, rho: wp.array, dt: float) -> None:
        """Move the fluid down its concentration gradient and carry v and rho along
        (kernels/shifting.py), with the sums that the step's last evaluation took in its pass
        (eval_rates with last_of_step): on the corrector's half step (predictor-corrector, pec)
        or the step's start (Verlet), so no extra neighbour pass is needed."""
        if not self._shifting_sums_taken:
            raise RuntimeError("shift_particles needs the sums of the step's last evaluation: "
                               "eval_rates(..., last_of_step=True) first")
        self._shifting_sums_taken = False
        m = self.model
        # the rows are read up to where the rates pass wrote (written_end, made a running maximum
        # by eval_rates) and cleared by apply_shift
        self.launch(shifting.apply_shift, self.n_fluid,
                    [self.shifting_sums, self.row_first, self.written_end, self.neighbours.cell_ordered, m.h,
                     m.scene.numerics.shifting, dt, x, v, rho])

    def enforce_impermeability(self, x: wp.array, v: wp.array, body: BodyState | None = None) -> None:
        """Mirror back any particle that ended a step behind a tank wall or inside a body
        (counted in wall_reflections and body_reflections)."""
        if self.has_walls:
            self.launch(ghosts.reflect_through_walls, self.n_fluid,
                        [x, v, self.walls.point, self.walls.normal, self.walls.interior_lo, self.walls.interior_hi,
                         self.wall_reflections])
        if self.has_bodies:
            self._clear_body_impulse(0)
            self.launch(body_kernels.reflect_out_of_bodies, self.n_fluid,
                        [x, v, self.body_faces, body.pos, body.vel, self.neighbours.masses, self.body_impulse, self.body_reflections])
            self.launch(body_kernels.apply_body_impulse, self.n_bodies,
                        [self.body_motion, self.body_mass, self.body_impulse, self.force_factor, body.vel])

    def reflection_counts(self) -> dict:
        """How often the impermeability safeguard fired so far, by kind of boundary."""
        return {name: int(getattr(self, name).numpy()[0]) for name in REFLECTION_COUNTERS}

    # -- health ---------------------------------------------------------------------------------
    def health(self, x: wp.array, v: wp.array, rho: wp.array) -> dict:
        m = self.model
        self.health_counts.zero_()
        wp.launch(reduce.health_check, dim=self.n_fluid,
                  inputs=[x, v, rho, wp.vec2(*m.box_lo), wp.vec2(*m.box_hi), self.neighbours.phases, self.density_range,
                          self.health_counts], device=m.device)
        c = self.health_counts.numpy()
        return {"nonfinite": int(c[0]), "outside": int(c[1]), "density_out_of_range": int(c[2]),
                **self.reflection_counts()}

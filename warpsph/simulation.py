"""A simulation assembled from a scene: model, state, solver, integrator and probes."""
from __future__ import annotations

import warp as wp

from .config import Scene
from .integrators import INTEGRATORS
from .model import build_model
from .probes import ProbeSet
from .solver import Solver
from .state import initial_state


class BlowUpError(RuntimeError):
    """The state became non-physical (NaN, particles outside the tank, density out of range)."""


class Simulation:
    def __init__(self, scene: Scene, device: str = "cpu"):
        wp.config.quiet = True  # module-load lines would drown the progress bar
        wp.init()
        self.scene = scene
        self.device = device
        self.model = build_model(scene, device)
        self.solver = Solver(self.model)
        integrator_cls = INTEGRATORS[scene.numerics.integrator]
        self.integrator = integrator_cls(self.solver)
        self.state = initial_state(self.model, integrator_cls.needs_history)
        sensors = [sensor.name for body in scene.bodies for sensor in body.sensors]
        self.probes = ProbeSet(self.model, scene.probes, sensors)
        self.reinit_every = scene.numerics.reinit_every
        self.shepard_fallbacks = 0
        self.evaluations = 0

    def advance(self) -> float:
        """One time step (and, every `reinit_every` steps, an MLS density re-initialisation)."""
        st = self.state
        dt = self.integrator.step(st)
        self.solver.enforce_walls(st.x, st.v)
        st.time += dt
        st.step += 1
        st.dt_prev = dt
        self.evaluations += self.integrator.evaluations_per_step
        if self.reinit_every and st.step % self.reinit_every == 0:
            self.shepard_fallbacks = self.solver.reinit_density(st.x, st.v, st.rho, st.body)
            self.integrator.after_reinit(st)
        return dt

    def sample_probes(self):
        return self.probes.sample(self.solver, self.state)

    def check_health(self) -> dict:
        report = self.solver.health(self.state.x, self.state.v, self.state.rho)
        if report["nonfinite"]:
            raise BlowUpError(f"{report['nonfinite']} particles have non-finite position, velocity or density")
        if report["density_out_of_range"]:
            raise BlowUpError(f"{report['density_out_of_range']} particles have a density outside "
                              f"[0.5, 2] x rho0")
        return report

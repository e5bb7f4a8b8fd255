"""A simulation assembled from a scene: model, state, solver, integrator and probes."""
from __future__ import annotations

import math

from .config import Scene
from .integrators import INTEGRATORS
from .model import build_model
from .phases import reinit_interval
from .probes import ProbeSet
from .solver import DENSITY_RANGE, REFLECTION_COUNTERS, Solver
from .state import initial_state
from .warp_setup import init_warp


class BlowUpError(RuntimeError):
    """The state became non-physical (NaN, particles outside the tank, density out of range)."""


class CheckpointError(ValueError):
    """A checkpoint lacks what this version needs to continue the run exactly."""


class Simulation:
    def __init__(self, scene: Scene, device: str = "cpu", keep_particles=None):
        init_warp()
        self.scene = scene
        self.device = device
        self.model = build_model(scene, device, keep_particles)
        self.solver = Solver(self.model)
        integrator_cls = INTEGRATORS[scene.numerics.integrator]
        self.integrator = integrator_cls(self.solver)
        self.state = initial_state(self.model, integrator_cls.needs_history)
        sensors = [sensor.name for body in scene.bodies for sensor in body.sensors]
        self.probes = ProbeSet(self.model, scene.probes, sensors)
        self.reinit_every = reinit_interval(scene)
        self.shepard_fallbacks = 0
        self.evaluations = 0
        self.probe_time = self.state.time

    def advance(self) -> float:
        """One time step (and, every `reinit_every` steps, an MLS density re-initialisation)."""
        st = self.state
        dt = self.integrator.step(st)
        if not (dt > 0.0 and math.isfinite(dt)):
            # NaN or overflowed rates somewhere: the clock would stall or run backwards, and the
            # health check, which runs at output times, would never be reached again
            raise BlowUpError(f"the time step became {dt!r} (non-finite or exploding rates)")
        if self.solver.has_shifting:
            self.solver.shift_particles(st.x, st.v, st.rho, dt)
        self.solver.enforce_impermeability(st.x, st.v, st.body)
        st.time += dt
        st.step += 1
        st.dt_prev = dt
        self.evaluations += self.integrator.evaluations_per_step
        if self.reinit_every and st.step % self.reinit_every == 0:
            self.shepard_fallbacks = self.solver.reinit_density(st.x, st.v, st.rho, st.body)
            self.integrator.after_reinit(st)
        return dt

    def sample_probes(self):
        """Probe values of the state the integrator offers (`probe_state`: the current state, or
        pec's mid-point, whose neighbour set its evaluation built); their time is left in
        self.probe_time. A set built here from the current state is kept for the first evaluation
        of the next advance(): between the two, change the state only through advance()
        (assigning to the state arrays in between would leave that evaluation a stale set)."""
        state, self.probe_time, unchanged = self.integrator.probe_state(self.state)
        values = self.probes.sample(self.solver, state, unchanged)
        if state is self.state and self.probes.builds_neighbours:
            self.solver.neighbours.reuse_once()
        return values

    @property
    def particle_count(self) -> int:
        """The particles a step advances (a refined scene's levels hold more, see levels.py)."""
        return self.model.n_fluid

    @property
    def particle_steps(self) -> int:
        return self.model.n_fluid * self.state.step

    def reflection_counts(self) -> dict:
        return self.solver.reflection_counts()

    def frame_arrays(self) -> dict:
        """Copies of what a particle frame holds: positions, velocities, densities (and bodies)."""
        st = self.state
        return {"x": st.x.numpy().copy(), "v": st.v.numpy().copy(), "rho": st.rho.numpy().copy(),
                "body_position": st.body.pos.numpy().copy() if st.body is not None else None}

    def checkpoint_contents(self, extra: dict) -> dict:
        return checkpoint_contents(self, extra)

    def load_checkpoint(self, path) -> dict:
        return load_checkpoint(self, path)

    def check_health(self) -> dict:
        report = self.solver.health(self.state.x, self.state.v, self.state.rho)
        if report["nonfinite"]:
            raise BlowUpError(f"{report['nonfinite']} particles have non-finite position, velocity or density")
        if report["density_out_of_range"]:
            (water_lo, water_hi), (air_lo, air_hi) = DENSITY_RANGE
            raise BlowUpError(f"{report['density_out_of_range']} particles have a density outside "
                              f"[{water_lo:g}, {water_hi:g}] x rho0 (water) or [{air_lo:g}, {air_hi:g}] x rho0 (air)")
        return report


CHECKPOINT_ARRAYS = ("x", "v", "rho", "v_prev", "rho_prev")


def _carried_arrays(sim: Simulation) -> dict:
    """What a step carries over from the last beside the state: the integrator's rates (pec) and
    the neighbour pipeline's contact weights (body_contact = "touch")."""
    return {**sim.integrator.rate_arrays(), **sim.solver.neighbours.carried_arrays()}


def checkpoint_contents(sim: Simulation, extra: dict, prefix: str = "") -> dict:
    """Everything needed to continue exactly: particle arrays, body state, clock, step count,
    dt history, integrator bookkeeping, counters; copied out of the simulation now, so that
    `write_checkpoint` may write it while the run steps on. Every name starts with `prefix` (a
    level of a refined scene: levels.py)."""
    import json

    st = sim.state
    arrays = {name: getattr(st, name).numpy().copy() for name in CHECKPOINT_ARRAYS if getattr(st, name) is not None}
    if st.body is not None:
        arrays["body_pos"] = st.body.pos.numpy().copy()
        arrays["body_vel"] = st.body.vel.numpy().copy()
        # boundary particles extrapolate their pressure with the last evaluation's acceleration
        arrays["body_accel"] = sim.solver.body_accel.numpy().copy()
    for name in REFLECTION_COUNTERS:
        arrays[name] = getattr(sim.solver, name).numpy().copy()
    for name, arr in _carried_arrays(sim).items():
        arrays[name] = arr.numpy().copy()
    attrs = dict(time=st.time, step=st.step, dt_prev=st.dt_prev, history=json.dumps(st.history),
                 evaluations=sim.evaluations, extra=json.dumps(extra))
    return {"arrays": {prefix + k: v for k, v in arrays.items()}, "attrs": {prefix + k: v for k, v in attrs.items()}}


def write_checkpoint(path, contents: dict) -> None:
    """checkpoint_contents to a temporary file, renamed over `path`: a crash while writing leaves
    the previous checkpoint intact."""
    from pathlib import Path

    import h5py

    from .io.hdf5 import replace_atomically

    def write(tmp):
        with h5py.File(tmp, "w") as f:
            for name, data in contents["arrays"].items():
                f[name] = data
            f.attrs.update(contents["attrs"])

    replace_atomically(Path(path), write)


def load_checkpoint(sim: Simulation, path, prefix: str = "") -> dict:
    import json

    import h5py

    st = sim.state
    with h5py.File(path, "r") as file:
        f = _Prefixed(file, prefix)
        for name in CHECKPOINT_ARRAYS:
            if name in f and getattr(st, name) is not None:
                getattr(st, name).assign(f[name][()])
        if st.body is not None:
            st.body.pos.assign(f["body_pos"][()])
            st.body.vel.assign(f["body_vel"][()])
            if "body_accel" in f:  # absent in checkpoints written before boundary particles
                sim.solver.body_accel.assign(f["body_accel"][()])
        for name in REFLECTION_COUNTERS:
            if name in f:  # body_reflections is absent in checkpoints written before the body safeguard
                getattr(sim.solver, name).assign(f[name][()])
        for name, arr in _carried_arrays(sim).items():
            if name not in f:  # e.g. rate_dt_min, which pec checkpoints carry since the time step is taken with the rates
                raise CheckpointError(f"{path} has no {name!r}: it was written by an older warpsph, which this one "
                                      f"cannot continue exactly; start the run again")
            arr.assign(f[name][()])
        st.time = float(f.attrs["time"])
        st.step = int(f.attrs["step"])
        st.dt_prev = float(f.attrs["dt_prev"])
        st.history = json.loads(f.attrs["history"])
        sim.evaluations = int(f.attrs["evaluations"])
        return json.loads(f.attrs["extra"])


class _Prefixed:
    """A checkpoint's names under a prefix, read as plain names (`name in f`, `f[name]`, `f.attrs`)."""

    def __init__(self, file, prefix: str):
        self.file, self.prefix = file, prefix
        self.attrs = {k[len(prefix):]: v for k, v in file.attrs.items() if k.startswith(prefix)}

    def __contains__(self, name: str) -> bool:
        return self.prefix + name in self.file

    def __getitem__(self, name: str):
        return self.file[self.prefix + name]


def make_simulation(scene: Scene, device: str = "cpu"):
    """The simulation of a scene: one level, or two where it has a [refinement] box (levels.py)."""
    if scene.refinement.enabled:
        from .levels import RefinedSimulation

        return RefinedSimulation.of_scene(scene, device)
    return Simulation(scene, device)

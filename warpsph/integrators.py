"""Time integrators: stage order only; the physics is in Solver.eval_rates.

predictor_corrector (Monaghan 1989; Colagrossi & Landrini 2003), two evaluations a step:
    y* = y^n + dt/2 F(y^n);  y^{n+1} = y^n + dt F(y*)   (positions advance with v*)
verlet (Monaghan 1994), one evaluation a step, with an Euler step every N steps and right after a
density re-initialisation (which breaks the rho^{n-1} history).
pec, predict-evaluate-correct, one evaluation a step (the scheme of PySPH's PECIntegrator): the
predictor's half step takes the rates of the previous step's mid-point evaluation,
    y* = y^n + dt/2 F(y*_{n-1});  y^{n+1} = y^n + dt F(y*)
so it costs what Verlet costs and keeps the predictor-corrector's mid-point corrector. Those
last rates are part of the state: a checkpoint carries them (`rate_arrays`).
"""
from __future__ import annotations

import warp as wp

from .bodies import BodyState
from .state import State
from .kernels import bodies as body_kernels
from .kernels import integrate


class PredictorCorrector:
    name = "predictor_corrector"
    evaluations_per_step = 2
    needs_history = False
    # whether the corrector's evaluation takes the time step's limit: here the step's dt comes from
    # the predictor's, so the corrector's pass goes without it (the same bits, a little less work)
    corrector_takes_time_step = False

    def __init__(self, solver):
        self.solver = solver
        dev, n = solver.model.device, solver.n_fluid
        self.x_half = wp.zeros(n, dtype=wp.vec2, device=dev)
        self.v_half = wp.zeros(n, dtype=wp.vec2, device=dev)
        self.rho_half = wp.zeros(n, dtype=float, device=dev)
        self.body_half = None

    def rate_arrays(self) -> dict:
        return {}  # every step starts with an evaluation: nothing carries over

    def _start_rates(self, state) -> None:
        self.solver.eval_rates(state.x, state.v, state.rho, state.body)

    def step(self, state) -> float:
        s = self.solver
        body = state.body
        self._start_rates(state)
        dt = s.time_step()
        s.launch(integrate.euler_update, s.n_fluid,
                 [state.x, state.v, state.rho, state.v, s.accel, s.drho_dt, 0.5 * dt,
                  self.x_half, self.v_half, self.rho_half], key="predictor")
        if body is not None:
            if self.body_half is None:
                self.body_half = BodyState.like(body)
            half = self.body_half
            s.launch(body_kernels.body_euler_update, s.n_bodies,
                     [body.pos, body.vel, body.vel, s.body_accel, 0.5 * dt, half.pos, half.vel], key="predictor")
        s.eval_rates(self.x_half, self.v_half, self.rho_half, self.body_half, last_of_step=True,
                     takes_time_step=self.corrector_takes_time_step)
        s.launch(integrate.euler_update, s.n_fluid,
                 [state.x, state.v, state.rho, self.v_half, s.accel, s.drho_dt, dt, state.x, state.v, state.rho],
                 key="corrector")
        if body is not None:
            s.launch(body_kernels.body_euler_update, s.n_bodies,
                     [body.pos, body.vel, self.body_half.vel, s.body_accel, dt, body.pos, body.vel], key="corrector")
        return dt

    def after_reinit(self, state) -> None:
        pass

    def probe_state(self, state):
        """(state to sample, its time, whether its last neighbour build is still valid)."""
        return state, state.time, False


class PredictEvaluateCorrect(PredictorCorrector):
    name = "pec"
    evaluations_per_step = 1
    corrector_takes_time_step = True  # the next step's dt

    def __init__(self, solver):
        super().__init__(solver)
        self._mid_time = None  # the time of the last step's mid-point y*; none before a step

    def rate_arrays(self) -> dict:
        """The last evaluation's rates, which the next predictor uses (saved with a checkpoint)."""
        s = self.solver
        arrays = {"rate_accel": s.accel, "rate_drho_dt": s.drho_dt, "rate_dt_min": s.dt_min}
        if s.has_bodies:
            arrays["rate_body_accel"] = s.body_accel
        return arrays

    def _start_rates(self, state) -> None:
        if not state.history.get("has_rates", False):  # the first step: the rates of y^0
            super()._start_rates(state)
            state.history["has_rates"] = True

    def step(self, state) -> float:
        dt = super().step(state)
        self._mid_time = state.time + 0.5 * dt  # the clock advances after the step
        return dt

    def probe_state(self, state):
        """The mid-point y* of the last step, at t + dt/2: the only state pec evaluates, so its
        probes cost no neighbour build of their own (and the wall pressure the sensors read, from
        that evaluation, belongs to the same instant). Before the first step: the state itself."""
        mid = self._mid_time
        if mid is None:
            return state, state.time, False
        return State(x=self.x_half, v=self.v_half, rho=self.rho_half, body=self.body_half, time=mid), mid, True


class Verlet:
    name = "verlet"
    probe_state = PredictorCorrector.probe_state
    evaluations_per_step = 1
    needs_history = True

    def __init__(self, solver):
        self.solver = solver
        self.euler_every = solver.model.scene.numerics.verlet_euler_every

    def step(self, state) -> float:
        s = self.solver
        s.eval_rates(state.x, state.v, state.rho, state.body, last_of_step=True)
        dt = s.time_step()
        euler = state.step == 0 or state.step % self.euler_every == 0 or state.history.pop("euler", False)
        s.launch(integrate.verlet_update, s.n_fluid,
                 [state.x, state.v, state.v_prev, state.rho, state.rho_prev, s.accel, s.drho_dt, dt, state.dt_prev,
                  int(euler)])
        if state.body is not None:
            s.launch(body_kernels.body_verlet_update, s.n_bodies, [state.body.pos, state.body.vel, s.body_accel, dt])
        return dt

    def rate_arrays(self) -> dict:
        return {}

    def after_reinit(self, state) -> None:
        state.history["euler"] = True


INTEGRATORS = {cls.name: cls for cls in (PredictorCorrector, Verlet, PredictEvaluateCorrect)}

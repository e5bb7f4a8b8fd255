"""Probes: what a scene measures, sampled from the fluid (and ghosts) every few steps."""
from __future__ import annotations

import numpy as np
import warp as wp

from .kernels import probes as probe_kernels

SENSOR_FACE_POINTS = 5  # points across a sensor's face for a face-averaged pressure


class ProbeSet:
    """Pressure points (optionally face-averaged), wave gauges, surge front and column height.
    Only the kinds a scene uses are launched."""

    def __init__(self, model, specs):
        self.model = model
        dev = model.device
        self.names = [p.name for p in specs]
        self.units = {}
        points, self._pressure_slices = [], []
        self._gauges, self._extremes = [], []
        for i, p in enumerate(specs):
            if p.kind == "pressure":
                start = len(points)
                points.extend(_sensor_points(p))
                self._pressure_slices.append((i, start, len(points)))
                self.units[p.name] = "Pa"
            elif p.kind == "gauge":
                self._gauges.append((i, p.x))
                self.units[p.name] = "m"
            else:
                self._extremes.append((i, p.kind))
                self.units[p.name] = "m"
        self._points = (wp.array(np.array(points, dtype=np.float32).reshape(-1, 3), dtype=wp.vec3, device=dev)
                        if points else None)
        self._pressure_out = wp.zeros(len(points), dtype=float, device=dev) if points else None
        self._coverage_out = wp.zeros(len(points), dtype=float, device=dev) if points else None
        self._gauge_x = (wp.array(np.array([g[1] for g in self._gauges], dtype=np.float32), dtype=float, device=dev)
                         if self._gauges else None)
        self._gauge_out = wp.zeros(len(self._gauges), dtype=float, device=dev) if self._gauges else None
        self._extreme_out = wp.zeros(1, dtype=float, device=dev)
        self._shepard = probe_kernels.shepard_pressure_kernel(model.smoothing)

    def __len__(self):
        return len(self.names)

    def sample(self, solver, state) -> np.ndarray:
        """One sample of every probe for the current state (the neighbour set is rebuilt from it)."""
        m = self.model
        out = np.zeros(len(self.names))
        if not self.names:
            return out
        solver.build_neighbours(state.x, state.v, state.rho)
        if self._points is not None:
            wp.launch(self._shepard, dim=self._points.shape[0],
                      inputs=[solver.nb, self._points, m.h, m.radius, self._pressure_out, self._coverage_out],
                      device=m.device)
            values = self._pressure_out.numpy()
            for i, a, b in self._pressure_slices:
                out[i] = values[a:b].mean()
        if self._gauge_x is not None:
            self._gauge_out.zero_()
            wp.launch(probe_kernels.wave_gauge_height, dim=solver.n_fluid,
                      inputs=[state.x, solver.nb.m, state.rho, self._gauge_x, m.h, self._gauge_out],
                      device=m.device)
            values = self._gauge_out.numpy()
            for k, (i, _x) in enumerate(self._gauges):
                out[i] = values[k]
        for i, kind in self._extremes:
            out[i] = self._extreme(solver, kind)
        return out

    def _extreme(self, solver, kind: str) -> float:
        m = self.model
        band = m.radius  # a floor (or wall) band one support radius thick
        big = 1.0e30
        if kind == "front":  # surge front: the largest x of the water on the floor
            lo, hi, axis = wp.vec2(-big, -big), wp.vec2(big, band), 0
        else:  # column_height: the highest water at the left wall
            lo, hi, axis = wp.vec2(-big, -big), wp.vec2(band, big), 1
        self._extreme_out.fill_(-big)
        wp.launch(probe_kernels.connected_extreme, dim=solver.n_fluid,
                  inputs=[solver.nb, lo, hi, axis, 1.5 * m.dx, self._extreme_out], device=m.device)
        value = float(self._extreme_out.numpy()[0])
        # a particle centre sits dx/2 inside the edge of the water it represents
        return value + 0.5 * m.dx if value > -big else float("nan")


def _sensor_points(p):
    if p.diameter <= 0.0:
        return [(p.x, p.y, 0.0)]
    offsets = np.linspace(-0.5, 0.5, SENSOR_FACE_POINTS) * p.diameter
    if p.face_normal == "x":  # a sensor on a vertical wall: its face spans y
        return [(p.x, p.y + o, 0.0) for o in offsets]
    return [(p.x + o, p.y, 0.0) for o in offsets]

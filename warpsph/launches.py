"""Kernel launches recorded once and replayed, re-packing only the arguments that changed.

`wp.launch` converts every argument to its C form on every call: 25-45 microseconds for a kernel
that takes a struct of arrays, and a time step makes about 25 launches (eight of them the slices
of the rates pass). A recorded `wp.Launch` replays in a few microseconds; this cache keeps one per
(kernel, key) and re-packs an argument only when the object passed is not the one passed last
time. Arrays and structs are therefore compared by identity: a struct passed again must not have
had its fields reassigned in between (NeighbourPipeline builds a new NeighbourSet when it grows;
the other structs are built once).
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import warp as wp


class _Recorded:
    __slots__ = ("cmd", "inputs", "dim")

    def __init__(self, cmd, inputs: list, dim: int):
        self.cmd, self.inputs, self.dim = cmd, inputs, dim


class LaunchCache:
    def __init__(self, device):
        self.device = device
        self._recorded: dict = {}

    def __call__(self, kernel, dim: int, inputs: list, key=None) -> None:
        """wp.launch(kernel, dim, inputs) on this cache's device. `key` tells apart launches of one
        kernel whose arguments differ every time (the slices of a pass, the two stages of a step),
        so that each replays with its own arguments. A launch of size 0 does nothing, as in
        wp.launch (which records nothing for it either)."""
        if dim == 0:
            return  # no ghosts at this build, for one
        self.prepare(kernel, dim, inputs, key).launch()

    def prepare(self, kernel, dim: int, inputs: list, key=None) -> wp.Launch:
        """The recorded launch with these arguments, to be launched by the caller (a pool thread:
        recording and packing stay on the calling thread, and a module is never loaded from two
        threads at once, which crashes Warp). `dim` > 0."""
        entry = self._recorded.get((kernel, key))
        if entry is None:
            cmd = wp.launch(kernel, dim=dim, inputs=inputs, device=self.device, record_cmd=True)
            entry = self._recorded[(kernel, key)] = _Recorded(cmd, list(inputs), dim)
        else:
            cmd, last = entry.cmd, entry.inputs
            for i, value in enumerate(inputs):
                if value is not last[i]:
                    cmd.set_param_at_index(i, value)
                    last[i] = value
            if dim != entry.dim:
                cmd.set_dim(dim)
                entry.dim = dim
        return entry.cmd


def slices(n: int, parts: int) -> list:
    """(first, count) of `parts` contiguous ranges covering [0, n)."""
    parts = max(1, min(parts, n))
    edges = np.linspace(0, n, parts + 1).astype(int)
    return [(int(a), int(b - a)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


class ThreadTeam:
    """The calling thread and `threads - 1` pool threads, which run recorded launches together:
    each takes the next launch until none is left. One hand-off per helper thread rather than
    per launch, and the caller works instead of waiting (measured: about 8 % of a wedge15 step
    against a pool of `threads` that the caller waits for)."""

    def __init__(self, threads: int):
        self.helpers = threads - 1
        self.pool = ThreadPoolExecutor(self.helpers)

    def run(self, commands: list) -> None:
        remaining = iter(commands)  # next() on a list iterator is atomic under the GIL

        def work():
            for command in remaining:
                command.launch()

        helpers = [self.pool.submit(work) for _ in range(self.helpers)]
        work()
        for helper in helpers:
            helper.result()

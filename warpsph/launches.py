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

import _thread
import threading
import weakref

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


def run_slices(launch: LaunchCache, team, kernel, ranges: list, inputs: list, slot: bool = False) -> None:
    """One launch of `kernel` per (first, count) range of particles, by the thread team (in turn
    without one). Its last arguments are the range's first position, after the range's index
    where `slot` (the row of its partial sums)."""
    commands = [launch.prepare(kernel, count, [*inputs, i, first] if slot else [*inputs, first], key=("slice", i))
                for i, (first, count) in enumerate(ranges) if count > 0]
    if team is None:
        for command in commands:
            command.launch()
    else:
        team.run(commands)


def slices(n: int, parts: int) -> list:
    """(first, count) of `parts` contiguous ranges covering [0, n)."""
    parts = max(1, min(parts, n))
    edges = [n * k // parts for k in range(parts + 1)]
    return [(a, b - a) for a, b in zip(edges[:-1], edges[1:]) if b > a]


class ThreadTeam:
    """The calling thread and `threads - 1` helper threads, which run recorded launches together:
    each takes the next launch until none is left. A helper waits on a raw lock of its own, so a
    hand-off is two lock releases (measured: 50 against 90 microseconds for a ThreadPoolExecutor's
    futures, for a pass that takes 10 on one thread), and the caller works instead of waiting."""

    def __init__(self, threads: int):
        self.threads = threads
        self._helpers = []
        for _ in range(threads - 1):
            start, done = _thread.allocate_lock(), _thread.allocate_lock()
            start.acquire()
            done.acquire()
            job = [None, None]  # the run's launches (an iterator; None: stop) and a helper's error
            threading.Thread(target=_help, args=(start, done, job), daemon=True, name="warpsph-team").start()
            self._helpers.append((start, done, job))
        # the helpers hold no reference to the team: they stop when it is collected
        weakref.finalize(self, _stop, self._helpers)

    def run(self, commands: list) -> None:
        remaining = iter(commands)  # next() on a list iterator is atomic under the GIL
        for start, _done, job in self._helpers:
            job[0] = remaining
            start.release()
        try:
            for command in remaining:
                command.launch()
        finally:
            for _start, done, _job in self._helpers:
                done.acquire()
        for _start, _done, job in self._helpers:
            if job[1] is not None:
                error, job[1] = job[1], None
                raise error


def _help(start, done, job) -> None:
    while True:
        start.acquire()
        if job[0] is None:
            return
        try:
            for command in job[0]:
                command.launch()
        except BaseException as error:  # handed to the caller, which re-raises it
            job[1] = error
        finally:
            done.release()


def _stop(helpers) -> None:
    for start, _done, job in helpers:
        job[0] = None
        start.release()

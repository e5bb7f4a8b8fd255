"""Kernel launches recorded once and replayed, re-packing only the arguments that changed.

`wp.launch` converts every argument to its C form on every call: 25-45 microseconds for a kernel
that takes a struct of arrays, and a time step makes about 25 launches (eight of them the slices
of the rates pass). A recorded `wp.Launch` replays faster, but on the CPU its `launch()` still
builds a ctypes structure of all the arguments, field by field, for every call (about 5
microseconds for the rates kernel's 19). This cache keeps one recording per (kernel, key) and
re-packs an argument only when the object passed is not the one passed last time; on the CPU it
also keeps that structure, updates the field of a re-packed argument, and replays by calling the
kernel's compiled entry point with it, which is what `Launch.launch` does after building the
structure anew. Where the recording lacks what that needs (a Warp version that packs launches
otherwise, a CPU kernel with thread blocks, CUDA), it replays with `Launch.launch`.

A launch whose arrays alternate between a few sets (the predictor's and the corrector's state,
the body's and its half step's) keeps one recording per set (up to ALTERNATES), so that none of them
is re-packed at every step (a Warp argument's packing costs about 20 microseconds: a struct of
arrays per set, 10-26 a step in the wedge).

Arrays and structs are compared by identity: a struct passed again must not have had its fields
reassigned in between (NeighbourPipeline builds a new NeighbourSet when it grows; the other
structs are built once). A replay bypasses Warp's CPU graph capture, which this package does not
use.
"""
from __future__ import annotations

import _thread
import ctypes
import functools
import operator
import threading
import weakref

import warp as wp

# the recordings kept per launch of a kernel, one per set of arrays it alternates between (a step
# alternates between two states; one more spare)
ALTERNATES = 3


def _packed_arguments(cmd: wp.Launch):
    """The forward arguments of a recorded CPU launch in one ctypes structure, as Warp's CPU
    `invoke` builds it for each call, or None where `cmd` cannot be replayed that way. Warp passed
    a CPU kernel's arguments one by one before it passed them in a structure (2025) and cached
    that structure's type on the kernel (`_invoke_cache`, early 2026): without the cache this is
    an older Warp, replayed by Launch.launch."""
    if not hasattr(cmd.kernel, "_invoke_cache"):
        return None
    params = getattr(cmd, "params", None)
    hooks = getattr(cmd, "hooks", None)
    args = getattr(getattr(cmd.kernel, "adj", None), "args", None)
    if (not cmd.device.is_cpu or getattr(cmd, "block_dim", 1) != 1 or getattr(cmd, "adjoint", False)
            or getattr(hooks, "forward", None) is None or params is None or args is None
            or len(params) != len(args) + 1 or not isinstance(getattr(cmd, "bounds", None), ctypes.Structure)):
        return None
    fields = [(arg.label, type(value)) for arg, value in zip(args, params[1:])]
    return type("Arguments", (ctypes.Structure,), {"_fields_": fields})(*params[1:])


class _Recorded:
    """One recorded launch, the arguments it was last packed with, and `launch()` to replay it."""
    __slots__ = ("cmd", "inputs", "dim", "packed", "labels", "scalar", "fixed", "launch")

    def __init__(self, cmd: wp.Launch, inputs: list, dim: int, direct: bool = True):
        self.cmd, self.inputs, self.dim = cmd, list(inputs), dim
        self.packed = _packed_arguments(cmd) if direct else None
        if self.packed is not None:
            args = cmd.kernel.adj.args
            self.labels = [arg.label for arg in args]
            # a float32 or int32 argument is a field that takes a Python number as it is
            self.scalar = [arg.type in (wp.float32, wp.int32) for arg in args]
        # the arguments that are costly to re-pack: which set of arrays this recording is for
        self.fixed = [i for i in range(len(inputs)) if self.packed is None or not self.scalar[i]]
        self._bind()

    def _bind(self) -> None:
        if self.packed is None:
            self.launch = self.cmd.launch
        else:  # the launch bounds and the structure, by reference, as Warp's invoke passes them
            self.launch = functools.partial(self.cmd.hooks.forward, ctypes.byref(self.cmd.bounds),
                                            ctypes.byref(self.packed))

    def holds(self, inputs: list) -> bool:
        """Whether these inputs have this recording's arrays and structs (its scalars may differ)."""
        last = self.inputs
        return all(inputs[i] is last[i] for i in self.fixed)

    def matches(self, inputs: list, dim: int) -> bool:
        """Whether this recording was last packed with these very inputs and this size."""
        return dim == self.dim and all(map(operator.is_, inputs, self.inputs))

    def update(self, inputs: list, dim: int) -> None:
        if self.matches(inputs, dim):
            return  # the usual case within a run: the same arrays and structs, the same size
        last = self.inputs
        cmd, packed = self.cmd, self.packed
        for i, value in enumerate(inputs):
            if value is not last[i]:
                if packed is not None and self.scalar[i] and type(value) in (int, float):
                    setattr(packed, self.labels[i], value)  # what pack_arg would give, without its checks
                else:
                    cmd.set_param_at_index(i, value)
                    if packed is not None:
                        setattr(packed, self.labels[i], cmd.params[1 + i])
                last[i] = value
        if dim != self.dim:
            cmd.set_dim(dim)  # new launch bounds
            self.dim = dim
            self._bind()


class LaunchCache:
    def __init__(self, device, direct: bool = True):
        """`direct`: replay CPU launches through their packed structure (False: by Launch.launch)."""
        self.device = device
        self.direct = direct
        self._recorded: dict = {}
        self._sliced: dict = {}

    def __call__(self, kernel, dim: int, inputs: list, key=None) -> None:
        """wp.launch(kernel, dim, inputs) on this cache's device. `key` tells apart launches of one
        kernel whose arguments differ every time (the slices of a pass, the two stages of a step),
        so that each replays with its own arguments. A launch of size 0 does nothing, as in
        wp.launch (which records nothing for it either)."""
        if dim == 0:
            return  # no ghosts at this build, for one
        entries = self._recorded.get((kernel, key))
        if entries:  # the usual case, answered first: the last recording's inputs, all of them
            last = entries[0]
            if last.matches(inputs, dim):
                last.launch()
                return
        self.prepare(kernel, dim, inputs, key).launch()

    def prepare(self, kernel, dim: int, inputs: list, key=None) -> _Recorded:
        """The recorded launch with these arguments, whose `launch()` the caller calls (a pool
        thread: recording and packing stay on the calling thread, and a module is never loaded
        from two threads at once, which crashes Warp). `dim` > 0."""
        entries = self._recorded.setdefault((kernel, key), [])  # the most recently used first
        for n, entry in enumerate(entries):
            if entry.holds(inputs):
                if n:
                    entries.insert(0, entries.pop(n))
                entry.update(inputs, dim)
                return entry
        if len(entries) < ALTERNATES:
            cmd = wp.launch(kernel, dim=dim, inputs=inputs, device=self.device, record_cmd=True)
            entry = _Recorded(cmd, inputs, dim, self.direct)
        else:  # a new set of arrays: the least recently used recording is re-packed for it
            entry = entries.pop()
            entry.update(inputs, dim)
        entries.insert(0, entry)
        return entry

    def prepare_slices(self, kernel, ranges: list, inputs: list, slot: bool = False) -> list:
        """The recorded launches of `kernel` over the (first, count) ranges, one per non-empty
        range, whose last arguments are the range's first position, after the range's index
        where `slot`. A pass repeated with the same inputs and ranges (every step's) is
        answered from its call without looking at each slice (up to ALTERNATES passes, the least
        recently used one re-packed for a new one). Each kept pass owns its launches (the keys
        ("slice", its number, i) of `kernel`, which belong to this method: a prepare() with one
        of them would go unseen here), so that preparing one pass never changes another's."""
        passes = self._sliced.setdefault(kernel, [])  # (inputs, ranges, launches, number), latest first
        for n, (last_inputs, last_ranges, commands, _number) in enumerate(passes):
            if last_ranges == ranges and all(map(operator.is_, inputs, last_inputs)):
                if n:
                    passes.insert(0, passes.pop(n))
                return commands
        if len(passes) < ALTERNATES:
            number = min(set(range(ALTERNATES)) - {kept[3] for kept in passes})
        else:
            number = passes.pop()[3]
        commands = [self.prepare(kernel, count, [*inputs, i, first] if slot else [*inputs, first],
                                 key=("slice", number, i))
                    for i, (first, count) in enumerate(ranges) if count > 0]
        passes.insert(0, (list(inputs), list(ranges), commands, number))
        return commands


def run_slices(launch: LaunchCache, team, kernel, ranges: list, inputs: list, slot: bool = False) -> None:
    """One launch of `kernel` per (first, count) range of particles, by the thread team (in turn
    without one). Its last arguments are the range's first position, after the range's index
    where `slot` (the row of its partial sums)."""
    commands = launch.prepare_slices(kernel, ranges, inputs, slot)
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


def host_reader(array: wp.array):
    """A function that returns `array` on the host, for the counters a step reads (the ghosts
    emitted, the time step's limit): on the CPU a numpy view of the same memory, made once, so
    that a read costs no call into Warp; elsewhere a copy at each call. The array must not be
    reallocated while the function is in use."""
    if array.device.is_cpu:
        view = array.numpy()
        return lambda: view
    return array.numpy


def host_filler(array: wp.array):
    """A function `fill(value)` that sets every element of `array` to value, for the counters and
    limits a step resets: on the CPU through a numpy view made once (Warp's zero_ and fill_ check
    their arguments and the capture state first, 5-20 microseconds a call, several calls a step);
    elsewhere fill_. The array must not be reallocated while the function is in use."""
    if array.device.is_cpu:
        return array.numpy().fill
    return array.fill_


def _native_int_scan():
    """Warp's native inclusive/exclusive scan of int32 on the host, or None where this Warp has
    it elsewhere (it is what wp.utils.array_scan calls for a CPU array, after its checks)."""
    context = getattr(getattr(wp, "_src", None), "context", None)
    core = getattr(getattr(context, "runtime", None), "core", None)
    return getattr(core, "wp_array_scan_int_host", None)


def inclusive_scan(source: wp.array, dest: wp.array):
    """A function that writes the inclusive prefix sum of the int32 array `source` into `dest`
    (same size, contiguous): on the CPU Warp's native scan called directly, which spares
    wp.utils.array_scan's ~25 microseconds of checks a call; elsewhere array_scan. The arrays
    must not be reallocated while the function is in use."""
    native = _native_int_scan() if source.device.is_cpu else None
    if (native is None or source.dtype != wp.int32 or dest.dtype != wp.int32 or source.size != dest.size
            or not (source.is_contiguous and dest.is_contiguous) or source.device != dest.device):
        return functools.partial(wp.utils.array_scan, source, dest, inclusive=True)
    # (in, out, count, in stride, out stride, scalars per element, inclusive), as array_scan passes them
    return functools.partial(native, source.ptr, dest.ptr, source.size, 4, 4, 1, True)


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

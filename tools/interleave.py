"""Runs of several versions time-sliced on one machine, so that each sees the same moments of it.

This machine's speed drifts by up to 1.6x within minutes (a wedge15 run took 24 to 37 s in one
half hour), more than the gains the benchmark compares. Alternating whole runs leaves each run a
different stretch of that drift; here the runs of a round start together and take turns, one at
a time, `slice_s` seconds each (SIGSTOP / SIGCONT), the turn going to the run that is furthest
behind in simulated time (its fraction of t_end), so that all of them advance together, finish
together and share the drift alike (plain turns would leave the slowest version running alone
at the end, a stretch of the drift of its own). Each run records when its stepping loop started
and ended (a wrapper around `warpsph.runner._loop`, which every version has, on the system-wide
monotonic clock of time.perf_counter) and its progress after every step (a wrapper around
`Simulation.advance`, into a memory-mapped file: about a microsecond a step); its wall time is
the loop's span less the time it spent stopped.
"""
from __future__ import annotations

import json
import mmap
import signal
import struct
import subprocess
import time
from pathlib import Path

# `python -c LOOP_CLOCK CLOCK_FILE PROGRESS_FILE ARGS...`: `warpsph ARGS...`, writing the loop's
# start and end to CLOCK_FILE and the simulated fraction of t_end to PROGRESS_FILE (8 bytes)
LOOP_CLOCK = """
import faulthandler, json, mmap, signal, struct, sys, time
faulthandler.enable()
signal.signal(signal.SIGHUP, signal.SIG_IGN)  # a stopped run of a group orphaned under it gets SIGHUP
from warpsph import runner, simulation
clock_file, progress_file, sys.argv = sys.argv[1], sys.argv[2], ["warpsph", *sys.argv[3:]]
progress_handle = open(progress_file, "r+b")
progress = mmap.mmap(progress_handle.fileno(), 8)
loop, advance = runner._loop, simulation.Simulation.advance
def timed(*args, **kwargs):
    start = time.perf_counter()
    try:
        return loop(*args, **kwargs)
    finally:
        with open(clock_file, "w") as f:
            json.dump({"start": start, "end": time.perf_counter()}, f)
def advance_and_tell(self):
    dt = advance(self)
    struct.pack_into("d", progress, 0, self.state.time / self.scene.run.t_end)
    return dt
runner._loop = timed
simulation.Simulation.advance = advance_and_tell
from warpsph.cli import app
app(prog_name="warpsph")
"""


def overlap(intervals: list[tuple[float, float]], start: float, end: float) -> float:
    return sum(max(0.0, min(b, end) - max(a, start)) for a, b in intervals)


def run_interleaved(commands: list[tuple[list[str], dict, Path]], slice_s: float) -> list[float]:
    """Start every (argv, env, cwd) (argv from loop_clock_argv), let them run one at a time in
    turns of slice_s seconds, the least advanced first, and return each one's loop wall time less
    its stopped time."""
    procs, logs, progress = [], [], []
    for argv, env, cwd in commands:
        Path(argv[4]).write_bytes(bytes(8))
        log = open(Path(cwd) / "interleave.log", "w")
        logs.append(log)
        # a session of its own: stopped children left in the caller's process group would be sent
        # SIGHUP should that group be orphaned (a benchmark started in the background of a shell)
        procs.append(subprocess.Popen(argv, env=env, cwd=cwd, stdout=log, stderr=subprocess.STDOUT,
                                      start_new_session=True))
        with open(argv[4], "r+b") as fh:
            progress.append(mmap.mmap(fh.fileno(), 8))
    stopped_since: dict[int, float] = {}
    stopped: list[list[tuple[float, float]]] = [[] for _ in procs]
    for i, p in enumerate(procs):
        p.send_signal(signal.SIGSTOP)
        stopped_since[i] = time.perf_counter()
    started = time.perf_counter()
    live, turns = list(range(len(procs))), 0
    last_turn = [0] * len(procs)
    try:
        while live:
            # the least advanced run next; among equals (still setting up) the one waiting longest
            i = min(live, key=lambda k: (struct.unpack_from("d", progress[k])[0], last_turn[k]))
            turns += 1
            last_turn[i] = turns
            p = procs[i]
            p.send_signal(signal.SIGCONT)
            stopped[i].append((stopped_since.pop(i), time.perf_counter()))
            try:
                p.wait(timeout=slice_s if len(live) > 1 else None)
                live.remove(i)
            except subprocess.TimeoutExpired:
                p.send_signal(signal.SIGSTOP)
                stopped_since[i] = time.perf_counter()
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGCONT)
                p.kill()
        for log in logs:
            log.close()
    walls = []
    for (argv, _env, cwd), p, pauses in zip(commands, procs, stopped):
        if p.returncode != 0:
            raise RuntimeError(f"warpsph {' '.join(argv[5:])} failed (exit status {p.returncode}):\n"
                               f"{(Path(cwd) / 'interleave.log').read_text()[-2000:]}")
        clock = json.loads(Path(argv[3]).read_text())
        walls.append(clock["end"] - clock["start"] - overlap(pauses, clock["start"], clock["end"]))
        print(f"interleaved: {walls[-1]:.2f} s of stepping in a span of {clock['end'] - clock['start']:.2f} s, "
              f"ended {clock['end'] - started:.1f} s after the start: {Path(cwd).name}", flush=True)
    return walls


def loop_clock_argv(python: str, folder: Path, warpsph_args: list[str]) -> list[str]:
    return [python, "-c", LOOP_CLOCK, str(folder / "loop_clock.json"), str(folder / "progress.bin"), *warpsph_args]

"""Runs of several versions time-sliced on one machine, so that each sees the same moments of it.

This machine's speed drifts by up to 1.6x within minutes (a wedge15 run took 24 to 37 s in one
half hour), more than the gains the benchmark compares. Alternating whole runs leaves each run a
different stretch of that drift; here the runs of a round start together and take turns, one at
a time, `slice_s` seconds each (SIGSTOP / SIGCONT), so the drift falls on all of them alike. Each
run records when its stepping loop started and ended (a wrapper around `warpsph.runner._loop`,
which every version has, on the system-wide monotonic clock of time.perf_counter); its wall time
is that span less the time it spent stopped.
"""
from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

# `python -c LOOP_CLOCK CLOCK_FILE ARGS...`: `warpsph ARGS...`, writing the loop's start and end
LOOP_CLOCK = """
import json, sys, time
from warpsph import runner
clock_file, sys.argv = sys.argv[1], ["warpsph", *sys.argv[2:]]
loop = runner._loop
def timed(*args, **kwargs):
    start = time.perf_counter()
    try:
        return loop(*args, **kwargs)
    finally:
        with open(clock_file, "w") as f:
            json.dump({"start": start, "end": time.perf_counter()}, f)
runner._loop = timed
from warpsph.cli import app
app(prog_name="warpsph")
"""


def overlap(intervals: list[tuple[float, float]], start: float, end: float) -> float:
    return sum(max(0.0, min(b, end) - max(a, start)) for a, b in intervals)


def run_interleaved(commands: list[tuple[list[str], dict, Path]], slice_s: float) -> list[float]:
    """Start every (argv, env, cwd), let them run one at a time in turns of slice_s seconds, and
    return each one's loop wall time less its stopped time. argv must begin with the LOOP_CLOCK
    call (see loop_clock_argv)."""
    procs, logs = [], []
    for argv, env, cwd in commands:
        log = open(Path(cwd) / "interleave.log", "w")
        logs.append(log)
        procs.append(subprocess.Popen(argv, env=env, cwd=cwd, stdout=log, stderr=subprocess.STDOUT))
    stopped_since: dict[int, float] = {}
    stopped: list[list[tuple[float, float]]] = [[] for _ in procs]
    for i, p in enumerate(procs):
        p.send_signal(signal.SIGSTOP)
        stopped_since[i] = time.perf_counter()
    live = list(range(len(procs)))
    try:
        while live:
            for i in list(live):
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
            raise RuntimeError(f"warpsph {' '.join(argv[4:])} failed:\n{(Path(cwd) / 'interleave.log').read_text()[-2000:]}")
        clock = json.loads(Path(argv[3]).read_text())
        walls.append(clock["end"] - clock["start"] - overlap(pauses, clock["start"], clock["end"]))
    return walls


def loop_clock_argv(python: str, clock_file: Path, warpsph_args: list[str]) -> list[str]:
    return [python, "-c", LOOP_CLOCK, str(clock_file), *warpsph_args]

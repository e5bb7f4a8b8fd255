#!/usr/bin/env bash
# The speed study of docs/report.md ("Speed against error"): every row of tools/results/bench.csv and bench_mls.csv,
# bench.md and bench.png, and tank_roundoff.csv, in one command (about 2 h 30 min on 2 cores, of which
# 40 for the 250 /m rows and 25 for the three interleaved rounds at 70 and 100 /m; run nothing beside it).
#     bash tools/bench_study.sh
# PYSPH_PYTHON: python of the PySPH venv (../shared/peers/pysph/README.md), default /tmp/pysph-venv.
set -euo pipefail
cd "$(dirname "$0")/.."
PYSPH_PYTHON=${PYSPH_PYTHON:-/tmp/pysph-venv/bin/python}
B="python tools/bench.py"
$B --baseline cad36aa --scene wedge15 --resolution 100 --repeat 3 --interleave 1
$B --baseline cad36aa --scene wedge15 --resolution 250 --extra parameters.gap=0.025 --extra parameters.after_impact=0.045 \
   --interleave 1
$B --baseline cad36aa --scene wedge15 --resolution 100 --extra numerics.shifting=6 --interleave 1
# the cheapest run to a slamming pressure (the speed issue's minutes-to-pressure rows)
$B --baseline cad36aa --scene wedge15 --resolution 70 --extra numerics.shifting=6 --repeat 3 --interleave 1
# the 250 /m round-off: rho0 moved by a part in a million
$B --scene wedge15 --resolution 250 --setting fast --extra parameters.gap=0.025 --extra parameters.after_impact=0.045 \
   --extra fluid.density=1000.001
# PySPH's case has no-slip ghosts, like its wall particles (tools/bench_peer.py); fast_mirror: the paper's free-slip ones
$B --scene none --pysph-python "$PYSPH_PYTHON" --setting paper --setting fast \
   --setting "fast_mirror=numerics.profile=fast,tank.ghost_velocity=mirror"
$B --baseline cad36aa --scene wedge15 --resolution 50 --resolution 70
$B --scene wedge15 --resolution 150 --setting fast
$B --scene tank
$B --scene tank --resolution 40 --setting "fast_cfl04=numerics.profile=fast,numerics.cfl=0.4" \
   --setting "wendland133_cfl04=numerics.profile=fast,numerics.smoothing=wendland,numerics.cfl=0.4" \
   --setting "wendland2_cfl03=numerics.profile=fast,numerics.smoothing=wendland,numerics.h_over_dx=2.0"
$B --scene dambreak_square
$B --scene wedge15_cv
$B --scene wedge15 --setting "fast_cfl025=numerics.profile=fast,numerics.cfl=0.25" \
   --setting "wendland133_cfl04=numerics.profile=fast,numerics.smoothing=wendland,numerics.cfl=0.4"
# the MLS interval as a knob (tools/results/bench_mls.*)
M="--setting fast --setting fast_mls40=numerics.profile=fast,numerics.reinit_every=40 --out tools/results/bench_mls"
$B --scene tank --resolution 40 $M
$B --scene dambreak_square --resolution 40/a $M
$B --scene wedge15 --resolution 100 $M
$B --scene wedge15_cv --resolution 100 $M
python tools/tank_roundoff.py --runs 3

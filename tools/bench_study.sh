#!/usr/bin/env bash
# The speed study of docs/report.md ("Speed against error"): every row of tools/results/bench.csv,
# bench.md and bench.png, and tank_roundoff.csv, in one command (about 2 h 10 min on 2 cores, of which
# 35 for the 250 /m rows and 20 for the three interleaved rounds at 100 /m; run nothing beside it).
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
python tools/tank_roundoff.py --runs 3

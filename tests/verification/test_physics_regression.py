"""Physics regressions: coarse runs of the named scenes, bounded against theory and experiment.

Each test runs a named scene (`warpsph.scenes.scene_path` + `--set`-style overrides) through
`warpsph.runner.run`, reads `run.h5` with `read_probes` and scores it twice: with `validate_run`
(what `warpsph validate` reports) and with an independent computation from `warpsph.theory` and
the reference data, which must agree with it. The bounds come from the measured convergence
tables in tools/results/ (the coarse settings here reproduce their rows exactly where a row
exists); a band is the value measured at this setting plus or minus the change the table shows
from this resolution to twice it, i.e. a break must move the result by more than halving dx does.
Each test names the broken kernels it catches; each was proved against deliberate breaks (one at
a time, in a scratch worktree):

    break                                   caught by (measured value under the break)
    (a) sign of Pi_ab flipped, rates.py     peak Cp 1.11 W; sensors; speed lost 1.60 x MLM; square
                                            front 7.2 %  (not: force 1.22 x MLM, peak decel 1.24, tank)
    (b) sign of laminar term, viscosity.py  no-slip lag +0.013 a; square front 4.73 %  (the others
                                            do not use it)
    (c1) no floor ghosts, ghosts.py         all eight (square: unshifted front RMS 5.9 %, held back)
    (c2) no body ghosts, bodies.py          the five wedge tests (force 0)
    (c3) no left-wall (symmetry) ghosts     the five wedge tests; tank (mean -2.6 %, 2 058 wall reflections);
                                            square residual height RMS 0.136
    (d) particle mass halved, initial.py    force 0.67 x MLM, Cp 0.52 W, sensors, peak decel 0.79,
                                            speed lost 0.57, tank +68 %  (not the square: its
                                            kinematics do not depend on m, see the square test)
    (e1) Tait exponent 6 in eos.py          tank (mean -1.7 %, oscillation 16 %) only
    (e2) c(rho) halved in eos.py (AV only)  tank (oscillation 0.60 %) only

Settings (setup wall time of each run, measured on the 2 shared cores at a load of 2-4; the whole
file took 114 s there, 230 s at a load of 5-8):
    wedge15_cv       50 /m, 30 ms after impact                 26 s   table row wedge15_cv 50 /m
    wedge15          50 /m, 40 ms after impact                 26 s   table row wedge15 50 /m
    dambreak_square  20/a to T = 3.3, viscous and inviscid     29 + 18 s   table rows 20/a
    tank             20 /m, 1 s = 3.1 sqrt(H/g)                13 s
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from warpsph.config import load_scene_file
from warpsph.initial import eos_hydrostatic_pressure
from warpsph.io.hdf5 import read_probes
from warpsph.runner import run
from warpsph.scenes import scene_path
from warpsph.theory.wedge import (free_drop_mlm, mlm_wedge, wagner_constant_speed, wagner_wetting_factor)
from warpsph.validate import validate_run
from warpsph.validation.reference import load_csv
from warpsph.validation.signal import moving_average

RHO, G = 1000.0, 9.81
CP_WAGNER_15 = (math.pi / (2 * math.tan(math.radians(15.0)))) ** 2  # Wagner's Cp_max at 15 deg: 34.37


@pytest.fixture(scope="module", params=("paper", "fast"))
def profile(request) -> str:
    """Every run below is made with each numerics profile: the bounds hold for both (the fast
    profile's pec integrator at CFL 0.3 gives the same errors as the paper's predictor-corrector
    within a fraction of the resolution change the bands allow; docs/report.md, Speed)."""
    return request.param


def _run(tmp_path_factory, name: str, overrides: list[str], validate: str | None = None) -> dict:
    """Run a named scene into a fresh directory; its probes, bodies and attributes (read_probes),
    the validate metrics (when `validate` names the validation), and the resolved scene."""
    scene = load_scene_file(scene_path(name), overrides)
    out = tmp_path_factory.mktemp(name) / "run"
    result = run(scene, out, progress=False, usd=False)
    assert result.status == "completed", result.status
    data = read_probes(out / "run.h5")
    data["result"] = result
    data["metrics"] = data["validate_error"] = None
    if validate:
        try:  # a broken run may break validate too: the physics bounds below still get to report
            data["metrics"] = validate_run(validate, out, plots=False)[0]
        except Exception as exc:  # noqa: BLE001 - re-raised by _metrics in the tests that use it
            data["validate_error"] = exc
    return data


def _metrics(data: dict) -> dict:
    """The validate metrics of a run, or a test failure naming validate's exception."""
    if data["validate_error"] is not None:
        pytest.fail(f"validate_run raised {data['validate_error']!r}")
    return data["metrics"]


def _impact(body: dict, depth: float) -> tuple[float, float]:
    """Time at which the apex first reaches the undisturbed surface, and its downward speed then
    (linear interpolation between the samples on either side)."""
    t, y, vy = body["time"], body["position"][:, 1], body["velocity"][:, 1]
    i = int(np.argmax(y <= depth))
    assert y[i] <= depth < y[i - 1], "the apex must start above the water and reach it"
    f = (y[i - 1] - depth) / (y[i - 1] - y[i])
    return t[i - 1] + f * (t[i] - t[i - 1]), -(vy[i - 1] + f * (vy[i] - vy[i - 1]))


# ------------------------------------------------------------------------------------------------
# Constant-speed 15 deg wedge: wedge15_cv at 50 /m, c0 = 120 m/s, half domain.
# Table: tools/results/convergence_wedge15_wedge15_cv_wedge25.md (run to 60 ms after impact; the
# scores use only the first 26 ms, so stopping at 30 ms gives the same numbers, to all digits).
#                      50 /m    100 /m   150 /m   250 /m (_short)
#   F/(rho V^3 t)      113.4    100.2    87.6     86        (MLM 84.5, Wagner 108.0, vK 43.8)
#   F / MLM            1.343    1.186    1.037    1.015
#   median peak Cp / W 0.927    1.014    1.018    0.95      (Wagner Cp_max 34.37)
#   peak s / Wagner's  1.280    1.205    1.185    1.08
# ------------------------------------------------------------------------------------------------
CV_SETS = ["numerics.resolution=50", "parameters.after_impact=0.03", "run.frame_rate=0"]


@pytest.fixture(scope="module")
def wedge_cv(tmp_path_factory, profile):
    return _run(tmp_path_factory, "wedge15_cv", [f"numerics.profile={profile}", *CV_SETS], validate="wedge15_cv")


def test_constant_speed_15deg_force_against_mlm(wedge_cv):
    """F/(rho V^3 t) over the self-similar phase (Wagner's c in 0.2-0.9 of B/2), recomputed here
    from the body force and checked against validate's number, against the MLM (Korobkin 2004).

    Measured here (= the table's 50 /m row): 113.4 = 1.343 x MLM. Band 1.343 +- 0.155 (the table's
    change from 50 to 100 /m, 1.343 -> 1.186): [1.19, 1.50] x MLM = [100, 127]. Catches a halved
    particle mass (0.67 x MLM: the force exchanged with the body's ghosts scales with m^2 P and the
    water settles at 2 P), missing body ghosts (0), missing floor (0.92) or symmetry-plane (0.37)
    ghosts. It does not catch a sign flip of the artificial viscosity (1.22 x MLM): the Cp,
    sensor and impulse tests do."""
    body, scene = wedge_cv["bodies"]["wedge"], wedge_cv["attrs"]["scene"]
    V = -scene["bodies"][0]["velocity"][1]
    t_imp, v_imp = _impact(body, scene["fluid"]["depth"])
    assert v_imp == pytest.approx(V, rel=1e-3)  # prescribed motion
    tau = body["time"] - t_imp
    c = wagner_wetting_factor(15.0) * V * tau
    half_beam = 0.5 * scene["bodies"][0]["beam"]
    window = (tau > 0) & (c >= 0.2 * half_beam) & (c <= 0.9 * half_beam)
    assert window.sum() > 100
    coeff = float(np.mean(body["force"][window, 1] / (RHO * V**3 * tau[window])))
    ratio = coeff / mlm_wedge(15.0).force_coefficient
    print(f"wedge15_cv F/(rho V^3 t) = {coeff:.2f} = {ratio:.4f} x MLM")
    assert 1.19 <= ratio <= 1.50, f"F/(rho V^3 t) = {coeff:.1f} = {ratio:.3f} x MLM, expected 1.19-1.50 (1.343 at HEAD)"
    cs = _metrics(wedge_cv)["constant_speed"]
    assert coeff == pytest.approx(cs["force_coefficient_measured"], rel=1e-6)
    assert cs["force_coefficient_MLM"] == mlm_wedge(15.0).force_coefficient


def test_constant_speed_15deg_peak_cp_against_wagner(wedge_cv):
    """Peak Cp of the face-0 wall-pressure profile (0.5 ms averages), the median over the
    self-similar phase, recomputed here and compared with Wagner's Cp_max = (pi/(2 tan b))^2; and
    where that peak sits against Wagner's spray root.

    Measured here (= table, 50 /m): Cp 31.86 = 0.927 x Wagner, position 1.280 x Wagner's. Bands:
    0.927 +- 0.09 -> [0.84, 1.02] (table 50 -> 100 /m: 0.927 -> 1.014; inside the issue's +-20 %) and
    1.28 +- 0.08 -> [1.20, 1.36] (1.280 -> 1.205). Catches a sign flip of the artificial
    viscosity (Cp 1.11 x Wagner: the peak is at the spray root, where the pairs approach fastest),
    a halved mass (0.52), missing floor (0.46) or symmetry-plane (0.38) ghosts, missing body
    ghosts. Not a Tait exponent of 6 (0.918) or a halved c(rho) in the viscosity (0.914)."""
    body, scene = wedge_cv["bodies"]["wedge"], wedge_cv["attrs"]["scene"]
    V, beam = -scene["bodies"][0]["velocity"][1], scene["bodies"][0]["beam"]
    t_imp, _ = _impact(body, scene["fluid"]["depth"])
    t = body["time"]
    tau = t - t_imp
    face0 = body["wall_face_index"] == 0
    profile = np.column_stack([moving_average(t, body["wall_pressure"][:, j], 0.5e-3) for j in np.flatnonzero(face0)])
    wag = wagner_constant_speed(15.0, V, np.maximum(tau, 1e-9), RHO)
    window = (tau > 0) & (wag.c >= 0.1 * beam) & (wag.c <= 0.45 * beam)
    k = np.argmax(profile[window], axis=1)
    cp_median = float(np.median(profile[window][np.arange(k.size), k])) / (0.5 * RHO * V * V)
    s_ratio = float(np.median(body["wall_s"][face0][k] / np.asarray(wag.s_peak)[window]))
    cp_wagner = CP_WAGNER_15
    print(f"wedge15_cv median peak Cp {cp_median:.3f} = {cp_median / cp_wagner:.4f} x Wagner, at {s_ratio:.4f} x s_Wagner")
    assert 0.84 <= cp_median / cp_wagner <= 1.02, \
        f"median peak Cp {cp_median:.2f} = {cp_median / cp_wagner:.3f} x Wagner (0.927 at HEAD)"
    assert 1.20 <= s_ratio <= 1.36, f"peak at {s_ratio:.3f} x Wagner's spray root (1.280 at HEAD)"
    cs = _metrics(wedge_cv)["constant_speed"]
    assert cp_median == pytest.approx(cs["Cp_peak_median"], rel=1e-9)
    assert s_ratio == pytest.approx(cs["peak_position_over_Wagner_median"], rel=1e-9)
    assert cs["Cp_max_Wagner"] == pytest.approx(cp_wagner, rel=1e-12)


def test_body_sensors_read_the_face_profile_where_they_ride(wedge_cv):
    """Stronger form of tests/verification/test_bodies.py::test_sensors_move_with_the_body (which
    asserts only p > 1000 Pa once submerged). The sensors ride on the body: at every sample each
    sensor is the wall-pressure profile of its face (stored in the body frame) at its distance;
    P3 (0.22 m) stays dry until the spray root approaches it; and the sensors see the spray root
    pass in the self-similar order of a constant-speed entry: peak times proportional to the
    distance, at the time the profile's peak (1.28 x Wagner's spray-root position, previous test)
    reaches them.

    Measured here: P3/P2 peak-time ratio 2.33 against s3/s2 = 2.2 (+6 %); peak time / Wagner's
    arrival time 0.72 (P2) and 0.77 (P3), against 1/1.28 = 0.78 expected from the profile's peak
    position (1/1.205 = 0.83 at 100 /m). Bands: ratio within 20 % of 2.2 (one 1-dx bin is 20 % of
    P2's distance at 50 /m); arrival fraction in [0.6, 0.95]. Peak Cp (0.5 ms average) 28.1 / 30.5
    = 0.82 / 0.89 x Wagner at P2 / P3: in [0.65, 1.15] (a single bin: the per-sample peak of the
    profile spreads over 0.49-1.24 x Wagner, 10-90 %). Meant to catch sensors that do not follow
    the body (wrong frame) and a wall-pressure binning that no longer matches the face; catches
    the same physics breaks as the Cp test (AV sign: P2 at 1.16 x Wagner; halved mass: P2 at
    0.43; no floor / symmetry ghosts: P3 / P2 timing 1.18 / 1.08 against 2.2)."""
    body, probes = wedge_cv["bodies"]["wedge"], wedge_cv["probes"]
    scene = wedge_cv["attrs"]["scene"]
    V = -scene["bodies"][0]["velocity"][1]
    np.testing.assert_array_equal(probes["time"], body["time"])
    face0 = body["wall_face_index"] == 0
    s_bins = body["wall_s"][face0]
    t_imp, _ = _impact(body, scene["fluid"]["depth"])
    t = probes["time"]
    tau = t - t_imp
    q = 0.5 * RHO * V * V
    k_wet = wagner_wetting_factor(15.0)
    peaks = {}
    for sensor in scene["bodies"][0]["sensors"]:
        name, s = sensor["name"], sensor["distance"]
        expected = np.array([np.interp(s, s_bins, row[face0]) for row in body["wall_pressure"]])
        np.testing.assert_allclose(probes[name], expected, rtol=1e-6, atol=1e-3 * q)
        smooth = moving_average(t, probes[name], 0.5e-3)
        i = int(np.argmax(smooth))
        t_arrival = s * math.cos(math.radians(15.0)) / (k_wet * V)
        peaks[name] = (tau[i], smooth[i] / q, t_arrival)
    p3 = probes["P3"]
    assert np.all(p3[tau < 0.0] == 0.0), "P3 (0.22 m up the face) wet before the apex touched the water"
    assert np.all(np.abs(p3[tau < 0.5 * peaks["P3"][2]]) < 0.02 * q)
    t2, t3 = peaks["P2"][0], peaks["P3"][0]
    print("sensors (t_peak, Cp, t_arrival_Wagner):", peaks, "P3/P2 time ratio", t3 / t2)
    assert 0.8 * (0.22 / 0.10) <= t3 / t2 <= 1.2 * (0.22 / 0.10), peaks
    for name in ("P2", "P3"):
        t_peak, cp, t_arrival = peaks[name]
        assert 0.6 <= t_peak / t_arrival <= 0.95, (name, peaks)
        assert 0.65 <= cp / CP_WAGNER_15 <= 1.15, (name, peaks)


# ------------------------------------------------------------------------------------------------
# Free drop of the 15 deg wedge (74 kg/m, 1.5 m/s design impact speed): wedge15 at 50 /m.
# Table: tools/results/convergence_wedge15_wedge15_cv_wedge25.md (run to 100 ms after impact; the
# 5 ms average and the peak search end at the theory's chine wetting, 37 ms, so stopping at 40 ms
# gives the same numbers). Peak deceleration (5 ms average) against the MLM, mlm_peak_decel_rel_err:
#   50 /m +17.7 %, 100 /m +8.1 %, 150 /m +6.8 %, 250 /m +8 % (A = 3: +17 / +10 / +5.5 % at 100-250)
# ------------------------------------------------------------------------------------------------
DROP_SETS = ["numerics.resolution=50", "parameters.after_impact=0.04", "run.frame_rate=0"]


@pytest.fixture(scope="module")
def wedge_drop(tmp_path_factory, profile):
    return _run(tmp_path_factory, "wedge15", [f"numerics.profile={profile}", *DROP_SETS], validate="wedge15")


def test_free_drop_15deg_peak_deceleration_against_mlm(wedge_drop):
    """Stronger form of tests/verification/test_wedge_validate.py::
    test_validate_free_drop_reports_momentum_theory_and_mlm (which asserts peak > 0 and an
    identity): the impact, the 5 ms-averaged deceleration's peak and the MLM free-drop curve are
    recomputed here (own impact detection, the MLM integrated at its own step) and must agree with
    what validate reports; then the peak is bounded against the MLM's.

    Measured here (= table, 50 /m): 26.44 m/s^2 against the MLM's 22.46 (+17.7 %; momentum theory
    26.57). Band +17.7 +- 9.6 % (table 50 -> 100 /m: +17.7 -> +8.1 %): [1.08, 1.27] x MLM. Catches a
    halved particle mass (0.79 x MLM: the body force halves while the body mass stays), missing
    body, floor (2.33) or symmetry-plane (4.13) ghosts. Not the artificial viscosity's sign (1.24,
    just inside: the impulse test catches it)."""
    body, scene = wedge_drop["bodies"]["wedge"], wedge_drop["attrs"]["scene"]
    spec = scene["bodies"][0]
    t_imp, v_imp = _impact(body, scene["fluid"]["depth"])
    t = body["time"]
    tau = t - t_imp
    # 5 ms centred average of the piecewise-linear acceleration, on a fine uniform grid (own code)
    grid = np.arange(t[0], t[-1], 2e-6)
    a_grid = np.interp(grid, t, body["acceleration"][:, 1])  # y up: the deceleration is +a_y
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (a_grid[1:] + a_grid[:-1]) * np.diff(grid))])
    half = 2.5e-3
    lo, hi = np.clip(t - half, grid[0], grid[-1]), np.clip(t + half, grid[0], grid[-1])
    avg = (np.interp(hi, grid, cum) - np.interp(lo, grid, cum)) / (hi - lo)
    mlm = free_drop_mlm(15.0, spec["mass"], v_imp, spec["beam"], rho=RHO, g=G, dt=2e-6)
    slam = (tau >= 0) & (tau <= mlm.t_chine)
    peak = float(avg[slam].max())
    ratio = peak / mlm.peak_deceleration
    print(f"wedge15 peak deceleration {peak:.3f} m/s^2 = {ratio:.4f} x MLM {mlm.peak_deceleration:.3f}")
    assert 1.08 <= ratio <= 1.27, f"peak deceleration {peak:.2f} m/s^2 = {ratio:.3f} x MLM (1.177 at HEAD)"
    fd = _metrics(wedge_drop)["free_drop"]
    assert t_imp == pytest.approx(fd["t_impact"], rel=1e-9) and v_imp == pytest.approx(fd["V0"], rel=1e-9)
    assert peak == pytest.approx(fd["mlm"]["peak_deceleration_sim"], rel=2e-3)
    assert mlm.peak_deceleration == pytest.approx(fd["mlm"]["peak_deceleration_theory"], rel=1e-3)
    assert fd["mlm"]["peak_deceleration_rel_error"] == pytest.approx(ratio - 1, abs=3e-3)


def test_free_drop_15deg_velocity_lost_against_mlm(wedge_drop):
    """The impulse of the slam: the speed the wedge has lost by the MLM's chine wetting (t_chine =
    34 ms after impact), against the MLM's. An integral of the force, so it is insensitive to the
    acoustic ringing that makes the peak's timing ill-conditioned at this resolution (-44 % at
    50 /m in the table), and it sees a force that is wrong over the whole slam.

    Measured here: 0.563 m/s against the MLM's 0.541 (ratio 1.040); at 100 /m (same setting,
    measured for this test, 540 s on a shared machine) 0.584 against 0.565 (1.034). No table
    column: the band is 1.040 +- 5 % -> [0.99, 1.09], wider than the 0.6 % change from 50 to
    100 /m so that it does not fail on noise-level changes. Catches a halved particle mass (0.57),
    a sign flip of the artificial viscosity (1.60), missing body, floor (1.27) or symmetry-plane
    (1.28) ghosts. Not a Tait exponent of 6 (1.058)."""
    body = wedge_drop["bodies"]["wedge"]
    scene = wedge_drop["attrs"]["scene"]
    spec = scene["bodies"][0]
    t_imp, v_imp = _impact(body, scene["fluid"]["depth"])
    mlm = free_drop_mlm(15.0, spec["mass"], v_imp, spec["beam"], rho=RHO, g=G, dt=2e-6)
    v_sim = -np.interp(t_imp + mlm.t_chine, body["time"], body["velocity"][:, 1])
    lost_sim, lost_mlm = v_imp - v_sim, v_imp - mlm.V_chine
    ratio = lost_sim / lost_mlm
    print(f"wedge15 speed lost {lost_sim:.4f} m/s = {ratio:.4f} x MLM {lost_mlm:.4f}")
    assert 0.99 <= ratio <= 1.09, f"speed lost {lost_sim:.3f} m/s = {ratio:.3f} x MLM's {lost_mlm:.3f} (1.040 at HEAD)"


# ------------------------------------------------------------------------------------------------
# Square column (Martin & Moyce 1952): dambreak_square at 20 per a, to T = 3.3 (the front is scored
# over T <= 3). Table tools/results/convergence_dambreak_square_visc.md (viscous, no-slip; the
# scene's default) and convergence_dambreak_square_dambreak.md (inviscid, free-slip; a = 1 m,
# scale-free):
#                        20/a      40/a      80/a
#   viscous  shifted RMS 4.34 %    4.66 %    4.44 %    best shift -0.183 / -0.205 / -0.206
#            unshifted   12.29 %   13.80 %   13.72 %
#   inviscid shifted RMS 4.53 %    5.18 %    5.48 %    unshifted 12.6 / 14.7 / 15.6 %
# ------------------------------------------------------------------------------------------------
SQUARE_SETS = ["numerics.resolution=20/a", "run.t_end=3.3*sqrt(a/g)", "run.frame_rate=0"]


@pytest.fixture(scope="module")
def square(tmp_path_factory, profile):
    return _run(tmp_path_factory, "dambreak_square", [f"numerics.profile={profile}", *SQUARE_SETS], validate="dambreak_square")


@pytest.fixture(scope="module")
def square_inviscid(tmp_path_factory, profile):
    return _run(tmp_path_factory, "dambreak_square",
                [f"numerics.profile={profile}", *SQUARE_SETS, "fluid.viscosity=0", "tank.no_slip=false"],
                validate="dambreak_square")


def _front(data) -> tuple[np.ndarray, np.ndarray]:
    scene = data["attrs"]["scene"]
    a = scene["fluid"]["width"]
    p = data["probes"]
    return p["time"] * math.sqrt(G / a), p["front_x"] / a


def test_square_column_front_against_martin_moyce(square):
    """Stronger form of tests/verification/test_dambreak.py::test_front_advances_monotonically
    (which asserts only a monotonic front that moved half a width): the relative RMS of the front
    Z = x/a against Martin & Moyce's table (T <= 3), after the best time shift (searched here, and
    checked against what validate reports), and unshifted; every point of the front within a bound
    of the experiment's after the shift; a front that never moves back; and the residual column
    height on the back wall against Martin & Moyce's.

    Measured here (= table, 20/a): shifted RMS 4.34 % at dT = -0.183, unshifted 12.29 %; after the
    shift the worst point is off by 8.30 % (9.29 % at 40/a, same setting, measured for this test).
    Bands from the 20 -> 40/a change: shifted RMS <= 4.34 + 0.32 = 4.66 % (inside validate's 5 %
    criterion), unshifted 12.29 +- 1.5 %, dT = -0.183 +- 0.022, worst point <= 8.30 + 0.99 = 9.3 %.
    Residual height H* RMS over the MM points with tau <= 3.3 (6 points): 0.030; bound 0.030 +
    0.005 (the table's 20 -> 40/a change over the whole run, 0.026 -> 0.021).
    Catches a sign flip of the artificial viscosity (7.2 %) or, barely, of the laminar term
    (4.73 %; test_no_slip_floor_slows_the_front catches it with margin), missing floor ghosts (the
    tip is held back: unshifted RMS 5.9 %, closer to the experiment but outside the band, which is
    two-sided for that reason) and missing back-wall ghosts (residual RMS 0.136; the front alone
    is unmoved).
    It cannot catch a halved particle mass (4.59 %, 13.1 %, -0.194): with the MLS
    re-initialisation (which normalises the mass away) the water only settles at twice the
    pressure, and the free-surface kinematics are those of a softer EOS. The tank and the wedges
    see it in their pressures and forces."""
    T, Z = _front(square)
    ref = load_csv("mm1952_n2-1_front_2dp.csv")
    keep = (ref["T"] > 0) & (ref["T"] <= 3.0)
    T_ref, Z_ref = ref["T"][keep], ref["Z"][keep]

    def rms(shift):
        return float(np.sqrt(np.mean(((np.interp(T_ref + shift, T, Z) - Z_ref) / Z_ref) ** 2)))

    # own search for the best shift dT (sim(T) ~ MM(T - dT)) over validate's range, step 0.001
    shifts = np.arange(-0.6, min(0.6, T[-1] - T_ref[-1]) + 1e-12, 0.001)
    shift = float(shifts[np.argmin([rms(x) for x in shifts])])
    worst = float(np.max(np.abs(np.interp(T_ref + shift, T, Z) / Z_ref - 1)))
    print(f"square front RMS shifted {rms(shift):.4%} at {shift:+.4f}, unshifted {rms(0.0):.4%}, worst point {worst:.4%}")
    assert rms(shift) <= 0.0466, f"front RMS after the best shift {rms(shift):.2%} (4.34 % at HEAD)"
    assert 0.108 <= rms(0.0) <= 0.138, f"front RMS unshifted {rms(0.0):.2%} (12.29 % at HEAD)"
    assert -0.205 <= shift <= -0.161, f"best shift {shift:+.3f} (-0.183 at HEAD)"
    assert worst <= 0.093, f"worst front point after the shift {worst:.2%} (8.30 % at HEAD)"
    assert np.all(np.diff(Z) >= -1e-6), "the front moved backwards"
    a = square["attrs"]["scene"]["fluid"]["width"]
    tau_sim = square["probes"]["time"] * math.sqrt(G / a)
    h_sim = square["probes"]["column_height"] / a  # n^2 = 1: H* = height / a, tau = t sqrt(g/a)
    res = load_csv("mm1952_n2-1_residual_height.csv")
    within = (res["tau"] > 0) & (res["tau"] <= tau_sim[-1])
    residual = float(np.sqrt(np.mean((np.interp(res["tau"][within], tau_sim, h_sim) - res["H"][within]) ** 2)))
    print(f"square residual height RMS {residual:.4f} over {within.sum()} points")
    assert residual <= 0.035, f"residual column height RMS {residual:.3f} (0.030 at HEAD)"
    validated = _metrics(square)
    assert validated["residual_height"]["rms_H_unshifted"] == pytest.approx(residual, rel=1e-9)
    m = validated["front"]["primary"]
    assert m["best_shift_T"] == pytest.approx(shift, abs=0.003)
    assert rms(m["best_shift_T"]) == pytest.approx(m["rms_rel_Z_shifted"], rel=1e-9)
    assert m["rms_rel_Z_shifted"] <= rms(shift) + 1e-4
    assert rms(0.0) == pytest.approx(m["rms_rel_Z_unshifted"], rel=1e-9)


def test_no_slip_floor_slows_the_front(square, square_inviscid):
    """The laminar viscosity over the no-slip floor holds the thin tip back (README, "Square
    column"): the viscous front lags the inviscid one at the same resolution, and so fits
    Martin & Moyce better unshifted (table, 20/a: 12.29 % against 12.6 %; 40/a: 13.8 against
    14.7 %; 80/a: 13.7 against 15.6 %). A sign flip of the laminar term (kernels/viscosity.py)
    pushes the tip instead: measured, that moved the viscous front's unshifted RMS to 12.90 %,
    ahead of the inviscid one, which is what this test is meant to catch.

    Measured here: mean of Z_viscous - Z_inviscid over 1 <= T <= 3 is -0.0130 (-0.0356 at 40/a,
    same setting, measured for this test); the bound is the physics, lag < 0."""
    T, Z = _front(square)
    Ti, Zi = _front(square_inviscid)
    sample = np.linspace(1.0, 3.0, 41)
    lag = float(np.mean(np.interp(sample, T, Z) - np.interp(sample, Ti, Zi)))
    print(f"viscous - inviscid front {lag:+.5f} a")
    assert lag < 0.0, f"viscous minus inviscid front {lag:+.4f} a (must be behind; -0.0130 at HEAD)"
    viscous, inviscid = (_metrics(d)["front"]["primary"]["rms_rel_Z_unshifted"] for d in (square, square_inviscid))
    print(f"unshifted front RMS: viscous {viscous:.4%}, inviscid {inviscid:.4%}")
    assert viscous < inviscid


# ------------------------------------------------------------------------------------------------
# Still tank: tank at 20 /m (H = 1 m, c0 = 31.3 m/s) for 1 s = 3.1 sqrt(H/g), all eight probes.
# tools/results/bench_tank.md, 40 /m over 12 sqrt(H/g): worst mean error 0.093 %, worst
# oscillation 0.23 % (Gaussian, predictor-corrector); the paper saw 0.1-0.5 %.
# ------------------------------------------------------------------------------------------------
TANK_SETS = ["numerics.resolution=20", "run.t_end=1.0", "run.frame_rate=0"]


@pytest.fixture(scope="module")
def tank(tmp_path_factory, profile):
    return _run(tmp_path_factory, "tank", [f"numerics.profile={profile}", *TANK_SETS], validate="tank")


def test_still_tank_holds_the_tait_hydrostat(tank):
    """Every probe (four depths, centre line and near the left wall) against the hydrostatic
    pressure of the model's own Tait EOS: the mean over the last sqrt(H/g) and the oscillation
    (half peak-to-peak after the first sqrt(H/g)). Tighter than test_tank.py's 1 % on a 1 m tank.

    Measured here: worst mean error +0.107 % (p_w25), worst oscillation 0.283 % (p_w25). Bounds:
    mean within 0.3 % (three times the 40 /m bench value, 0.093 %), oscillation within 0.5 % (the
    paper's upper end; 0.23 % at 40 /m); no wall reflection. Catches a halved particle mass
    (+68 %: the pressure force per unit pressure halves, so the water settles at twice the
    pressure), missing floor ghosts, missing left-wall ghosts (2 058 wall reflections), a Tait
    exponent of 6 in the kernel (the initial hydrostatic density gives 6/7 of the pressure: mean
    -1.7 %, oscillation 16 %) and, barely, a halved c(rho) in the artificial viscosity (less
    damping: oscillation 0.60 %). Not the artificial viscosity's sign (still water has no
    approaching pairs: 0.34 %)."""
    scene, p = tank["attrs"]["scene"], tank["probes"]
    f = scene["fluid"]
    t = p["time"]
    t_ref = math.sqrt(f["depth"] / G)
    worst = 0.0
    for probe in scene["probes"]:
        ref = eos_hydrostatic_pressure(f["depth"] - probe["y"], f["density"], f["sound_speed"], f["gamma"], G)
        assert ref == pytest.approx(RHO * G * (f["depth"] - probe["y"]), rel=0.01)  # the EOS hydrostat is near rho g d
        series = p[probe["name"]]
        mean = series[t >= t[-1] - t_ref].mean() / ref - 1
        osc = 0.5 * np.ptp(series[t >= t_ref]) / ref
        print(f"tank {probe['name']}: mean {mean:+.4%} osc {osc:.4%}")
        assert abs(mean) <= 0.003, f"{probe['name']}: mean {mean:+.3%} off the Tait hydrostat"
        assert osc <= 0.005, f"{probe['name']}: oscillation {osc:.3%}"
        worst = max(worst, abs(mean))
    # `warpsph validate tank` scores the same run the same way, and passes it
    metrics = _metrics(tank)
    assert metrics["worst_mean_rel_error"] == pytest.approx(worst, rel=1e-9)
    assert metrics["pass"]
    assert tank["attrs"]["particles_outside"] == 0
    assert tank["attrs"]["wall_reflections"] == 0, f"{tank['attrs']['wall_reflections']} wall reflections"

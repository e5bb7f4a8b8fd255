"""What the free-drop wedge's hull-pressure spikes and early deceleration peak are (issue 31).

    python tools/wedge_spikes.py                       # run what is missing into /work/runs/spikes, then the table
    python tools/wedge_spikes.py --no-run              # only the table, from the runs already there
    python tools/wedge_spikes.py --runs-dir DIR --only r150_c120 --only r150_c240

Every run is `warpsph scene wedge15` over the slam (`parameters.gap=0.025`,
`parameters.after_impact=0.045`), particle frames at 2000 /s (for the particle diagnostics), no
USD, no plots; a run whose run.h5 exists with status "completed" is not run again. The variants
(RUNS) change one thing each against r150_c120 (150 /m, c0 = 120 m/s, the scene's defaults):
the sound speed (acoustic or not), a part-in-a-million change of rho0 (round-off: how much a
spike moves by chance), delta-SPH, particle shifting, no MLS re-initialisation, h/dx, the
artificial viscosity, the body boundary, MLS every 5 steps; the resolution (100, 250 /m);
delta-SPH in place of the MLS re-initialisation at 100, 150 and 250 /m; and the two remedies at
the contact line (docs/report.md, "The contact line"): delta-SPH's renormalised form with and
without MLS, and the artificial viscosity at the body (numerics.alpha_body_factor) with the
paper's ghosts and with body_contact = "touch". A run analysed replaces its row of the table; the
rows of runs not analysed in this invocation stay as they were measured.

Per run (tools/results/wedge_spikes.csv, and .md with the CPU and a legend of the columns):

* P1-P3 peaks, raw and through the centred moving average of 0.1 ms and 0.5 ms
  (warpsph.validation.signal.moving_average), and their times after impact; the MLM's
  (free_drop_theory(..., model="mlm") and mlm_sensor_pressure, interpolated onto the probe times
  tau = t - t_impact, 0 before impact) through the same filters. t_impact: the apex crossing the
  still surface (warpsph.validate._impact).
* Wetting: where the SPH wall-pressure peak runs along face 0 against Wagner's root c = k zeta
  (k = pi / (2 tan beta)) with the run's own apex depth zeta (median over 8-20 ms), and the apex
  depth at which each sensor's 0.1 ms peak comes against the depth at which Wagner's root reaches it.
  An MLM whose wetted width is that many times Wagner's (force coefficient scaled by the square)
  gives the deceleration peak and time that such a wetting alone would give.
* The P3 spike: its width at half height, the MLS cycle it sits in (steps since the last
  re-initialisation, what it rose within that cycle, what the next re-initialisation takes off),
  the Shepard face pressure at P3 beside the wall-bin value the sensor reads, the bin values
  around it, and from the nearest particle frame the particle nearest P3 (pressure, distance from
  the face, neighbours within 2 dx: about 12 in the bulk).
* The MLS sawtooth of the body acceleration: its mean over 5-20 ms after impact by the step's
  phase in the re-initialisation cycle; the drop at the re-initialisation over the mean.
* Deceleration (5 ms average, as warpsph validate): peak and time against the MLM, the curve RMS;
  the fluctuation of the 1 ms average about the 5 ms one (3-20 ms and 20-40 ms); dips of the
  1 ms average more than 3 m/s^2 below the 5 ms one; when the SPH wetted face reaches the chine.
"""
from __future__ import annotations

import argparse
import glob
import math
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from tables import cpu_model, markdown_table, read_table, update_table  # noqa: E402

from warpsph.io.hdf5 import read_probes  # noqa: E402
from warpsph.theory.wedge import _added_mass_free_drop, mlm_sensor_pressure, mlm_wedge, wagner_wetting_factor  # noqa: E402
from warpsph.validate import ACCEL_FILTER_S, _impact  # noqa: E402
from warpsph.validation.signal import moving_average  # noqa: E402
from warpsph.validation.wedge import fitted_peak_time, free_drop_metrics, free_drop_theory  # noqa: E402

RESULTS = Path(__file__).parent / "results"
DEFAULT_RUNS_DIR = Path("/work/runs/spikes")
COMMON = ["--set", "parameters.gap=0.025", "--set", "parameters.after_impact=0.045", "--set", "run.frame_rate=2000",
          "--no-usd", "--no-plots", "-q"]
# name, resolution, extra --set overrides
RUNS = [
    ("r100_c120", 100, []),
    ("r150_c120", 150, []),
    ("r250_c120", 250, []),
    ("r150_rho1e-6", 150, ["fluid.density=1000.001"]),
    ("r150_c180", 150, ["fluid.sound_speed=180"]),
    ("r150_c240", 150, ["fluid.sound_speed=240"]),
    ("r100_c240", 100, ["fluid.sound_speed=240"]),
    ("r250_c240", 250, ["fluid.sound_speed=240"]),
    ("r150_delta01", 150, ["numerics.delta=0.1"]),
    ("r150_shift3", 150, ["numerics.shifting=3"]),
    ("r150_noreinit", 150, ["numerics.reinit_every=0"]),
    ("r100_noreinit", 100, ["numerics.reinit_every=0"]),
    ("r150_h16", 150, ["numerics.h_over_dx=1.6"]),
    ("r150_alpha01", 150, ["numerics.alpha=0.1"]),
    ("r150_particles", 150, ["bodies.0.boundary=particles"]),
    ("r150_reinit5", 150, ["numerics.reinit_every=5"]),
    ("r100_delta01_noreinit", 100, ["numerics.delta=0.1", "numerics.reinit_every=0"]),
    ("r150_delta01_noreinit", 150, ["numerics.delta=0.1", "numerics.reinit_every=0"]),
    ("r250_delta01_noreinit", 250, ["numerics.delta=0.1", "numerics.reinit_every=0"]),
    # delta-SPH with the renormalised density gradients (numerics.delta_form, kernels/diffusion.py)
    ("r100_rdelta01", 100, ["numerics.delta=0.1", "numerics.delta_form=renormalised"]),
    ("r150_rdelta01", 150, ["numerics.delta=0.1", "numerics.delta_form=renormalised"]),
    ("r250_rdelta01", 250, ["numerics.delta=0.1", "numerics.delta_form=renormalised"]),
    ("r100_rdelta01_noreinit", 100, ["numerics.delta=0.1", "numerics.delta_form=renormalised", "numerics.reinit_every=0"]),
    ("r150_rdelta01_noreinit", 150, ["numerics.delta=0.1", "numerics.delta_form=renormalised", "numerics.reinit_every=0"]),
    ("r250_rdelta01_noreinit", 250, ["numerics.delta=0.1", "numerics.delta_form=renormalised", "numerics.reinit_every=0"]),
    ("r150_rdelta03", 150, ["numerics.delta=0.3", "numerics.delta_form=renormalised"]),
    ("r150_rdelta03_noreinit", 150, ["numerics.delta=0.3", "numerics.delta_form=renormalised", "numerics.reinit_every=0"]),
    # the artificial viscosity between the water and the body's ghosts only (numerics.alpha_body_factor)
    ("r150_abody3", 150, ["numerics.alpha_body_factor=3"]),
    ("r150_abody10", 150, ["numerics.alpha_body_factor=10"]),
    ("r150_abody5", 150, ["numerics.alpha_body_factor=5"]),
    ("r100_abody10", 100, ["numerics.alpha_body_factor=10"]),
    ("r250_abody10", 250, ["numerics.alpha_body_factor=10"]),
    ("r100_touch_abody10", 100, ["numerics.body_contact=touch", "numerics.alpha_body_factor=10"]),
    ("r150_touch_abody10", 150, ["numerics.body_contact=touch", "numerics.alpha_body_factor=10"]),
    ("r250_touch_abody10", 250, ["numerics.body_contact=touch", "numerics.alpha_body_factor=10"]),
    ("r150_touch_abody3", 150, ["numerics.body_contact=touch", "numerics.alpha_body_factor=3"]),
    ("r150_touch_abody5", 150, ["numerics.body_contact=touch", "numerics.alpha_body_factor=5"]),
    ("r150_touch", 150, ["numerics.body_contact=touch"]),
    # how far round-off alone moves the sensors: rho0 moved by parts in a million
    ("r100_rho1e-6", 100, ["fluid.density=1000.001"]),
    ("r150_rho2e-6", 150, ["fluid.density=1000.002"]),
    ("r150_rho-1e-6", 150, ["fluid.density=999.999"]),
    ("r250_rho1e-6", 250, ["fluid.density=1000.001"]),
]
WINDOWS = (0.0, 1.0e-4, 5.0e-4)  # s; 0: raw
WET_LEVEL = 2.0e3  # Pa: a wall bin counts as wetted above this (0.5 ms average)


def completed(run_dir: Path) -> bool:
    h5 = run_dir / "run.h5"
    if not h5.exists():
        return False
    try:
        with h5py.File(h5, "r") as f:
            status = f.attrs.get("status")
    except OSError:
        return False
    return (status.decode() if isinstance(status, bytes) else status) == "completed"


def ensure_run(runs_dir: Path, name: str, resolution: float, sets: list[str]) -> None:
    out = runs_dir / name
    if completed(out):
        return
    h5 = out / "run.h5"
    if h5.exists() and time.time() - h5.stat().st_mtime < 120.0:
        print(f"{name}: run.h5 written in the last two minutes, another process may be running it; skipped")
        return
    cmd = ["warpsph", "scene", "wedge15", "--resolution", str(resolution), *COMMON, "--out", str(out)]
    if out.exists():
        cmd.append("--overwrite")
    for s in sets:
        cmd += ["--set", s]
    print("running:", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def _peak(t, v, width):
    s = v if width == 0 else moving_average(t, v, width)
    i = int(np.nanargmax(s))
    return float(s[i]), i


def _half_width(p: np.ndarray, tau: np.ndarray, i: int) -> float:
    lo = hi = i
    while lo > 0 and p[lo - 1] > 0.5 * p[i]:
        lo -= 1
    while hi < p.size - 1 and p[hi + 1] > 0.5 * p[i]:
        hi += 1
    return float(tau[hi] - tau[lo])


def _reinit_phase(a: np.ndarray, every: int, mask: np.ndarray) -> int | None:
    """The sample phase (index mod `every`) of the first sample after a re-initialisation: where the
    mean jump from the sample before is largest (the acceleration drops there)."""
    if every <= 0:
        return None
    jumps = np.zeros(every)
    idx = np.arange(1, a.size)
    for p in range(every):
        sel = idx[(idx % every == p) & mask[1:]]
        jumps[p] = np.mean(a[sel - 1] - a[sel]) if sel.size else 0.0
    return int(np.argmax(jumps))


def _nearest_particle(run_dir: Path, t_target: float, point: np.ndarray, face_p0: np.ndarray,
                      face_t: np.ndarray, face_n: np.ndarray, dx: float, body_t: np.ndarray,
                      body_v: np.ndarray) -> dict:
    """From the particle frame nearest t_target: the particle nearest `point` (a face point in
    the world frame at the frame's time, built from the body position stored with the frame), and
    the contact line there: the particles within 1 dx of the face and 3 dx of `point` along it,
    their fastest normal velocity towards the face relative to the body (`body_v` at `body_t`)
    and the span of their pressures."""
    files = sorted(glob.glob(str(run_dir / "frames" / "*.h5")))
    if not files:
        return {}
    times = []
    for fn in files:
        with h5py.File(fn, "r") as f:
            times.append(float(f.attrs["time"]))
    k = int(np.argmin(np.abs(np.array(times) - t_target)))
    with h5py.File(files[k], "r") as f:
        x, p, v = f["position"][()], f["pressure"][()], f["velocity"][()]
        bp = f["body_position"][()][0]
    bv = np.array([np.interp(times[k], body_t, body_v[:, c]) for c in range(2)])
    pt = bp + point
    d = np.linalg.norm(x - pt, axis=1)
    j = int(np.argmin(d))
    normal_dist = float(np.dot(x[j] - (bp + face_p0), face_n))  # > 0 in the water (outward normal)
    along = float(np.dot(x[j] - (bp + face_p0), face_t))
    neighbours = int(np.sum(np.linalg.norm(x - x[j], axis=1) < 2.0 * dx)) - 1
    # a sheet running up the face ahead of P3: particles within 1.5 dx of the face, further along it
    rel = x - (bp + face_p0)
    on_face = (rel @ face_n < 1.5 * dx) & (rel @ face_n > -0.5 * dx)
    s_point = np.dot(point - face_p0, face_t)
    ahead = int(np.sum(on_face & (rel @ face_t > s_point + 0.5 * dx)))
    contact = (rel @ face_n < 1.0 * dx) & (rel @ face_n > -0.5 * dx) & (np.abs(rel @ face_t - s_point) < 3.0 * dx)
    out = {"frame_dt_ms": round(1e3 * (times[k] - t_target), 2), "particle_p_kPa": round(float(p[j]) / 1e3, 1),
           "particle_wall_dist_dx": round(normal_dist / dx, 2), "particle_s_m": round(along, 4),
           "particle_neighbours_2dx": neighbours, "particles_on_face_ahead": ahead,
           "contact_particles": int(contact.sum())}
    if contact.any():
        out["contact_vn_min_mps"] = round(float(np.min((v[contact] - bv) @ face_n)), 2)
        out["contact_p_span_kPa"] = f"{p[contact].min() / 1e3:.0f} to {p[contact].max() / 1e3:.0f}"
    return out


def analyse(run_dir: Path) -> dict:
    data = read_probes(run_dir / "run.h5")
    attrs, scene, probes = data["attrs"], data["attrs"]["scene"], data["probes"]
    (spec,) = scene["bodies"]
    body = data["bodies"][spec["name"]]
    num, fluid = scene["numerics"], scene["fluid"]
    rho, g, depth, beta, beam, mass = fluid["density"], num["gravity"], fluid["depth"], spec["deadrise"], spec["beam"], spec["mass"]
    dx = 1.0 / num["resolution"]
    t_imp, v_imp = _impact(body, depth)
    t = body["time"]
    tau = t - t_imp
    tp = probes["time"]
    taup = tp - t_imp
    dt_med = float(np.median(np.diff(t)))
    every = int(num["reinit_every"])
    row = {"run": run_dir.name, "resolution": num["resolution"], "c0": fluid["sound_speed"], "delta": num["delta"],
           "shifting": num["shifting"], "reinit_every": every, "alpha": num["alpha"], "h_over_dx": num["h_over_dx"],
           "boundary": spec.get("boundary", ""), "steps": attrs.get("steps"),
           "wall_time_s": round(float(attrs.get("wall_time_s", float("nan"))), 1),
           "dt_us": round(1e6 * dt_med, 2), "t_impact_ms": round(1e3 * t_imp, 3), "v_impact": round(v_imp, 4)}
    mlm = free_drop_theory(beta, mass, v_imp, beam, rho, g, model="mlm")
    k_w = wagner_wetting_factor(beta)
    cosb = math.cos(math.radians(beta))
    zeta = depth - body["position"][:, 1]

    # sensor peaks against the MLM through the same filters
    for s in spec["sensors"]:
        name, dist = s["name"], s["distance"]
        series = probes[name]
        p_mlm = np.interp(taup, mlm.t, mlm_sensor_pressure(dist, beta, mlm, rho), left=0.0, right=0.0)
        for w in WINDOWS:
            tag = "raw" if w == 0 else f"f{w * 1e4:02.0f}"  # f01 = 0.1 ms, f05 = 0.5 ms
            pk, i = _peak(tp, series, w)
            pm, j = _peak(tp, p_mlm, w)
            row[f"{name}_{tag}_kPa"] = round(pk / 1e3, 1)
            row[f"{name}_{tag}_ms"] = round(1e3 * taup[i], 2)
            row[f"{name}_mlm_{tag}_kPa"] = round(pm / 1e3, 1)
            row[f"{name}_mlm_{tag}_ms"] = round(1e3 * taup[j], 2)
            if w > 0:
                row[f"{name}_err_{tag}"] = round(pk / pm - 1.0, 3)  # against the MLM, like with like
        _, i01 = _peak(tp, series, 1e-4)
        zeta_w = dist * cosb / k_w  # Wagner's root reaches the sensor at this apex depth
        row[f"{name}_zetaW_over_zeta"] = round(zeta_w / float(np.interp(tp[i01], t, zeta)), 3)

    # where the wall-pressure peak runs along face 0, against Wagner's root
    f0 = body["wall_face_index"] == 0
    s_bins, wall = body["wall_s"][f0], body["wall_pressure"][:, f0]
    ratios = []
    for ms in np.arange(8.0, 20.5, 1.0):
        i = int(np.argmin(np.abs(tau - 1e-3 * ms)))
        sel = (t > t[i] - 2.5e-4) & (t < t[i] + 2.5e-4)
        prof = wall[sel].mean(axis=0)
        ratios.append(s_bins[int(np.argmax(prof))] / (k_w * zeta[i] / cosb))
    wet_ratio = float(np.median(ratios))
    row["root_over_wagner_8_20ms"] = round(wet_ratio, 3)
    # the chine: first time the last bin of face 0 is wetted (0.5 ms average)
    last = moving_average(t, wall[:, -1], 5e-4)
    hit = np.flatnonzero((tau > 0) & (last > WET_LEVEL))
    row["t_wet_chine_ms"] = round(1e3 * tau[hit[0]], 1) if hit.size else ""
    row["t_chine_mlm_ms"] = round(1e3 * mlm.t_chine, 1)
    # first force before impact
    first = np.flatnonzero(np.abs(body["force"][:, 1]) > 1.0)
    row["t_first_force_ms"] = round(1e3 * tau[first[0]], 2) if first.size else ""

    # the P3 spike
    p3 = probes["P3"]
    i = int(np.argmax(p3))
    row["P3_fwhm_ms"] = round(1e3 * _half_width(p3, taup, i), 3)
    accel = body["acceleration"][:, 1]  # y up: > 0 slows the fall
    mask = (tau > 5e-3) & (tau < 20e-3)
    phase0 = _reinit_phase(accel, every, mask)
    if phase0 is not None and tp.size == t.size:
        since = (i - phase0) % every  # steps since the last re-initialisation
        start = i - since
        nxt = start + every
        row["P3_peak_steps_since_reinit"] = since
        row["P3_rise_in_cycle_kPa"] = round((p3[i] - p3[start]) / 1e3, 1)
        row["P3_drop_at_next_reinit_kPa"] = round((p3[nxt - 1] - p3[nxt]) / 1e3, 1) if nxt < p3.size else ""
        ph = np.arange(t.size) % every
        by_phase = np.array([accel[mask & (ph == (phase0 + q) % every)].mean() for q in range(every)])
        row["accel_saw_after_reinit"] = round(float(by_phase[0]), 2)
        row["accel_saw_before_reinit"] = round(float(by_phase[-1]), 2)
        row["accel_saw_drop_over_mean"] = round(float((by_phase[-1] - by_phase[0]) / by_phase.mean()), 3)
        row["reinit_period_ms"] = round(1e3 * every * dt_med, 3)
        for name in ("P1", "P2", "P3"):  # the same for the sensors, over the samples above 5 kPa
            ps = probes[name]
            wet = (taup > 0) & (ps > 5e3)
            if wet.sum() > 4 * every:
                bp = np.array([ps[wet & (ph == (phase0 + q) % every)].mean() for q in range(every)])
                row[f"{name}_saw_drop_over_mean"] = round(float((bp[-1] - bp[0]) / bp.mean()), 3)
    ff0 = body["face_index"] == 0
    shep = np.interp(0.22, body["face_s"][ff0], body["face_pressure"][i][ff0])
    row["P3_shepard_at_peak_kPa"] = round(float(shep) / 1e3, 1)
    row["P3_shepard_max_kPa"] = round(float(np.max([np.interp(0.22, body["face_s"][ff0], r[ff0])
                                                     for r in body["face_pressure"]])) / 1e3, 1)
    near = np.flatnonzero(np.abs(s_bins - 0.22) < 2.0 * dx)
    row["P3_bins_at_peak_kPa"] = " ".join(f"{v / 1e3:.0f}" for v in wall[i, near])
    verts = body["vertices"]
    e = verts[1] - verts[0]
    length = float(np.linalg.norm(e))
    e = e / length
    n = np.array([e[1], -e[0]])  # outward normal of a counter-clockwise face: the water side
    row.update(_nearest_particle(run_dir, tp[i], verts[0] + 0.22 * e, verts[0], e, n, dx, t, body["velocity"]))

    # deceleration
    a5 = moving_average(t, accel, ACCEL_FILTER_S)
    fd = free_drop_metrics(t, a5, beta, mass, v_imp, beam, rho, g, t_imp, acceleration_positive_down=False,
                           unfiltered=accel)["mlm"]
    row["decel_peak_rel_mlm"] = round(fd["peak_deceleration_rel_error"], 3)
    row["decel_t_peak_rel_mlm"] = round(fd["t_peak_rel_error"], 3)
    row["decel_curve_rms_mlm"] = round(fd["curve_rms_rel"], 3)
    # the rise: when the 5 ms average first reaches 50 % and 80 % of the MLM's peak, against the MLM
    th_tau, th_dec = np.asarray(mlm.t), -np.asarray(mlm.acceleration)
    for frac in (0.5, 0.8):
        lvl = frac * mlm.peak_deceleration
        hit_s = np.flatnonzero((tau > 0) & (a5 >= lvl))
        hit_t = np.flatnonzero(th_dec >= lvl)
        row[f"decel_t{frac * 100:.0f}_lead_ms"] = (round(1e3 * (th_tau[hit_t[0]] - tau[hit_s[0]]), 2)
                                                    if hit_s.size and hit_t.size else "")
    # the curve RMS (5 ms average - MLM, over the MLM's peak) split where the SPH wetted face reaches the chine
    if hit.size:
        t_sep = tau[hit[0]]
        th_on = np.interp(tau, th_tau, th_dec)
        for lab, sel in (("before", (tau >= 0) & (tau < t_sep)), ("after", (tau >= t_sep) & (tau <= mlm.t_chine))):
            row[f"decel_rms_{lab}_chine_wet"] = (round(float(np.sqrt(np.mean((a5[sel] - th_on[sel]) ** 2)))
                                                       / mlm.peak_deceleration, 3) if sel.any() else "")
    # an MLM whose wetted width is wet_ratio times Wagner's
    co = mlm_wedge(beta)
    scaled = _added_mass_free_drop(mass, v_imp, beam, rho, g, k_w * wet_ratio, co.force_coefficient * wet_ratio ** 2,
                                   co.added_mass_coefficient, mlm.t[1] - mlm.t[0], 20_000_000, {})
    th_t = fitted_peak_time(np.asarray(mlm.t), -np.asarray(mlm.acceleration), mlm.t_chine)
    sc_t = fitted_peak_time(np.asarray(scaled.t), -np.asarray(scaled.acceleration), scaled.t_chine)
    for frac in (0.5,):
        lvl = frac * mlm.peak_deceleration
        hit_w = np.flatnonzero(-np.asarray(scaled.acceleration) >= lvl)
        hit_t = np.flatnonzero(-np.asarray(mlm.acceleration) >= lvl)
        row["mlm_wider_t50_lead_ms"] = (round(1e3 * (mlm.t[hit_t[0]] - scaled.t[hit_w[0]]), 2)
                                        if hit_w.size and hit_t.size else "")
    row["mlm_wider_peak_rel"] = round(scaled.peak_deceleration / mlm.peak_deceleration - 1.0, 3)
    row["mlm_wider_t_peak_rel"] = round(sc_t / th_t - 1.0, 3)
    grid = np.arange(0.0, 40.0, 0.02) * 1e-3
    a1g = moving_average(t, accel, 1e-3, at=grid + t_imp)
    a5g = moving_average(t, accel, ACCEL_FILTER_S, at=grid + t_imp)
    r = a1g - a5g
    row["decel_fluct_3_20ms"] = round(float(np.std(r[(grid > 3e-3) & (grid < 20e-3)])), 2)
    row["decel_fluct_20_40ms"] = round(float(np.std(r[grid >= 20e-3])), 2)
    # the raw acceleration's strongest line above 1.5 kHz (detrended by a 2 ms average, 5-25 ms after
    # impact) beside the MLS re-initialisation frequency and the acoustic times depth/c0, 2c/c0
    tu = np.arange(5e-3, 25e-3, 5e-6) + t_imp
    wig = np.interp(tu, t, accel) - moving_average(t, accel, 2e-3, at=tu)
    spec_ = np.abs(np.fft.rfft((wig - wig.mean()) * np.hanning(wig.size), n=2 ** 17))
    freq = np.fft.rfftfreq(2 ** 17, 5e-6)
    band = (freq > 1500.0) & (freq < 8000.0)
    row["accel_ring_hz"] = round(float(freq[band][np.argmax(spec_[band])]))
    row["reinit_hz"] = round(1.0 / (every * dt_med)) if every > 0 else ""
    row["depth_over_c0_ms"] = round(1e3 * depth / fluid["sound_speed"], 2)
    c_peak = k_w * float(np.interp(mlm.t_peak, tau, zeta))
    row["wetted_width_over_c0_ms"] = round(1e3 * 2.0 * c_peak / fluid["sound_speed"], 2)
    dips = [q for q in range(1, r.size - 1) if r[q] <= r[q - 1] and r[q] < r[q + 1] and r[q] < -3.0]
    kept = []
    for q in sorted(dips, key=lambda q: r[q]):  # the deepest first, 0.8 ms apart
        if all(abs(q - p) > 40 for p in kept):
            kept.append(q)
    row["decel_dips_ms"] = " ".join(f"{1e3 * grid[q]:.1f}({r[q]:.0f})" for q in sorted(kept))
    return row


PEAK_COLUMNS = ["run"] + [f"{p}_{tag}" for p in ("P1", "P2", "P3") for tag in ("raw", "f01", "f05")]


def _peak_rows(rows: list[dict]) -> list[dict]:
    out = []
    for r in rows:
        o = {"run": r["run"]}
        for p in ("P1", "P2", "P3"):
            for tag in ("raw", "f01", "f05"):
                o[f"{p}_{tag}"] = (f"{r[f'{p}_{tag}_kPa']} @ {r[f'{p}_{tag}_ms']} "
                                   f"(MLM {r[f'{p}_mlm_{tag}_kPa']} @ {r[f'{p}_mlm_{tag}_ms']})")
        out.append(o)
    return out


DIAG_GROUPS = {
    "Wetting: where the SPH root is": [
        "run", "root_over_wagner_8_20ms", "P2_zetaW_over_zeta", "P3_zetaW_over_zeta",
        "t_wet_chine_ms", "t_chine_mlm_ms", "t_first_force_ms"],
    "The P3 spike": [
        "run", "P3_fwhm_ms", "P3_peak_steps_since_reinit", "P3_rise_in_cycle_kPa", "P3_drop_at_next_reinit_kPa",
        "P3_shepard_at_peak_kPa", "P3_shepard_max_kPa", "P3_bins_at_peak_kPa", "particle_p_kPa",
        "particle_wall_dist_dx", "particle_neighbours_2dx", "particles_on_face_ahead", "contact_particles",
        "contact_vn_min_mps", "contact_p_span_kPa", "frame_dt_ms"],
    "The MLS sawtooth and the ringing": [
        "run", "reinit_period_ms", "accel_saw_after_reinit", "accel_saw_before_reinit", "accel_saw_drop_over_mean",
        "P1_saw_drop_over_mean", "P2_saw_drop_over_mean", "P3_saw_drop_over_mean", "accel_ring_hz", "reinit_hz",
        "depth_over_c0_ms", "wetted_width_over_c0_ms"],
    "Deceleration against the MLM": [
        "run", "decel_peak_rel_mlm", "decel_t_peak_rel_mlm", "decel_curve_rms_mlm", "decel_rms_before_chine_wet",
        "decel_rms_after_chine_wet", "decel_t50_lead_ms", "decel_t80_lead_ms", "mlm_wider_t50_lead_ms",
        "mlm_wider_peak_rel", "mlm_wider_t_peak_rel", "decel_fluct_3_20ms", "decel_fluct_20_40ms", "decel_dips_ms"],
}

LEGEND = """Columns (times in ms after impact, pressures in kPa; MLM: the modified Logvinovich model through
the same filter, on the probe times):

* `Pn_raw`, `Pn_f01`, `Pn_f05`: the sensor's peak raw, through a 0.1 ms and a 0.5 ms centred moving
  average, `value @ time (MLM value @ time)`; in the CSV `Pn_err_f01`, `Pn_err_f05`: the filtered
  peak over the MLM's through the same filter, less 1 (rows of the earlier session lack them).
* `root_over_wagner_8_20ms`: where the wall-pressure peak is along face 0 over Wagner's root
  s = k zeta / cos(beta) at the run's own apex depth (median of 8-20 ms). `Pn_zetaW_over_zeta`: the apex
  depth at which Wagner's root reaches the sensor over the run's apex depth at the sensor's 0.1 ms
  peak (> 1: the water got there at a shallower depth; P1's, in the CSV, is not meaningful: P1 is
  2-5 dx from the apex). `t_wet_chine_ms`: the last dx of face 0 first
  above 2 kPa (0.5 ms average); `t_chine_mlm_ms`: the MLM's (Wagner's) chine wetting.
  `t_first_force_ms`: first body force above 1 N/m (before impact: < 0).
* `P3_fwhm_ms`: the raw P3 peak's width at half height; `P3_peak_steps_since_reinit`: steps since the
  last MLS re-initialisation at the raw peak (of `reinit_every`); `P3_rise_in_cycle_kPa`: what P3 rose
  from the cycle's first step to the peak; `P3_drop_at_next_reinit_kPa`: what the next
  re-initialisation takes off. `P3_shepard_at_peak_kPa`: the Shepard-interpolated face pressure at P3
  at that sample (the sensor reads the wall bins); `P3_bins_at_peak_kPa`: the wall bins within 2 dx.
  `particle_*`: the particle nearest P3 in the particle frame nearest the peak (`frame_dt_ms` off):
  its pressure, its distance from the face in dx, its neighbours within 2 dx (about 12 in the bulk);
  `particles_on_face_ahead`: particles within 1.5 dx of face 0 further along it than P3 (a sheet ahead).
  `contact_*`: in the same frame, the particles within 1 dx of the face and 3 dx of P3 along it: how
  many, their most negative normal velocity relative to the body [m/s] (< 0: towards the face) and
  the range of their pressures.
* `accel_saw_*`: body acceleration [m/s^2] (y up) averaged over 5-20 ms by phase in the MLS cycle:
  the first step after a re-initialisation, the last before one, and the drop over the mean;
  `Pn_saw_drop_over_mean`: the same drop of the sensor, over its samples above 5 kPa.
* `decel_*_rel_mlm`, `decel_curve_rms_mlm`: the 5 ms-averaged deceleration against the MLM as in
  `warpsph validate`; `decel_rms_before/after_chine_wet`: the same RMS over impact to `t_wet_chine_ms`
  and from there to the MLM's chine wetting; `decel_t50/t80_lead_ms`: how much earlier than the MLM the
  5 ms average first reaches 50 % / 80 % of the MLM's peak. `mlm_wider_*`: the same for an MLM whose wetted width is
  `root_over_wagner_8_20ms` times Wagner's (force coefficient scaled by its square), against the MLM,
  and how much earlier it reaches 50 % of the MLM's peak (`mlm_wider_t50_lead_ms`).
  `decel_fluct_*`: RMS of the 1 ms average about the 5 ms average [m/s^2]; `decel_dips_ms`: dips of
  the 1 ms average more than 3 m/s^2 below the 5 ms average, `time(depth)`. `accel_ring_hz`: the
  strongest line of the raw acceleration above 1.5 kHz (5-25 ms, less a 2 ms average), beside the MLS
  re-initialisation frequency `reinit_hz` and the acoustic times `depth_over_c0_ms` and
  `wetted_width_over_c0_ms` (2 c / c0 with Wagner's c at the MLM's peak time).
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs-dir", type=Path, default=DEFAULT_RUNS_DIR)
    ap.add_argument("--no-run", action="store_true", help="only analyse the completed runs already there")
    ap.add_argument("--only", action="append", help="a run name of RUNS (repeatable)")
    ap.add_argument("--out", type=Path, default=RESULTS / "wedge_spikes", help="table path without suffix")
    args = ap.parse_args(argv)
    chosen = [r for r in RUNS if not args.only or r[0] in args.only]
    rows = []
    for name, resolution, sets in chosen:
        if not args.no_run:
            ensure_run(args.runs_dir, name, resolution, sets)
        if completed(args.runs_dir / name):
            rows.append(analyse(args.runs_dir / name))
            print(name, "analysed", flush=True)
        else:
            print(name, "missing, skipped", flush=True)
    if not rows:
        print("no completed runs", file=sys.stderr)
        return 1
    cpu = cpu_model()
    for row in rows:
        row["cpu"] = cpu
    # a run analysed now replaces its row; the rows of runs not analysed now stay as measured
    update_table(rows, Path(f"{args.out}.csv"), key=("run",))
    _columns, rows = read_table(Path(f"{args.out}.csv"))
    order = {name: k for k, (name, _r, _s) in enumerate(RUNS)}
    rows.sort(key=lambda r: order.get(r["run"], len(order)))
    chosen = [r for r in RUNS if r[0] in {row["run"] for row in rows}]
    md = ["# Free-drop wedge15: what the hull-pressure spikes and the early deceleration peak are (issue 31)\n",
          f"`python tools/wedge_spikes.py` (runs in `{args.runs_dir}`): `warpsph scene wedge15 --resolution R "
          + " ".join(COMMON) + "` plus each run's `--set`; two threads, the CPU in each row of the CSV "
          "(rows without one: AMD EPYC, an earlier session; the `contact_*` columns are newer than those rows).\n",
          "Runs: " + "; ".join(f"`{n}`: {r} /m" + (", " + ", ".join(f"`{s}`" for s in sets) if sets else "")
                               for n, r, sets in chosen) + ".\n",
          "## Sensor peaks against the MLM\n", markdown_table(_peak_rows(rows), PEAK_COLUMNS),
          *[part for title, cols in DIAG_GROUPS.items()
            for part in (f"\n## {title}\n", markdown_table(rows, cols))],
          "\n", LEGEND]
    Path(f"{args.out}.md").write_text("\n".join(md))
    print(f"wrote {args.out}.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())

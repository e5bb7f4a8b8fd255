"""Dam-break validation metrics: fed the reference curves themselves they must report ~zero error;
perturbed copies must give back the perturbation; each MARIN criterion (issue item 11) must pass
and fail on synthetic series, and the reported-only rows never decide `pass`; missing data must
fail clearly."""

import json
import math

import numpy as np
import pytest

from warpsph.validation import dambreak as vd
from warpsph.validation.reference import load_csv

H = 0.6
G = 9.81
RHO = 1000.0
A_MM = 2.25 * 0.0254  # Martin & Moyce column width, 2.25 in


def _marin_probes(source=vd.BUCHNER_P1, t_shift=0.0, p_scale=1.0):
    """A fake MARIN run made of reference curves: (time [s], probes in SI units)."""
    t_star = np.arange(0.0, 8.0, 0.001)
    t_ref, p_ref = vd.reference_curve(source, "t_star", "P_star")  # sorted: digitised curves double back
    probes = {"p_wall_016": p_scale * np.interp(t_star - t_shift, t_ref, p_ref) * RHO * G * H}
    p2 = load_csv(vd.BUCHNER_P2)
    probes["p_wall_058"] = np.interp(t_star, p2["t_star"], p2["P_star"]) * RHO * G * H
    for key, (_, fname) in vd.ZHOU_GAUGES.items():
        gauge = load_csv(fname)
        probes[key] = np.interp(t_star, gauge["t_star"], gauge["h_over_H"]) * H
    return t_star / math.sqrt(G / H), probes


def _mm_run(n2, shift_T=0.0):
    """A fake column collapse made of the MM tables (front lagging by shift_T in T)."""
    files = vd.MM_FILES[n2]
    front, resid = load_csv(files["front"]), load_csv(files["residual"])
    T_tab = np.concatenate(([0.0], front["T"]))
    Z_tab = np.concatenate(([1.0], front["Z"]))
    tau_tab = np.concatenate(([0.0], resid["tau"]))
    H_tab = np.concatenate(([1.0], resid["H"]))
    scale = math.sqrt(G / A_MM)
    t = np.linspace(0.0, 8.0 / scale, 8001)
    front_x = np.interp(math.sqrt(n2) * t * scale - shift_T, T_tab, Z_tab) * A_MM
    height = np.interp(t * scale, tau_tab, H_tab) * n2 * A_MM
    return t, front_x, height


def test_buchner_curve_as_simulation_has_zero_error_but_misses_the_isph_profile():
    metrics = vd.zhou_metrics(*_marin_probes(), H, RHO, G)
    json.dumps(metrics, allow_nan=False)  # strictly JSON-serialisable
    b = "buchner2002"
    assert abs(metrics["first_impact_tstar"][b]["error"]) < 1e-3
    assert abs(metrics["first_peak_Pstar"][b]["error"]) < 1e-3
    assert abs(metrics["plateau_mean_Pstar"][b]["error"]) < 1e-4
    assert metrics["criteria"]["first_impact_vs_buchner2002"] is True
    # matching the experiment's plateau is no pass: the profile is scored against the ISPH, whose
    # mean at 0.16 m is 0.30, and the run has no lower sensors
    assert metrics["decourcy2024_ISPH_profile"]["p_wall_016"]["mean_check"]["pass"] is False
    assert metrics["criteria"]["isph_mean_p_wall_y006mm"] is False
    assert metrics["pass"] is False
    # Digitised reference: raw maximum P* = 0.687 at t* = 2.774; its 0.05 t* average peaks at 0.684.
    assert metrics["first_peak_Pstar"][b]["reference"] == pytest.approx(0.684, abs=1e-3)
    assert metrics["simulated"]["peak_Pstar_unfiltered"] == pytest.approx(0.687, abs=1e-3)
    assert metrics["first_peak_tstar"][b] == pytest.approx(2.774, abs=0.01)
    assert set(metrics["marrone2011_deltaSPH"]) == {"H40", "H80", "H320"}
    for gauge in metrics["gauges"].values():
        assert abs(gauge["arrival_tstar"]["error"]) < 5e-3
        assert gauge["rms_h_over_H"] < 1e-3
    upper = metrics["upper_sensor"]["peak_Pstar"]
    assert abs(upper["error"]) < 1e-3 and upper["pass"] is None


def test_centred_sensor_curve_is_scored_against_the_isph_solution_at_its_height():
    """Fed De Courcy's ISPH curve, the nominal sensor matches it (RMS ~0) and misses Buchner's
    plateau by what separates the two references; fed Buchner's, the other way round."""
    as_isph = vd.zhou_metrics(*_marin_probes(source=vd.DECOURCY_P4), H, RHO, G)
    as_exp = vd.zhou_metrics(*_marin_probes(), H, RHO, G)
    isph_vs_exp = as_isph["centred_sensor_curve_rms_Pstar"]["vs_buchner2002"]
    isph_vs_isph = as_isph["decourcy2024_ISPH_profile"]["p_wall_016"]["rms_Pstar"]
    exp_vs_exp = as_exp["centred_sensor_curve_rms_Pstar"]["vs_buchner2002"]
    exp_vs_isph = as_exp["decourcy2024_ISPH_profile"]["p_wall_016"]["rms_Pstar"]
    assert isph_vs_isph < 2e-3 and exp_vs_exp < 2e-3
    # symmetric: the same distance between the two references either way
    assert isph_vs_exp == pytest.approx(exp_vs_isph, rel=0.02)
    assert isph_vs_exp > 0.2
    # (0.6 % apart: the digitised curve doubles back 48 times, and sampling its sorted zigzag
    # every 0.001 t* does not reproduce every jump)
    assert as_isph["decourcy2024_ISPH_H400_y160mm"]["plateau_mean_Pstar"] == pytest.approx(
        as_isph["simulated"]["plateau_mean_Pstar"], rel=0.01)
    # the converged ISPH itself crosses P* = 0.05 at the nominal height 0.29 t* after Buchner
    assert as_isph["first_impact_tstar"]["buchner2002"]["error"] == pytest.approx(0.29, abs=0.01)
    assert as_isph["criteria"]["first_impact_vs_buchner2002"] is False


def test_wall_profile_is_scored_against_the_isph_at_every_height(tmp_path):
    """Each lower sensor fed De Courcy's curve at its height scores RMS ~0; fed the curve of the
    next height up, it scores what separates the two."""
    t, probes = _marin_probes(source=vd.DECOURCY_P4)
    t_star = t * math.sqrt(G / H)
    keys = list(vd.DECOURCY_SENSORS)
    for key in keys[:-1]:
        t_ref, p_ref = vd.reference_curve(vd.DECOURCY_SENSORS[key][1], "t_star", "P_star")
        probes[key] = np.interp(t_star, t_ref, p_ref) * RHO * G * H
    profile = vd.zhou_metrics(t, probes, H, RHO, G)["decourcy2024_ISPH_profile"]
    assert set(profile) == set(keys)
    for key, entry in profile.items():
        assert entry["rms_Pstar"] < 5e-3 and entry["rms_Pstar_filtered"] < 5e-3, (key, entry)
        assert entry["mean_Pstar_simulated"] == pytest.approx(entry["mean_Pstar_isph"], rel=0.01)
    # the pressure falls with height on the plateau: 6 mm > 30 mm > 60 mm > 160 mm
    means = [profile[k]["mean_Pstar_isph"] for k in keys]
    assert all(a > b for a, b in zip(means, means[1:]))
    probes["p_wall_y060mm"] = probes["p_wall_016"]
    shifted = vd.zhou_metrics(t, probes, H, RHO, G)["decourcy2024_ISPH_profile"]["p_wall_y060mm"]
    assert shifted["rms_Pstar"] > 0.3 and shifted["rms_Pstar_filtered"] > 0.3
    assert vd.plot_isph_profile(t, probes, H, tmp_path / "isph.png").stat().st_size > 1000


# --- the criteria of issue item 11, on synthetic series built from the ISPH curves --------------
PROFILE_KEYS = list(vd.DECOURCY_SENSORS)
BUCHNER_IMPACT = 2.459  # t*, Buchner's first crossing of P* = 0.05 after the Ritter gate
RIPPLE_PERIOD = 0.2  # t*: longer than the 0.05 t* average, so most of it survives the filter


def _profile_run(impact_shift=0.0, precursor=True, scale=None, ripple=None):
    """A fake run that is the converged ISPH at all four heights. The ISPH's own nominal sensor
    crosses the impact threshold 0.29 t* after Buchner's, so a short P* = 0.1 precursor puts the
    crossing at Buchner's impact + impact_shift (it ends before the scored window unless shifted
    into it). scale: {sensor: factor}; ripple: {sensor: amplitude of a zero-mean sine of period
    RIPPLE_PERIOD over the window t* 2.5-5.5, 15 whole periods}."""
    t_star = np.arange(0.0, 8.0, 0.001)
    probes = {}
    for key, (_, fname) in vd.DECOURCY_SENSORS.items():
        p = np.interp(t_star, *vd.reference_curve(fname, "t_star", "P_star")) * (scale or {}).get(key, 1.0)
        window = (t_star >= vd.DECOURCY_WINDOW[0]) & (t_star <= vd.DECOURCY_WINDOW[1])
        p += window * (ripple or {}).get(key, 0.0) * np.sin(2 * np.pi * (t_star - vd.DECOURCY_WINDOW[0]) / RIPPLE_PERIOD)
        probes[key] = p * RHO * G * H
    if precursor:
        start = BUCHNER_IMPACT + impact_shift
        probes["p_wall_016"] += ((t_star >= start) & (t_star < start + 0.035)) * 0.1 * RHO * G * H
    return t_star / math.sqrt(G / H), probes


def _score(run, resolution_per_H=80.0):
    return vd.zhou_metrics(*run, H, RHO, G, resolution_per_H=resolution_per_H)


def test_isph_profile_run_meets_every_criterion():
    metrics = _score(_profile_run())
    json.dumps(metrics, allow_nan=False)
    expected = {"first_impact_vs_buchner2002"} | {f"isph_{what}_{key}" for key in PROFILE_KEYS
                                                  for what in ("mean", "rms_filtered")}
    assert set(metrics["criteria"]) == expected
    assert all(metrics["criteria"].values()) and metrics["pass"] is True
    for entry in metrics["decourcy2024_ISPH_profile"].values():
        assert entry["mean_check"]["role"] == "criterion" and entry["rms_filtered_check"]["role"] == "criterion"


@pytest.mark.parametrize("shift,ok", [(0.1, True), (-0.1, True), (0.2, False), (-0.2, False)])
def test_first_impact_criterion_against_buchner(shift, ok):
    metrics = _score(_profile_run(impact_shift=shift))
    entry = metrics["first_impact_tstar"]["buchner2002"]
    assert entry["error"] == pytest.approx(shift, abs=2e-3)
    assert entry["role"] == "criterion" and entry["tolerance"] == vd.TOL_IMPACT
    assert metrics["criteria"]["first_impact_vs_buchner2002"] is ok and metrics["pass"] is ok


def test_the_isph_alone_fails_the_impact_criterion():
    metrics = _score(_profile_run(precursor=False))
    assert metrics["criteria"]["first_impact_vs_buchner2002"] is False and metrics["pass"] is False


@pytest.mark.parametrize("key", PROFILE_KEYS)
@pytest.mark.parametrize("factor,ok", [(1.08, True), (0.92, True), (1.12, False), (0.88, False)])
def test_isph_mean_criterion_at_each_height(key, factor, ok):
    # at 40 per H the RMS bound is only reported, so the mean alone decides (a 12 % scaling of the
    # 6 mm curve would break the RMS bound too)
    metrics = _score(_profile_run(scale={key: factor}), resolution_per_H=40.0)
    check = metrics["decourcy2024_ISPH_profile"][key]["mean_check"]
    assert check["error"] == pytest.approx(factor - 1, abs=0.01)
    assert metrics["criteria"][f"isph_mean_{key}"] is ok and metrics["pass"] is ok


@pytest.mark.parametrize("key", PROFILE_KEYS)
@pytest.mark.parametrize("amplitude,ok", [(0.05, True), (0.1, False)])
def test_isph_rms_criterion_at_each_height(key, amplitude, ok):
    # a sine of period 0.2 t* keeps 0.9 of its amplitude through the 0.05 t* average: RMS 0.64 A
    metrics = _score(_profile_run(ripple={key: amplitude}))
    entry = metrics["decourcy2024_ISPH_profile"][key]
    assert entry["rms_Pstar_filtered"] == pytest.approx(0.64 * amplitude, abs=0.006)
    assert entry["mean_check"]["pass"] is True  # zero-mean over the window: only the RMS moves
    assert metrics["criteria"][f"isph_rms_filtered_{key}"] is ok and metrics["pass"] is ok


@pytest.mark.parametrize("resolution,applies", [(40.0, False), (79.0, False), (80.0, True), (160.0, True),
                                                (None, True)])
def test_rms_bound_applies_at_80_per_H_and_is_reported_below(resolution, applies):
    metrics = _score(_profile_run(ripple={"p_wall_y030mm": 0.1}), resolution_per_H=resolution)
    check = metrics["decourcy2024_ISPH_profile"]["p_wall_y030mm"]["rms_filtered_check"]
    assert check["within_bound"] is False and check["tolerance"] == vd.TOL_ISPH_RMS_FILTERED
    assert ("isph_rms_filtered_p_wall_y030mm" in metrics["criteria"]) is applies
    if applies:
        assert check["role"] == "criterion" and check["pass"] is False and metrics["pass"] is False
    else:
        assert check["role"] == "reported" and check["pass"] is None and metrics["pass"] is True
        assert "80 per H" in check["reason"]


def test_reported_rows_never_flip_pass():
    """Buchner's peak and plateau, Zhou's impact and the top-edge face are reported with their
    deviation and reason: far off, they leave a passing run passing."""
    t, probes = _profile_run()
    probes[vd.SENSOR_TOP_AT_016] = 3.0 * probes["p_wall_016"]
    metrics = _score((t, probes))
    assert metrics["pass"] is True
    for key in ("first_peak_Pstar", "plateau_mean_Pstar"):
        for entry in metrics[key].values():
            assert entry["role"] == "reported" and entry["pass"] is None and entry["error"] < -0.3
    plateau = metrics["plateau_mean_Pstar"]["buchner2002"]
    assert plateau["error"] == pytest.approx(0.3526 / 0.5437 - 1, abs=0.01)
    assert "the converged ISPH misses the experiment's plateau" in plateau["reason"]
    assert "it gives 0.35" in plateau["reason"]
    assert "it gives 0.39" in metrics["first_peak_Pstar"]["buchner2002"]["reason"]
    assert metrics["first_impact_tstar"]["zhou1999"]["role"] == "reported"
    top = metrics["sensor_top_at_016"]
    assert all(entry["pass"] is None and entry["role"] == "reported"
               for key in vd.SENSOR_METRICS for entry in top[key].values())
    assert top["plateau_mean_Pstar"]["buchner2002"]["error"] > 0.5


def test_a_missing_profile_sensor_fails_its_criteria():
    t, probes = _profile_run()
    del probes["p_wall_y030mm"]
    metrics = _score((t, probes))
    assert metrics["criteria"]["isph_mean_p_wall_y030mm"] is False
    assert metrics["criteria"]["isph_rms_filtered_p_wall_y030mm"] is False
    assert metrics["pass"] is False


def test_validate_table_check_column(tmp_path):
    """Criteria print pass / FAIL; reported rows 'reported', their deviation and the number of a
    note row that gives the reason."""
    from warpsph.validate import validate_dambreak

    t, probes = _profile_run(ripple={"p_wall_y006mm": 0.1})
    scene = {"fluid": {"depth": H, "width": 2 * H, "density": RHO}, "numerics": {"gravity": G, "resolution": 40 / H},
             "tank": {"length": vd.MARIN_WALL_OVER_H * H}}
    metrics, rows = validate_dambreak({"attrs": {"scene": scene}, "probes": {"time": t, **probes}}, tmp_path, False)
    checks = {row[0]: row[4] for row in rows}
    notes = {label.split(":", 1)[0]: label.split(": ", 1)[1] for label in checks if label.startswith("note ")}
    assert checks["sensor centred at 0.16 m: first impact t* vs buchner2002"] == "pass"
    plateau = next(label for label in checks if label.startswith("sensor centred at 0.16 m: plateau mean P* (t* 3-5.5) "
                                                                  "vs buchner2002"))
    assert checks[plateau] == "reported" and "(reported: -35%, note " in plateau
    assert notes[f"note {plateau.rsplit('note ', 1)[1].rstrip(')')}"].startswith("the converged ISPH misses "
                                                                                 "the experiment's plateau")
    rms = next(label for label in checks if label.startswith("p_wall_y006mm") and "RMS" in label)
    assert checks[rms] == "reported" and "(reported: 0.06" in rms and "against <= 0.05" in rms
    assert checks[next(label for label in checks if label.startswith("p_wall_y006mm") and "mean" in label)] == "pass"
    assert len(notes) == len(set(notes.values()))  # each reason once
    assert checks[next(label for label in checks if label.startswith("MARIN pass"))] == "pass"
    assert metrics["pass"] is True


def test_first_peak_ignores_a_single_acoustic_spike():
    # A spike of one sample (a weakly compressible run at first contact) above the experimental
    # curve moves the raw maximum but not the 0.05 t* average that the peak is picked from.
    t, probes = _marin_probes()
    t_star = t * math.sqrt(G / H)
    spike = int(np.searchsorted(t_star, 2.6))
    probes["p_wall_016"][spike] = 1.5 * RHO * G * H
    metrics = vd.zhou_metrics(t, probes, H, RHO, G)
    assert metrics["simulated"]["peak_Pstar_unfiltered"] == pytest.approx(1.5)
    assert abs(metrics["first_peak_Pstar"]["buchner2002"]["error"]) < 0.03


def test_top_edge_sensor_is_reported_beside_the_nominal_one():
    t, probes = _marin_probes()
    probes[vd.SENSOR_TOP_AT_016] = 0.5 * probes["p_wall_016"]
    metrics = vd.zhou_metrics(t, probes, H, RHO, G)
    top = metrics["sensor_top_at_016"]
    assert top["probe"] == vd.SENSOR_TOP_AT_016
    assert top["plateau_mean_Pstar"]["buchner2002"]["error"] == pytest.approx(-0.5, abs=1e-3)
    assert top["plateau_mean_Pstar"]["buchner2002"]["reason"] == vd.TOP_EDGE_REASON
    assert "all_pass" not in top and "sensor_top" not in " ".join(metrics["criteria"])


def test_zhou_curve_as_simulation_has_zero_error():
    metrics = vd.zhou_metrics(*_marin_probes(source=vd.ZHOU_PRESSURE), H, RHO, G)
    z = "zhou1999"
    assert abs(metrics["first_impact_tstar"][z]["error"]) < 1e-3
    # 2e-3: the fixture resamples Zhou's densely digitised, noisy trace every 0.001 t*.
    assert abs(metrics["first_peak_Pstar"][z]["error"]) < 2e-3
    assert abs(metrics["plateau_mean_Pstar"][z]["error"]) < 1e-4
    # the two digitisations agree on the first impact within its tolerance
    assert metrics["first_impact_tstar"]["buchner2002"]["pass"] is True


def test_late_impact_fails_and_is_measured():
    metrics = vd.zhou_metrics(*_marin_probes(t_shift=0.3), H, RHO, G)
    entry = metrics["first_impact_tstar"]["buchner2002"]
    assert entry["error"] == pytest.approx(0.3, abs=2e-3)
    assert entry["pass"] is False and metrics["criteria"]["first_impact_vs_buchner2002"] is False
    assert metrics["pass"] is False


def test_too_strong_pressure_is_measured_and_reported():
    metrics = vd.zhou_metrics(*_marin_probes(p_scale=1.4), H, RHO, G)
    peak = metrics["first_peak_Pstar"]["buchner2002"]
    assert peak["error"] == pytest.approx(0.4, abs=1e-3)
    assert peak["pass"] is None and peak["role"] == "reported"
    assert metrics["plateau_mean_Pstar"]["buchner2002"]["error"] == pytest.approx(0.4, abs=1e-3)
    # The threshold is crossed a little earlier but still within the +-0.15 tolerance.
    assert metrics["first_impact_tstar"]["buchner2002"]["pass"] is True


def test_physical_gate_ignores_pre_arrival_noise_in_zhou_data():
    # Zhou's digitised trace exceeds P* = 0.05 at t* ~ 0.45, long before water can reach the wall.
    t, p = vd.reference_curve(vd.ZHOU_PRESSURE, "t_star", "P_star")
    assert vd.first_crossing(t, p, 0.05) < 1.0
    gate = vd.ritter_earliest_arrival(vd.MARIN_WALL_OVER_H)
    assert gate == pytest.approx(1.683)
    assert 2.35 < vd.first_crossing(t, p, 0.05, t_min=gate) < 2.45


@pytest.mark.parametrize("n2", [1, 2])
def test_mm_reference_as_simulation_has_zero_error(n2):
    metrics = vd.martin_moyce_metrics(*_mm_run(n2), A_MM, n2=n2, g=G)
    json.dumps(metrics, allow_nan=False)
    primary = metrics["front"]["primary"]
    assert primary["rms_rel_Z_unshifted"] < 1e-3
    assert abs(primary["best_shift_T"]) < 5e-3
    assert metrics["pass"] is True
    assert metrics["residual_height"]["rms_H_unshifted"] < 1e-3
    # The second transcription is within a few hundredths in T of the first.
    assert metrics["front"]["secondary"]["rms_rel_Z_shifted"] < 0.01


@pytest.mark.parametrize("n2,shift", [(1, 0.3), (1, -0.25), (2, 0.4)])
def test_mm_time_shift_is_recovered(n2, shift):
    metrics = vd.martin_moyce_metrics(*_mm_run(n2, shift_T=shift), A_MM, n2=n2, g=G)
    primary = metrics["front"]["primary"]
    assert primary["best_shift_T"] == pytest.approx(shift, abs=5e-3)
    assert primary["rms_rel_Z_unshifted"] > 0.05  # unshifted, the lag shows
    assert primary["rms_rel_Z_shifted"] < 1e-3
    assert metrics["pass"] is True


def test_mm_rejects_unknown_aspect_ratio():
    with pytest.raises(ValueError):
        vd.martin_moyce_metrics(*_mm_run(1), A_MM, n2=3.0)


def test_missing_reference_directory_raises(monkeypatch, tmp_path):
    monkeypatch.setenv("WARPSPH_REFERENCE", str(tmp_path))
    with pytest.raises(vd.MissingReferenceError) as info:
        vd.zhou_metrics(*_fake_zero_run())
    assert vd.BUCHNER_P1 in str(info.value) and str(tmp_path) in str(info.value)
    assert isinstance(info.value, FileNotFoundError)
    with pytest.raises(vd.MissingReferenceError, match="mm1952_n2-1_front_2dp.csv"):
        t = np.linspace(0.0, 1.0, 11)
        vd.martin_moyce_metrics(t, A_MM * (1 + t), A_MM * (1 - 0.5 * t), A_MM)


def test_unset_nonexistent_reference_directory_raises(monkeypatch, tmp_path):
    monkeypatch.setenv("WARPSPH_REFERENCE", str(tmp_path / "nowhere"))
    with pytest.raises(vd.MissingReferenceError, match=vd.BUCHNER_P1):
        vd.zhou_metrics(*_fake_zero_run())


def _fake_zero_run():
    t = np.linspace(0.0, 2.0, 21)
    return t, {"p_wall_016": np.zeros_like(t)}, H


def test_plots_are_written(tmp_path):
    pytest.importorskip("matplotlib")
    time, probes = _marin_probes()
    out = vd.plot_zhou(time, probes, H, tmp_path / "zhou.png")
    assert out.is_file() and out.stat().st_size > 1000
    t, front, height = _mm_run(1, shift_T=0.2)
    out = vd.plot_martin_moyce(t, front, height, A_MM, tmp_path / "mm.png", n2=1, shift_T=0.2)
    assert out.is_file() and out.stat().st_size > 1000

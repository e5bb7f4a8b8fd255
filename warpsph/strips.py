"""Strip theory over hull sections (Veen & Gourlay section 6): run one 2D section per strip of the
bow and add up their forces,

    F(t) = sum_i f_i(t) dx_i,        x_cp(t) = sum_i x_i f_i(t) dx_i / F(t),

with f_i the vertical force per unit length of section i [N/m] and dx_i its strip width.

A strips file (TOML) names a base scene, which gives the tank, water, numerics and run of every
section and the body's mass and motion, and lists the sections: each has a name, its
longitudinal position x and strip width, its local impact speed (the base scene's parameter V)
and its own body fields (a named shape with its parameters, or a polygon's vertices or
vertices_file) and scene overrides. Each section runs into its own folder OUT/sections/<name>;
a rerun skips the sections that completed with the same scene, resumes an interrupted one from
its checkpoint and reruns one that failed, so a failed section costs only itself.

The sections run on local processes, or on a Dask cluster (the optional extra `cluster`): an
existing scheduler's address or a LocalCluster. Dask is the engine for moving past one machine;
nothing here schedules work itself. A section's task returns its force series, so combining the
results does not need the workers' run folders to be on a shared file system.
"""
from __future__ import annotations

import copy
import json
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from .config import SceneError, read_scene_data, scene_from_dict

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SECTION_KEYS = {"name", "x", "width", "velocity", "body", "set"}
FILE_KEYS = {"name", "description", "base", "set", "sections"}
SECTIONS_DIR = "sections"
STRIPS_DIR = Path(__file__).resolve().parent / "scenes" / "strips"
SCHEDULER_TIMEOUT_S = 10


@dataclass
class Section:
    name: str
    x: float  # longitudinal position of the strip's centre [m]
    width: float  # strip width dx_i [m]
    velocity: float  # local impact speed [m/s]
    scene: dict  # the section's raw scene table (base + its body fields and overrides)
    overrides: list = field(default_factory=list)


@dataclass
class Strips:
    name: str
    path: Path
    sections: list

    def scene_of(self, section: Section):
        return scene_from_dict(section.scene, section.overrides, base_dir=self.path.parent)


def strips_path(name_or_path: str) -> Path:
    """A strips file given by path, or by the name of one shipped in warpsph/scenes/strips."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = STRIPS_DIR / f"{name_or_path}.toml"
    if shipped.is_file():
        return shipped
    names = ", ".join(sorted(p.stem for p in STRIPS_DIR.glob("*.toml")))
    raise SceneError(f"strips file '{name_or_path}' does not exist (shipped examples: {names})")


def _number(value, where: str, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SceneError(f"strips field '{where}': expected a finite number, got {value!r}")
    if positive and value <= 0:
        raise SceneError(f"strips field '{where}': {value} is out of range; allowed: > 0")
    return float(value)


def _string_list(value, where: str) -> list:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise SceneError(f"strips field '{where}': expected a list of KEY=VALUE strings, got {value!r}")
    return list(value)


def _absolute_vertex_files(scene: dict, base_dir: Path) -> None:
    for body in scene.get("bodies", []) if isinstance(scene.get("bodies"), list) else []:
        if isinstance(body, dict) and isinstance(body.get("vertices_file"), str) and body["vertices_file"]:
            body["vertices_file"] = str((base_dir / body["vertices_file"]).resolve())


def load_strips(name_or_path: str) -> Strips:
    """Read and check a strips file: every section's scene is built (and so validated) here, so a
    bad section fails before anything runs, naming the section and the field."""
    path = strips_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise SceneError(f"strips file '{path}': cannot be read as TOML: {exc}") from None
    unknown = sorted(set(data) - FILE_KEYS)
    if unknown:
        raise SceneError(f"strips field '{unknown[0]}': unknown key; allowed: {', '.join(sorted(FILE_KEYS))}")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise SceneError(f"strips field 'name': expected a non-empty string, got {name!r}")
    if "base" not in data or not isinstance(data["base"], str):
        raise SceneError("strips field 'base': the scene every section starts from (a named scene such as "
                         "'wedge25', or a scene file relative to the strips file)")
    base_path = (path.parent / data["base"]) if (path.parent / data["base"]).is_file() else None
    if base_path is None:
        from .scenes import scene_names, scene_path

        try:
            base_path = scene_path(data["base"])
        except KeyError:
            raise SceneError(f"strips field 'base': {data['base']!r} is neither a scene file beside the strips "
                             f"file nor a named scene ({', '.join(scene_names())})") from None
    base = read_scene_data(base_path)
    _absolute_vertex_files(base, base_path.parent)
    if not base.get("bodies"):
        raise SceneError(f"strips field 'base': scene {data['base']!r} has no body to cut into sections")
    if "V" not in base.get("parameters", {}):
        raise SceneError(f"strips field 'base': scene {data['base']!r} has no parameters.V, the impact speed "
                         f"each section sets")
    common = _string_list(data.get("set", []), "set")
    sections_data = data.get("sections")
    if not isinstance(sections_data, list) or not sections_data:
        raise SceneError("strips field 'sections': expected one or more [[sections]] tables")
    sections, names = [], set()
    for i, sd in enumerate(sections_data):
        where = f"sections[{i}]"
        if not isinstance(sd, dict):
            raise SceneError(f"strips field '{where}': expected a table")
        unknown = sorted(set(sd) - SECTION_KEYS)
        if unknown:
            raise SceneError(f"strips field '{where}.{unknown[0]}': unknown key; allowed: {', '.join(sorted(SECTION_KEYS))}")
        sname = sd.get("name")
        if not isinstance(sname, str) or not sname.replace("_", "").replace("-", "").isalnum():
            raise SceneError(f"strips field '{where}.name': {sname!r} must be letters, digits, '_' and '-' "
                             f"(it names the section's run folder)")
        if sname in names:
            raise SceneError(f"strips field '{where}.name': duplicate section name {sname!r}")
        names.add(sname)
        x = _number(sd.get("x"), f"{where}.x", positive=False)
        width = _number(sd.get("width"), f"{where}.width")
        velocity = _number(sd.get("velocity"), f"{where}.velocity")
        scene = copy.deepcopy(base)
        scene["name"] = f"{name}-{sname}"
        scene.setdefault("parameters", {})["V"] = velocity
        body = sd.get("body", {})
        if not isinstance(body, dict):
            raise SceneError(f"strips field '{where}.body': expected a table of body fields")
        body = copy.deepcopy(body)
        if isinstance(body.get("vertices_file"), str) and body["vertices_file"]:
            body["vertices_file"] = str((path.parent / body["vertices_file"]).resolve())
        if "vertices" in body or "vertices_file" in body:
            scene["bodies"][0].pop("vertices", None)
            scene["bodies"][0].pop("vertices_file", None)
        scene["bodies"][0].update(body)
        section = Section(sname, x, width, velocity, scene, [*common, *_string_list(sd.get("set", []), f"{where}.set")])
        try:
            Strips(name, path, []).scene_of(section)
        except SceneError as exc:
            raise SceneError(f"strips section {sname!r}: {exc}") from None
        sections.append(section)
    return Strips(name, path, sections)


# -- running one section (a picklable task: local process or Dask worker) ---------------------------

def run_section(scene_json: str, out_dir: str, device: str = "cpu", rerun: bool = False) -> dict:
    """Run (or resume, or skip) one section into out_dir; returns its status and force series."""
    from .config import scene_from_dict as build
    from .io.hdf5 import read_probes
    from .runner import resume, run

    out = Path(out_dir)
    scene = build(json.loads(scene_json))
    h5 = out / "run.h5"
    status = "ran"
    previous = _run_status(out)
    if previous is not None and not rerun:
        same = json.loads((out / "scene.json").read_text()) == scene.to_dict()
        if not same:
            raise RuntimeError(f"{out} holds a run of another scene than this section's (the strips file changed); "
                               f"pass --rerun to replace it")
    if previous == "completed" and not rerun:
        status = "skipped"
    elif previous is not None and not rerun and (out / "checkpoint.h5").is_file():
        resume(out, device=device, progress=False)
        status = "resumed"
    else:
        run(scene, out, device=device, progress=False, overwrite=True)
    data = read_probes(h5)
    body = data["bodies"][scene.bodies[0].name]
    return {"status": status, "time": body["time"].tolist(), "force": body["force"][:, 1].tolist(),
            "wall_time_s": float(data["attrs"]["wall_time_s"])}


def _run_status(out: Path) -> str | None:
    """'completed', another status, or None when out holds no readable run."""
    from .io.hdf5 import read_probes

    if not (out / "run.h5").is_file() or not (out / "scene.json").is_file():
        return None
    try:
        return str(read_probes(out / "run.h5")["attrs"].get("status"))
    except (OSError, KeyError, ValueError):
        return None


# -- combining --------------------------------------------------------------------------------------

@dataclass
class StripsResult:
    time: np.ndarray
    section_force: np.ndarray  # (n_t, n_sections): f_i [N/m]
    total_force: np.ndarray  # F [N]
    centre_of_pressure: np.ndarray  # x_cp [m], NaN where F = 0
    x: np.ndarray
    width: np.ndarray
    names: list
    status: dict


def combine(sections: list, results: list) -> StripsResult:
    """F(t) = sum f_i dx_i and x_cp on the time samples the sections share (the sections of one
    hull run the same clock; each is interpolated onto the first's samples within the common
    span)."""
    t_end = min(r["time"][-1] for r in results)
    t = np.asarray(results[0]["time"])
    t = t[t <= t_end]
    f = np.column_stack([np.interp(t, r["time"], r["force"]) for r in results])
    width = np.array([s.width for s in sections])
    x = np.array([s.x for s in sections])
    total = f @ width
    moment = f @ (width * x)
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = np.where(total != 0.0, moment / np.where(total != 0.0, total, 1.0), np.nan)
    return StripsResult(t, f, total, cop, x, width, [s.name for s in sections],
                        {s.name: r["status"] for s, r in zip(sections, results)})


def write_outputs(result: StripsResult, out_dir: Path, plots: bool = True) -> list:
    """strips.h5, strips.csv and (with matplotlib) strips.png in out_dir; the paths written."""
    import h5py

    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    h5 = out_dir / "strips.h5"
    with h5py.File(h5, "w") as f:
        f.create_dataset("time", data=result.time).attrs["units"] = "s"
        f.create_dataset("total_force", data=result.total_force).attrs["units"] = "N"
        f.create_dataset("centre_of_pressure", data=result.centre_of_pressure).attrs["units"] = "m"
        f.create_dataset("section_force", data=result.section_force).attrs["units"] = "N/m"
        f.create_dataset("x", data=result.x).attrs["units"] = "m"
        f.create_dataset("width", data=result.width).attrs["units"] = "m"
        f.attrs["sections"] = json.dumps(result.names)
    written.append(h5)
    csv = out_dir / "strips.csv"
    header = ["time_s", "total_force_N", "centre_of_pressure_m", *[f"f_{n}_N_per_m" for n in result.names]]
    table = np.column_stack([result.time, result.total_force, result.centre_of_pressure, result.section_force])
    np.savetxt(csv, table, delimiter=",", header=",".join(header), comments="", fmt="%.9g")
    written.append(csv)
    if plots:
        from .plotting import new_figure

        fig = new_figure((8.0, 6.0))
        ax_f, ax_d = fig.subplots(2, 1)
        ax_f.plot(result.time, result.total_force, "k", label="total F(t)")
        for k, name in enumerate(result.names):
            ax_f.plot(result.time, result.section_force[:, k] * result.width[k], lw=0.8, label=f"{name}: f dx")
        ax_f.set(xlabel="time [s]", ylabel="vertical force [N]")
        ax_f.legend(fontsize=7)
        k_peak = int(np.nanargmax(result.total_force))
        ax_d.bar(result.x, result.section_force[k_peak], width=0.9 * result.width, color="tab:blue")
        ax_d.set(xlabel="longitudinal position x [m]", ylabel="f [N/m]",
                 title=f"distribution at the peak, t = {result.time[k_peak]:.4f} s, "
                       f"centre of pressure x = {result.centre_of_pressure[k_peak]:.3f} m")
        png = out_dir / "strips.png"
        fig.savefig(png, dpi=120)
        written.append(png)
    return written


# -- executing --------------------------------------------------------------------------------------

def section_dirs(strips: Strips, out_dir: Path) -> list:
    return [out_dir / SECTIONS_DIR / s.name for s in strips.sections]


def run_strips(strips: Strips, out_dir: Path, device: str = "cpu", jobs: int | None = None,
               scheduler: str | None = None, local_cluster: int | None = None, rerun: bool = False,
               on_done=None) -> StripsResult:
    """Every section, on local processes (`jobs` at once) or on Dask (`scheduler` address, or a
    LocalCluster of `local_cluster` workers); `on_done(name, result_or_exception)` as each ends.
    Raises RuntimeError naming the sections that failed, after all have ended."""
    tasks = [(strips.scene_of(s).to_json(), str(d), device, rerun) for s, d in zip(strips.sections, section_dirs(strips, out_dir))]
    if scheduler is not None or local_cluster is not None:
        results = _on_dask(strips, tasks, scheduler, local_cluster, on_done)
    else:
        results = _on_processes(strips, tasks, jobs, on_done)
    failed = [s.name for s, r in zip(strips.sections, results) if isinstance(r, BaseException)]
    if failed:
        details = "; ".join(f"{s.name}: {r}" for s, r in zip(strips.sections, results) if isinstance(r, BaseException))
        raise RuntimeError(f"{len(failed)} of {len(results)} sections failed ({details}); the others are kept, and a "
                           f"rerun of the same command runs only what is not complete")
    return combine(strips.sections, results)


def default_jobs(strips: Strips) -> int:
    threads = max(strips.scene_of(s).numerics.cpu_threads for s in strips.sections)
    return max(1, min(len(strips.sections), (os.cpu_count() or 1) // max(threads, 1)))


def _on_processes(strips, tasks, jobs, on_done) -> list:
    jobs = jobs or default_jobs(strips)
    results = [None] * len(tasks)
    # spawn, not fork: a forked child would inherit the parent's Warp runtime state
    with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(run_section, *task): k for k, task in enumerate(tasks)}
        from concurrent.futures import as_completed

        for future in as_completed(futures):
            k = futures[future]
            try:
                results[k] = future.result()
            except Exception as exc:  # a failed section is reported, the others go on
                results[k] = exc
            if on_done is not None:
                on_done(strips.sections[k].name, results[k])
    return results


def _on_dask(strips, tasks, scheduler, local_cluster, on_done) -> list:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SceneError("running on a Dask cluster needs the optional extra: python -m pip install "
                         "'warpsph-slamming[cluster]' (Dask distributed)") from None
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=local_cluster, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    try:
        client = Client(scheduler if scheduler is not None else cluster, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        if cluster is not None:
            cluster.close()
        raise RuntimeError(f"cannot reach the Dask scheduler at {scheduler!r} within {SCHEDULER_TIMEOUT_S} s: "
                           f"{exc}; no section was run") from None
    try:
        futures = [client.submit(run_section, *task, key=f"warpsph-{strips.name}-{s.name}", pure=False)
                   for s, task in zip(strips.sections, tasks)]
        index = {f.key: k for k, f in enumerate(futures)}
        results = [None] * len(tasks)
        for future in as_completed(futures):
            k = index[future.key]
            try:
                results[k] = future.result()
            except Exception as exc:
                results[k] = exc
            if on_done is not None:
                on_done(strips.sections[k].name, results[k])
        return results
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

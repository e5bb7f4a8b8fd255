"""run.h5: the output contract (README "Output files"), appended as the run goes."""
from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from .. import __version__


class RunFile:
    """`/probes/time` [s] and `/probes/<name>` (SI units, attribute `units`), root attributes
    `scene` (resolved scene, JSON), `version`, `particle_count`, `steps`, `wall_time_s`,
    `compile_time_s`, `status`. Datasets are extendable and flushed at every output interval, so
    an interrupted run keeps every sample taken so far."""

    @classmethod
    def reopen(cls, path: str | Path, n_samples: int, n_frames: int) -> "RunFile":
        """Continue a run file (resume): series are cut back to n_samples, frames to n_frames."""
        self = cls.__new__(cls)
        self.path = Path(path)
        self.file = h5py.File(self.path, "a")
        g = self.file["probes"]
        self.probe_names = [k for k in g if k != "time"]
        self._datasets = [g["time"]] + [g[k] for k in self.probe_names]
        for ds in self._datasets:
            ds.resize((n_samples,))
        if "body" in self.file:
            self.body_names = list(self.file["body"])
            for name in self.body_names:
                b = self.file["body"][name]
                for key in ("time", *self.BODY_SERIES, "face_pressure", "wall_pressure"):
                    b[key].resize((n_samples, *b[key].shape[1:]))
        frames = self.file.get("frames")
        if frames is not None:
            for key in list(frames):
                if int(key) >= n_frames:
                    del frames[key]
            frames.attrs["count"] = len(frames)
        self.file.attrs["status"] = "running"
        return self

    def restore_body_masks(self, monitor) -> None:
        self._body_mask = [monitor.face_body == k for k in range(len(self.body_names))]
        self._bin_mask = [monitor.bin_body == k for k in range(len(self.body_names))]

    def __init__(self, path: str | Path, scene_json: str, particle_count: int, probe_names, units: dict):
        self.path = Path(path)
        self.file = h5py.File(self.path, "w")
        a = self.file.attrs
        a["scene"] = scene_json
        a["version"] = __version__
        a["particle_count"] = int(particle_count)
        a["steps"] = 0
        a["wall_time_s"] = 0.0
        a["compile_time_s"] = 0.0
        a["status"] = "running"
        g = self.file.create_group("probes")
        self.probe_names = list(probe_names)
        self._datasets = [self._series(g, "time", "s")]
        self._datasets += [self._series(g, name, units.get(name, "")) for name in self.probe_names]

    @staticmethod
    def _series(group, name, units):
        ds = group.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(4096,))
        ds.attrs["units"] = units
        return ds

    BODY_SERIES = {"position": "m", "velocity": "m/s", "acceleration": "m/s^2", "force": "N/m",
                   "force_pressure": "N/m"}

    def add_bodies(self, monitor) -> None:
        """`/body/<name>/{time, position, velocity, acceleration, force, force_pressure}` ((n, 2),
        x and y; force is the fluid force per unit length from the momentum exchange with the
        body's ghosts, force_pressure the integral of the face pressure) and `face_pressure`
        (n, points) with the points' `face_index`, `face_s` (distance from the face's first vertex)
        and `face_local` (body frame) beside it; `vertices`: the polygon in the body frame."""
        self.body_names = list(monitor.names)
        grp = self.file.create_group("body")
        for k, name in enumerate(self.body_names):
            g = grp.create_group(name)
            self._series(g, "time", "s")
            for key, units in self.BODY_SERIES.items():
                ds = g.create_dataset(key, shape=(0, 2), maxshape=(None, 2), dtype="f8", chunks=(1024, 2))
                ds.attrs["units"] = units
            mine = monitor.face_body == k
            npts = int(mine.sum())
            ds = g.create_dataset("face_pressure", shape=(0, npts), maxshape=(None, npts), dtype="f4",
                                  chunks=(max(1, min(256, 65536 // max(npts, 1))), npts), compression="gzip")
            ds.attrs["units"] = "Pa"
            bins = monitor.bin_body == k
            nbins = int(bins.sum())
            ds = g.create_dataset("wall_pressure", shape=(0, nbins), maxshape=(None, nbins), dtype="f4",
                                  chunks=(max(1, min(256, 65536 // max(nbins, 1))), nbins), compression="gzip")
            ds.attrs["units"] = "Pa"
            local_face = monitor.bin_face[bins] - monitor.bin_face[bins].min()
            g["wall_face_index"] = local_face
            g["wall_s"] = monitor.bin_s[bins]
            g["vertices"] = monitor.model.bodies.vertices[k]
            g["face_index"] = monitor.face_index[mine]
            g["face_s"] = monitor.face_s[mine]
            g["face_local"] = monitor.face_local[mine]
            g.attrs["mass_per_length"] = float(self._scene_body(name)["mass"])
        self._body_mask = [monitor.face_body == k for k in range(len(self.body_names))]
        self._bin_mask = [monitor.bin_body == k for k in range(len(self.body_names))]

    def _scene_body(self, name):
        return next(b for b in json.loads(self.file.attrs["scene"])["bodies"] if b["name"] == name)

    def append_bodies(self, times, records) -> None:
        if not records:
            return
        for k, name in enumerate(self.body_names):
            g = self.file["body"][name]
            n0 = g["time"].shape[0]
            g["time"].resize((n0 + len(times),))
            g["time"][n0:] = times
            for key in self.BODY_SERIES:
                ds = g[key]
                ds.resize((n0 + len(times), 2))
                ds[n0:] = np.array([r[key][k] for r in records])
            ds = g["face_pressure"]
            ds.resize((n0 + len(times), ds.shape[1]))
            ds[n0:] = np.array([r["face_pressure"][self._body_mask[k]] for r in records])
            ds = g["wall_pressure"]
            ds.resize((n0 + len(times), ds.shape[1]))
            ds[n0:] = np.array([r["wall_pressure"][self._bin_mask[k]] for r in records])

    def add_frame(self, k: int, time: float, position, velocity, pressure, density) -> None:
        """`/frames/<k>` (k zero-padded to 6 digits) with `position`, `velocity` (n, 2) [m, m/s],
        `pressure` [Pa], `density` [kg/m^3], attribute `time` [s]; chunked, gzip-compressed."""
        frames = self.file.require_group("frames")
        g = frames.create_group(f"{k:06d}")
        g.attrs["time"] = float(time)
        for name, data, units in (("position", position, "m"), ("velocity", velocity, "m/s"),
                                  ("pressure", pressure, "Pa"), ("density", density, "kg/m^3")):
            ds = g.create_dataset(name, data=np.asarray(data, dtype=np.float32), chunks=True,
                                  compression="gzip", compression_opts=4, shuffle=True)
            ds.attrs["units"] = units
        frames.attrs["count"] = len(frames)

    def append_probes(self, times, values) -> None:
        times = np.asarray(times, dtype=np.float64)
        if times.size == 0:
            return
        values = np.asarray(values, dtype=np.float64).reshape(len(times), -1)
        n0 = self._datasets[0].shape[0]
        for k, ds in enumerate(self._datasets):
            ds.resize((n0 + len(times),))
            ds[n0:] = times if k == 0 else values[:, k - 1]

    def set_attrs(self, **attrs) -> None:
        for key, value in attrs.items():
            self.file.attrs[key] = value

    def flush(self) -> None:
        self.file.flush()

    def close(self) -> None:
        if self.file.id.valid:
            self.file.close()


def read_probes(path: str | Path) -> dict:
    """All probe series of a run.h5 as numpy arrays (including "time"), plus the root attributes."""
    with h5py.File(path, "r") as f:
        probes = {name: f["probes"][name][()] for name in f["probes"]}
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        bodies = {}
        for name in f.get("body", {}):
            g = f["body"][name]
            bodies[name] = {key: g[key][()] for key in g}
            bodies[name].update({k: v for k, v in g.attrs.items()})
    attrs["scene"] = json.loads(attrs["scene"])
    return {"probes": probes, "attrs": attrs, "bodies": bodies}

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
    attrs["scene"] = json.loads(attrs["scene"])
    return {"probes": probes, "attrs": attrs}

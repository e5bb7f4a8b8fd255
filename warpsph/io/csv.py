"""probes.csv: header `time,<probe names>`, one row per sample, appended as the run goes."""
from __future__ import annotations

from pathlib import Path

import numpy as np


class ProbeCsv:
    def __init__(self, path: str | Path, probe_names):
        self.path = Path(path)
        with self.path.open("w") as f:
            f.write(",".join(["time", *probe_names]) + "\n")

    def append(self, times, values) -> None:
        if len(times) == 0:
            return
        rows = np.column_stack([np.asarray(times), np.asarray(values).reshape(len(times), -1)])
        with self.path.open("a") as f:
            np.savetxt(f, rows, delimiter=",", fmt="%.9g")

    @classmethod
    def reopen(cls, path: str | Path, n_samples: int) -> "ProbeCsv":
        """Continue a probes.csv (resume): keep the header and the first n_samples rows."""
        self = cls.__new__(cls)
        self.path = Path(path)
        lines = self.path.read_text().splitlines(keepends=True)
        self.path.write_text("".join(lines[: 1 + n_samples]))
        return self

"""The files warpsph writes in an output directory, so that `--overwrite` removes exactly those.

The fixed names are the run's own files; the PNGs that plots and validation write are recorded in
a manifest as they are saved, because a user may keep other PNGs in the same folder."""
from __future__ import annotations

import re
import shutil
from pathlib import Path

from .hdf5 import FRAMES_DIR

MANIFEST = ".warpsph-files"
RUN_FILES = ("run.h5", "probes.csv", "scene.json", "checkpoint.h5", "run.usdc", "metrics.json", MANIFEST)
# what an interrupted write can leave: replace_atomically's temporaries, the USD compaction copy
TEMPORARIES = (*(f"{name}.tmp" for name in RUN_FILES), ".run.compacting.usdc")
_FRAME_FILE = re.compile(r"\d{6}\.h5(\.tmp)?")


def is_run_dir(folder: Path) -> bool:
    return (Path(folder) / "run.h5").is_file()


def record(path: Path) -> None:
    """Note a file written into a run directory (PNG plots); other folders are left untouched."""
    path = Path(path)
    if not is_run_dir(path.parent):
        return
    manifest = path.parent / MANIFEST
    known = set(manifest.read_text().splitlines()) if manifest.is_file() else set()
    if path.name not in known:
        with manifest.open("a") as handle:
            handle.write(path.name + "\n")


def remove_run_files(out_dir: Path) -> list[Path]:
    """Delete what warpsph wrote in out_dir (and the temporaries of an interrupted write); any
    other file stays. Returns the paths removed."""
    out_dir = Path(out_dir)
    manifest = out_dir / MANIFEST
    recorded = manifest.read_text().splitlines() if manifest.is_file() else []
    names = {*RUN_FILES, *TEMPORARIES, *recorded}
    removed = [out_dir / n for n in sorted(names) if "/" not in n and (out_dir / n).is_file()]
    frames = out_dir / FRAMES_DIR
    if frames.is_dir():
        removed += [f for f in sorted(frames.iterdir()) if f.is_file() and _FRAME_FILE.fullmatch(f.name)]
    for path in removed:
        path.unlink()
    if frames.is_dir() and not any(frames.iterdir()):
        shutil.rmtree(frames)
    return removed

"""The named scenes: TOML files beside this module. Copy one, edit it, run it with `warpsph run`."""
from __future__ import annotations

from pathlib import Path

SCENE_DIR = Path(__file__).resolve().parent


def scene_names() -> list[str]:
    return sorted(p.stem for p in SCENE_DIR.glob("*.toml"))


def scene_path(name: str) -> Path:
    path = SCENE_DIR / f"{name}.toml"
    if not path.is_file():
        raise KeyError(name)
    return path

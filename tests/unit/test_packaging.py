"""The package as installed: imported from where pip put it, with its data and declared dependencies."""
import ast
import json
import re
import sys
from importlib import metadata
from pathlib import Path

import pytest

import warpsph

DIST = "warpsph-slamming"
PACKAGE_DIR = Path(warpsph.__file__).resolve().parent


def _is_editable() -> bool:
    direct_url = metadata.distribution(DIST).read_text("direct_url.json")
    return bool(direct_url) and json.loads(direct_url).get("dir_info", {}).get("editable", False)


def test_suite_imports_the_installed_package_not_the_checkout():
    """A non-editable install (CI) must be what the tests import: the checkout beside the tests
    would hide packaging mistakes (a module, a kernel or a data file left out of the wheel)."""
    if _is_editable():
        pytest.skip("editable install: the checkout is the installed package")
    site = {Path(p).resolve() for p in sys.path if p.endswith("site-packages")}
    assert any(PACKAGE_DIR.is_relative_to(s) for s in site), PACKAGE_DIR


def test_kernels_scenes_and_reference_data_are_inside_the_package():
    from warpsph import kernels, scenes
    from warpsph.scenes import scene_names, scene_path

    for sub in (kernels, scenes):
        assert Path(sub.__file__).absolute().parent.parent == PACKAGE_DIR  # not resolved: a checkout links them
    assert {"tank", "dambreak", "dambreak_square", "wedge15", "wedge15_cv"} <= set(scene_names())
    assert all(scene_path(name).is_file() for name in scene_names())
    shipped = sorted((PACKAGE_DIR / "data" / "reference").glob("*.csv"))
    assert len(shipped) >= 20


def _top_level_imports(root: Path) -> set[str]:
    names = set()
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names


def test_every_third_party_import_is_a_declared_dependency():
    declared = set()
    for req in metadata.requires(DIST) or []:
        declared.add(re.split(r"[ ;<>=!\[]", req, maxsplit=1)[0].lower().replace("_", "-"))
    providers = metadata.packages_distributions()
    stdlib = sys.stdlib_module_names
    undeclared = {}
    for module in sorted(_top_level_imports(PACKAGE_DIR) - stdlib - {"warpsph"}):
        dists = {d.lower().replace("_", "-") for d in providers.get(module, [module])}
        if not dists & declared:
            undeclared[module] = sorted(dists)
    assert not undeclared, f"imported but not declared in pyproject.toml: {undeclared}"


def test_numpy_floor_admits_the_api_the_package_and_tests_use():
    import numpy as np

    floor = next(r for r in metadata.requires(DIST) if r.startswith("numpy"))
    assert ">=2" in floor and hasattr(np, "trapezoid")  # np.trapezoid is numpy >= 2 only

"""Unit tests for warpsph.validation.reference (locating and reading reference CSVs)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from warpsph.validation import reference as ref

WEDGE_TABLE = "wedge_constant_velocity_wagner_vonkarman_COMPUTED.csv"


@pytest.fixture
def shared_dir(monkeypatch):
    """The reference data as a user gets it: the copy shipped in the installed package."""
    monkeypatch.delenv(ref.ENV_VAR, raising=False)
    return ref.reference_dir()


def test_default_is_the_packaged_copy_with_its_provenance(shared_dir):
    import warpsph

    assert shared_dir == ref.PACKAGED_DIR
    assert shared_dir.is_relative_to(Path(warpsph.__file__).parent)
    assert (shared_dir / WEDGE_TABLE).is_file()
    assert (shared_dir / "README.md").read_text().startswith("# Reference data")  # the provenance


def test_every_file_validation_uses_is_shipped(shared_dir):
    from warpsph.theory.wedge import CONSTANT_VELOCITY_TABLE
    from warpsph.validation import dambreak

    def csv_names(value):
        if isinstance(value, str):
            return {value} if value.endswith(".csv") else set()
        if isinstance(value, (dict, tuple, list)):
            items = value.values() if isinstance(value, dict) else value
            return set().union(*map(csv_names, items)) if items else set()
        return set()

    used = {CONSTANT_VELOCITY_TABLE} | csv_names(vars(dambreak))
    assert len(used) > 10
    missing = sorted(name for name in used if not (shared_dir / name).is_file())
    assert not missing


def test_load_real_file(shared_dir):
    data = ref.load_csv(WEDGE_TABLE)
    assert list(data)[:2] == ["beta_deg", "Cp_max_Wagner"]
    assert data["beta_deg"].dtype == float
    assert data["beta_deg"][0] == pytest.approx(4.0)
    assert all(arr.shape == data["beta_deg"].shape for arr in data.values())
    # ".csv" may be omitted.
    assert np.array_equal(ref.load_csv(WEDGE_TABLE[:-4])["beta_deg"], data["beta_deg"])


def test_read_comments_real_file(shared_dir):
    comments = ref.read_comments(WEDGE_TABLE)
    assert comments and comments[0].startswith("COMPUTED")
    assert not any(c.startswith("#") for c in comments)


def test_env_var_takes_precedence(tmp_path, monkeypatch):
    (tmp_path / "mini.csv").write_text("# a comment\n# second\nx,y\n1,2\n3,\n")
    monkeypatch.setenv(ref.ENV_VAR, str(tmp_path))
    assert ref.reference_dir() == tmp_path
    data = ref.load_csv("mini.csv")
    assert np.array_equal(data["x"], [1.0, 3.0])
    assert data["y"][0] == 2.0 and np.isnan(data["y"][1])  # empty cell -> NaN
    assert ref.read_comments("mini.csv") == ["a comment", "second"]


def test_missing_file_in_empty_env_dir(tmp_path, monkeypatch):
    monkeypatch.setenv(ref.ENV_VAR, str(tmp_path))
    with pytest.raises(FileNotFoundError) as info:
        ref.load_csv(WEDGE_TABLE)
    msg = str(info.value)
    assert WEDGE_TABLE in msg and str(tmp_path) in msg


def test_env_var_pointing_nowhere(tmp_path, monkeypatch):
    monkeypatch.setenv(ref.ENV_VAR, str(tmp_path / "does_not_exist"))
    with pytest.raises(FileNotFoundError, match=ref.ENV_VAR):
        ref.reference_dir()


def test_missing_packaged_copy_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.delenv(ref.ENV_VAR, raising=False)
    monkeypatch.setattr(ref, "PACKAGED_DIR", tmp_path / "gone")
    with pytest.raises(FileNotFoundError) as info:
        ref.reference_dir()
    msg = str(info.value)
    assert ref.ENV_VAR in msg and str(tmp_path / "gone") in msg


def test_every_shared_file_parses(shared_dir):
    for path in sorted(shared_dir.glob("*.csv")):
        data = ref.load_csv(path.name)
        assert data, path.name
        n = {arr.shape for arr in data.values()}
        assert len(n) == 1, path.name

"""Unit tests for warpsph.validation.reference (locating and reading reference CSVs)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from warpsph.validation import reference as ref

WEDGE_TABLE = "wedge_constant_velocity_wagner_vonkarman_COMPUTED.csv"
SHARED = Path("/work/shared/reference")


@pytest.fixture
def shared_dir(monkeypatch):
    if not (SHARED / WEDGE_TABLE).is_file():
        pytest.skip(f"{SHARED} with {WEDGE_TABLE} not available on this machine")
    monkeypatch.delenv(ref.ENV_VAR, raising=False)
    return SHARED


def test_default_search_finds_shared(shared_dir):
    assert (ref.reference_dir() / WEDGE_TABLE).is_file()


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


def test_no_directory_found_lists_places(tmp_path, monkeypatch):
    monkeypatch.delenv(ref.ENV_VAR, raising=False)
    fake = [tmp_path / "a", tmp_path / "b"]
    monkeypatch.setattr(ref, "_candidate_dirs", lambda: fake)
    with pytest.raises(FileNotFoundError) as info:
        ref.reference_dir()
    msg = str(info.value)
    assert ref.ENV_VAR in msg and all(str(p) in msg for p in fake)


def test_every_shared_file_parses(shared_dir):
    for path in sorted(shared_dir.glob("*.csv")):
        data = ref.load_csv(path.name)
        assert data, path.name
        n = {arr.shape for arr in data.values()}
        assert len(n) == 1, path.name

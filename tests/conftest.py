"""Shared fixtures. The helpers live in sph_fixtures.py (on pytest's `pythonpath`), so test modules
import them by name while the suite imports the installed warpsph, not the checkout."""
import pytest

from sph_fixtures import tank_dict
from warpsph.config import scene_from_dict


@pytest.fixture
def small_tank():
    return scene_from_dict(tank_dict())

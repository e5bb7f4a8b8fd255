"""numerics.body_contact = "touch": a mirror body's ghosts only where the water touches its faces
(kernels/bodies.py: water_coverage_kernel, update_contact, contact_weight)."""
import math

import numpy as np
import pytest
import warp as wp

from warpsph.config import SceneError, scene_from_dict
from warpsph.neighbours import CONTACT_DRY, CONTACT_RELEASE, CONTACT_WET
from warpsph.kernels import bodies as body_kernels
from warpsph.simulation import Simulation
from sph_fixtures import tank_dict

DX = 0.02
HALF = 0.15  # the box's half side: faces on lattice lines, 15 wall bins each


def _box_in_tank(centre_y, contact, centre_x=0.61):
    d = tank_dict(numerics__resolution=1.0 / DX, numerics__body_contact=contact)
    d["tank"].update(length=1.2, height=1.0)
    d["fluid"].update(width=1.2, depth=0.5)
    d["bodies"] = [{"name": "box", "shape": "polygon", "position": [centre_x, centre_y], "motion": "fixed", "carve": True,
                    "vertices": [[-HALF, -HALF], [HALF, -HALF], [HALF, HALF], [-HALF, HALF]]}]
    sim = Simulation(scene_from_dict(d))
    st = sim.state
    sim.solver.neighbours.build(st.x, st.v, st.rho, st.body)
    return sim


def _bin_centres(centre_y, centre_x=0.61):
    """Faces bottom, right, top, left (the vertices' order); bin i of a face at (i + 1/2) dx from its first vertex."""
    corners = np.array([[-HALF, -HALF], [HALF, -HALF], [HALF, HALF], [-HALF, HALF]]) + [centre_x, centre_y]
    out = []
    for f in range(4):
        p0, p1 = corners[f], corners[(f + 1) % 4]
        t = (p1 - p0) / np.linalg.norm(p1 - p0)
        normal = np.array([t[1], -t[0]])
        out += [(p0 + (i + 0.5) * DX * t, normal) for i in range(round(2 * HALF / DX))]
    return out


def _lattice_coverage(sim, centre_y, centre_x=0.61):
    """sum V_b W(x_bin - x_b) over the fluid in front of each bin's face and the fluid's images
    behind the left wall (x = 0), in numpy (eq. 4's truncated Gaussian)."""
    x = sim.state.x.numpy()[:, :2]
    volume = sim.solver.neighbours.masses.numpy()[: len(x)] / sim.state.rho.numpy()
    x, volume = np.concatenate([x, x * [-1, 1]]), np.concatenate([volume, volume])
    h = sim.model.h
    out = []
    for c, normal in _bin_centres(centre_y, centre_x):
        front = (x - c) @ normal > 0
        q2 = ((x[front] - c) ** 2).sum(axis=1) / h**2
        w = np.where(q2 < 9, (np.exp(-q2) - math.exp(-9)) / (math.pi * (1 - 10 * math.exp(-9)) * h**2), 0)
        out.append(float((volume[front] * w).sum()))
    return np.array(out)


def test_touching_faces_are_walls_and_the_dry_face_is_none():
    """A box half in the water, its faces on lattice lines half a spacing from the water's rows:
    the coverage is the lattice sum (numpy), about 1/2 on the wetted faces, which get their full wall,
    and 0 on the dry top, which gets none. Caught: a coverage summed behind the face or over the whole
    kernel (1 instead of 1/2), the wrong bin, a weight that is not 1 at a touching face."""
    sim = _box_in_tank(0.49, "touch")  # bottom at 0.34, top at 0.64; the water's top row at 0.49
    nb = sim.solver.neighbours
    coverage, weight = nb.water_coverage.numpy(), nb.contact_weight.numpy()
    np.testing.assert_allclose(coverage, _lattice_coverage(sim, 0.49), atol=2e-3)
    bins = round(2 * HALF / DX)
    bottom, right, top = slice(2, bins - 2), slice(bins, bins + 4), slice(2 * bins, 3 * bins)
    assert np.abs(coverage[bottom] - 0.5).max() < 0.02, coverage[bottom]
    assert np.abs(coverage[right] - 0.5).max() < 0.02, coverage[right]
    assert (weight[bottom] == 1).all() and (weight[right] == 1).all()
    assert (coverage[top] == 0).all() and (weight[top] == 0).all()


def test_the_water_behind_a_wall_covers_a_face_that_meets_it():
    """The box against the left wall (a symmetry plane through a body is one): the water's images
    behind the wall cover the bins next to it as the water covers the others (without them the
    first bins of the bottom face read about 0.3 and would lose their wall)."""
    sim = _box_in_tank(0.49, "touch", centre_x=HALF)
    coverage = sim.solver.neighbours.water_coverage.numpy()
    np.testing.assert_allclose(coverage, _lattice_coverage(sim, 0.49, HALF), atol=2e-3)
    bins = round(2 * HALF / DX)
    assert np.abs(coverage[:bins - 2] - 0.5).max() < 0.02, coverage[:bins]
    assert (sim.solver.neighbours.contact_weight.numpy()[:bins - 2] == 1).all()


@pytest.mark.parametrize("contact", ["reach", "touch"])
def test_a_body_above_the_water_has_no_ghosts_until_it_touches(contact):
    """The box's bottom a spacing above the water's top row (half a spacing of air between it and
    where a touching lattice would end): with "reach" the particles within the kernel's radius of
    it have ghosts, so the body is felt across the air; with "touch" the coverage (0.29, the numpy
    lattice sum) is under CONTACT_DRY and there is none."""
    centre = 0.49 + DX + HALF
    sim = _box_in_tank(centre, contact)
    nb = sim.solver.neighbours
    if contact == "reach":
        assert nb.n_body_ghost > 0
        return
    bins = round(2 * HALF / DX)
    coverage = nb.water_coverage.numpy()
    np.testing.assert_allclose(coverage, _lattice_coverage(sim, centre), atol=2e-3)
    assert 0.2 < coverage[2:bins - 2].min() and coverage[:bins].max() < CONTACT_DRY
    assert nb.n_body_ghost == 0


def test_contact_weight_keeps_its_most_until_the_water_leaves():
    """update_contact: the weight ramps linearly from CONTACT_DRY to CONTACT_WET as the water
    arrives, keeps the most it reached while the coverage stays above CONTACT_RELEASE (a wetted
    face whose coverage sags under CONTACT_WET keeps its wall), and is 0 below. Caught: no memory
    (the weight follows the coverage down), no release, a ramp between other bounds."""
    weight = wp.zeros(2, dtype=float)
    quarter = CONTACT_DRY + 0.25 * (CONTACT_WET - CONTACT_DRY)
    half = 0.5 * (CONTACT_DRY + CONTACT_WET)
    between = 0.5 * (CONTACT_RELEASE + CONTACT_DRY)
    history = [([quarter, CONTACT_WET], [0.25, 1.0]),
               ([half, between], [0.5, 1.0]),
               ([quarter, 0.9 * CONTACT_RELEASE], [0.5, 0.0]),
               ([0.9 * CONTACT_RELEASE, half], [0.0, 0.5]),
               ([1.0, between], [1.0, 0.5])]
    for coverage, expected in history:
        wp.launch(body_kernels.update_contact, dim=2,
                  inputs=[wp.array(coverage, dtype=float), CONTACT_DRY, CONTACT_WET, CONTACT_RELEASE, weight])
        np.testing.assert_allclose(weight.numpy(), expected, atol=1e-6)


def test_bad_body_contact_names_the_choices():
    with pytest.raises(SceneError, match=r"body_contact.*reach.*touch"):
        scene_from_dict(tank_dict(numerics__body_contact="near"))

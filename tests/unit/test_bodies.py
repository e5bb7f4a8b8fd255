"""Rigid bodies: ghost completeness at faces and corners, bad definitions."""
import math

import numpy as np
import pytest
import warp as wp

from types import SimpleNamespace

from warpsph.bodies import inside_polygon
from warpsph.config import SceneError, scene_from_dict
from warpsph.model import build_model
from warpsph.solver import Solver
from warpsph.state import initial_state
from warpsph.kernels.probes import shepard_pressure_kernel
from warpsph.simulation import Simulation
from sph_fixtures import tank_dict


def _coverage(sim, points):
    m = sim.model
    st = sim.state
    sim.solver.neighbours.build(st.x, st.v, st.rho, st.body)
    pts = np.zeros((len(points), 3), dtype=np.float32)
    pts[:, :2] = points
    p = wp.zeros(len(points), dtype=float)
    c = wp.zeros(len(points), dtype=float)
    wp.launch(shepard_pressure_kernel(m.smoothing), dim=len(points),
              inputs=[sim.solver.nb, wp.array(pts, dtype=wp.vec3), m.h, m.radius, p, c])
    return c.numpy()


def _box_sim(body, dx=0.02):
    d = tank_dict(numerics__resolution=1.0 / dx)
    d["tank"]["length"] = 1.2
    d["fluid"]["width"] = 1.2
    d["fluid"]["depth"] = 0.5
    d["tank"]["walls"] = ["left", "right", "floor"]
    d["bodies"] = [body]
    scene = scene_from_dict(d)
    sim = Simulation(scene)
    return sim


def test_box_faces_and_corners_see_a_full_kernel():
    """A box held in the water: fluid next to its faces and around its corners sees sum V W = 1."""
    body = {"name": "box", "shape": "polygon", "vertices": [[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]],
            "position": [0.61, 0.49], "motion": "fixed", "carve": True}  # faces on lattice lines
    sim = _box_sim(body)
    x = sim.model.initial_x
    dx = sim.model.dx
    rel = x - [0.61, 0.49]
    below = (rel[:, 1] > -0.15 - dx) & (rel[:, 1] < -0.15) & (np.abs(rel[:, 0]) < 0.1)
    side = (rel[:, 0] > 0.15) & (rel[:, 0] < 0.15 + dx) & (rel[:, 1] > -0.1) & (rel[:, 1] < -0.02)
    corner = (np.abs(np.abs(rel[:, 0]) - 0.15 - 0.5 * dx) < 0.6 * dx) & (np.abs(rel[:, 1] + 0.15 + 0.5 * dx) < 0.6 * dx)
    for label, mask in (("below", below), ("side", side), ("corner", corner)):
        assert mask.any(), label
        cov = _coverage(sim, x[mask])
        assert np.abs(cov - 1).max() < 0.02, (label, cov)


def test_right_angle_apex_sees_a_full_kernel():
    """A 45-degree-deadrise wedge (90-degree apex) in a lattice rotated by 45 degrees, so both faces
    are lattice rows: next to each face and at the apex the kernel is full (within 2 %)."""
    dx = 0.02
    d = tank_dict(numerics__resolution=1.0 / dx)
    d["tank"].update(length=1.2, height=1.2)
    d["fluid"].update(width=1.2, depth=1.0)
    d["bodies"] = [{"name": "w", "shape": "wedge", "beam": 0.4, "deadrise": 45.0, "side_height": 0.1,
                    "position": [0.6, 0.6], "motion": "fixed", "carve": True}]
    model = build_model(scene_from_dict(d))
    # the fluid: a 45-degree lattice whose rows run along both faces, dx/2 from them
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    i, j = np.meshgrid(np.arange(-60, 60), np.arange(-60, 60))
    u = (i.ravel() + 0.5) * dx
    w = (j.ravel() + 0.5) * dx
    pts = np.column_stack([c * u - s * w, s * u + c * w]) + [0.6, 0.6]
    keep = (~inside_polygon(pts, model.bodies.vertices[0] + [0.6, 0.6]) & (pts[:, 1] > 0.3) & (pts[:, 1] < 0.9)
            & (np.abs(pts[:, 0] - 0.6) < 0.3))
    pts = pts[keep]
    model.initial_x, model.n_fluid = pts, len(pts)
    model.initial_rho = np.full(len(pts), 1000.0)
    model.mass = np.full(len(pts), 1000.0 * dx * dx)
    sim = SimpleNamespace(model=model, solver=Solver(model), state=initial_state(model, False))
    rel = pts - [0.6, 0.6]
    r = np.linalg.norm(rel, axis=1)
    apex = (r < 1.5 * dx) & (rel[:, 1] < 0)
    face = (np.abs(rel @ np.array([s, -c]) - 0.5 * dx) < 0.1 * dx) & (r > 0.06) & (r < 0.15)
    assert apex.any() and face.any()
    # only points whose kernel stays inside the fluid block (away from its edges)
    for label, mask in (("apex", apex), ("face", face)):
        cov = _coverage(sim, pts[mask])
        assert np.abs(cov - 1).max() < 0.02, (label, cov)


def test_obtuse_apex_is_filled_once():
    """At a 15-degree wedge's apex (interior angle 150 degrees) the ghosts of the two faces share
    the inside along the bisector: the ghost density inside the body near the apex equals the fluid
    density (double counting would give 2, a hole 0)."""
    dx = 0.01
    d = tank_dict(numerics__resolution=1.0 / dx)
    d["tank"].update(length=1.0, height=1.0)
    d["fluid"].update(width=1.0, depth=0.8)
    d["bodies"] = [{"name": "w", "shape": "wedge", "beam": 0.5, "deadrise": 15.0, "position": [0.5, 0.6],
                    "motion": "fixed", "carve": True}]
    sim = Simulation(scene_from_dict(d))
    st = sim.state
    sim.solver.neighbours.build(st.x, st.v, st.rho, st.body)
    n = sim.model.n_fluid
    g = sim.solver.nb.x.numpy()[n:n + sim.solver.neighbours.n_body_ghost, :2] - [0.5, 0.6]
    # the ghost layer inside the body near the apex: |x| < 0.1, at most 3 dx deep below the faces
    tb = math.tan(math.radians(15))

    def layer(p):
        depth = (p[:, 1] - np.abs(p[:, 0]) * tb) * math.cos(math.radians(15))
        return (np.abs(p[:, 0]) < 0.1) & (depth > 0) & (depth < 3 * dx)

    grid = np.stack(np.meshgrid(np.linspace(-0.1, 0.1, 801), np.linspace(0, 0.1, 401)), -1).reshape(-1, 2)
    area = layer(grid).mean() * 0.2 * 0.1
    density = layer(g).sum() * dx * dx / area
    # the water within dx/4 of the faces is carved away at t = 0, so its mirror is missing: ~1/12
    assert 0.85 < density < 1.05, density


@pytest.mark.parametrize("body,fragment", [
    ({"shape": "polygon", "vertices": [[0, 0], [0.1, 0]]}, "at least 3 distinct vertices"),
    ({"shape": "polygon", "vertices": [[0, 0], [0.1, 0], [0.1, 0], [0, 0.1]]}, "consecutive vertices coincide"),
    ({"shape": "polygon", "vertices": [[0, 0], [0, 0.1], [0.1, 0]]}, "counter-clockwise"),
    ({"shape": "polygon", "vertices": [[0, 0], [0.2, 0], [0.1, 0.05], [0.2, 0.1], [0, 0.1]]}, "convex"),
    ({"shape": "polygon"}, "needs vertices"),
    ({"shape": "wedge", "position": [0.95, 0.55]}, "must lie inside the tank"),
    ({"shape": "wedge", "position": [0.5, 0.45]}, "overlaps the water at t = 0"),
    ({"shape": "wedge", "position": [0.5, 0.55], "motion": "free_drop", "velocity": [0.1, -1]}, "free_drop is vertical"),
    ({"shape": "wedge", "position": [0.5, 0.55], "sensors": [{"name": "P9", "face": 0, "distance": 0.5}]}, "beyond the face"),
    ({"shape": "wedge", "position": [0.5, 0.55], "sensors": [{"name": "P9", "face": 7, "distance": 0.1}]}, "faces 0..4"),
    ({"shape": "wedge", "motion": "drop"}, "choose one of: fixed, prescribed, free_drop"),
])
def test_bad_body_definitions_name_the_field(body, fragment):
    d = tank_dict()
    d["tank"]["height"] = 1.0
    d["bodies"] = [{"name": "b", "position": [0.5, 0.6], **body}]
    with pytest.raises(SceneError) as err:
        scene_from_dict(d)
    assert fragment in str(err.value)
    assert "bodies" in str(err.value)


def test_particle_inside_a_body_is_mirrored_out_through_the_nearest_face():
    """The body impermeability safeguard: a particle found 0.3 dx inside the box's bottom face,
    moving up into it relative to the (moving) box, leaves 0.3 dx below that face with its
    relative normal velocity reversed; particles outside are untouched; the event is counted."""
    body = {"name": "box", "shape": "polygon", "vertices": [[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]],
            "position": [0.61, 0.49], "motion": "prescribed", "velocity": [0.0, -1.0], "carve": True}
    sim = _box_sim(body)
    st, dx = sim.state, sim.model.dx
    x, v = st.x.numpy(), st.v.numpy()
    inside = 0
    x[inside] = [0.60, 0.49 - 0.15 + 0.3 * dx]
    v[inside] = [0.2, 0.5]  # relative to the box moving down at 1 m/s: 1.5 m/s into it
    st.x.assign(x)
    st.v.assign(v)
    before_x, before_v = x.copy(), v.copy()
    sim.solver.enforce_impermeability(st.x, st.v, st.body)
    x, v = st.x.numpy(), st.v.numpy()
    assert x[inside] == pytest.approx([0.60, 0.49 - 0.15 - 0.3 * dx], abs=1e-6)
    assert v[inside] == pytest.approx([0.2, -2.5], abs=1e-6)  # -1 - 1.5: moving away at 1.5 m/s
    assert np.array_equal(x[1:], before_x[1:]) and np.array_equal(v[1:], before_v[1:])
    assert sim.check_health()["body_reflections"] == 1


def test_free_body_takes_the_impulse_of_a_mirrored_particle():
    """Momentum is kept: the free-dropping box gains what the mirrored particle loses."""
    body = {"name": "box", "shape": "polygon", "vertices": [[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]],
            "position": [0.61, 0.49], "motion": "free_drop", "mass": 40.0, "carve": True}
    sim = _box_sim(body)
    st, dx = sim.state, sim.model.dx
    x, v = st.x.numpy(), st.v.numpy()
    x[0] = [0.60, 0.49 - 0.15 + 0.3 * dx]
    v[0] = [0.0, 0.5]
    st.x.assign(x)
    st.v.assign(v)
    body_v0 = st.body.vel.numpy()[0].copy()
    sim.solver.enforce_impermeability(st.x, st.v, st.body)
    m = sim.model.mass[0]
    fluid_dp = m * (st.v.numpy()[0][1] - 0.5)
    body_dp = 40.0 * (st.body.vel.numpy()[0][1] - body_v0[1])
    assert fluid_dp == pytest.approx(-m * 1.0, rel=1e-5)
    assert body_dp == pytest.approx(-fluid_dp, rel=1e-4)

"""Rigid bodies: polygon geometry, checks of a scene's bodies, and their device state.

A body is a convex polygon in its own frame (counter-clockwise), placed by a translation: the
motions here (fixed, prescribed constant velocity, vertical free drop) do not rotate it. Face i
runs from vertex i to vertex i+1; its outward normal points into the fluid.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from .config import BodySpec, Scene, SceneError
from .kernels import bodies as body_kernels

MOTION_CODES = {"fixed": 0, "prescribed": 1, "free_drop": 2}


def body_polygon(spec: BodySpec) -> np.ndarray:
    """Vertices (n, 2) in the body frame, counter-clockwise. A wedge has its apex at the origin and
    the chines at (+-beam/2, beam/2 tan(deadrise)); face 0 runs from the apex to the starboard
    chine, the last face from the port chine back to the apex. Above the chines the model has
    vertical sides of `side_height` (drop-test wedges are built on a box): the mirror ghosts of
    the bottom faces need a body at least one kernel radius deep, which a bare 15-degree triangle
    (0.067 m high at the chine) is not."""
    if spec.shape == "wedge":
        half = 0.5 * spec.beam
        top = half * math.tan(math.radians(spec.deadrise))
        if spec.side_height > 0.0:
            deck = top + spec.side_height
            return np.array([[0.0, 0.0], [half, top], [half, deck], [-half, deck], [-half, top]])
        return np.array([[0.0, 0.0], [half, top], [-half, top]])
    v = np.array(spec.vertices, dtype=float)
    return v


def _polygon_problem(v: np.ndarray) -> str | None:
    if v.ndim != 2 or v.shape[1] != 2:
        return "vertices must be a list of [x, y] pairs"
    if len(v) >= 2 and np.allclose(v[0], v[-1]):
        v = v[:-1]  # an explicitly closed list
    if len(v) < 3:
        return f"a closed polygon needs at least 3 distinct vertices, got {len(v)}"
    edges = np.roll(v, -1, axis=0) - v
    if np.any(np.linalg.norm(edges, axis=1) < 1e-12):
        return "two consecutive vertices coincide"
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    if area <= 0:
        return "the polygon must be counter-clockwise with a positive area (reverse the vertex order)"
    cross = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    if np.any(cross <= 1e-14):
        return "the polygon must be convex (a non-convex hull section is not supported yet)"
    return None


def polygon_vertices(spec: BodySpec) -> np.ndarray:
    v = body_polygon(spec)
    if len(v) >= 2 and np.allclose(v[0], v[-1]):
        v = v[:-1]
    return v


def faces_of(v: np.ndarray):
    p0 = v
    p1 = np.roll(v, -1, axis=0)
    t = p1 - p0
    length = np.linalg.norm(t, axis=1)
    t = t / length[:, None]
    n = np.column_stack([t[:, 1], -t[:, 0]])  # outward for counter-clockwise vertices
    return p0, t, n, length


def inside_polygon(points: np.ndarray, v: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Points inside the convex polygon v grown by `margin`."""
    p0, _t, n, _l = faces_of(v)
    dist = np.einsum("pfk,fk->pf", points[:, None, :] - p0[None, :, :], n)
    return np.all(dist < margin, axis=1)


def validate_bodies(scene: Scene) -> None:
    """Closed convex polygons, inside the tank (the symmetry plane may cut a body), no overlap
    with the water at t = 0 unless carve = true."""
    from .initial import lattice

    t = scene.tank
    f = scene.fluid
    dx = 1.0 / scene.numerics.resolution
    for i, b in enumerate(scene.bodies):
        where = f"bodies[{i}] ('{b.name}')"
        if b.shape == "polygon" and not b.vertices:
            raise SceneError(f"scene field '{where}.vertices': a polygon body needs vertices [[x, y], ...]")
        if b.shape == "wedge" and b.vertices:
            raise SceneError(f"scene field '{where}.vertices': a wedge is given by beam and deadrise; "
                             f"use shape = 'polygon' for vertices")
        v = body_polygon(b)
        problem = _polygon_problem(v)
        if problem:
            raise SceneError(f"scene field '{where}.vertices': {problem}")
        if len(b.position) != 2 or len(b.velocity) != 2:
            raise SceneError(f"scene field '{where}.position/velocity': expected [x, y]")
        world = polygon_vertices(b) + np.array(b.position)
        x_lo = -np.inf if t.symmetric else 0.0
        if world[:, 0].min() < x_lo or world[:, 0].max() > t.length or world[:, 1].min() < 0.0:
            raise SceneError(f"scene field '{where}.position': the body spans x [{world[:, 0].min():.4g}, "
                             f"{world[:, 0].max():.4g}] m, y from {world[:, 1].min():.4g} m: it must lie inside "
                             f"the tank (x in [0, {t.length}], y >= 0)")
        if t.symmetric and world[:, 0].min() < 0.0 and abs(b.position[0]) > 1e-12:
            raise SceneError(f"scene field '{where}.position': with tank.symmetric = 1 a body cut by the "
                             f"symmetry plane must be centred on it (position x = 0)")
        if b.motion == "free_drop" and abs(b.velocity[0]) > 0:
            raise SceneError(f"scene field '{where}.velocity': free_drop is vertical; the x velocity must be 0")
        for j, s in enumerate(b.sensors):
            vs = polygon_vertices(b)
            if s.face >= len(vs):
                raise SceneError(f"scene field '{where}.sensors[{j}].face': {s.face}; the body has faces 0..{len(vs) - 1}")
            length = float(np.linalg.norm(vs[(s.face + 1) % len(vs)] - vs[s.face]))
            if s.distance > length:
                raise SceneError(f"scene field '{where}.sensors[{j}].distance': {s.distance} m is beyond the "
                                 f"face's length {length:.4g} m")
        if not b.carve:
            water = lattice(f.x_start, f.x_start + f.width, 0.0, f.depth, dx)
            n_inside = int(inside_polygon(water, world, margin=0.25 * dx).sum())
            if n_inside:
                raise SceneError(f"scene field '{where}.position': the body overlaps the water at t = 0 "
                                 f"({n_inside} particles inside it); start it above the surface or set "
                                 f"carve = true to remove that water")


@dataclass
class BodyGeometry:
    names: list
    vertices: list  # per body (n, 2), body frame
    motion: np.ndarray
    mass: np.ndarray
    position0: np.ndarray
    velocity0: np.ndarray


def body_geometry(scene: Scene) -> BodyGeometry:
    bs = scene.bodies
    return BodyGeometry(
        names=[b.name for b in bs],
        vertices=[polygon_vertices(b) for b in bs],
        motion=np.array([MOTION_CODES[b.motion] for b in bs], dtype=np.int32),
        mass=np.array([b.mass for b in bs], dtype=np.float32),
        position0=np.array([b.position for b in bs], dtype=np.float32).reshape(-1, 2),
        velocity0=np.array([b.velocity for b in bs], dtype=np.float32).reshape(-1, 2),
    )


OBTUSE_COS = 1e-9  # a vertex is shared by its faces when its interior angle is >= 90 degrees


def shared_neighbours(v: np.ndarray, offset: int = 0):
    """For each face: the previous / next face if they meet at a vertex with an interior angle of
    90 degrees or more, else -1 (see kernels/bodies.py)."""
    _p0, t, _n, _l = faces_of(v)
    m = len(v)
    prev = np.full(m, -1, dtype=np.int32)
    nxt = np.full(m, -1, dtype=np.int32)
    for f in range(m):
        g = (f + 1) % m
        # interior angle at the vertex between face f and g is pi - turning angle; >= 90 deg
        # exactly when the tangents t_f . t_g >= 0
        if float(np.dot(t[f], t[g])) >= -OBTUSE_COS:
            nxt[f] = g + offset
            prev[g] = f + offset
    return prev, nxt


def face_bins(geom: BodyGeometry, bin_width: float):
    """Wall-pressure bins along every face: (first bin per face, bin count per face, total)."""
    counts = []
    for v in geom.vertices:
        _p0, _t, _n, length = faces_of(v)
        counts += [max(int(np.ceil(l / bin_width)), 1) for l in length]
    counts = np.array(counts, dtype=np.int32)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int32)
    return first, counts, int(counts.sum())


def empty_faces(device) -> body_kernels.BodyFaces:
    """A BodyFaces with no faces, for kernels specialised without bodies (the argument is unused)."""
    faces = body_kernels.BodyFaces()
    for name in ("p0", "tangent", "normal"):
        setattr(faces, name, wp.zeros(0, dtype=wp.vec2, device=device))
    faces.length = wp.zeros(0, dtype=float, device=device)
    for name in ("body", "first_face", "face_count", "share_prev", "share_next", "bin_first", "bin_count"):
        setattr(faces, name, wp.zeros(0, dtype=int, device=device))
    faces.bin_width = 1.0
    return faces


def device_faces(geom: BodyGeometry, device, bin_width: float) -> body_kernels.BodyFaces:
    p0s, ts, ns, ls, owner, prevs, nexts, first, count = [], [], [], [], [], [], [], [], []
    for k, v in enumerate(geom.vertices):
        p0, t, n, length = faces_of(v)
        first.append(sum(len(x) for x in ls))
        count.append(len(v))
        prev, nxt = shared_neighbours(v, offset=sum(len(x) for x in ls))
        prevs.append(prev)
        nexts.append(nxt)
        p0s.append(p0)
        ts.append(t)
        ns.append(n)
        ls.append(length)
        owner += [k] * len(v)
    faces = body_kernels.BodyFaces()
    faces.p0 = wp.array(np.concatenate(p0s).astype(np.float32), dtype=wp.vec2, device=device)
    faces.tangent = wp.array(np.concatenate(ts).astype(np.float32), dtype=wp.vec2, device=device)
    faces.normal = wp.array(np.concatenate(ns).astype(np.float32), dtype=wp.vec2, device=device)
    faces.length = wp.array(np.concatenate(ls).astype(np.float32), dtype=float, device=device)
    faces.body = wp.array(np.array(owner, dtype=np.int32), dtype=int, device=device)
    faces.first_face = wp.array(np.array(first, dtype=np.int32), dtype=int, device=device)
    faces.face_count = wp.array(np.array(count, dtype=np.int32), dtype=int, device=device)
    faces.share_prev = wp.array(np.concatenate(prevs), dtype=int, device=device)
    faces.share_next = wp.array(np.concatenate(nexts), dtype=int, device=device)
    bin_first, bin_count, _total = face_bins(geom, bin_width)
    faces.bin_first = wp.array(bin_first, dtype=int, device=device)
    faces.bin_count = wp.array(bin_count, dtype=int, device=device)
    faces.bin_width = float(bin_width)
    return faces


class BodyState:
    """Body position and velocity on the device (one entry per body)."""

    def __init__(self, geom: BodyGeometry, device):
        self.pos = wp.array(geom.position0, dtype=wp.vec2, device=device)
        self.vel = wp.array(geom.velocity0, dtype=wp.vec2, device=device)

    @classmethod
    def like(cls, other: "BodyState") -> "BodyState":
        new = cls.__new__(cls)
        new.pos = wp.clone(other.pos)
        new.vel = wp.clone(other.vel)
        return new

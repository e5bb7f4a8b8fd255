"""Rigid bodies: polygon geometry, checks of a scene's bodies, and their device state.

A body is a simple polygon in its own frame (counter-clockwise), placed by a translation: the
motions here (fixed, prescribed constant velocity, vertical free drop) do not rotate it. Face i
runs from vertex i to vertex i+1; its outward normal points into the fluid. Its boundary is
either mirror ghosts about the faces (convex bodies, kernels/bodies.py) or fixed boundary
particles filling it to a kernel radius below the surface (any polygon, kernels/boundary.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from .config import BodySpec, Scene, SceneError
from .kernels import bodies as body_kernels

MOTION_CODES = {"fixed": 0, "prescribed": 1, "free_drop": 2}
BOUNDARY_CODES = {"mirror": 0, "particles": 1}


def body_polygon(spec: BodySpec) -> np.ndarray:
    """Vertices (n, 2) in the body frame, counter-clockwise. A wedge has its apex at the origin and
    the chines at (+-beam/2, beam/2 tan(deadrise)); face 0 runs from the apex to the starboard
    chine, the last face from the port chine back to the apex. Above the chines the model has
    vertical sides of `side_height` (drop-test wedges are built on a box): the mirror ghosts of
    the bottom faces need a body at least one kernel radius deep, which a bare 15-degree triangle
    (0.067 m high at the chine) is not. With `plate_depth` > 0 a vertical plate of
    `plate_thickness` hangs outboard of each chine to plate_depth below it (Whelan's wedge with
    side plates): an arch each side of the wedge, and a concave corner where plate meets wedge."""
    if spec.shape == "wedge":
        half = 0.5 * spec.beam
        top = half * math.tan(math.radians(spec.deadrise))
        deck = top + spec.side_height
        if spec.plate_depth > 0.0:
            low, out = top - spec.plate_depth, half + spec.plate_thickness
            return np.array([[0.0, 0.0], [half, top], [half, low], [out, low], [out, deck],
                             [-out, deck], [-out, low], [-half, low], [-half, top]])
        if spec.side_height > 0.0:
            return np.array([[0.0, 0.0], [half, top], [half, deck], [-half, deck], [-half, top]])
        return np.array([[0.0, 0.0], [half, top], [-half, top]])
    return np.array(spec.vertices, dtype=float)


def _polygon_problem(v: np.ndarray, dx: float) -> str | None:
    """What makes v unusable as a body outline, in words, or None."""
    if v.ndim != 2 or v.shape[1] != 2:
        return "vertices must be a list of [x, y] pairs"
    if len(v) >= 2 and np.allclose(v[0], v[-1]):
        v = v[:-1]  # an explicitly closed list
    if len(v) < 3:
        return f"a closed polygon needs at least 3 distinct vertices, got {len(v)} (the outline is open)"
    lengths = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
    short = np.flatnonzero(lengths < 0.1 * dx)
    if len(short):
        i = int(short[0])
        return (f"edge {i} (vertex {i} to {(i + 1) % len(v)}) is {lengths[i]:.3g} m long, shorter than dx/10 = "
                f"{0.1 * dx:.3g} m: merge those vertices")
    crossing = crossing_edges(v)
    if crossing is not None:
        i, j = crossing
        return f"the outline crosses itself: edge {i} meets edge {j} (a body must be a simple polygon)"
    area = polygon_area(v)
    if abs(area) < 1e-12:
        return "the vertices enclose no area (they lie on a line: the outline is open)"
    if area < 0:
        return "the vertices run clockwise; list them counter-clockwise (reverse the order)"
    return None


def boundary_method(spec: BodySpec) -> str:
    """'mirror' or 'particles': what `boundary = auto` means for this body's outline."""
    if spec.boundary != "auto":
        return spec.boundary
    return "mirror" if is_convex(polygon_vertices(spec)) else "particles"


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


def polygon_area(v: np.ndarray) -> float:
    """Signed area (shoelace): positive for counter-clockwise vertices."""
    return 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))


def is_convex(v: np.ndarray) -> bool:
    """A counter-clockwise polygon turns left (or runs straight on) at every vertex."""
    edges = np.roll(v, -1, axis=0) - v
    cross = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    return bool(np.all(cross >= -1e-12 * np.max(np.abs(v)) ** 2))


def crossing_edges(v: np.ndarray):
    """The first pair (i, j) of non-adjacent edges that touch or cross, else None."""
    p, q = v, np.roll(v, -1, axis=0)
    m = len(v)

    def orient(a, b, c):  # sign of the turn a -> b -> c, for every pair of edges
        return np.sign((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
                       - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))

    pi, qi, pj, qj = p[:, None], q[:, None], p[None, :], q[None, :]
    o1, o2 = orient(pi, qi, pj), orient(pi, qi, qj)
    o3, o4 = orient(pj, qj, pi), orient(pj, qj, qi)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    # collinear overlap or a vertex lying on another edge counts as touching
    def on_segment(a, b, c):  # c on segment ab, given collinear
        return ((np.minimum(a[..., 0], b[..., 0]) <= c[..., 0]) & (c[..., 0] <= np.maximum(a[..., 0], b[..., 0]))
                & (np.minimum(a[..., 1], b[..., 1]) <= c[..., 1]) & (c[..., 1] <= np.maximum(a[..., 1], b[..., 1])))
    touch = (((o1 == 0) & on_segment(pi, qi, pj)) | ((o2 == 0) & on_segment(pi, qi, qj))
             | ((o3 == 0) & on_segment(pj, qj, pi)) | ((o4 == 0) & on_segment(pj, qj, qi)))
    i, j = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
    adjacent = (np.abs(i - j) <= 1) | (np.abs(i - j) == m - 1)
    bad = (proper | touch) & ~adjacent & (i < j)
    if not bad.any():
        return None
    k = int(np.argmax(bad.ravel()))
    return divmod(k, m)


def segment_distances(points: np.ndarray, v: np.ndarray):
    """Distance of each point to each face (segment), (n_points, n_faces), and the position of
    the nearest point along the face, clamped to [0, length]."""
    p0, t, _n, length = faces_of(v)
    rel = points[:, None, :] - p0[None, :, :]
    s = np.clip(np.einsum("pfk,fk->pf", rel, t), 0.0, length[None, :])
    nearest = p0[None, :, :] + s[..., None] * t[None, :, :]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2), s


def inside_polygon(points: np.ndarray, v: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Points inside the simple polygon v (crossing number) or within `margin` of its boundary."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    a, b = v, np.roll(v, -1, axis=0)
    px, py = points[:, 0:1], points[:, 1:2]
    straddles = (a[None, :, 1] > py) != (b[None, :, 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[None, :, 0] + (py - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
    inside = (np.count_nonzero(straddles & (px < x_cross), axis=1) % 2) == 1
    if margin > 0.0:
        inside |= segment_distances(points, v)[0].min(axis=1) < margin
    return inside


def boundary_particles(v: np.ndarray, dx: float, depth: float):
    """Fixed boundary particles filling the body to `depth` below its surface (Adami et al. 2012),
    in the body frame: layers at (j + 1/2) dx below each face, spaced about dx along it, and arcs
    of the same radii about each reflex vertex (a concave corner of the body, where the side plate
    meets the wedge), which the faces' layers do not reach. Each point is kept by the face (or
    vertex) it is nearest to, so the layers of two faces meeting at a corner neither overlap nor
    leave a gap, and a body thinner than 2 depth is filled once. Returns the points and, for each,
    the face it is nearest to (its wall-pressure bins)."""
    p0, t, n, length = faces_of(v)
    m = len(v)
    layers = max(int(np.ceil(depth / dx - 0.5)), 1)
    offsets = (np.arange(layers) + 0.5) * dx
    points, origin = [], []
    for f in range(m):
        count = max(int(round(length[f] / dx)), 1)
        s = (np.arange(count) + 0.5) * (length[f] / count)
        grid = p0[f] + s[:, None, None] * t[f] - offsets[None, :, None] * n[f]
        points.append(grid.reshape(-1, 2))
        origin.append(np.full(count * layers, f))
    for f in range(m):  # reflex vertex between face f-1 and face f
        g = (f - 1) % m
        turn = t[g, 0] * t[f, 1] - t[g, 1] * t[f, 0]
        if turn >= 0.0:
            continue
        a0 = np.arctan2(-n[g, 1], -n[g, 0])
        sweep = np.arctan2(t[g, 0] * t[f, 1] - t[g, 1] * t[f, 0], float(np.dot(t[g], t[f])))  # < 0: clockwise
        for r in offsets:
            count = int(round(abs(sweep) * r / dx))
            if count < 1:
                continue
            angles = a0 + sweep * (np.arange(count) + 0.5) / count
            points.append(v[f] + r * np.column_stack([np.cos(angles), np.sin(angles)]))
            # the vertex's points bin with the face whose inward normal they are nearer
            origin.append(np.where(np.arange(count) + 0.5 < 0.5 * count, g, f) + m)
    points = np.concatenate(points)
    origin = np.concatenate(origin)
    dist, _s = segment_distances(points, v)
    nearest = dist.min(axis=1)
    tol = 1e-6 * dx
    from_face = origin < m
    face = np.where(from_face, origin, origin - m)
    first_nearest = np.argmax(dist <= nearest[:, None] + tol, axis=1)
    keep = np.where(from_face, first_nearest == face, nearest >= dist[np.arange(len(points)), face] - tol)
    keep &= inside_polygon(points, v) & (nearest < depth)
    return points[keep], face[keep].astype(np.int32)


def validate_bodies(scene: Scene) -> None:
    """Simple counter-clockwise polygons (convex for mirror ghosts), inside the tank (the symmetry
    plane may cut a body), no overlap with the water at t = 0 unless carve = true."""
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
        if b.shape == "wedge" and b.plate_depth > 0.0 and b.side_height <= 0.0:
            raise SceneError(f"scene field '{where}.side_height': side plates hang from the sides above the chines; "
                             f"side_height must be > 0 with plate_depth > 0")
        v = body_polygon(b)
        problem = _polygon_problem(v, dx)
        if problem:
            field = "shape" if b.shape == "wedge" else ("vertices_file" if b.vertices_file else "vertices")
            raise SceneError(f"scene field '{where}.{field}': {problem}")
        if b.boundary == "mirror" and not is_convex(polygon_vertices(b)):
            raise SceneError(f"scene field '{where}.boundary': 'mirror' ghosts need a convex body, and this outline "
                             f"has a concave corner; allowed here: 'particles' or 'auto'")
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
    boundary: np.ndarray  # per body: BOUNDARY_CODES of its boundary method

    @property
    def has_mirror(self) -> bool:
        return bool(np.any(self.boundary == BOUNDARY_CODES["mirror"]))

    @property
    def has_particles(self) -> bool:
        return bool(np.any(self.boundary == BOUNDARY_CODES["particles"]))


@dataclass
class BoundaryParticles:
    """The fixed boundary particles of the bodies with boundary = particles, in their body frames."""
    local: np.ndarray  # (n, 2) position in the body frame
    body: np.ndarray  # (n,) owning body
    face: np.ndarray  # (n,) global index of the face each is nearest to (wall-pressure bins)

    def __len__(self) -> int:
        return len(self.body)


def boundary_particle_set(geom: BodyGeometry, dx: float, depth: float, symmetric: bool) -> BoundaryParticles:
    """Every particles-body's boundary particles. With a symmetry plane the body is centred on
    x = 0 and only its x > 0 half is kept: the plane images it like the fluid (kernels/ghosts.py)."""
    local, body, face = [np.zeros((0, 2))], [np.zeros(0, dtype=np.int32)], [np.zeros(0, dtype=np.int32)]
    first_face = 0
    for k, v in enumerate(geom.vertices):
        if geom.boundary[k] == BOUNDARY_CODES["particles"]:
            pts, f = boundary_particles(v, dx, depth)
            if symmetric:
                world_x = pts[:, 0] + geom.position0[k][0]
                pts, f = pts[world_x > 0.0], f[world_x > 0.0]
            local.append(pts)
            body.append(np.full(len(pts), k, dtype=np.int32))
            face.append(f + first_face)
        first_face += len(v)
    return BoundaryParticles(np.concatenate(local), np.concatenate(body), np.concatenate(face).astype(np.int32))


def body_geometry(scene: Scene) -> BodyGeometry:
    bs = scene.bodies
    return BodyGeometry(
        boundary=np.array([BOUNDARY_CODES[boundary_method(b)] for b in bs], dtype=np.int32),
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

"""Rigid bodies: ghost particles about convex polygon faces, and the body's equation of motion.
(Bodies of any outline use boundary particles instead: kernels/boundary.py.)

Ghosts (paper section 2.6, extended to moving convex bodies). A fluid particle a within the
support radius of face f is mirrored about the face's line, x_g = x_a - 2 d n. At a vertex whose
interior angle is 90 degrees or more (a wedge's apex) the two faces share the body's inside along
the angle's bisector: the ghost of face f is kept only if it is deeper below the neighbouring face
than below f. Each interior point near such a vertex is then the image of exactly one exterior
point, so the ghosts fill the body once, without the double counting of plain face mirrors. At
an acute vertex (a wedge's chine, 15 degrees) the neighbour's share would be a sliver, thinner
than the kernel, whose sources (water above the deck) are usually absent: there face f mirrors
over its full depth. A ghost that falls outside the body (a body thinner than the kernel) is
dropped: beyond the body there is air, or water that sees the body's other face.
The ghost velocity reverses the normal velocity relative to the moving face:
u_g = u_a - 2((u_a - u_w) . n) n.
"""
import functools

import warp as wp

from .eos import TaitEOS
from .ghosts import emit_ghost, ghost_state_func, reflect_velocity
from .neighbours import NeighbourSet, planar

BISECTOR_TOLERANCE = wp.constant(1.0e-5)  # m
MOTION_FIXED = wp.constant(0)
MOTION_PRESCRIBED = wp.constant(1)
MOTION_FREE_DROP = wp.constant(2)


@wp.struct
class BodyFaces:
    p0: wp.array(dtype=wp.vec2)  # first vertex of each face, body frame
    tangent: wp.array(dtype=wp.vec2)  # unit vector from p0 to p1
    normal: wp.array(dtype=wp.vec2)  # outward unit normal (into the fluid)
    length: wp.array(dtype=float)
    body: wp.array(dtype=int)  # owning body
    first_face: wp.array(dtype=int)  # per body: index of its first face
    face_count: wp.array(dtype=int)  # per body
    share_prev: wp.array(dtype=int)  # the face before f if they share an obtuse vertex, else -1
    share_next: wp.array(dtype=int)  # the face after f, likewise
    box_lo: wp.array(dtype=wp.vec2)  # per body: its outline's bounding box, body frame (lets the
    box_hi: wp.array(dtype=wp.vec2)  # per-particle passes skip a body far from the particle)
    bin_first: wp.array(dtype=int)  # per face: first bin of its wall-pressure bins
    bin_count: wp.array(dtype=int)  # per face: number of bins (each bin_width long)
    bin_width: float


@wp.func
def near_box(faces: BodyFaces, k: int, p: wp.vec2, margin: float) -> bool:
    """Whether body-frame point p lies in body k's bounding box grown by `margin` (edges included)."""
    lo = faces.box_lo[k]
    hi = faces.box_hi[k]
    return p[0] >= lo[0] - margin and p[0] <= hi[0] + margin and p[1] >= lo[1] - margin and p[1] <= hi[1] + margin


@functools.cache
def water_coverage_kernel(smoothing):
    """For body_contact = "touch": the water's kernel coverage at the centre of each wall bin of a
    mirror body, sum over fluid b of V_b W(x_bin - x_b) over the water in front of the face, and
    over its images behind the static walls (a symmetry plane through the body continues the
    water); `coverage` zeroed before. Where the water touches a face it is about 1/2 (half a kernel
    full); where it has not reached the face yet it falls off with the gap (update_contact)."""
    w2 = smoothing.w2

    @wp.func
    def cover_faces(faces: BodyFaces, k: int, origin: wp.vec2, x: wp.vec2, volume: float, h: float, radius: float,
                    coverage: wp.array(dtype=float)):
        bw = faces.bin_width
        start = faces.first_face[k]
        for f in range(start, start + faces.face_count[k]):
            rel = x - (origin + faces.p0[f])
            d = wp.dot(rel, faces.normal[f])
            if d > 0.0 and d < radius:
                s = wp.dot(rel, faces.tangent[f])
                lo = wp.max(int(wp.floor((s - radius) / bw)), 0)
                hi = wp.min(int(wp.floor((s + radius) / bw)), faces.bin_count[f] - 1)
                for i in range(lo, hi + 1):
                    ds = s - (float(i) + 0.5) * bw
                    r2 = d * d + ds * ds
                    if r2 < radius * radius:
                        wp.atomic_add(coverage, faces.bin_first[f] + i, volume * w2(r2, h))

    @wp.kernel(module="unique")
    def water_coverage_at_faces(
        nb: NeighbourSet,
        faces: BodyFaces,
        boundary_kind: wp.array(dtype=int),
        body_pos: wp.array(dtype=wp.vec2),
        plane_point: wp.array(dtype=wp.vec2),
        plane_normal: wp.array(dtype=wp.vec2),
        h: float,
        radius: float,
        coverage: wp.array(dtype=float),
    ):
        a = wp.tid()
        xa = planar(nb.x[a])
        volume = nb.m[a] / nb.rho[a]
        for k in range(faces.first_face.shape[0]):
            if boundary_kind[k] != 0:
                continue
            origin = body_pos[k]
            if not near_box(faces, k, xa - origin, 2.0 * radius):
                continue
            if near_box(faces, k, xa - origin, radius):
                cover_faces(faces, k, origin, xa, volume, h, radius, coverage)
            for w in range(plane_point.shape[0]):
                dw = wp.dot(xa - plane_point[w], plane_normal[w])
                if dw < radius:
                    image = xa - 2.0 * dw * plane_normal[w]
                    if near_box(faces, k, image - origin, radius):
                        cover_faces(faces, k, origin, image, volume, h, radius, coverage)

    return water_coverage_at_faces


@wp.kernel
def update_contact(coverage: wp.array(dtype=float), dry: float, wet: float, release: float,
                   weight: wp.array(dtype=float)):
    """Each wall bin's contact weight from its coverage (water_coverage_kernel): it ramps from
    no wall at `dry` (air between) to the full wall at `wet` as the water arrives, and keeps the
    highest weight it has reached until the coverage falls below `release` (the water leaves the
    face), so that a wetted face, whose coverage stands a little under a lattice's 1/2 where the
    water's density and spacing at the wall are not the lattice's, keeps its wall. Continuous in
    time while the water stays: a step in the ghosts' mass is a pressure pulse."""
    b = wp.tid()
    c = coverage[b]
    if c < release:
        weight[b] = 0.0
    else:
        weight[b] = wp.max(weight[b], wp.clamp((c - dry) / (wet - dry), 0.0, 1.0))


@wp.func
def contact_weight(faces: BodyFaces, weight: wp.array(dtype=float), f: int, s: float) -> float:
    """The wall bins' contact weight (update_contact) at distance s along face f, interpolated
    between the bin centres."""
    u = s / faces.bin_width - 0.5
    last = faces.bin_count[f] - 1
    i0 = wp.clamp(int(wp.floor(u)), 0, last)
    i1 = wp.min(i0 + 1, last)
    t = wp.clamp(u - float(i0), 0.0, 1.0)
    return (1.0 - t) * weight[faces.bin_first[f] + i0] + t * weight[faces.bin_first[f] + i1]


@functools.cache
def body_ghost_kernel(hydrostatic: bool, touch: bool = False):
    """`touch` (numerics.body_contact = "touch"): a ghost only where the water touches the face,
    its mass scaled by contact_weight at its parent's foot on the face (the water coverage of this
    build, water_coverage_kernel); otherwise (the paper's "reach") every fluid particle within the support radius
    of a face has one."""
    ghost_state = ghost_state_func(hydrostatic)

    @wp.kernel(module="unique")
    def mirror_fluid_about_bodies(
        nb: NeighbourSet,
        faces: BodyFaces,
        boundary_kind: wp.array(dtype=int),
        body_pos: wp.array(dtype=wp.vec2),
        body_vel: wp.array(dtype=wp.vec2),
        radius: float,
        phase_eos: wp.array(dtype=TaitEOS),
        gravity: wp.vec2,
        first_slot: int,
        counter: wp.array(dtype=int),
        capacity: int,
        contact: wp.array(dtype=float),
    ):
        a = wp.tid()
        xa = planar(nb.x[a])
        for k in range(faces.first_face.shape[0]):
            if boundary_kind[k] != 0:
                continue  # a body with boundary particles (kernels/boundary.py)
            origin = body_pos[k]
            # a ghost needs the particle within radius of a face's line and extent, so within
            # sqrt(2) radius of the body's box along each axis
            if not near_box(faces, k, xa - origin, 1.5 * radius):
                continue
            start = faces.first_face[k]
            for f in range(start, start + faces.face_count[k]):
                n = faces.normal[f]
                rel = xa - (origin + faces.p0[f])
                d = wp.dot(rel, n)
                if d > 0.0 and d < radius:
                    s = wp.dot(rel, faces.tangent[f])
                    if s > -radius and s < faces.length[f] + radius:
                        xg = xa - 2.0 * d * n
                        # beyond the bisector of an obtuse vertex the ghost belongs to the neighbour
                        own = int(1)
                        # two mirror-image sources land on the bisector itself; a tolerance above
                        # float32 round-off gives such a ghost to the earlier face only
                        j = faces.share_prev[f]
                        if j >= 0:
                            if wp.dot(xg - (origin + faces.p0[j]), faces.normal[j]) > -d - BISECTOR_TOLERANCE:
                                own = 0
                        j = faces.share_next[f]
                        if j >= 0:
                            if wp.dot(xg - (origin + faces.p0[j]), faces.normal[j]) > -d + BISECTOR_TOLERANCE:
                                own = 0
                        for j2 in range(start, start + faces.face_count[k]):
                            if wp.dot(xg - (origin + faces.p0[j2]), faces.normal[j2]) >= 0.0:
                                own = 0
                        m_g = nb.m[a]
                        if wp.static(touch):
                            m_g = m_g * contact_weight(faces, contact, f, s)
                        if own == 1 and m_g > 0.0:
                            phase = nb.phase[a]
                            state = wp.static(ghost_state)(phase_eos[phase], gravity, xa, xg, nb.rho[a], nb.p[a])
                            vg = reflect_velocity(nb.v[a], body_vel[k], n)
                            emit_ghost(nb, counter, first_slot, capacity, xg, vg, state[0], state[1], m_g, k, f,
                                       phase)

    return mirror_fluid_about_bodies


@wp.kernel
def body_acceleration(
    motion: wp.array(dtype=int),
    mass: wp.array(dtype=float),
    fluid_force: wp.array(dtype=wp.vec2),
    gravity: wp.vec2,
    force_factor: wp.vec2,
    force: wp.array(dtype=wp.vec2),
    accel: wp.array(dtype=wp.vec2),
):
    """Acceleration of each body from the fluid force (momentum exchange with its ghosts).
    free_drop is vertical (1 DOF): a_y = F_y / m + g_y. With a symmetry plane the domain holds
    half the body's wetted surface: the whole body's force is force_factor = (0, 2) times it."""
    k = wp.tid()
    f = wp.cw_mul(fluid_force[k], force_factor)
    force[k] = f
    if motion[k] == MOTION_FREE_DROP:
        accel[k] = wp.vec2(0.0, f[1] / mass[k] + gravity[1])
    else:
        accel[k] = wp.vec2(0.0, 0.0)


@wp.kernel
def body_euler_update(
    pos0: wp.array(dtype=wp.vec2),
    vel0: wp.array(dtype=wp.vec2),
    vel_for_pos: wp.array(dtype=wp.vec2),
    accel: wp.array(dtype=wp.vec2),
    dt: float,
    pos: wp.array(dtype=wp.vec2),
    vel: wp.array(dtype=wp.vec2),
):
    """Body stage of the predictor-corrector, as for the fluid (fixed and prescribed bodies have
    zero acceleration, so they keep their velocity)."""
    k = wp.tid()
    p = pos0[k] + dt * vel_for_pos[k]
    v = vel0[k] + dt * accel[k]
    pos[k] = p
    vel[k] = v


@wp.kernel
def body_verlet_update(pos: wp.array(dtype=wp.vec2), vel: wp.array(dtype=wp.vec2),
                       accel: wp.array(dtype=wp.vec2), dt: float):
    k = wp.tid()
    v = vel[k]
    pos[k] = pos[k] + dt * v + (0.5 * dt * dt) * accel[k]
    vel[k] = v + dt * accel[k]


@wp.kernel
def reflect_out_of_bodies(
    x: wp.array(dtype=wp.vec2),
    v: wp.array(dtype=wp.vec2),
    faces: BodyFaces,
    body_pos: wp.array(dtype=wp.vec2),
    body_vel: wp.array(dtype=wp.vec2),
    particle_mass: wp.array(dtype=float),
    impulse: wp.array(dtype=wp.vec2),
    reflections: wp.array(dtype=int),
):
    """Impermeability safeguard for bodies, as reflect_through_walls is for the tank: a particle
    found inside a body (crossing number; at a spray root, a jet particle in tension pulled onto
    its own ghost) is mirrored out through its nearest face, and its normal velocity relative to
    the body is reversed if it points inward. The body takes the opposite impulse
    (apply_body_impulse), so momentum is kept. Every event is counted and reported."""
    i = wp.tid()
    xi = x[i]
    for k in range(faces.first_face.shape[0]):
        p = xi - body_pos[k]
        if not near_box(faces, k, p, 0.0):
            continue  # outside the bounding box: not inside the body
        start = faces.first_face[k]
        nearest = start
        best = float(1.0e30)
        crossings = int(0)
        for f in range(start, start + faces.face_count[k]):
            a = faces.p0[f]
            t = faces.tangent[f]
            b = a + faces.length[f] * t
            if (a[1] > p[1] and b[1] <= p[1]) or (b[1] > p[1] and a[1] <= p[1]):
                if p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]):
                    crossings += 1
            s = wp.clamp(wp.dot(p - a, t), 0.0, faces.length[f])
            d = wp.length(p - (a + s * t))
            if d < best:
                best = d
                nearest = f
        if crossings % 2 == 1:
            n = faces.normal[nearest]
            depth = wp.dot(p - faces.p0[nearest], n)  # < 0: behind the face
            xi = xi - 2.0 * depth * n
            vn = wp.dot(v[i] - body_vel[k], n)
            if vn < 0.0:
                v[i] = reflect_velocity(v[i], body_vel[k], n)
                wp.atomic_add(impulse, k, (2.0 * particle_mass[i] * vn) * n)
            wp.atomic_add(reflections, 0, 1)
    x[i] = xi


@wp.kernel
def apply_body_impulse(
    motion: wp.array(dtype=int),
    mass: wp.array(dtype=float),
    impulse: wp.array(dtype=wp.vec2),
    force_factor: wp.vec2,
    vel: wp.array(dtype=wp.vec2),
):
    """A free-dropping body takes the impulse of the particles mirrored out of it (vertical, and
    for the whole body with a symmetry plane, as in body_acceleration); fixed and prescribed
    bodies move as imposed."""
    k = wp.tid()
    if motion[k] == MOTION_FREE_DROP:
        j = wp.cw_mul(impulse[k], force_factor)
        vel[k] = vel[k] + wp.vec2(0.0, j[1] / mass[k])

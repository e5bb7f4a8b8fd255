"""Laminar (physical) viscosity, Morris, Fox & Zhu (1997) eq. 8; not in the paper.

    du_a/dt += sum_b m_b (mu_a + mu_b) / (rho_a rho_b) (r_ab . grad_a W_ab) / (r_ab^2 + eps h^2) u_ab

with mu = rho nu, a Brookshaw-type Laplacian nu lap(u) that converges on the viscous stress of
a Newtonian fluid, unlike the artificial viscosity of eq. 12 (which acts only on approaching
pairs and scales with h c0).

Walls: the mirror ghosts carry the free-slip velocity (kernels/ghosts.py), which is what the
pressure and artificial-viscosity terms need. For a no-slip wall this term replaces it by the
velocity that makes u vanish on the wall, u_g = -u_a for the parent a (Morris et al. 1997 with
the ghost as far behind the wall as the parent is in front), recovered from the stored free-slip
velocity by undoing each mirror the ghost lies behind: a corner ghost (behind two no-slip walls)
gets +u_a. A wall flagged free-slip (the symmetry plane) keeps its mirror. With
tank.ghost_velocity = "no_slip" the ghosts carry that velocity already (kernels/ghosts.py) and the
term, built with no_slip=False, reads them as they are. Body ghosts are not included: the scene
schema refuses viscosity with bodies.
"""
import functools

import warp as wp

from .ghosts import reflect_velocity
from .neighbours import OWNER_FLUID, OWNER_WALL, NeighbourSet, planar


@wp.func
def no_slip_ghost_velocity(
    xg: wp.vec2,
    vg: wp.vec2,
    plane_point: wp.array(dtype=wp.vec2),
    plane_normal: wp.array(dtype=wp.vec2),
    plane_no_slip: wp.array(dtype=int),
) -> wp.vec2:
    zero = wp.vec2(0.0, 0.0)
    parent = vg
    for k in range(plane_point.shape[0]):  # the tank's walls are perpendicular: mirrors commute
        if wp.dot(xg - plane_point[k], plane_normal[k]) < 0.0:
            parent = reflect_velocity(parent, zero, plane_normal[k])
    image = parent
    for k in range(plane_point.shape[0]):
        if wp.dot(xg - plane_point[k], plane_normal[k]) < 0.0:
            if plane_no_slip[k] != 0:
                image = -image
            else:
                image = reflect_velocity(image, zero, plane_normal[k])
    return image


@functools.cache
def laminar_viscosity_kernel(smoothing, no_slip: bool):
    """Adds the viscous acceleration to `accel` (after the continuity-momentum pass)."""
    grad_factor = smoothing.grad_factor  # (dW/dr)/r from r^2, as in the rates kernel

    @wp.kernel(module="unique")
    def laminar_viscosity(
        nb: NeighbourSet,
        h: float,
        radius: float,
        eps: float,
        nu: float,
        plane_point: wp.array(dtype=wp.vec2),
        plane_normal: wp.array(dtype=wp.vec2),
        plane_no_slip: wp.array(dtype=int),
        accel: wp.array(dtype=wp.vec2),
        first: int,
    ):
        a = wp.tid() + first
        xa = nb.x[a]
        va = nb.v[a]
        inv_rho_a = 1.0 / nb.rho[a]
        radius2 = radius * radius
        eps_h2 = eps * h * h
        acc = wp.vec2(0.0, 0.0)
        b = int(0)
        query = wp.hash_grid_query(nb.grid, xa, radius)
        while wp.hash_grid_query_next(query, b):
            r_ab = planar(xa - nb.x[b])
            r2 = wp.dot(r_ab, r_ab)
            owner = nb.owner[b]
            if r2 < radius2 and b != a and (owner == OWNER_FLUID or owner == OWNER_WALL):
                vb = nb.v[b]
                if wp.static(no_slip):
                    if owner == OWNER_WALL:
                        vb = no_slip_ghost_velocity(planar(nb.x[b]), vb, plane_point, plane_normal, plane_no_slip)
                # r . grad W = r dW/dr = r^2 (dW/dr)/r
                coef = nb.m[b] * nu * (inv_rho_a + 1.0 / nb.rho[b]) * r2 * wp.static(grad_factor)(r2, h) / (r2 + eps_h2)
                acc += coef * (va - vb)
        accel[a] = accel[a] + acc

    return laminar_viscosity

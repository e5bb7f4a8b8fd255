"""Copies the fluid state into the neighbour set, with the per-particle terms of the pair loops:
pressure (paper eq. 9), P/rho^2 and sound speed."""
import warp as wp

from .eos import TaitEOS, tait_pressure, tait_sound_speed
from .neighbours import NeighbourSet


@wp.kernel
def gather_fluid(
    x: wp.array(dtype=wp.vec2),
    v: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
    eos: TaitEOS,
    nb: NeighbourSet,
):
    i = wp.tid()
    xi = x[i]
    nb.x[i] = wp.vec3(xi[0], xi[1], 0.0)
    nb.v[i] = v[i]
    ri = rho[i]
    nb.rho[i] = ri
    p = tait_pressure(eos, ri)
    nb.p[i] = p
    nb.p_over_rho2[i] = p / (ri * ri)
    nb.c[i] = tait_sound_speed(eos, ri)


@wp.kernel
def particle_terms(eos: TaitEOS, nb: NeighbourSet, first: int):
    """P/rho^2 and c of the particles from `first` on (the ghosts, once their pressure is known),
    once per build: the pair loops read them instead of evaluating the Tait power law for every
    neighbour pair."""
    i = wp.tid() + first
    rho = nb.rho[i]
    nb.p_over_rho2[i] = nb.p[i] / (rho * rho)
    nb.c[i] = tait_sound_speed(eos, rho)

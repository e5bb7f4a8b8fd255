"""Copies the fluid state into the neighbour set (and computes its pressure, paper eq. 9)."""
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
    nb.rho[i] = rho[i]
    nb.p[i] = tait_pressure(eos, rho[i])


@wp.kernel
def particle_terms(eos: TaitEOS, nb: NeighbourSet):
    """P/rho^2 and c of every particle of the set (fluid and ghosts), once per build: the pair
    loops read them instead of evaluating the Tait power law for every neighbour pair."""
    i = wp.tid()
    rho = nb.rho[i]
    nb.p_over_rho2[i] = nb.p[i] / (rho * rho)
    nb.c[i] = tait_sound_speed(eos, rho)

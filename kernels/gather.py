"""Copies the fluid state into the neighbour set, with its pressure (paper eq. 9)."""
import warp as wp

from .eos import TaitEOS, tait_pressure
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
    nb.p[i] = tait_pressure(eos, ri)

"""Density re-initialisation with the first-order MLS kernel (paper eq. 14).

    rho_a = sum_b m_b W^MLS_ab,   W^MLS_ab = (beta . p_ab) W_ab,   p_ab = [1, (x_a-x_b)/h, (y_a-y_b)/h]
    beta  = A^-1 e1,              A = sum_b W_ab (m_b/rho_b) p_ab p_ab^T

(Belytschko et al. 1998; Colagrossi & Landrini 2003.) Scaling the offsets by h keeps A of order
one, so one threshold on det(A) detects an ill-conditioned moment matrix (a particle with few
neighbours, in spray or at a sharp free-surface tip); there the zeroth-order Shepard filter
rho_a = sum_b m_b W_ab / sum_b (m_b/rho_b) W_ab is used instead. In one pass we accumulate A and
s = sum_b m_b W_ab p_ab, since rho_a = beta . s.
"""
import functools

import warp as wp

from .neighbours import NeighbourSet, planar

# det(A) of a full kernel support is about 1/4 (Gaussian, unit-h moments of 1/2 each); a tenth of a
# percent of that marks a near-singular moment matrix.
MLS_MIN_DETERMINANT = wp.constant(2.5e-4)


@functools.cache
def mls_density_kernel(smoothing):
    w2 = smoothing.w2  # W from r^2: no square root for the Gaussian

    @wp.kernel(module="unique")
    def mls_density(nb: NeighbourSet, h: float, radius: float,
                    rho_out: wp.array(dtype=float), used_shepard: wp.array(dtype=int), first: int):
        a = wp.tid() + first  # launches may cover a slice of the fluid (one per CPU thread)
        xa = nb.x[a]
        moment = wp.mat33(0.0)
        s = wp.vec3(0.0)
        radius2 = radius * radius
        inv_h = 1.0 / h
        b = int(0)
        query = wp.hash_grid_query(nb.grid, xa, radius)
        while wp.hash_grid_query_next(query, b):
            r_ab = planar(xa - nb.x[b])
            r2 = wp.dot(r_ab, r_ab)
            if r2 < radius2:
                w_ab = wp.static(w2)(r2, h)
                p = wp.vec3(1.0, r_ab[0] * inv_h, r_ab[1] * inv_h)
                m_b = nb.m[b]
                moment += (w_ab * m_b / nb.rho[b]) * wp.outer(p, p)
                s += (m_b * w_ab) * p
        det = wp.determinant(moment)
        if det > MLS_MIN_DETERMINANT:
            beta = wp.inverse(moment) * wp.vec3(1.0, 0.0, 0.0)
            rho_out[a] = wp.dot(beta, s)
            used_shepard[a] = 0
        else:
            rho_out[a] = s[0] / moment[0, 0]
            used_shepard[a] = 1

    return mls_density

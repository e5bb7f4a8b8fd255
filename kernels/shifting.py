"""Particle shifting: a small displacement down the particle-concentration gradient (not in the paper).

    dr_a = -A h |u_a| dt sum_b [1 + R (W_ab / W(dx))^4] V_b grad_a W_ab            (1)

The sum is the concentration gradient with the anti-clumping weight of Sun et al. (2017, the
delta+-SPH, eq. 7; R = 0.2, exponent 4); the scale A h |u_a| dt is the local-speed form of Skillen
et al. (2013), used by DualSPHysics, so water at rest is never shifted. A particle whose kernel
is truncated by a free surface would be pushed out through it (its concentration gradient points
into the fluid); there the shift keeps only its part along the surface (Lind et al. 2012).
Such a particle is detected by the divergence of the position,

    div r_a = -sum_b V_b r_ab . grad_a W_ab,                                        (2)

which is 2 in a full 2D support and about 1 on a flat surface; below FREE_SURFACE_DIV_R the
particle counts as a free-surface particle, its outward normal is -sum_b V_b grad_a W_ab
normalised. Density and velocity are carried to the shifted position to first order (Xu et al.
2009; Lind et al. 2012), with the SPH gradients

    grad f_a = sum_b V_b (f_b - f_a) grad_a W_ab,      f_a += grad f_a . dr_a        (3)

so that a particle shifted across a pressure gradient takes the pressure of where it lands.

Ghosts take part as neighbours, so a particle next to a wall or a body sees a full support and
is not pulled into it. The sums run over the neighbour set in cell order (kernels/cells.py), as
the rates and the MLS do, so that shifting needs no HashGrid.
"""
import functools

import warp as wp

from .cells import CellOrderedSet, cell_of, reach_rows, row_run

ANTI_CLUMPING_R = wp.constant(0.2)
# Lind et al. (2012) use 1.5 in 2D for the free-surface threshold of div r (full support: 2).
FREE_SURFACE_DIV_R = wp.constant(1.5)


@functools.cache
def shifting_kernel(smoothing):
    w2, grad_factor = smoothing.w2, smoothing.grad_factor  # from r^2, as in the rates kernel

    @wp.kernel(module="unique")
    def shift_particles(cs: CellOrderedSet, h: float, radius: float, w_dx: float, coefficient: float, dt: float,
                        x: wp.array(dtype=wp.vec2), v: wp.array(dtype=wp.vec2), rho: wp.array(dtype=float),
                        first: int):
        a = wp.tid() + first  # a fluid position in cell order; launches may cover a slice (one per CPU thread)
        xa = cs.x[a]
        radius2 = radius * radius
        gradient = wp.vec2(0.0, 0.0)
        inward = wp.vec2(0.0, 0.0)
        div_r = float(0.0)
        rho_a = cs.rho[a]
        v_a = cs.v[a]
        grad_rho = wp.vec2(0.0, 0.0)
        grad_v = wp.mat22(0.0)
        ix, iy = cell_of(cs, xa)
        row_first, row_end = reach_rows(cs, iy)
        for ghosts in range(2):  # the fluid's runs, then the ghosts'
            for row in range(row_first, row_end):
                run_first, run_end = row_run(cs, ghosts, row, ix)
                for b in range(run_first, run_end):
                    r_ab = xa - cs.x[b]
                    r2 = wp.dot(r_ab, r_ab)
                    if r2 < radius2 and b != a:
                        rho_b = cs.rho[b]
                        volume_grad_w = r_ab * (cs.m[b] / rho_b * wp.static(grad_factor)(r2, h))
                        ratio = wp.static(w2)(r2, h) / w_dx
                        gradient += (1.0 + ANTI_CLUMPING_R * ratio * ratio * ratio * ratio) * volume_grad_w
                        inward += volume_grad_w
                        div_r -= wp.dot(r_ab, volume_grad_w)
                        grad_rho += (rho_b - rho_a) * volume_grad_w
                        grad_v += wp.outer(cs.v[b] - v_a, volume_grad_w)
        shift = -(coefficient * h * wp.length(v_a) * dt) * gradient
        if div_r < FREE_SURFACE_DIV_R:
            inward_length = wp.length(inward)
            if inward_length > 0.0:
                n = inward / inward_length
                shift = shift - wp.dot(shift, n) * n
        i = cs.index[a]
        x[i] = x[i] + shift
        rho[i] = rho[i] + wp.dot(grad_rho, shift)
        v[i] = v[i] + grad_v * shift

    return shift_particles

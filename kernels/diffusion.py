"""The renormalised density gradient of the delta-SPH density diffusion (numerics.delta_form =
"renormalised"; Antuono et al. 2010, Comput. Phys. Commun. 181: 532-549, eq. 5-6; Marrone et al.
2011, Comput. Methods Appl. Mech. Engrg. 200: 1526-1542, for impacts).

    <grad rho>^L_a = L_a sum_b V_b (rho_b - rho_a) grad_a W_ab
    L_a = M_a^-1,   M_a = -sum_b V_b grad_a W_ab (x) r_ab = -sum_b V_b F_ab r_ab (x) r_ab          (1)

(grad_a W_ab = F_ab r_ab, r_ab = x_a - x_b.) M_a is the identity in a full support; L_a restores
the gradient of a linear density field exactly where the support is cut (a free surface, a
thin jet, the water at a body's face). The rates pass (kernels/rates.py) then diffuses

    psi_ab = (rho_a - rho_b) - 1/2 (<grad rho>^L_a + <grad rho>^L_b) . r_ab                     (2)

which vanishes for any linear density field, the hydrostatic one included. The hydrostatic form
(psi_ab = (rho_a - rho_b) - rho0 g . r_ab / c0^2, Fourtakas et al. 2019) removes only the
hydrostatic part, so where a kernel is cut across a dynamic pressure gradient (the spray root of
a slam) its Laplacian of the density has an O(1/h) error that moves mass out of the cut side.

The sums run over the fluid only: the mirror ghosts extend the density evenly across a face, which
(2) would read as a kink, so with this form a wall or a body is a cut in the support as a free
surface is, and (1) and (2) are consistent there. Where M_a is near singular (fewer neighbours
than a line of them: a particle alone in the spray) the gradient is the hydrostatic one, so that
(2) falls back to the hydrostatic form.
"""
import functools

import warp as wp

from .cells import CellOrderedSet, reach_of, row_run

# the smaller eigenvalue of M_a (1 in a full support, about 1/2 on a flat surface) below which
# L_a is not trusted
RENORMALISATION_MIN_EIGENVALUE = wp.constant(0.1)


@functools.cache
def renormalised_density_gradient_kernel(smoothing):
    grad_factor = smoothing.grad_factor_tabulated

    @wp.kernel(module="unique")
    def renormalised_density_gradient(cs: CellOrderedSet, h: float, radius: float, exp_table: wp.array(dtype=float),
                                      hydrostatic_gradient: wp.vec2, gradient: wp.array(dtype=wp.vec2), first: int):
        a = wp.tid() + first  # a fluid position in cell order; launches may cover a slice (one per CPU thread)
        xa = cs.motion[a].x
        rho_a = cs.state[a].rho
        radius2 = radius * radius
        moment = wp.mat22(0.0)
        raw = wp.vec2(0.0, 0.0)
        reach = reach_of(cs, xa)
        for row in range(reach.row_first, reach.row_end):
            run_first, run_end = row_run(cs, 0, row, reach)  # the fluid only (see the module's note)
            for b in range(run_first, run_end):
                r_ab = xa - cs.motion[b].x
                r2 = wp.dot(r_ab, r_ab)
                if r2 < radius2:  # b = a adds nothing: r_ab = 0
                    f_ab = wp.static(grad_factor)(r2, h, exp_table)
                    state_b = cs.state[b]
                    volume_f = (state_b.m / state_b.rho) * f_ab
                    raw += (volume_f * (state_b.rho - rho_a)) * r_ab
                    moment -= volume_f * wp.outer(r_ab, r_ab)
        half_trace = 0.5 * (moment[0, 0] + moment[1, 1])
        smallest = half_trace - wp.sqrt(wp.max(half_trace * half_trace - wp.determinant(moment), 0.0))
        if smallest > RENORMALISATION_MIN_EIGENVALUE:
            gradient[a] = wp.inverse(moment) * raw
        else:
            gradient[a] = hydrostatic_gradient

    return renormalised_density_gradient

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
is not pulled into it. The sums are taken in the pass of the rates (kernels/rates.py, specialised
with `shifting`) over the neighbour set of the step's last evaluation, pair by pair with the
rates, so they share its walk over the neighbours, its loads and its kernel gradient: each fluid
pair once, by its lower position, the other particle's terms going into the row of the slice
(`concentration_terms`); `apply_shift` adds up the rows and moves the particles.
"""
import warp as wp

from .cells import CellOrderedSet
from .reduce import rows_reaching

ANTI_CLUMPING_R = wp.constant(0.2)
# Lind et al. (2012) use 1.5 in 2D for the free-surface threshold of div r (full support: 2).
FREE_SURFACE_DIV_R = wp.constant(1.5)


@wp.struct
class ShiftingSums:
    """Per slice (row) and fluid position in cell order, the sums of eq. (1)-(3): a pair adds to
    both of its particles, to the other one's row of the slice that evaluates it (as the rates
    do, kernels/rates.py), and `apply_shift` adds the rows up."""

    gradient: wp.array2d(dtype=wp.vec2)  # eq. (1): sum_b [1 + R (W_ab / W(dx))^4] V_b grad_a W_ab
    inward: wp.array2d(dtype=wp.vec2)  # sum_b V_b grad_a W_ab (minus the free-surface normal)
    div_r: wp.array2d(dtype=float)  # eq. (2)
    grad_rho: wp.array2d(dtype=wp.vec2)  # eq. (3)
    grad_v: wp.array2d(dtype=wp.mat22)


def shifting_sums(rows: int, n: int, device) -> ShiftingSums:
    """Zeroed rows of partial sums for `rows` slices of n fluid particles."""
    sums = ShiftingSums()
    sums.gradient = wp.zeros((rows, n), dtype=wp.vec2, device=device)
    sums.inward = wp.zeros((rows, n), dtype=wp.vec2, device=device)
    sums.div_r = wp.zeros((rows, n), dtype=float, device=device)
    sums.grad_rho = wp.zeros((rows, n), dtype=wp.vec2, device=device)
    sums.grad_v = wp.zeros((rows, n), dtype=wp.mat22, device=device)
    return sums


@wp.func
def concentration_terms(r_dot_grad_w: float, grad_w: wp.vec2, w_over_w_dx: float, d_rho: float, d_v: wp.vec2):
    """One neighbour's terms of eq. (1)-(3) per unit volume of the neighbour, given the pair's
    r_ab . grad_a W_ab (r^2 times the gradient factor: no dot product), grad_a W_ab, W_ab / W(dx)
    and f_b - f_a of the density and the velocity: the anti-clumping gradient, the plain one (for
    the free-surface normal), the term of div r, and those of grad rho and grad u. The rates pass
    (kernels/rates.py) evaluates them once per pair and sums them for a times V_b and for b times
    V_a: grad_b W_ba = -grad_a W_ab flips the gradients and r_ba = -r_ab keeps the div r term, and
    the differences change sign with the gradient, so b takes minus the first two, plus the rest."""
    w2 = w_over_w_dx * w_over_w_dx
    clumping = 1.0 + ANTI_CLUMPING_R * w2 * w2
    return (clumping * grad_w, grad_w, -r_dot_grad_w, d_rho * grad_w, wp.outer(d_v, grad_w))


@wp.kernel
def apply_shift(sums: ShiftingSums, row_first: wp.array(dtype=int), written_end: wp.array(dtype=int),
                cs: CellOrderedSet, h: float, coefficient: float, dt: float,
                x: wp.array(dtype=wp.vec2), v: wp.array(dtype=wp.vec2), rho: wp.array(dtype=float)):
    """Eq. (1)-(3) from the rows of the slices (read and cleared as the rates' are, rows_reaching),
    onto the state (`x`, `v`, `rho`, in the state's order)."""
    j = wp.tid()
    first, own = rows_reaching(j, row_first, written_end, sums.div_r.shape[1])
    gradient = wp.vec2(0.0, 0.0)
    inward = wp.vec2(0.0, 0.0)
    div_r = float(0.0)
    grad_rho = wp.vec2(0.0, 0.0)
    grad_v = wp.mat22(0.0)
    for row in range(first, own + 1):
        gradient += sums.gradient[row, j]
        inward += sums.inward[row, j]
        div_r += sums.div_r[row, j]
        grad_rho += sums.grad_rho[row, j]
        grad_v += sums.grad_v[row, j]
        sums.gradient[row, j] = wp.vec2(0.0, 0.0)
        sums.inward[row, j] = wp.vec2(0.0, 0.0)
        sums.div_r[row, j] = 0.0
        sums.grad_rho[row, j] = wp.vec2(0.0, 0.0)
        sums.grad_v[row, j] = wp.mat22(0.0)
    shift = -(coefficient * h * wp.length(cs.motion[j].v) * dt) * gradient
    if div_r < FREE_SURFACE_DIV_R:
        inward_length = wp.length(inward)
        if inward_length > 0.0:
            n = inward / inward_length
            shift = shift - wp.dot(shift, n) * n
    i = cs.index[j]
    x[i] = x[i] + shift
    rho[i] = rho[i] + wp.dot(grad_rho, shift)
    v[i] = v[i] + grad_v * shift

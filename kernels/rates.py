"""Continuity (paper eq. 8) and momentum with artificial viscosity (eq. 11-13) in one neighbour pass.

    drho_a/dt = sum_b m_b (u_a - u_b) . grad_a W_ab                                   (eq. 8)
    du_a/dt   = -sum_b m_b (P_a/rho_a^2 + P_b/rho_b^2 + Pi_ab) grad_a W_ab + g         (eq. 11)
    Pi_ab     = (-alpha c_ab mu_ab + beta mu_ab^2) / rho_ab   if u_ab . r_ab < 0       (eq. 12)
    mu_ab     = h u_ab . r_ab / (r_ab^2 + eps h^2)                                      (eq. 13)

Optional density diffusion (delta-SPH; Molteni & Colagrossi 2009, with the hydrostatic
correction of Fourtakas et al. 2019), added to eq. 8 when numerics.delta > 0:

    drho_a/dt += 2 delta h c0 sum_b V_b psi_ab (r_ab . grad_a W_ab) / (r_ab^2 + eps h^2)
    psi_ab     = (rho_a - rho_b) - rho0 (g . r_ab) / c0^2

or, with numerics.delta_form = "renormalised" (`renormalised`: Antuono et al. 2010), over the
fluid's pairs only, with the renormalised density gradients of kernels/diffusion.py
(`density_gradient`, in cell order; a placeholder otherwise):

    psi_ab     = (rho_a - rho_b) - 1/2 (<grad rho>^L_a + <grad rho>^L_b) . r_ab

The diffusion term is a Brookshaw Laplacian of the density less its hydrostatic (or linear) part,
so a still tank is left alone while the layered, high-frequency pressure noise that an impact
leaves next to a wall (a compressed first layer over a second layer in tension) is smoothed. It is
not in the paper.

Between the water and a mirror body's ghosts eq. 12 takes `alpha_body` (numerics.alpha_body_factor
times alpha; DualSPHysics' ViscoBoundFactor): its mu_ab grows as 1/r as a particle nears its own
image, so it brakes water that strikes the face where the mirror pressure's repulsion, with
grad W -> 0 as r -> 0, fades (docs/report.md, "The contact line").

With a second phase (air, warpsph/phases.py; `multiphase`), both equations take the volume form
of Colagrossi & Landrini (2003, J. Comput. Phys. 191: 448-475), which stays sharp at the water-air density
ratio of 830 because no particle's density enters another's pressure term:

    drho_a/dt = rho_a sum_b V_b (u_a - u_b) . grad_a W_ab,            V_b = m_b / rho_b
    du_a/dt   = -sum_b m_b ((P_a + P_b) / (rho_a rho_b) + Pi_ab) grad_a W_ab + g

(the pressure term is -1/rho_a sum_b V_b (P_a + P_b) grad_a W_ab), and the artificial viscosity
Pi_ab (eq. 12) acts between particles of one phase only. Between particles of two phases the pair
takes twice the contact state of the acoustic Riemann problem between them (`contact_weights`):
the air's pressure and the water's velocity. With P_a + P_b across the interface a water
particle under air feels its own pressure pushed back by the air's neighbours, a kink in the
pressure that the kernel smears, and a still two-layer tank's air layer lifts off the water
(measured: docs/report.md, "Air"). Pressures are gauge pressures: the air's background pressure
is not added, so a uniform pressure exerts no force.

The sum runs over fluid and ghost neighbours, read from the neighbour set in cell order
(kernels/cells.py): a particle's candidates are contiguous runs, one per grid row for the fluid
and one for the ghosts, and the rates are written at cell-order positions. The kernel is specialised at compile time on the
smoothing function, on whether the scene has viscosity (alpha or beta > 0), density diffusion
(delta > 0) and bodies, so a scene pays only for the terms it uses; and, for the last evaluation
of a step in a scene with particle shifting, on taking the shifting's sums in the same pass
(`shifting`: the terms of kernels/shifting.py, eq. 1-3 there, into their rows of the slice), and on
taking the time step's limit (`time_step`: not in the predictor-corrector's corrector, whose limit no
step uses). The Gaussian's
exp(-q^2) is read from `exp_table` (kernels/smoothing.py, `tabulated_exp`), as accurate as expf and
cheaper in this loop. With bodies, the force each
fluid particle exchanges with a body's ghosts is also binned along the faces (bins of one dx):
that is the wall pressure consistent with the body force. Those two sums go into row `slot` of
their arrays, one row per slice of the fluid: Warp's CPU atomics are atomic within a launch, not
across the threads that run slices of the fluid at once, so each slice owns a row and the rows
are summed after the launch (`reduce.sum_rows`).

Each fluid-fluid pair is evaluated once, by the lower position a < b: every term is symmetric or
antisymmetric in (a, b) (grad_b W_ba = -grad_a W_ab, Pi_ab = Pi_ba, |mu_ab| = |mu_ba|,
psi_ba = -psi_ab), so b gets its share with the mass m_a, which halves the arithmetic of the
pair loop. A pair with a ghost is evaluated by its fluid particle alone. The rates therefore
go into rows too (`rate_rows`, (drho/dt, du/dt) side by side: b may lie in another thread's slice),
which `sum_rate_rows` adds up (and adds gravity to) after the launch; `written_end` records how
far each row was written. On CUDA there is one row and
the atomics do the work.
"""
import functools

import warp as wp

from .bodies import BodyFaces
from .cells import CellOrderedSet, reach_of, row_run_after
from .eos import AIR, BOUNDARY, TaitEOS
from .reduce import rows_reaching
from .shifting import ShiftingSums, concentration_terms


@wp.func
def larger(a: float, b: float) -> float:
    """max(a, b) as one select. Warp's float max keeps C's NaN semantics (a compare, a NaN test and
    two selects), which cost the pair loop 8 % for its three min/max a pair (measured); the same
    value wherever b is a number."""
    return wp.where(a > b, a, b)


@wp.func
def smaller(a: float, b: float) -> float:
    """min(a, b) as one select (see `larger`)."""
    return wp.where(a < b, a, b)


@wp.func
def contact_weights(phase_a: int, phase_b: int):
    """(lambda_a, lambda_b): the weights of a's and b's own pressure and velocity in a pair,
    P_a + P_b -> lambda_a P_a + lambda_b P_b and, in a's continuity, u_a - u_b -> lambda_a (u_a - u_b)
    (b's: lambda_b). One phase: (1, 1), the usual pair.

    Water and air: twice the contact state of the acoustic Riemann problem between them,
    p* = (Z_a P_b + Z_b P_a) / (Z_a + Z_b), u* = (Z_a u_a + Z_b u_b) / (Z_a + Z_b) (Rezavand, Zhang
    & Hu 2020), in the limit of the water's impedance Z = rho c over the air's (76-290 in the
    scenes): p* is the air's pressure and u* the water's velocity. The water sees a free surface
    at the air's pressure and ignores the air's velocity, as in one phase; the air sees its own
    pressure and the water's velocity, a moving wall as its mirror ghosts are. With the finite
    ratio the water's pressure leaks into the air's pairs (2 Z_a / (Z_a + Z_b) of it): over a still
    tank that lifted the air 0.6 dx off the water and the top probe drifted 1 % (docs/report.md,
    "Air").

    A body's boundary particle (BOUNDARY, kernels/boundary.py) carries the water's extrapolated
    pressure: the water takes it as in one phase (1, 1); the air sees a wall with its own pressure
    moving with the body (2, 0)."""
    if phase_a == phase_b:
        return 1.0, 1.0
    if phase_a == AIR:
        return 2.0, 0.0
    if phase_b == BOUNDARY:
        return 1.0, 1.0
    return 0.0, 2.0


@functools.cache
def continuity_momentum_kernel(smoothing, viscosity: bool, body_coupling: bool, diffusion: bool = False,
                               shifting: bool = False, time_step: bool = True, multiphase: bool = False,
                               renormalised: bool = False):
    grad_factor, w2_grad_factor = smoothing.grad_factor_tabulated, smoothing.w2_grad_factor_tabulated

    @wp.kernel(module="unique")
    def continuity_momentum(
        cs: CellOrderedSet,
        eos: TaitEOS,
        h: float,
        radius: float,
        alpha: float,
        beta: float,
        eps: float,
        delta: float,
        gravity: wp.vec2,
        rate_rows: wp.array2d(dtype=wp.vec3),
        signal_speed: wp.array(dtype=float),
        written_end: wp.array(dtype=int),
        body_force: wp.array2d(dtype=wp.vec2),
        faces: BodyFaces,
        body_pos: wp.array(dtype=wp.vec2),
        wall_force: wp.array2d(dtype=wp.vec2),
        shift_sums: ShiftingSums,
        inv_w_dx: float,
        exp_table: wp.array(dtype=float),
        density_gradient: wp.array(dtype=wp.vec2),
        alpha_body: float,
        slot: int,
        first: int,
    ):
        a = wp.tid() + first  # a position in cell order; launches may cover a slice (one per CPU thread)
        motion_a = cs.motion[a]
        xa = motion_a.x
        va = motion_a.v
        state_a = cs.state[a]
        rho_a = state_a.rho
        m_a = state_a.m
        pa_term = state_a.p_over_rho2
        c_a = state_a.c
        radius2 = radius * radius
        eps_h2 = eps * h * h
        diffusion_scale = 2.0 * delta * h * eos.c0

        drho = float(0.0)
        diffusion_sum = float(0.0)
        hydrostatic_drho = eos.rho0 / (eos.c0 * eos.c0)
        grad_rho_a = wp.vec2(0.0, 0.0)
        if wp.static(renormalised):
            grad_rho_a = density_gradient[a]
        acc = wp.vec2(0.0, 0.0)
        signal = c_a  # the largest c + |mu_ab| this particle's pairs reach (the time step's limit)
        volume_a = m_a / rho_a
        gradient = wp.vec2(0.0, 0.0)  # the shifting's sums (kernels/shifting.py, eq. 1-3)
        inward = wp.vec2(0.0, 0.0)
        div_r = float(0.0)
        grad_rho = wp.vec2(0.0, 0.0)
        grad_v = wp.mat22(0.0)
        last_b = a  # the last position this particle writes in its rows
        phase_a = int(0)
        p_a = float(0.0)
        if wp.static(multiphase):
            phase_a = cs.phase[a]
            p_a = pa_term * rho_a * rho_a
        reach = reach_of(cs, xa)
        for ghosts in range(2):  # the fluid's runs, then the ghosts'
            for row in range(reach.row_first, reach.row_end):
                run_first, run_end = row_run_after(cs, ghosts, row, reach, a)  # a fluid pair once
                for b in range(run_first, run_end):
                    motion_b = cs.motion[b]
                    r_ab = xa - motion_b.x
                    r2 = wp.dot(r_ab, r_ab)
                    if r2 < radius2:
                        w_ab = float(0.0)  # W itself: only the shifting's anti-clumping term needs it
                        if wp.static(shifting):
                            w_ab, grad_factor_ab = wp.static(w2_grad_factor)(r2, h, exp_table)
                        else:
                            grad_factor_ab = wp.static(grad_factor)(r2, h, exp_table)
                        grad_w = r_ab * grad_factor_ab
                        state_b = cs.state[b]
                        m_b = state_b.m
                        rho_b = state_b.rho
                        u_ab = va - motion_b.v
                        # grad W is r_ab times the factor, so u_ab . grad W is (u_ab . r_ab) times it, and
                        # u_ab . r_ab is what mu_ab (eq. 13) needs too: one dot product for both
                        ur = wp.dot(u_ab, r_ab)
                        u_grad_w = ur * grad_factor_ab
                        # the weights of a's and b's own pressure and velocity in the pair (MULTIPHASE)
                        own_a = float(1.0)
                        own_b = float(1.0)
                        if wp.static(multiphase):
                            own_a, own_b = contact_weights(phase_a, cs.phase[b])
                            drho += (rho_a * own_a * m_b / rho_b) * u_grad_w
                        else:
                            drho += m_b * u_grad_w
                        diffusion_ab = float(0.0)
                        if wp.static(diffusion):
                            psi = float(0.0)
                            if wp.static(renormalised):
                                if ghosts == 0:  # the fluid's pairs only (kernels/diffusion.py)
                                    psi = (rho_a - rho_b) - 0.5 * wp.dot(grad_rho_a + density_gradient[b], r_ab)
                            else:
                                psi = (rho_a - rho_b) - hydrostatic_drho * wp.dot(gravity, r_ab)
                            diffusion_ab = psi * (r2 * grad_factor_ab) / (r2 + eps_h2)  # r_ab . grad W
                            diffusion_sum += (m_b / rho_b) * diffusion_ab
                        mu = h * ur / (r2 + eps_h2)
                        mu_abs = wp.abs(mu)
                        coef = float(0.0)
                        if wp.static(multiphase):
                            p_b = state_b.p_over_rho2 * rho_b * rho_b
                            coef = (own_a * p_a + own_b * p_b) / (rho_a * rho_b)
                        else:
                            coef = pa_term + state_b.p_over_rho2
                        if wp.static(viscosity):
                            # eq. 12 acts on approaching pairs only (u_ab . r_ab < 0, i.e. mu < 0). With
                            # mu clamped to <= 0 it vanishes for the others without a branch: whether a
                            # pair approaches is a coin toss the CPU mispredicts, which cost more than
                            # the division this evaluates for every pair
                            mu_in = smaller(mu, 0.0)
                            if wp.static(multiphase):
                                # within a phase (and between the water and the bodies' boundary
                                # particles): the pairs that contact_weights leaves as they are
                                mu_in = wp.where(own_a == own_b, mu_in, 0.0)
                            c_ab = 0.5 * (c_a + state_b.c)
                            alpha_ab = alpha
                            if wp.static(body_coupling):
                                if ghosts == 1:
                                    if cs.owner[b] >= 0:
                                        alpha_ab = alpha_body
                            coef += (-alpha_ab * c_ab * mu_in + beta * mu_in * mu_in) / (0.5 * (rho_a + rho_b))
                        force_factor = coef * grad_factor_ab  # the force per unit mass of each side over r_ab
                        acc -= (m_b * force_factor) * r_ab
                        if wp.static(shifting):
                            w_ratio = w_ab * inv_w_dx
                            d_rho = rho_b - rho_a
                            d_v = -u_ab
                            # the terms once, per unit volume: a takes them with V_b, b with V_a
                            g, n, d, gr, gv = concentration_terms(r2 * grad_factor_ab, grad_w, w_ratio, d_rho, d_v)
                            volume_b = m_b / rho_b
                            gradient += volume_b * g
                            inward += volume_b * n
                            div_r += volume_b * d
                            grad_rho += volume_b * gr
                            grad_v += volume_b * gv
                            if ghosts == 0:  # b's: the gradients' signs flipped, the rest kept
                                wp.atomic_sub(shift_sums.gradient, slot, b, volume_a * g)
                                wp.atomic_sub(shift_sums.inward, slot, b, volume_a * n)
                                wp.atomic_add(shift_sums.div_r, slot, b, volume_a * d)
                                wp.atomic_add(shift_sums.grad_rho, slot, b, volume_a * gr)
                                wp.atomic_add(shift_sums.grad_v, slot, b, volume_a * gv)
                        if ghosts == 0:  # b's share (eq. 8 and 11 seen from b)
                            drho_b = m_a * u_grad_w
                            if wp.static(multiphase):
                                drho_b = (rho_b * own_b * volume_a) * u_grad_w
                            if wp.static(diffusion):
                                drho_b -= diffusion_scale * (m_a / rho_a) * diffusion_ab
                            share_b = (m_a * force_factor) * r_ab
                            wp.atomic_add(rate_rows, slot, b, wp.vec3(drho_b, share_b[0], share_b[1]))
                            if wp.static(time_step):
                                # b's limit, c_b + |mu_ab|, is taken here: the step needs only the smallest
                                # limit of all, so no row has to carry it to b
                                signal = larger(larger(c_a, state_b.c) + mu_abs, signal)
                            last_b = wp.max(last_b, b)
                        else:
                            if wp.static(time_step):
                                signal = larger(c_a + mu_abs, signal)  # a ghost has no time step of its own
                            if wp.static(body_coupling):
                                k = cs.owner[b]
                                if k >= 0:
                                    # Newton's third law: the body gets the opposite of what its ghost gives a,
                                    # transmitted where the pair's midpoint projects onto the ghost's face
                                    f_ab = -(m_a * m_b * force_factor) * r_ab
                                    wp.atomic_sub(body_force, slot, k, f_ab)
                                    f = cs.face[b]
                                    mid = 0.5 * (xa + motion_b.x)
                                    s = wp.dot(mid - (body_pos[k] + faces.p0[f]), faces.tangent[f])
                                    i = wp.clamp(int(wp.floor(s / faces.bin_width)), 0, faces.bin_count[f] - 1)
                                    wp.atomic_sub(wall_force, slot, faces.bin_first[f] + i, f_ab)
        if wp.static(diffusion):
            drho += diffusion_scale * diffusion_sum
        wp.atomic_add(rate_rows, slot, a, wp.vec3(drho, acc[0], acc[1]))
        if wp.static(shifting):
            wp.atomic_add(shift_sums.gradient, slot, a, gradient)
            wp.atomic_add(shift_sums.inward, slot, a, inward)
            wp.atomic_add(shift_sums.div_r, slot, a, div_r)
            wp.atomic_add(shift_sums.grad_rho, slot, a, grad_rho)
            wp.atomic_add(shift_sums.grad_v, slot, a, grad_v)
        if wp.static(time_step):
            signal_speed[a] = signal
        wp.atomic_max(written_end, slot, last_b + 1)

    return continuity_momentum


@wp.kernel
def sum_rate_rows(
    rate_rows: wp.array2d(dtype=wp.vec3),
    row_first: wp.array(dtype=int),
    written_end: wp.array(dtype=int),
    index: wp.array(dtype=int),
    gravity: wp.vec2,
    signal_speed: wp.array(dtype=float),
    h: float,
    drho_dt: wp.array(dtype=float),
    accel: wp.array(dtype=wp.vec2),
    dt_min: wp.array(dtype=float),
    time_step: int,
):
    """The rates of each fluid particle from the rows of the slices (eq. 8, eq. 11 + g), from cell
    order (`index`: position -> fluid index) back to the state's order. Slice k (its particles
    from row_first[k] on) writes its row only before written_end[k]: its own particles and the
    neighbours after them, a few grid rows. Position j therefore reads only the rows that reach
    it (`rows_reaching`), and clears what it read for the next pass, so the rows need no zeroing
    of their own.

    With the rates complete, the limit of the adaptive time step is taken here too (no pass of
    its own): dt_min[0] = min over particles of the force criterion sqrt(h/|f_a|) and the
    acoustic-viscous criterion h/(c_a + max_b |mu_ab|) (Monaghan & Kos 1999; the caller
    multiplies by the CFL number), c_a the sound speed of the evaluated state. The rates pass
    gives the second as `signal_speed` (in cell order): the largest c + |mu_ab| over the pairs a
    particle evaluated, its own sound speed and its partner's, so the minimum over particles is
    that of h/(c_a + max_b |mu_ab|), to the bit. dt_min must be reset before the launch; its
    atomic minimum is safe in one CPU launch, and on CUDA. With `time_step` 0 (an evaluation whose
    limit no step uses, from a rates pass specialised without it) dt_min is left alone."""
    j = wp.tid()
    first, own = rows_reaching(j, row_first, written_end, rate_rows.shape[1])
    drho = float(0.0)
    acc = wp.vec2(0.0, 0.0)
    for row in range(first, own + 1):
        rates_j = rate_rows[row, j]
        drho += rates_j[0]
        acc += wp.vec2(rates_j[1], rates_j[2])
        rate_rows[row, j] = wp.vec3(0.0)
    i = index[j]
    drho_dt[i] = drho
    f_a = acc + gravity
    accel[i] = f_a
    if time_step == 0:
        return
    dt_force = wp.sqrt(h / wp.max(wp.length(f_a), 1.0e-12))
    dt_cv = h / signal_speed[j]
    wp.atomic_min(dt_min, 0, wp.min(dt_force, dt_cv))

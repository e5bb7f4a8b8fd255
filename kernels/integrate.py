"""Time-integration updates of the fluid particles. Stage order lives in warpsph/integrators.py."""
import warp as wp


@wp.kernel
def euler_update(
    x0: wp.array(dtype=wp.vec2),
    v0: wp.array(dtype=wp.vec2),
    rho0: wp.array(dtype=float),
    v_for_x: wp.array(dtype=wp.vec2),
    accel: wp.array(dtype=wp.vec2),
    drho_dt: wp.array(dtype=float),
    dt: float,
    x: wp.array(dtype=wp.vec2),
    v: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
):
    """y = y0 + dt * rate. Predictor (dt/2, rates at n) and corrector (dt, rates at n+1/2) of the
    Monaghan (1989) predictor-corrector; elementwise, so the output may alias the input."""
    i = wp.tid()
    xi = x0[i] + dt * v_for_x[i]
    vi = v0[i] + dt * accel[i]
    ri = rho0[i] + dt * drho_dt[i]
    x[i] = xi
    v[i] = vi
    rho[i] = ri


@wp.kernel
def verlet_update(
    x: wp.array(dtype=wp.vec2),
    v: wp.array(dtype=wp.vec2),
    v_prev: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
    rho_prev: wp.array(dtype=float),
    accel: wp.array(dtype=wp.vec2),
    drho_dt: wp.array(dtype=float),
    dt: float,
    dt_prev: float,
    euler_step: int,
):
    """Verlet scheme of Monaghan (1994) with variable dt: x += dt v + dt^2/2 a,
    v^{n+1} = v^{n-1} + (dt + dt_prev) a^n (likewise rho). Every few steps an Euler step
    v^{n+1} = v^n + dt a^n decouples the odd and even sequences."""
    i = wp.tid()
    vi = v[i]
    ai = accel[i]
    x[i] = x[i] + dt * vi + (0.5 * dt * dt) * ai
    ri = rho[i]
    if euler_step != 0:
        v[i] = vi + dt * ai
        rho[i] = ri + dt * drho_dt[i]
    else:
        v[i] = v_prev[i] + (dt + dt_prev) * ai
        rho[i] = rho_prev[i] + (dt + dt_prev) * drho_dt[i]
    v_prev[i] = vi
    rho_prev[i] = ri

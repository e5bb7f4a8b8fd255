"""Tait equation of state (paper eq. 9-10): P = B ((rho/rho0)^gamma - 1), B = c0^2 rho0 / gamma."""
import warp as wp


@wp.struct
class TaitEOS:
    rho0: float
    b: float  # B = c0^2 rho0 / gamma (eq. 10)
    gamma: float
    c0: float


@wp.func
def tait_pressure(eos: TaitEOS, rho: float) -> float:
    return eos.b * (wp.pow(rho / eos.rho0, eos.gamma) - 1.0)


@wp.func
def tait_density(eos: TaitEOS, p: float) -> float:
    """Inverse of eq. 9. Clamped so that a tension below -B cannot produce a NaN."""
    return eos.rho0 * wp.pow(wp.max(p / eos.b + 1.0, 1.0e-6), 1.0 / eos.gamma)


@wp.func
def tait_sound_speed(eos: TaitEOS, rho: float) -> float:
    """c = sqrt(dP/drho) = c0 (rho/rho0)^((gamma-1)/2)."""
    return eos.c0 * wp.pow(rho / eos.rho0, 0.5 * (eos.gamma - 1.0))


@wp.kernel
def pressure_from_density(eos: TaitEOS, rho: wp.array(dtype=float), p: wp.array(dtype=float)):
    i = wp.tid()
    p[i] = tait_pressure(eos, rho[i])


@wp.kernel
def density_from_pressure(eos: TaitEOS, p: wp.array(dtype=float), rho: wp.array(dtype=float)):
    i = wp.tid()
    rho[i] = tait_density(eos, p[i])

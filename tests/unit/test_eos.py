import numpy as np
import pytest
import warp as wp

from warpsph.kernels.eos import TaitEOS, density_from_pressure, pressure_from_density, sound_speed_of_state
from warpsph.initial import eos_hydrostatic_pressure, tait_b


def _eos(c0=20.0, rho0=1000.0, gamma=7.0):
    e = TaitEOS()
    e.rho0, e.gamma, e.c0, e.b = rho0, gamma, c0, tait_b(rho0, c0, gamma)
    return e


def test_tait_pressure_closed_form_and_inverse():
    eos = _eos()
    rho = np.array([990.0, 1000.0, 1005.0, 1010.0], dtype=np.float32)
    p = wp.zeros(4, dtype=float)
    wp.launch(pressure_from_density, dim=4, inputs=[eos, wp.array(rho, dtype=float), p])
    b = 20.0**2 * 1000.0 / 7.0
    expected = b * ((rho.astype(np.float64) / 1000.0) ** 7 - 1.0)
    np.testing.assert_allclose(p.numpy(), expected, rtol=1e-4, atol=1e-2)
    assert p.numpy()[1] == 0.0
    back = wp.zeros(4, dtype=float)
    wp.launch(density_from_pressure, dim=4, inputs=[eos, p, back])
    np.testing.assert_allclose(back.numpy(), rho, rtol=1e-6)


def test_tait_pressure_is_eq_9_to_float32_round_off_by_products_and_by_the_power():
    """gamma = 7 is evaluated as products, any other exponent by the power: both within a few
    float32 ulp of B s^gamma (s = rho/rho0) of eq. 9 in float64 (a product short, s^6, misses by
    percents)."""
    rho = np.array([950.0, 990.0, 999.9, 1000.5, 1005.0, 1010.0, 1030.0], dtype=np.float32)
    for gamma in (7.0, 7.5, 1.4):
        eos = _eos(gamma=gamma)
        p = wp.zeros(len(rho), dtype=float)
        wp.launch(pressure_from_density, dim=len(rho), inputs=[eos, wp.array(rho, dtype=float), p])
        s_gamma = (rho.astype(np.float64) / 1000.0) ** gamma
        expected = eos.b * (s_gamma - 1.0)
        ulp = np.finfo(np.float32).eps * eos.b * s_gamma
        assert np.all(np.abs(p.numpy() - expected) <= 8.0 * ulp), (gamma, p.numpy() - expected, ulp)


def test_eos_hydrostatic_solves_the_ode():
    """P(d) satisfies dP/dd = rho(P) g, and is ~0.5 % above rho0 g d at the floor for c0 = 10 sqrt(gH)."""
    g, rho0, gamma, H = 9.81, 1000.0, 7.0, 1.0
    c0 = 10 * np.sqrt(g * H)
    d = np.linspace(0, H, 2001)
    p = eos_hydrostatic_pressure(d, rho0, c0, gamma, g)
    b = tait_b(rho0, c0, gamma)
    rho = rho0 * (p / b + 1) ** (1 / gamma)
    np.testing.assert_allclose(np.gradient(p, d), rho * g, rtol=1e-5)
    assert p[-1] / (rho0 * g * H) - 1 == pytest.approx(0.005, abs=0.0005)


def test_sound_speed_from_the_state_is_the_derivative_of_eq_9():
    """c = sqrt(gamma (P + B) / rho) of a Tait state equals c0 (rho/rho0)^((gamma-1)/2) =
    sqrt(dP/drho) (a wrong factor or exponent would miss by percents), for gamma = 7 and 1.4."""
    for gamma in (7.0, 1.4):
        eos = _eos(gamma=gamma)
        rho = np.array([950.0, 990.0, 1000.0, 1005.0, 1030.0], dtype=np.float32)
        p, c = wp.zeros(5, dtype=float), wp.zeros(5, dtype=float)
        wp.launch(pressure_from_density, dim=5, inputs=[eos, wp.array(rho, dtype=float), p])
        wp.launch(sound_speed_of_state, dim=5, inputs=[eos, wp.array(rho, dtype=float), p, c])
        expected = 20.0 * (rho.astype(np.float64) / 1000.0) ** ((gamma - 1) / 2)
        np.testing.assert_allclose(c.numpy(), expected, rtol=2e-6)

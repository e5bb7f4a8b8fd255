import numpy as np
import pytest
import warp as wp

from warpsph.kernels.eos import TaitEOS, density_from_pressure, pressure_from_density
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

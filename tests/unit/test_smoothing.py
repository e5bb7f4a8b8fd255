"""Smoothing functions against their closed forms: value, derivative, normalisation, lattice sums."""
import math

import numpy as np
import pytest
import warp as wp

from warpsph.kernels.smoothing import SMOOTHING_FUNCTIONS, exp_table, tabulated_exp
from warpsph.initial import lattice
from warpsph.kernels.probes import shepard_pressure_kernel
from sph_fixtures import in_cell_order, neighbour_set


def _eval(sm, r, h):
    @wp.kernel(module="unique")
    def evaluate(r: wp.array(dtype=float), h: float, w: wp.array(dtype=float), dw: wp.array(dtype=float)):
        i = wp.tid()
        w[i] = wp.static(sm.w)(r[i], h)
        dw[i] = wp.static(sm.dw)(r[i], h)

    ra = wp.array(np.asarray(r, dtype=np.float32), dtype=float)
    w = wp.zeros(len(r), dtype=float)
    dw = wp.zeros(len(r), dtype=float)
    wp.launch(evaluate, dim=len(r), inputs=[ra, h, w, dw])
    return w.numpy().astype(np.float64), dw.numpy().astype(np.float64)


@pytest.mark.parametrize("name", ["gaussian", "wendland"])
def test_forms_of_r_squared_match_the_functions_of_r(name):
    """The pair loops' W(r^2) and (dW/dr)/r from r^2 are W and dW/dr divided by r, to float32
    round-off, inside the support and zero beyond it; so are the rates pass's forms with the
    Gaussian's exp from the table."""
    sm = SMOOTHING_FUNCTIONS[name]

    @wp.kernel(module="unique")
    def evaluate(r: wp.array(dtype=float), h: float, table: wp.array(dtype=float), w: wp.array(dtype=float),
                 g: wp.array(dtype=float), g_tab: wp.array(dtype=float), w_both: wp.array(dtype=float),
                 g_both: wp.array(dtype=float)):
        i = wp.tid()
        w[i] = wp.static(sm.w2)(r[i] * r[i], h)
        g[i] = wp.static(sm.grad_factor)(r[i] * r[i], h)
        g_tab[i] = wp.static(sm.grad_factor_tabulated)(r[i] * r[i], h, table)
        w_ab, g_ab = wp.static(sm.w2_grad_factor_tabulated)(r[i] * r[i], h, table)
        w_both[i] = w_ab
        g_both[i] = g_ab

    h = 0.013
    r = np.linspace(0.05 * h, 1.1 * sm.support * h, 200)
    out = [wp.zeros(len(r), dtype=float) for _ in range(5)]
    wp.launch(evaluate, dim=len(r), inputs=[wp.array(r.astype(np.float32), dtype=float), h,
                                            wp.array(exp_table(), dtype=float), *out])
    w2, grad, grad_tab, w_both, grad_both = (a.numpy() for a in out)
    w, dw = _eval(sm, r, h)
    r32 = r.astype(np.float32).astype(np.float64)
    for values in (w2, w_both):
        np.testing.assert_allclose(values, w, rtol=2e-5, atol=1e-6 * w.max())
    for values in (grad, grad_tab, grad_both):
        np.testing.assert_allclose(values, dw / r32, rtol=2e-5, atol=1e-6 * np.abs(dw / r32).max())
    outside = r >= sm.support * h
    assert all(np.all(values[outside] == 0.0) for values in (w2, grad, grad_tab, w_both, grad_both))


def test_tabulated_exp_is_as_accurate_as_expf():
    """The rates pass's exp(-q^2) from the table and its cubic is within 2.5e-7 of exp over the
    support, q^2 in [0, 9], like float32's expf (max 2.0e-7 here); a series cut one term
    shorter (f^2) misses by 7e-6, a table read one entry off by 3.5 %."""
    @wp.kernel(module="unique")
    def evaluate(q2: wp.array(dtype=float), table: wp.array(dtype=float), e: wp.array(dtype=float),
                 e_call: wp.array(dtype=float)):
        i = wp.tid()
        e[i] = tabulated_exp(q2[i], table)
        e_call[i] = wp.exp(-q2[i])

    q2 = np.concatenate([np.random.default_rng(1).uniform(0.0, 9.0, 200_000), np.arange(257) * (9.0 / 256.0),
                         [9.0]]).astype(np.float32)
    e, e_call = wp.zeros(len(q2), dtype=float), wp.zeros(len(q2), dtype=float)
    wp.launch(evaluate, dim=len(q2), inputs=[wp.array(q2, dtype=float), wp.array(exp_table(), dtype=float), e, e_call])
    exact = np.exp(-q2.astype(np.float64))
    assert np.abs(e.numpy() / exact - 1.0).max() < 2.5e-7
    assert np.abs(e_call.numpy() / exact - 1.0).max() < 2.5e-7


def gaussian_reference(r, h):
    q = r / h
    return np.where(q < 3, (np.exp(-q * q) - math.exp(-9)) / (math.pi * h * h * (1 - 10 * math.exp(-9))), 0.0)


def wendland_reference(r, h):
    q = r / h
    return np.where(q < 2, 7 / (4 * math.pi * h * h) * (1 - q / 2) ** 4 * (2 * q + 1), 0.0)


@pytest.mark.parametrize("name,ref", [("gaussian", gaussian_reference), ("wendland", wendland_reference)])
def test_values_and_derivative_match_closed_form(name, ref):
    sm = SMOOTHING_FUNCTIONS[name]
    h = 0.02
    r = np.linspace(0.0, 3.2 * h, 161)
    w, dw = _eval(sm, r, h)
    np.testing.assert_allclose(w, ref(r, h), rtol=2e-5, atol=1e-6 * ref(0.0, h))
    # derivative against a central difference of the closed form
    e = 1e-7
    fd = (ref(r + e, h) - ref(r - e, h)) / (2 * e)
    inside = r < (sm.support * h - 2 * e)
    np.testing.assert_allclose(dw[inside], fd[inside], rtol=1e-3, atol=1e-4 * abs(fd).max())
    assert w[r >= sm.support * h].max() == 0.0


@pytest.mark.parametrize("name", ["gaussian", "wendland"])
def test_continuous_normalisation(name):
    """Integral of W over the plane is 1 (2D), by quadrature of the closed form."""
    sm = SMOOTHING_FUNCTIONS[name]
    h = 1.0
    r = np.linspace(0.0, sm.support * h, 200001)
    ref = gaussian_reference if name == "gaussian" else wendland_reference
    integral = np.trapezoid(ref(r, h) * 2 * math.pi * r, r)
    assert integral == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("name,h_over_dx", [("gaussian", 1.33), ("wendland", 1.6), ("wendland", 2.0)])
def test_lattice_sum_is_one_inside(name, h_over_dx):
    """sum_b V_b W_ab = 1 within 0.5 % for a particle deep inside a lattice. (Wendland C2 needs
    h/dx >= 1.6 for that: at 1.33, its support of 2.66 dx gives 1.009.)"""
    sm = SMOOTHING_FUNCTIONS[name]
    dx = 0.01
    h = h_over_dx * dx
    radius = sm.support * h
    x = lattice(0.0, 0.3, 0.0, 0.3, dx)
    vol = dx * dx
    nb, grid = neighbour_set(x, rho=np.full(len(x), 1000.0), m=np.full(len(x), 1000.0 * vol), radius=radius)
    centre = np.array([[0.155, 0.155, 0.0]], dtype=np.float32)
    pts = wp.array(centre, dtype=wp.vec3)
    p = wp.zeros(1, dtype=float)
    cov = wp.zeros(1, dtype=float)
    wp.launch(shepard_pressure_kernel(sm), dim=1, inputs=[in_cell_order(nb, x, radius), pts, h, radius, p, cov])
    assert cov.numpy()[0] == pytest.approx(1.0, abs=5e-3)

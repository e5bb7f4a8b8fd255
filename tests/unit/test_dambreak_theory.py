"""Checks of the t = 0+ dam-break pressure (Colagrossi & Landrini 2003) against the boundary-value
problem it solves. Tolerances are in units of rho g H and are justified in each test."""

import numpy as np
import pytest

from warpsph.theory import dambreak as db
from warpsph.theory.dambreak import dam_break_initial_pressure, dam_break_truncation_bound

H = 0.6
L = 2.0 * H  # MARIN / Colagrossi column, L = 2H
RHO = 1000.0
G = 9.81
PH = RHO * G * H  # pressure scale


def p(x, y, length=L):
    return dam_break_initial_pressure(x, y, length, H, RHO, G)


def test_zero_on_top_free_surface():
    # cos(k_n H) = 0 in (A) and sinh(0) = 0 in (B): only round-off (~1e-16 per term) remains.
    x = np.linspace(0.0, L, 201)
    assert np.max(np.abs(p(x, np.full_like(x, H)))) / PH < 1e-12


def test_zero_on_side_free_surface():
    # On x = L the dual series (B) has cos(m_j L) = 0 term by term: round-off only.
    y = np.linspace(0.0, H, 201)
    assert np.max(np.abs(p(np.full_like(y, L), y))) / PH < 1e-12


def test_wall_mode_series_vanishes_on_side_face_within_its_bound():
    # The non-trivial check of (A): at x = L it is a Fourier series of rho g (H - y) and must
    # cancel it to within the algebraic bound 8/pi^2 / (2(2N-1)) (4.1e-4 for N = 1000).
    n_terms = 1000
    y = np.linspace(0.0, H, 61)
    residual = db._series_wall_modes(np.full_like(y, L), y, L, H, n_terms) / H
    bound = dam_break_truncation_bound(np.full_like(y, L), np.zeros_like(y), L, H, n_terms)
    assert np.all(np.abs(residual) <= bound.max())
    # Worst at the corner y = 0, where all terms have one sign: the error is ~ 2/(pi^2 N).
    assert abs(residual[0]) == pytest.approx(2.0 / (np.pi**2 * n_terms), rel=0.01)


def test_pressure_vanishes_linearly_towards_side_face():
    # p -> 0 as x -> L with a finite slope: p(L - delta, y)/delta converges as delta -> 0.
    # The slope -dp/dx grows only logarithmically towards the corner (2.06 rho g at y = 0.05 H).
    y = np.linspace(0.05 * H, 0.95 * H, 19)
    slopes = [p(np.full_like(y, L - d), y) / (RHO * G * d) for d in (1e-4 * H, 1e-6 * H)]
    assert np.max(np.abs(slopes[0] - slopes[1])) < 1e-4
    assert np.all(slopes[1] > 0) and np.max(slopes[1]) < 2.1


def test_two_series_agree_inside():
    # (A) and (B) satisfy different boundary conditions by construction; agreement inside the
    # column checks both derivations. 200 terms are far past convergence at these points.
    x = np.array([0.1, 0.4, 0.7, 0.85, 0.95]) * L
    y = np.array([0.2, 0.5, 0.8, 0.3, 0.6]) * H
    a = db._series_wall_modes(x, y, L, H, 200)
    b = db._series_floor_modes(x, y, L, H, 200)
    assert np.max(np.abs(a - b)) / H < 1e-12


def test_left_wall_close_to_hydrostatic():
    y = np.linspace(0.0, H, 121)
    hydro = RHO * G * (H - y)
    # L = 2H: the slowest mode decays only by cosh(pi) = 11.6 across the column, so the wall
    # pressure is below hydrostatic by (8/pi^2) cos(pi y/2H)/cosh(pi) rho g H, 6.99 % at the floor
    # (the next mode adds 1.5e-5). Measured: max |p - rho g (H-y)| = 0.06994 rho g H at y = 0.
    dev = (p(np.zeros_like(y), y) - hydro) / PH
    one_mode = -(8.0 / np.pi**2) * np.cos(np.pi * y / (2 * H)) / np.cosh(np.pi * L / (2 * H))
    assert np.max(np.abs(dev - one_mode)) < 2e-5
    assert np.max(np.abs(dev)) == pytest.approx(0.06994, abs=5e-5)
    # A wider column L = 4H is hydrostatic at the wall to 0.5 %: measured 0.303 %.
    dev_wide = (p(np.zeros_like(y), y, length=4 * H) - hydro) / PH
    assert np.max(np.abs(dev_wide)) < 0.005
    assert np.max(np.abs(dev_wide)) == pytest.approx(0.00303, abs=5e-5)


def test_floor_gradient_is_minus_rho_g_away_from_corner():
    # Second-order one-sided difference, step 1e-4 H: FD error ~ h^2 p'''/3 is < 1e-6 rho g
    # this far (>= 0.1 H) from the corner.
    h = 1e-4 * H
    x = np.linspace(0.0, L - 0.1 * H, 41)
    p0, p1, p2 = p(x, 0.0 * x), p(x, 0.0 * x + h), p(x, 0.0 * x + 2 * h)
    dpdy = (-3.0 * p0 + 4.0 * p1 - p2) / (2.0 * h)
    assert np.max(np.abs(dpdy / (RHO * G) + 1.0)) < 1e-5


def test_wall_gradient_is_zero():
    h = 1e-4 * H
    y = np.linspace(0.0, H, 31)
    p0, p1, p2 = p(0.0 * y, y), p(0.0 * y + h, y), p(0.0 * y + 2 * h, y)
    assert np.max(np.abs((-3.0 * p0 + 4.0 * p1 - p2) / (2.0 * h))) / (RHO * G) < 1e-5


def test_laplacian_vanishes_inside():
    # 5-point Laplacian, h = 1e-3 H, at points >= 0.1 H from every face. Each truncated sum is
    # exactly harmonic; what remains is the FD error h^2/12 (p_xxxx + p_yyyy) and round-off
    # ~1e-16 rho g H / h^2 ~ 1e-10 rho g / H.
    h = 1e-3 * H
    xs, ys = np.meshgrid(np.linspace(0.1 * H, L - 0.1 * H, 15), np.linspace(0.1 * H, 0.9 * H, 9))
    lap = (p(xs + h, ys) + p(xs - h, ys) + p(xs, ys + h) + p(xs, ys - h) - 4.0 * p(xs, ys)) / h**2
    assert np.max(np.abs(lap)) * H / (RHO * G) < 1e-4


def test_pressure_non_negative_everywhere():
    # Maximum principle: the minimum of p is on the Dirichlet faces, where p = 0.
    xs, ys = np.meshgrid(np.linspace(0.0, L, 81), np.linspace(0.0, H, 41))
    values = p(xs, ys)
    assert values.min() / PH >= -1e-12
    assert values.max() / PH < 1.0  # and below the hydrostatic maximum rho g H


def test_converged_against_many_terms():
    # The adaptive sum (tol 1e-12 rho g H) against a brute-force 8192-term sum of the series the
    # solver picks; near the corner the brute-force sum is itself limited by its own bound.
    x = np.array([0.0, 0.5 * L, L - 0.01 * H, L - 0.001 * H, 0.9 * L])
    y = np.array([0.0, 0.0, 0.01 * H, 0.002 * H, 0.5 * H])
    wall = db._use_wall_series(x, y, L, H)
    brute = np.where(
        wall,
        db._series_wall_modes(x, y, L, H, 8192),
        db._series_floor_modes(x, y, L, H, 8192),
    ) * RHO * G
    bound = dam_break_truncation_bound(x, y, L, H, 8192)
    assert np.all(np.abs(p(x, y) - brute) / PH <= bound + 1e-12)


def test_rejects_points_outside_column():
    with pytest.raises(ValueError):
        p(np.array([L * 1.01]), np.array([0.5 * H]))

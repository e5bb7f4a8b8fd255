"""Initial pressure field of a dam break released at t = 0 (no gate).

Problem (Colagrossi & Landrini 2003, J. Comput. Phys. 191:448-475, Sect. 4.1): a column of
inviscid, incompressible liquid, 0 <= x <= L, 0 <= y <= H, against a wall at x = 0, standing on a
floor y = 0, is released from rest at t = 0. At that instant the velocity is still zero, so the
momentum equation reduces to  rho Du/Dt = -grad p + rho g  with div(Du/Dt) = 0, hence

    laplacian(p) = 0                  in the column,
    p = 0                             on the free faces y = H and x = L,
    dp/dx = 0                         on the wall x = 0   (no horizontal acceleration there),
    dp/dy = -rho g                    on the floor y = 0  (no vertical acceleration there).

Derivation (separation of variables). Write p = rho g (H - y) + q. The hydrostatic part already
meets the top, wall and floor conditions, so q is harmonic with q(x, H) = 0, q_y(x, 0) = 0,
q_x(0, y) = 0 and q(L, y) = -rho g (H - y). The modes cos(k_n y) cosh(k_n x) with
k_n = (2n - 1) pi / (2H) satisfy all homogeneous conditions; the quarter-wave cosine coefficients
of (H - y) on [0, H] are (2/H) * int_0^H (H - y) cos(k_n y) dy = 2 / (H k_n^2). Hence

    p(x, y) = rho g (H - y) - (8 rho g H / pi^2) sum_n cos(k_n y) cosh(k_n x)
                                                      / ((2n - 1)^2 cosh(k_n L)),        (A)

which is the series of Colagrossi & Landrini (2003).

Convergence. For x < L the terms of (A) decay like exp(-k_n (L - x)), but on the face x = L the
series is a Fourier series of the boundary data and decays only like 1/(2n - 1)^2: at the corner
(L, 0) all terms have the same sign and N terms leave an error ~ 2 rho g H / (pi^2 N).

Convergence acceleration used here: the same solution has a second ("dual") representation with
modes in x, m_j = (2j - 1) pi / (2L), which build in p(L, y) = 0, dp/dx(0, y) = 0, p(x, H) = 0 and
leave the floor condition to the Fourier coefficients:

    p(x, y) = (8 rho g L / pi^2) sum_j (-1)^(j+1) cos(m_j x) sinh(m_j (H - y))
                                                 / ((2j - 1)^2 cosh(m_j H)).               (B)

(Coefficients: dp/dy(x, 0) = -sum B_j m_j cosh(m_j H) cos(m_j x) = -rho g gives
B_j = 2 rho g (-1)^(j+1) / (L m_j^2 cosh(m_j H)).) The terms of (B) decay like exp(-m_j y), so (B)
converges exponentially everywhere above the floor, and it gives p = 0 exactly on x = L. At every
point we sum the representation whose geometric decay ratio is smaller -- (A) if
(L - x)/H > y/L, else (B) -- so only a vanishing neighbourhood of the corner (L, 0) is left with
slow (algebraic) convergence, and there the algebraic bound is tiny anyway.

Truncation bound (rigorous, in units of rho g H): with 0 <= cosh(k x)/cosh(k L) <= min(1, 2 e^{-k(L-x)})
and 0 <= sinh(m(H-y))/cosh(m H) <= e^{-m y}, the tail after N terms of (A) is at most
(8/pi^2) * sum_{n>N} min(1, 2 r^(n - 1/2)) / (2n-1)^2  with r = exp(-pi (L - x) / H), which is
bounded by the smaller of  (8/pi^2) * 2 r^(N+1/2) / ((2N+1)^2 (1 - r))  and the algebraic bound
(8/pi^2) / (2 (2N - 1)) ~ 2/(pi^2 N); the same with r = exp(-pi y / L), no factor 2 and an overall
factor L/H for (B).
:func:`dam_break_truncation_bound` evaluates this; :func:`dam_break_initial_pressure` keeps adding
terms until it is below ``tol`` (default 1e-12 rho g H) or ``max_terms`` is reached.
"""

from __future__ import annotations

import numpy as np

__all__ = ["dam_break_initial_pressure", "dam_break_truncation_bound"]

# Candidate term counts: each point gets the smallest one whose bound meets the tolerance.
_TERM_LADDER = (8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384, 32768, 65536)
# Keep the (points x terms) work arrays small: the machine is shared.
_MAX_BLOCK_ENTRIES = 1 << 20


def _as_points(x, y, L: float, H: float) -> tuple[np.ndarray, np.ndarray]:
    """Broadcast x, y to float arrays and check they lie in the column (the series is not the
    solution outside it)."""
    if not (L > 0 and H > 0):
        raise ValueError(f"column size must be positive, got L={L}, H={H}")
    xb, yb = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    slack = 1e-12 * max(L, H)
    outside = (xb < -slack) | (xb > L + slack) | (yb < -slack) | (yb > H + slack)
    if np.any(outside):
        raise ValueError("points must lie in the column 0 <= x <= L, 0 <= y <= H")
    return np.clip(xb, 0.0, L), np.clip(yb, 0.0, H)


def _use_wall_series(x: np.ndarray, y: np.ndarray, L: float, H: float) -> np.ndarray:
    """True where series (A) (modes in y) decays faster than series (B) (modes in x)."""
    # Strict '>' so the corner (L, 0) itself goes to (B), which is exactly 0 on x = L.
    return (L - x) / H > y / L


def _tail_bound(ratio: np.ndarray, n_terms: int, scale: float, prefactor: float) -> np.ndarray:
    """Bound on sum_{n>N} scale * (8/pi^2) * min(1, prefactor r^(n-1/2)) / (2n-1)^2 (module docstring).

    ``prefactor`` is 2 for series (A) (from cosh ratio <= 2 e^{-k(L-x)}), 1 for (B); the bound is
    capped by the algebraic one, valid whatever r.
    """
    n = n_terms
    # sum_{n>N} 1/(2n-1)^2 <= int_N^inf dn/(2n-1)^2 = 1/(2(2N-1)).
    algebraic = scale * (8.0 / np.pi**2) / (2.0 * (2 * n - 1))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        geometric = (
            scale * (8.0 / np.pi**2) * prefactor * ratio ** (n + 0.5) / ((2 * n + 1) ** 2 * (1.0 - ratio))
        )
    geometric = np.where(ratio < 1.0, geometric, np.inf)
    return np.minimum(algebraic, geometric)


def dam_break_truncation_bound(x, y, L: float, H: float, n_terms: int) -> np.ndarray:
    """Upper bound, in units of rho g H, on the truncation error of the series summed at (x, y)
    when ``n_terms`` terms are kept (series (A) or (B) as chosen by
    :func:`dam_break_initial_pressure`). See the module docstring for the derivation."""
    xs, ys = _as_points(x, y, L, H)
    wall = _use_wall_series(xs, ys, L, H)
    bound_a = _tail_bound(np.exp(-np.pi * (L - xs) / H), n_terms, 1.0, 2.0)
    bound_b = _tail_bound(np.exp(-np.pi * ys / L), n_terms, L / H, 1.0)
    return np.where(wall, bound_a, bound_b)


def _series_wall_modes(x: np.ndarray, y: np.ndarray, L: float, H: float, n_terms: int) -> np.ndarray:
    """Series (A) divided by rho g: (H - y) - (8H/pi^2) sum cos(k y) cosh(k x) / ((2n-1)^2 cosh(k L))."""
    total = np.zeros_like(x)
    block = max(1, min(n_terms, _MAX_BLOCK_ENTRIES // max(1, x.size)))
    xc, yc = x[:, None], y[:, None]
    for start in range(1, n_terms + 1, block):
        odd = 2.0 * np.arange(start, min(start + block, n_terms + 1)) - 1.0
        k = odd * np.pi / (2.0 * H)
        # cosh(kx)/cosh(kL) written with decaying exponentials so large k cannot overflow.
        cosh_ratio = np.exp(k * (xc - L)) * (1.0 + np.exp(-2.0 * k * xc)) / (1.0 + np.exp(-2.0 * k * L))
        total += np.sum(np.cos(k * yc) * cosh_ratio / odd**2, axis=1)
    return (H - y) - (8.0 * H / np.pi**2) * total


def _series_floor_modes(x: np.ndarray, y: np.ndarray, L: float, H: float, n_terms: int) -> np.ndarray:
    """Series (B) divided by rho g: (8L/pi^2) sum (-1)^(j+1) cos(m x) sinh(m(H-y)) / ((2j-1)^2 cosh(m H))."""
    total = np.zeros_like(x)
    block = max(1, min(n_terms, _MAX_BLOCK_ENTRIES // max(1, x.size)))
    xc, yc = x[:, None], y[:, None]
    for start in range(1, n_terms + 1, block):
        j = np.arange(start, min(start + block, n_terms + 1))
        odd = 2.0 * j - 1.0
        sign = np.where(j % 2 == 1, 1.0, -1.0)
        m = odd * np.pi / (2.0 * L)
        # sinh(m(H-y))/cosh(mH) = e^{-my} (1 - e^{-2m(H-y)}) / (1 + e^{-2mH}), overflow-free.
        sinh_ratio = np.exp(-m * yc) * (1.0 - np.exp(-2.0 * m * (H - yc))) / (1.0 + np.exp(-2.0 * m * H))
        total += np.sum(sign * np.cos(m * xc) * sinh_ratio / odd**2, axis=1)
    return (8.0 * L / np.pi**2) * total


def _terms_needed(x: np.ndarray, y: np.ndarray, L: float, H: float, tol: float, max_terms: int) -> np.ndarray:
    """Per point, the smallest count on the ladder whose truncation bound is <= tol (capped)."""
    needed = np.full(x.shape, max_terms, dtype=np.int64)
    unresolved = np.ones(x.shape, dtype=bool)
    for n in _TERM_LADDER:
        if n >= max_terms:
            break
        ok = unresolved & (dam_break_truncation_bound(x, y, L, H, n) <= tol)
        needed[ok] = n
        unresolved &= ~ok
        if not unresolved.any():
            break
    return needed


def dam_break_initial_pressure(
    x, y, L: float, H: float, rho: float, g: float, *, tol: float = 1e-12, max_terms: int = 20000
) -> np.ndarray:
    """Pressure [Pa] at t = 0+ in a dam-break column released from rest without a gate.

    Solution of laplacian(p) = 0 in 0 <= x <= L, 0 <= y <= H with p = 0 on y = H and x = L,
    dp/dx = 0 on x = 0 and dp/dy = -rho g on y = 0 (Colagrossi & Landrini 2003, JCP 191:448).
    Each point is summed with the faster of the two equivalent series (A)/(B) of the module
    docstring, with enough terms that the rigorous truncation bound is <= ``tol * rho g H``; only
    within about 1e-8 H of the corner (L, 0) does ``max_terms`` cap it, where the bound is still
    2/(pi^2 max_terms) rho g H ~ 1e-5 rho g H (and the exact value there is 0, which (B) returns).

    Args:
        x, y: coordinates [m] (broadcast together), inside the column.
        L, H: column width and height [m].
        rho: density [kg/m^3]; g: gravity [m/s^2] (positive).
        tol: truncation tolerance relative to rho g H.
        max_terms: cap on the number of series terms per point.

    Returns:
        numpy array of pressure [Pa] with the broadcast shape of x and y.
    """
    xs, ys = _as_points(x, y, L, H)
    shape = xs.shape
    xs, ys = xs.ravel(), ys.ravel()
    result = np.empty_like(xs)
    wall = _use_wall_series(xs, ys, L, H)
    needed = _terms_needed(xs, ys, L, H, tol, max_terms)
    # Group points by term count so that interior points (a few dozen terms) stay cheap.
    for n in np.unique(needed):
        for use_wall, series in ((True, _series_wall_modes), (False, _series_floor_modes)):
            sel = (needed == n) & (wall == use_wall)
            if sel.any():
                result[sel] = series(xs[sel], ys[sel], L, H, int(n))
    return (rho * g * result).reshape(shape)

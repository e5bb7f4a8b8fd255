"""SPH smoothing functions W(r, h) and their radial derivatives dW/dr, in 2D.

Each smoothing function is a small record (`Smoothing`) holding its `wp.func` and its support
radius in units of h, so a kernel factory can specialise a Warp kernel on it at compile time
(no branch on the choice inside the neighbour loop).

The rates pass, the hottest loop, takes the Gaussian's exp(-q^2) from a table of 257 values and
a cubic (`tabulated_exp`, `*_tabulated`): within 2e-7 of exp (float32's own expf is within the
same), and 8-10 % shorter a pass than the call to expf (measured: docs/report.md). The other
passes keep wp.exp.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

# Truncated Gaussian (paper eq. 4): cut at q = 3 and shifted so that W(3h) = 0, renormalised.
GAUSSIAN_EXP9 = wp.constant(math.exp(-9.0))
GAUSSIAN_NORM = wp.constant(1.0 / (math.pi * (1.0 - 10.0 * math.exp(-9.0))))
# Wendland C2 in 2D (Wendland 1995; Dehnen & Aly 2012): support 2h.
WENDLAND_NORM = wp.constant(7.0 / (4.0 * math.pi))


@wp.func
def gaussian_w(r: float, h: float) -> float:
    """Paper eq. 4: (exp(-q^2) - exp(-9)) / (pi h^2 (1 - 10 exp(-9))), q = r/h < 3."""
    q = r / h
    if q >= 3.0:
        return 0.0
    return (wp.exp(-q * q) - GAUSSIAN_EXP9) * GAUSSIAN_NORM / (h * h)


@wp.func
def gaussian_dw(r: float, h: float) -> float:
    """dW/dr of eq. 4: -2 q exp(-q^2) / (pi h^3 (1 - 10 exp(-9)))."""
    q = r / h
    if q >= 3.0:
        return 0.0
    return -2.0 * q * wp.exp(-q * q) * GAUSSIAN_NORM / (h * h * h)


@wp.func
def gaussian_grad_factor(r2: float, h: float) -> float:
    """(dW/dr) / r of eq. 4 from r^2: -2 exp(-q^2) / (pi h^4 (1 - 10 exp(-9))). The pair loops
    form grad_a W_ab = r_ab (dW/dr) / r with it, without a square root or a division."""
    # multiplied by reciprocals of h only: inlined into a pair loop, they are computed once
    # outside it, and the loop has no division left (a division costs as much as the exp)
    q2 = r2 * (1.0 / (h * h))
    if q2 >= 9.0:
        return 0.0
    return wp.exp(-q2) * (-2.0 * GAUSSIAN_NORM / (h * h * h * h))


@wp.func
def gaussian_w2(r2: float, h: float) -> float:
    """W of eq. 4 from r^2 (no square root)."""
    q2 = r2 * (1.0 / (h * h))  # no division in the pair loop (see gaussian_grad_factor)
    if q2 >= 9.0:
        return 0.0
    return (wp.exp(-q2) - GAUSSIAN_EXP9) * (GAUSSIAN_NORM / (h * h))


# exp(-q^2) for q^2 in [0, 9]: exp(-k STEP) from a table times the series of exp(-f) to f^3,
# f = q^2 - k STEP in [0, STEP). STEP = 9/256 is exact in binary, so k STEP and f are exact, and
# the series' remainder f^4/24 < 6.4e-8 is below float32's half ulp.
EXP_TABLE_STEP = wp.constant(9.0 / 256.0)
EXP_TABLE_SIZE = 258  # k = 0..256 (q^2 = 9 itself) and one spare


def exp_table() -> np.ndarray:
    """exp(-k STEP), k = 0 .. 257, in float32: the argument `tabulated_exp` reads."""
    return np.exp(-np.arange(EXP_TABLE_SIZE) * (9.0 / 256.0)).astype(np.float32)


@wp.func
def tabulated_exp(q2: float, table: wp.array(dtype=float)) -> float:
    """exp(-q2) for 0 <= q2 <= 9, within 2e-7 relative (tests/unit/test_smoothing.py)."""
    k = int(q2 * (1.0 / EXP_TABLE_STEP))
    f = q2 - float(k) * EXP_TABLE_STEP
    return table[k] * (1.0 - f * (1.0 - f * (0.5 - f * (1.0 / 6.0))))


@wp.func
def gaussian_grad_factor_tabulated(r2: float, h: float, table: wp.array(dtype=float)) -> float:
    """gaussian_grad_factor with exp(-q^2) from the table."""
    q2 = r2 * (1.0 / (h * h))
    if q2 >= 9.0:
        return 0.0
    return tabulated_exp(q2, table) * (-2.0 * GAUSSIAN_NORM / (h * h * h * h))


@wp.func
def gaussian_w2_grad_factor_tabulated(r2: float, h: float, table: wp.array(dtype=float)):
    """W and (dW/dr) / r of eq. 4 from one r^2 and one tabulated exp: the pass that needs both
    (the rates with the particle shifting) evaluates it once."""
    q2 = r2 * (1.0 / (h * h))
    if q2 >= 9.0:
        return 0.0, 0.0
    e = tabulated_exp(q2, table)
    return (e - GAUSSIAN_EXP9) * (GAUSSIAN_NORM / (h * h)), e * (-2.0 * GAUSSIAN_NORM / (h * h * h * h))


@wp.func
def wendland_w(r: float, h: float) -> float:
    """Wendland C2: 7/(4 pi h^2) (1 - q/2)^4 (2q + 1), q = r/h < 2."""
    q = r / h
    if q >= 2.0:
        return 0.0
    s = 1.0 - 0.5 * q
    s2 = s * s
    return WENDLAND_NORM * s2 * s2 * (2.0 * q + 1.0) / (h * h)


@wp.func
def wendland_dw(r: float, h: float) -> float:
    """dW/dr of Wendland C2: -35 q (1 - q/2)^3 / (4 pi h^3)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    s = 1.0 - 0.5 * q
    return -5.0 * WENDLAND_NORM * q * s * s * s / (h * h * h)


@wp.func
def wendland_grad_factor(r2: float, h: float) -> float:
    """(dW/dr) / r of Wendland C2: -35 (1 - q/2)^3 / (4 pi h^4) (no division by r)."""
    q = wp.sqrt(r2) * (1.0 / h)  # no division in the pair loop (see gaussian_grad_factor)
    if q >= 2.0:
        return 0.0
    s = 1.0 - 0.5 * q
    return s * s * s * (-5.0 * WENDLAND_NORM / (h * h * h * h))


@wp.func
def wendland_w2(r2: float, h: float) -> float:
    return wendland_w(wp.sqrt(r2), h)


@wp.func
def wendland_grad_factor_tabulated(r2: float, h: float, table: wp.array(dtype=float)) -> float:
    """wendland_grad_factor (a polynomial: no table to read)."""
    return wendland_grad_factor(r2, h)


@wp.func
def wendland_w2_grad_factor_tabulated(r2: float, h: float, table: wp.array(dtype=float)):
    return wendland_w2(r2, h), wendland_grad_factor(r2, h)


@dataclass(frozen=True)
class Smoothing:
    name: str
    w: object  # wp.func (r, h) -> W
    dw: object  # wp.func (r, h) -> dW/dr
    support: float  # support radius / h
    grad_factor: object  # wp.func (r^2, h) -> (dW/dr) / r
    w2: object  # wp.func (r^2, h) -> W
    # for the rates pass, of (r^2, h, table), the table an array of `exp_table()` (the Gaussian's
    # read it): (dW/dr) / r, and (W, (dW/dr) / r) from one evaluation
    grad_factor_tabulated: object
    w2_grad_factor_tabulated: object


SMOOTHING_FUNCTIONS = {
    "gaussian": Smoothing("gaussian", gaussian_w, gaussian_dw, 3.0, gaussian_grad_factor, gaussian_w2,
                          gaussian_grad_factor_tabulated, gaussian_w2_grad_factor_tabulated),
    "wendland": Smoothing("wendland", wendland_w, wendland_dw, 2.0, wendland_grad_factor, wendland_w2,
                          wendland_grad_factor_tabulated, wendland_w2_grad_factor_tabulated),
}

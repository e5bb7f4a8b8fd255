"""The moving average used to pick filtered peaks: exact on piecewise-linear data."""
import numpy as np
import pytest

from warpsph.validation.signal import moving_average


def test_linear_signal_is_unchanged_inside_the_record():
    t = np.sort(np.random.default_rng(3).uniform(0.0, 10.0, 200))
    v = 2.0 * t - 1.0
    inside = (t > 1.0) & (t < 9.0)
    assert np.allclose(moving_average(t, v, 1.0)[inside], v[inside], atol=1e-12)


def test_sine_of_the_window_period_averages_to_zero():
    t = np.linspace(0.0, 1.0, 20001)
    v = np.sin(2.0 * np.pi * t / 0.05)
    inside = (t > 0.1) & (t < 0.9)
    assert np.max(np.abs(moving_average(t, v, 0.05)[inside])) < 1e-6


def test_sparse_and_dense_copies_of_one_curve_agree():
    # A triangle given by three knots and the same triangle sampled densely.
    knots, values = np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0])
    dense = np.linspace(0.0, 2.0, 2001)
    at = np.array([0.5, 1.0, 1.5])
    sparse_avg = moving_average(knots, values, 0.4, at)
    dense_avg = moving_average(dense, np.interp(dense, knots, values), 0.4, at)
    assert np.allclose(sparse_avg, dense_avg, atol=1e-9)
    assert sparse_avg[1] == pytest.approx(0.9)  # mean of the tent over [0.8, 1.2]

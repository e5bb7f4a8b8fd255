"""A replayed launch gives what wp.launch gives, also after its arguments or its size change."""
import numpy as np
import warp as wp

from warpsph.launches import LaunchCache


@wp.struct
class Scaled:
    values: wp.array(dtype=float)
    factor: float


@wp.kernel
def scale_into(src: Scaled, offset: float, out: wp.array(dtype=float)):
    i = wp.tid()
    out[i] = src.values[i] * src.factor + offset


def _scaled(values, factor):
    s = Scaled()
    s.values = wp.array(np.asarray(values, dtype=np.float32), dtype=float, device="cpu")
    s.factor = factor
    return s


def test_replay_repacks_what_changed():
    launch = LaunchCache("cpu")
    out = wp.zeros(4, dtype=float, device="cpu")
    first = _scaled([1, 2, 3, 4], 2.0)
    launch(scale_into, 4, [first, 0.5, out])
    np.testing.assert_array_equal(out.numpy(), [2.5, 4.5, 6.5, 8.5])

    launch(scale_into, 4, [first, 1.0, out])  # a new scalar
    np.testing.assert_array_equal(out.numpy(), [3, 5, 7, 9])

    other = wp.zeros(4, dtype=float, device="cpu")
    launch(scale_into, 4, [_scaled([1, 1, 1, 1], 3.0), 0.0, other])  # a new struct and a new array
    np.testing.assert_array_equal(other.numpy(), [3, 3, 3, 3])
    np.testing.assert_array_equal(out.numpy(), [3, 5, 7, 9])  # the earlier output is left alone

    out.zero_()
    launch(scale_into, 2, [first, 0.0, out])  # a smaller launch
    np.testing.assert_array_equal(out.numpy(), [2, 4, 0, 0])


def test_keys_keep_their_own_arguments():
    """Two launches of one kernel that alternate (the predictor and corrector of a step) replay with
    their own arguments, each recorded once."""
    launch = LaunchCache("cpu")
    a, b = wp.zeros(3, dtype=float, device="cpu"), wp.zeros(3, dtype=float, device="cpu")
    src = _scaled([1, 2, 3], 1.0)
    for step in range(3):
        launch(scale_into, 3, [src, float(step), a], key="first")
        launch(scale_into, 3, [src, 10.0 * step, b], key="second")
        np.testing.assert_array_equal(a.numpy(), np.array([1, 2, 3]) + step)
        np.testing.assert_array_equal(b.numpy(), np.array([1, 2, 3]) + 10 * step)
    assert len(launch._recorded) == 2


def test_a_launch_of_size_zero_does_nothing():
    """A build without ghosts launches the ghosts' terms over zero particles; wp.launch records
    nothing for such a launch, so the cache must not try to replay one."""
    launch = LaunchCache("cpu")
    out = wp.zeros(3, dtype=float, device="cpu")
    src = _scaled([1, 2, 3], 1.0)
    launch(scale_into, 0, [src, 5.0, out])
    np.testing.assert_array_equal(out.numpy(), [0, 0, 0])
    launch(scale_into, 3, [src, 5.0, out])
    np.testing.assert_array_equal(out.numpy(), [6, 7, 8])

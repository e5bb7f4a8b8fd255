"""A replayed launch gives what wp.launch gives, also after its arguments or its size change."""
import numpy as np
import pytest
import warp as wp

from warpsph import launches
from warpsph.launches import LaunchCache, host_filler, host_reader, inclusive_scan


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


def test_the_same_inputs_at_another_size_launch_at_that_size():
    """The replay of a launch with the very inputs of the last one (answered before any lookup)
    still takes the new size."""
    launch = LaunchCache("cpu")
    out = wp.zeros(4, dtype=float, device="cpu")
    inputs = [_scaled([1, 2, 3, 4], 1.0), 0.0, out]
    launch(scale_into, 2, inputs)
    np.testing.assert_array_equal(out.numpy(), [1, 2, 0, 0])
    launch(scale_into, 4, inputs)
    np.testing.assert_array_equal(out.numpy(), [1, 2, 3, 4])
    out.zero_()
    launch(scale_into, 3, inputs)
    np.testing.assert_array_equal(out.numpy(), [1, 2, 3, 0])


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


@wp.kernel
def affine_into(src: Scaled, offset: float, shift: wp.vec2, stride: int, out: wp.array(dtype=wp.vec2), first: int):
    i = wp.tid() + first
    out[i] = wp.vec2(src.values[i * stride] * src.factor + offset, float(stride)) + shift


def _affine(launch, src, offset, shift, stride, n, first=0):
    out = launch._out
    launch(affine_into, n, [src, offset, shift, stride, out, first])
    return out.numpy().copy()


def test_the_direct_replay_gives_what_warp_s_own_replay_gives():
    """On the CPU a replay calls the kernel's entry point with a structure kept from the last call
    (updated field by field); it must agree with Launch.launch, which builds the structure anew,
    for every kind of argument (struct of arrays, float, vec2, int, array) and after each change,
    a Python int given for a float among them."""
    direct, rebuilt = LaunchCache("cpu"), LaunchCache("cpu", direct=False)
    for cache in (direct, rebuilt):
        cache._out = wp.zeros(6, dtype=wp.vec2, device="cpu")
    a, b = _scaled([1, 2, 3, 4, 5, 6], 2.0), _scaled([6, 5, 4, 3, 2, 1], -1.0)
    # more structs than the recordings kept, so that the least recently used is re-packed too
    c, d = _scaled([2, 2, 2, 2, 2, 2], 0.5), _scaled([1, 0, 1, 0, 1, 0], 4.0)
    calls = [(a, 0.5, wp.vec2(1.0, 2.0), 1, 6), (a, 1.5, wp.vec2(1.0, 2.0), 1, 6), (b, 1.5, wp.vec2(0.0, -1.0), 1, 6),
             (b, 3, wp.vec2(0.0, -1.0), 2, 3), (a, 3, wp.vec2(0.0, -1.0), 2, 2), (c, 1.0, wp.vec2(2.0, 0.0), 1, 6),
             (d, 2.0, wp.vec2(0.0, 1.0), 1, 5), (b, 0.0, wp.vec2(1.0, 1.0), 1, 6), (a, 1.0, wp.vec2(0.0, 0.0), 2, 3)]
    for src, offset, shift, stride, n in calls:
        got, want = _affine(direct, src, offset, shift, stride, n), _affine(rebuilt, src, offset, shift, stride, n)
        np.testing.assert_array_equal(got, want)
    (entries,), (warp_entries,) = direct._recorded.values(), rebuilt._recorded.values()
    assert len(entries) == len(warp_entries) == launches.ALTERNATES
    assert all(entry.packed is not None for entry in entries), \
        "the CPU replay fell back to Launch.launch (Warp's launch objects changed?)"
    assert all(entry.packed is None for entry in warp_entries)
    expected = np.array([[6 * -1.0 + 3, 2.0 - 1.0], [4 * -1.0 + 3, 2.0 - 1.0]], dtype=np.float32)
    np.testing.assert_array_equal(_affine(direct, b, 3, wp.vec2(0.0, -1.0), 2, 2)[:2], expected)


def test_a_repeated_sliced_pass_replays_its_slices_and_sees_changes():
    """prepare_slices answers a pass with the same inputs and ranges from its last call; a new
    input or new ranges must still reach every slice."""
    launch = LaunchCache("cpu")
    out = wp.zeros(6, dtype=wp.vec2, device="cpu")
    src, no_shift = _scaled([1, 2, 3, 4, 5, 6], 1.0), wp.vec2(0.0, 0.0)

    def run(offset, ranges):
        out.zero_()
        for command in launch.prepare_slices(affine_into, ranges, [src, offset, no_shift, 1, out]):
            command.launch()
        return out.numpy()[:, 0].copy()

    halves = [(0, 3), (3, 3)]
    np.testing.assert_array_equal(run(0.0, halves), [1, 2, 3, 4, 5, 6])
    latest = launch._sliced[affine_into][0]
    first = launch.prepare_slices(affine_into, halves, latest[0])
    assert first is latest[2]  # the same inputs: the last call's launches
    np.testing.assert_array_equal(run(10.0, halves), [11, 12, 13, 14, 15, 16])  # a new offset in both
    np.testing.assert_array_equal(run(10.0, [(0, 2), (2, 1)]), [11, 12, 13, 0, 0, 0])  # new ranges alone


def test_passes_that_alternate_keep_their_own_slices():
    """A pass alternating between sets of inputs (a step's two states) is answered from each set's
    own launches; preparing one set, or the same inputs over other ranges, must not change what
    another set's launches do, also once there are more sets than the passes kept."""
    launch = LaunchCache("cpu")
    out = wp.zeros(6, dtype=wp.vec2, device="cpu")
    sources = [_scaled(np.arange(6) + 10 * k, 1.0) for k in range(launches.ALTERNATES + 1)]
    no_shift = wp.vec2(0.0, 0.0)
    halves, thirds = [(0, 3), (3, 3)], [(0, 2), (2, 2), (4, 2)]

    def run(src, ranges):
        out.zero_()
        for command in launch.prepare_slices(affine_into, ranges, [src, 0.0, no_shift, 1, out]):
            command.launch()
        return out.numpy()[:, 0].copy()

    for _ in range(2):
        for src in sources[:2]:
            np.testing.assert_array_equal(run(src, halves), src.values.numpy())
    np.testing.assert_array_equal(run(sources[0], thirds), sources[0].values.numpy())
    np.testing.assert_array_equal(run(sources[0], halves), sources[0].values.numpy())
    for src in sources + sources[::-1]:
        np.testing.assert_array_equal(run(src, halves), src.values.numpy())
    assert len(launch._sliced[affine_into]) == launches.ALTERNATES


def test_a_host_reader_sees_what_kernels_write_later():
    counter = wp.zeros(1, dtype=float, device="cpu")
    read = host_reader(counter)
    launch = LaunchCache("cpu")
    launch(scale_into, 1, [_scaled([2.0], 3.0), 1.0, counter])
    assert read()[0] == 7.0
    counter.assign(np.array([5.0], dtype=np.float32))  # a checkpoint's values, written in place
    assert read()[0] == 5.0


@wp.kernel
def add_one(values: wp.array(dtype=int)):
    values[wp.tid()] += 1


def test_a_host_filler_resets_what_kernels_wrote_since():
    """The fill goes to the array the kernels read (a copy filled instead would fail this)."""
    values = wp.zeros(4, dtype=int, device="cpu")
    fill = host_filler(values)
    launch = LaunchCache("cpu")
    launch(add_one, 4, [values])
    fill(7)
    launch(add_one, 4, [values])
    assert values.numpy().tolist() == [8, 8, 8, 8]
    fill(0)
    assert not values.numpy().any()


@pytest.mark.parametrize("native", [True, False])
def test_the_prepared_scan_is_array_scan_of_the_current_values(native, monkeypatch):
    """The native call and the fallback (wp.utils.array_scan) both give the inclusive prefix sum of
    what the source holds when called, not when prepared."""
    if not native:
        monkeypatch.setattr(launches, "_native_int_scan", lambda: None)
    rng = np.random.default_rng(3)
    source = wp.array(rng.integers(0, 9, 5000).astype(np.int32), dtype=int, device="cpu")
    dest = wp.zeros(5000, dtype=int, device="cpu")
    scan = inclusive_scan(source, dest)
    assert (scan.func is wp.utils.array_scan) != native
    for _ in range(2):
        scan()
        np.testing.assert_array_equal(dest.numpy(), np.cumsum(source.numpy()))
        source.assign(rng.integers(0, 9, 5000).astype(np.int32))

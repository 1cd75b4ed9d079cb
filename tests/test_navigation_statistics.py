"""Per-history full-rate statistics: the compiled one-pass extrema (of stored arrays and inside the
streaming strapdown kernel) against numpy's argmax."""

import dataclasses

import numpy as np
import pytest

from lunarnav.core import imu, strapdown, tracks
from lunarnav.core.error_statistics import history_statistics
from lunarnav.core.navigation_errors import horizontal


def numpy_statistics(t, err, checkpoints):
    """The same statistics written with numpy reductions along time (the independent reference)."""
    a = np.abs(err)
    i_max = np.argmax(a, axis=1)
    h = horizontal(err)
    i_h = np.argmax(h, axis=1)
    rows = np.arange(err.shape[0])
    idx = [int(np.argmin(np.abs(t - c))) for c in checkpoints]
    return {
        "max_abs": np.take_along_axis(a, i_max[:, None, :], axis=1)[:, 0, :],
        "time_of_max": t[i_max],
        "horizontal_max": h[rows, i_h],
        "horizontal_time_of_max": t[i_h],
        "at_checkpoint": err[:, idx, :],
    }


def test_extrema_equal_numpy_argmax_on_random_walks():
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 3601.0)
    err = np.cumsum(rng.normal(size=(13, t.size, 3)), axis=1) * np.array([3.0, 2.0, 0.1])
    got, ref = history_statistics(t, err, [600.0, 3600.0]), numpy_statistics(t, err, [600.0, 3600.0])
    for key in ref:
        np.testing.assert_array_equal(got[key], ref[key], err_msg=key)


def test_ties_take_the_first_maximum_and_signs_are_ignored():
    """|-5| = |5| twice on east; a horizontal tie at 3-4-5 and 4-3-5: the first time wins, as argmax."""
    t = np.arange(6.0)
    err = np.zeros((1, 6, 3))
    err[0, 1] = [-5.0, 3.0, 0.5]
    err[0, 3] = [5.0, -4.0, -0.5]
    err[0, 4] = [4.0, 3.0, 0.2]
    got = history_statistics(t, err, [0.0])
    np.testing.assert_array_equal(got["max_abs"], [[5.0, 4.0, 0.5]])
    np.testing.assert_array_equal(got["time_of_max"], [[1.0, 3.0, 1.0]])
    # hypot: 5.83 at t=1, 6.40 at t=3, 5 at t=4
    assert got["horizontal_max"][0] == np.hypot(5.0, -4.0)
    assert got["horizontal_time_of_max"][0] == 3.0


def test_zero_errors_give_zero_maxima_at_the_start():
    t = np.arange(10.0)
    got = history_statistics(t, np.zeros((2, 10, 3)), [5.0])
    assert not got["max_abs"].any() and not got["horizontal_max"].any()
    assert not got["time_of_max"].any() and not got["horizontal_time_of_max"].any()


@pytest.mark.parametrize("stride", [1, 10])
def test_kernel_statistics_of_a_propagation_equal_numpy_argmax_of_its_full_rate_errors(stride):
    """The streaming kernel folds every full-rate sample into the statistics while storing
    only every stride-th one; they equal numpy's argmax reductions of the full-rate errors
    bit for bit (times of first maxima, maxima, hypot at the horizontal maximum, checkpoint
    values), for each variable, with a chunked Gauss-Markov draw (block) as well."""
    track = tracks.make_track(tracks.preset("circle"), tracks.time_grid(1800.0, 1.0))
    model = dataclasses.replace(imu.resolve_imu("tactical-grade"), accel_bias_instability=1e-5)
    checks = [0.0, 600.4, 1799.6, 1800.0]
    full = strapdown.propagate(track, model, 3, range(5), block=2)
    got = strapdown.propagate_stored(track, model, 3, range(5), stride=stride, checkpoints=checks, block=3)
    for name in strapdown.ERROR_VARIABLES:
        ref = numpy_statistics(track.t, getattr(full, name), checks)
        for key, want in ref.items():
            assert np.array_equal(got.stats[name][key], want), (name, key)
    # the maxima are not at the start: a real search
    assert np.all(got.stats["position_error"]["time_of_max"] > 0.0)

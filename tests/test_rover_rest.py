"""The zero-displacement update at rest (architecture ``+zdu``, ``lunarnav.aiding.models.rover``):
closed forms in the covariance analysis and the truth of the Monte Carlo.

Over a rest the rover's ground-fixed position does not change. The update clones the pose at the
rest's start (``c = dr(t0)``, the visual odometry's clone states) and measures, at the rest's end,
``y = dr(t1) - c + n`` with ``n`` of variance ``s^2`` per axis (ground-fixed axes; the Moon's turn
over the rest is in the row). Two closed forms follow:

* an upper bound whatever else the filter knows: the estimator ``c^ + y`` (the clone's estimate
  at the start plus the measured displacement) has error ``(c - c^) - n``, of variance
  ``P0 + s^2``; the filter's minimum-variance estimate does no worse, so each horizontal axis
  ends the rest at ``P1 <= P0 + s^2`` (``P0`` its variance at the start);
* where nothing learnt during the rest tells more about the start (a prior the rest's rows do not
  see), the displacement error ``w = dr(t1) - c`` of variance ``G`` (the growth without the
  update) is independent of ``c`` and the row is a scalar Kalman update on ``w`` alone:
  ``P1 = P0 + G s^2 / (G + s^2)``.

Without the update a ZUPT-held rest grows the position by up to ``dt^2 (R_zupt + q)`` per step
(``tests/test_rover_stops.py``), so the update is what holds a night's position.
"""

import dataclasses

import numpy as np
import pytest

from lunarnav.aiding.filter import covariance as cv
from lunarnav.aiding.models import _observation_kernels as K
from lunarnav.aiding.models import rover
from lunarnav.aiding.montecarlo import runner as mc_
from lunarnav.core import imu, tracks
from lunarnav.core.constants import DEG, R_MOON

BEST = imu.resolve_imu("paper-best-case")
SIGMA = rover.RoverSensors().zdu_sigma


def _park_track():
    # 300 m one way at Mons Mouton: 100 m, a 2-h park, 200 m (tests/test_rover_stops.py)
    spec = tracks.preset(
        "leg",
        center_lat=-85.4 * DEG,
        center_lon=31.0 * DEG,
        radius=300.0 / (2 * R_MOON),
        duration=3 * 3600.0,
        stop_ramp=20.0,
        parks=((1200.0, 7200.0),),
    )
    return tracks.make_track(spec, tracks.time_grid(spec.duration, 1.0))


def _stop_track(duration=1800.0):
    # a 120-s stop every 600 s round a 0.01-deg circle (30-s ramps)
    spec = tracks.preset(
        "circle", duration=duration, radius=0.01 * DEG, stop_every=600.0, stop_length=120.0, stop_ramp=30.0
    )
    return tracks.make_track(spec, tracks.time_grid(duration, 1.0))


def _sensors(*names, **kw):
    return dataclasses.replace(rover.RoverSensors(), sensors=names, **kw)


def test_rests_are_the_runs_of_samples_at_rest():
    tr = _park_track()
    w = rover.rest_windows(tr)
    # the leg starts and ends at rest (one sample each) and parks for 7200 s from 1200 s
    np.testing.assert_array_equal(w, [[0, 0], [1200, 8400], [10800, 10800]])
    copies, k0, k1 = rover.clone_plan(tr, _sensors("zupt", "zdu"))
    np.testing.assert_array_equal(k0, [1200])  # one-sample rests give no row
    np.testing.assert_array_equal(k1, [8400])
    np.testing.assert_array_equal(copies, [1200])
    # the shortest rest that gets one: a 2-h park passes 7200 s, not 7201 s
    assert rover.clone_plan(tr, _sensors("zdu", zdu_min_rest=7200.0))[1].size == 1
    assert rover.clone_plan(tr, _sensors("zdu", zdu_min_rest=7201.0))[1].size == 0


def test_with_visual_odometry_every_relative_row_sees_its_own_clone():
    tr = _stop_track()
    vo = _sensors("vo", vo_interval=30.0)
    both = _sensors("vo", "zdu", vo_interval=30.0)
    # without the update the clone steps are the VO's, unchanged
    np.testing.assert_array_equal(rover.clone_plan(tr, vo)[0], rover.vo_starts(tr, vo))
    copies, k0, k1 = rover.clone_plan(tr, both)
    v0, v1, _ = rover.vo_baselines(tr, both)
    assert k0.size == 2  # the stops at 600 and 1200 s, 120 s each
    rows = np.r_[v1, k1]
    clones = np.r_[v0, k0]
    # a row at step k measures against the copy made at the end of the latest copy step before k
    latest = copies[np.searchsorted(copies, rows) - 1]
    np.testing.assert_array_equal(latest, clones)
    # each rest's clone and row lie inside the rest
    rest = tr.speed <= rover.AT_REST
    assert np.all(rest[k0]) and np.all(rest[k1]) and np.all(k1 > k0)
    # the VO rows are those of the VO alone, the zero-displacement rows added beside them
    sv = cv.covariance(tr, BEST, (), rover=vo, decimate_s=60.0).schedule
    sb = cv.covariance(tr, BEST, (), rover=both, decimate_s=60.0).schedule
    code = rover.TYPE_CODES["vo_displacement"]
    for f in ("step", "h_nav", "val", "sigma", "axis"):
        np.testing.assert_array_equal(getattr(sv, f)[sv.mtype == code], getattr(sb, f)[sb.mtype == code])
    zd = sb.mtype == rover.TYPE_CODES["zero_displacement"]
    assert zd.sum() == 3 * k1.size and np.all(sb.sigma[zd] == SIGMA)


def test_the_update_holds_the_position_of_a_rest_that_nothing_else_sees():
    """A static rover with a 1-m position prior the ZUPT and ZARU cannot see: the 2-h rest's
    growth ``G`` (about 2.9 m^2 per axis, near the ``dt^2 (R + q)`` bound) comes back to
    ``P0 + G s^2 / (G + s^2)`` at its end (module docstring)."""
    n = 7200
    spec = tracks.preset("static", duration=float(n), center_lat=-85.4 * DEG, center_lon=31.0 * DEG)
    tr = tracks.make_track(spec, tracks.time_grid(float(n), 1.0))
    kw = dict(initial_position_sigma=1.0, initial_velocity_sigma=0.02, initial_heading_sigma=1.5 * DEG)
    free = cv.covariance(tr, BEST, (), rover=_sensors("zupt", "zaru"), decimate_s=1.0, **kw)
    held = cv.covariance(tr, BEST, (), rover=_sensors("zupt", "zaru", "zdu"), decimate_s=1.0, **kw)
    P0 = free.position_sigma[0, :2] ** 2
    G = free.position_sigma[-1, :2] ** 2 - P0
    R = rover.RoverSensors().zupt_sigma ** 2
    assert np.all(G > 0.5 * n * R) and np.all(G <= n * (R + BEST.accel_vrw**2) * 1.001)
    # until the row the two are one filter (the clone states change nothing before it)
    np.testing.assert_array_equal(held.position_sigma[:-1], free.position_sigma[:-1])
    P1 = held.position_sigma[-1, :2] ** 2
    np.testing.assert_allclose(P1, P0 + G * SIGMA**2 / (G + SIGMA**2), atol=0.05 * SIGMA**2)
    # so the end is the start's sigma to within the update's
    assert np.all(np.abs(np.sqrt(P1) - np.sqrt(P0)) < SIGMA)


def test_the_smoother_holds_the_rest_as_a_bridge_between_its_ends():
    """The same unseen rest, smoothed (``lunarnav.aiding.filter.smoother``): with the position's
    growth ``g(t)`` a sum of independent increments (``Cov(w(t), w(T)) = g(t)``), the row at the
    end ``w(T) + n`` leaves ``P(t) = P0 + g - g^2 / (G + s^2)`` inside -- a Brownian bridge, at most
    ``P0 + G / 4`` at mid-rest, against ``P0 + g`` filtered (to 3 % of the bridge's peak)."""
    n = 7200
    spec = tracks.preset("static", duration=float(n), center_lat=-85.4 * DEG, center_lon=31.0 * DEG)
    tr = tracks.make_track(spec, tracks.time_grid(float(n), 1.0))
    kw = dict(initial_position_sigma=1.0, initial_velocity_sigma=0.02, initial_heading_sigma=1.5 * DEG)
    free = cv.covariance(tr, BEST, (), rover=_sensors("zupt", "zaru"), decimate_s=1.0, **kw)
    held = cv.covariance(
        tr, BEST, (), rover=_sensors("zupt", "zaru", "zdu"), decimate_s=1.0, smooth=True, **kw
    )
    P0 = free.position_sigma[0, :2] ** 2
    g = free.position_sigma[:, :2] ** 2 - P0
    G = g[-1]
    want = P0 + g - g**2 / (G + SIGMA**2)
    peak = np.max(g - g**2 / G, axis=0)
    np.testing.assert_allclose(peak, G / 4, rtol=0.01)  # the growth is linear in time
    got = held.smoothed_position_sigma[:, :2] ** 2
    assert np.all(np.abs(got - want) <= 0.03 * peak)


@pytest.mark.parametrize("sigma", [SIGMA, 0.1])
def test_a_park_between_drives_ends_within_the_update_of_its_start(sigma):
    """The park of ``tests/test_rover_stops.py`` (100 m driven, 2 h parked, 200 m): without the
    update the position grows by ``G`` (87 % of the ZUPT's bound); with it each horizontal
    axis ends the park at ``P1 <= P0 + s^2`` (module docstring: the bound holds whatever the
    park's rows also teach about the start, which here lowers P1 below P0)."""
    tr = _park_track()
    kw = dict(initial_velocity_sigma=0.02, initial_heading_sigma=1.5 * DEG, decimate_s=1.0)
    base = ("odometry", "nhc", "zupt", "zaru")
    free = cv.covariance(tr, BEST, (), rover=_sensors(*base), **kw)
    held = cv.covariance(tr, BEST, (), rover=_sensors(*base, "zdu", zdu_sigma=sigma), **kw)
    a, b = 1200, 8400
    P0 = held.position_sigma[a, :2] ** 2
    np.testing.assert_array_equal(P0, free.position_sigma[a, :2] ** 2)
    G = free.position_sigma[b, :2] ** 2 - P0
    assert np.all(G > 100 * SIGMA**2)  # grown by metres^2 without it
    P1 = held.position_sigma[b, :2] ** 2
    assert np.all(P1 <= P0 + sigma**2)
    assert np.all(P1 < P0 + 0.01 * G)  # held, where it had grown


def test_the_monte_carlo_truth_does_not_move_over_a_rest_and_both_filters_fly_it():
    tr = _stop_track()
    sens = _sensors("odometry", "nhc", "zupt", "zaru", "zdu")
    cov = cv.covariance(
        tr, BEST, (), rover=sens, initial_velocity_sigma=0.02, decimate_s=60.0, store_gains=True
    )
    sc = cov.schedule
    zd = np.flatnonzero(sc.mtype == rover.TYPE_CODES["zero_displacement"])
    assert zd.size == 3 * 2  # the stops at 600 and 1200 s, 120 s each
    rs, vs = mc_.row_parameters(sc, [], tr)
    no = np.empty(0)
    for i in zd:  # the true ground-fixed displacement since the clone: zero to rounding of r ~ 1.7e6 m
        k, k0 = sc.step[i], int(vs[i, 0])
        assert tr.speed[k0] <= rover.AT_REST and k - k0 == 120
        d = K.relative_position_value(tr.r_i[k], tr.r_i[k0], tr.C_ib[k0], rs[i], (k - k0) * 1.0, no, no)
        assert abs(d) < 1e-8
    # the simulated measurement is its noise alone (the truth adds nothing)
    obs = mc_.observables(cov, tr, BEST, (), 7, 0, rover=sens)
    np.testing.assert_allclose(obs.value[zd], obs.noise[zd] + obs.source_error[zd], atol=1e-8)
    n = 40
    for gains in mc_.GAIN_MODES:
        mc = mc_.montecarlo(cov, tr, BEST, (), 7, np.arange(n), rover=sens, gains=gains)
        lo, hi = mc_.nees_band(n)
        mean = np.mean(mc.nees[:, 1:], axis=0)
        assert ((mean >= lo) & (mean <= hi)).mean() >= 0.8, (gains, mean)

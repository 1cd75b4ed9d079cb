"""Drive-and-stop closed forms in the covariance analysis: the ZUPTs of a stop, the heading
between Sun fixes and the position over a long park.

* At a stop, N zero-velocity updates of variance ``R = zupt_sigma^2`` on a velocity error that
  is (nearly) a random constant give ``1 / sqrt(1 / P0 + N / R)`` per horizontal axis (the
  information form of the Kalman update); a rover that stops regularly keeps its velocity
  sigma near the ZUPT's whatever its prior.
* Between Sun fixes the heading error is the gyro's free drift: with angle random walk ``N``
  its variance grows by ``N^2 dt``; at a fix ``1 / P+ = 1 / P- + 1 / R_sun`` with
  ``R_sun = (sun_sigma / cos(elevation))^2`` (``lunarnav.aiding.models.rover``).
"""

import dataclasses
import math

import numpy as np
import pytest

from lunarnav.aiding.filter import covariance as cv
from lunarnav.aiding.models import rover
from lunarnav.core import imu, tracks
from lunarnav.core.constants import DEG, G_SURFACE, R_MOON

PERFECT = imu.resolve_imu("perfect")


def _halting_track():
    # 1 h round a 0.01-deg circle at the equator (1.9 km), a 120-s stop every 600 s, 30-s ramps
    spec = tracks.preset(
        "circle", duration=3600.0, radius=0.01 * DEG, stop_every=600.0, stop_length=120.0, stop_ramp=30.0
    )
    return tracks.make_track(spec, tracks.time_grid(3600.0, 1.0))


def test_zupts_at_each_stop_bound_the_velocity_sigma():
    tr = _halting_track()
    rs = dataclasses.replace(rover.RoverSensors(), sensors=("zupt",))
    c = cv.covariance(tr, PERFECT, (), rover=rs, initial_velocity_sigma=0.5, decimate_s=1.0)
    free = cv.covariance(tr, PERFECT, (), rover=None, initial_velocity_sigma=0.5, decimate_s=1.0)
    rest = tr.speed <= rover.AT_REST
    starts = np.flatnonzero(rest[1:] & ~rest[:-1]) + 1
    ends = np.flatnonzero(rest[:-1] & ~rest[1:])
    assert starts.size == 5 and ends.size == 5  # stops at 600, 1200, ..., 3000 s
    R = rs.zupt_sigma**2
    k0 = starts[0]
    P0 = c.velocity_sigma[k0 - 1, :2] ** 2  # no IMU error: the prior is the sigma one step before
    # the gravity gradient (omega_s^2 = g / R) couples the 300-m position error of the first
    # 600 s into the velocity during the stop: omega_s^2 x 600 s x N s stays below 1 % for N <= 10
    assert G_SURFACE / R_MOON * 600.0 * 10.0 < 0.01
    for n in (1, 2, 5, 10):
        want = 1.0 / np.sqrt(1.0 / P0 + n / R)
        np.testing.assert_allclose(c.velocity_sigma[k0 + n - 1, :2], want, rtol=0.01)
    # at the end of every stop the velocity sigma is held near the ZUPT's information bound
    # (N = the stop's samples), while without ZUPTs the 0.5-m/s prior only trades with the
    # position (the Schuler oscillation, period 2 pi sqrt(R / g) = 108 min: 0.5 |cos(w_s t)|
    # >= 0.13 m/s at these stop ends)
    for a, b in zip(starts, ends):
        n = b - a + 1
        assert np.all(c.velocity_sigma[b, :2] < 1.05 * rs.zupt_sigma / math.sqrt(n))
        assert np.all(free.velocity_sigma[b, :2] > 0.1)


def test_heading_between_sun_fixes_grows_as_the_gyro_free_drift():
    arw = 0.15 * DEG / 60.0  # 0.15 deg/sqrt(h) in rad/sqrt(s): a STIM300-class gyro (datasheet)
    model = dataclasses.replace(PERFECT, gyro_arw=arw)
    n_s = 3600
    tr = tracks.make_track(tracks.preset("static", duration=float(n_s)), tracks.time_grid(float(n_s), 1.0))
    el = np.full(tr.t.size, 30.0 * DEG)
    rs = dataclasses.replace(
        rover.RoverSensors(), sensors=("sun",), sun_elevation=el, sun_interval=600.0, sun_sigma=1.5 * DEG
    )
    c = cv.covariance(tr, model, (), rover=rs, initial_heading_sigma=0.5 * DEG, decimate_s=1.0)
    h = c.attitude_sigma[:, 2]
    fixes = np.flatnonzero(c.n_meas > 0)
    np.testing.assert_array_equal(fixes, np.arange(0, n_s + 1, 600))
    R = (1.5 * DEG / math.cos(30.0 * DEG)) ** 2
    # the Moon turns the local up by Omega t (1e-2 rad in the hour) under the inertial attitude
    # error, so a little of the heading prior becomes tilt the Sun cannot see and leaks back
    # into the heading: 0.12 % of the free-drift growth by the last interval here, hence 0.5 %
    for k in fixes:
        prior = (0.5 * DEG) ** 2 if k == 0 else h[k - 1] ** 2 + arw**2 * (tr.t[k] - tr.t[k - 1])
        assert h[k] ** 2 == pytest.approx(1.0 / (1.0 / prior + 1.0 / R), rel=1e-6)
        # free drift to the next fix: the variance grows by N^2 dt, linearly
        nxt = min(k + 600, n_s)
        if nxt > k + 1:
            dt = tr.t[k + 1 : nxt] - tr.t[k]
            np.testing.assert_allclose(h[k + 1 : nxt] ** 2 - h[k] ** 2, arw**2 * dt, rtol=5e-3)
    # the fixes hold the heading: after an hour it is set by the last fix, not by the 0.5-deg prior
    assert h[-1] < 1.5 * DEG / math.cos(30.0 * DEG) / math.sqrt(len(fixes)) * 1.01


def test_a_park_grows_the_position_no_faster_than_the_zupt_noise_allows():
    """A long park (``stops: parks_s``, the nights of a multi-day traverse): ZUPT and ZARU while
    parked. The position is not measured, only the velocity, so each 1-s ZUPT of variance ``R``
    (and a velocity process noise ``q`` per step) can grow a horizontal position variance by at
    most ``dt^2 (R + q)`` per step: with ``p' = p + dt v`` the variance after the update grows by
    ``2 dt P_pv + dt^2 P_vv - (P_pv + dt P_vv)^2 / (P_vv + q + R)``, whose maximum over the
    cross-covariance ``P_pv`` is ``dt^2 (R + q)`` (the random walk of a position integrated from
    the ZUPT's own noise). Every other row (ZARU, the Moon's gravity gradient that couples the
    position into the velocity) can only remove variance. The velocity stays below the ZUPT's
    sigma throughout."""
    model = imu.resolve_imu("paper-best-case")
    park = 7200.0
    spec = tracks.preset(
        "leg",
        center_lat=-85.4 * DEG,
        center_lon=31.0 * DEG,
        radius=300.0 / (2 * R_MOON),  # 300 m one way: 100 m before the park, 200 m after
        duration=3 * 3600.0,
        stop_ramp=20.0,
        parks=((1200.0, park),),
    )
    tr = tracks.make_track(spec, tracks.time_grid(spec.duration, 1.0))
    rs = dataclasses.replace(rover.RoverSensors(), sensors=("odometry", "nhc", "zupt", "zaru"))
    c = cv.covariance(
        tr, model, (), rover=rs, initial_velocity_sigma=0.02, initial_heading_sigma=1.5 * DEG, decimate_s=1.0
    )
    (a, b) = spec.rest_windows[0]
    assert (a, b) == (1200.0, 1200.0 + park)
    k = np.flatnonzero((tr.t >= a) & (tr.t <= b))
    assert tr.speed[k].max() < 1e-12
    hvar = np.sum(c.position_sigma[:, :2] ** 2, axis=1)  # east + north, 1-sigma^2
    dt = 1.0
    step_bound = 2 * dt**2 * (rs.zupt_sigma**2 + model.accel_vrw**2 * dt)  # two horizontal axes
    growth = np.diff(hvar[k])
    assert np.all(growth <= step_bound * (1 + 1e-3))
    total = hvar[k[-1]] - hvar[k[0]]
    assert total <= step_bound * (k.size - 1)
    # ... and the park does grow it, close to the bound (2 R x 7200 s = 5.8 m^2; 87 % of it here):
    # the ZUPT observes no position, only the Moon's gravity gradient (the Schuler period
    # 2 pi sqrt(R / g) = 108 min) couples the position into the velocity it sees
    assert total > 0.5 * step_bound * (k.size - 1)
    # the velocity held below the ZUPT's sigma all along the park (at its start the stop's first
    # samples, later a steady state of the tilt noise the gyro's ARW drives through lunar g)
    vel = c.velocity_sigma[k, :2]
    assert np.all(vel <= vel[0]) and np.all(vel < rs.zupt_sigma)

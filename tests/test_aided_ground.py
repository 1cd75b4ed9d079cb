"""The aided engines hold a surface-held draped track to the ground, as the core engines do.

docs/physics.md#surface-mode-terrain: on a draped track the surface mode holds the navigated
position to the ground under the truth, ``|r| - G . r = |p|`` (``G = u - n / (n . u)``), and
LinCov's map is its linearisation. The aided covariance analysis propagates with LinCov's step
matrices and its closed-loop Monte Carlo mechanises with the IMU-only kernel's step and hold, so
with no measurement:

* the aided covariance is core LinCov's on the same draped track -- two implementations of one
  linear recursion (the sensitivity and noise recursions of :mod:`lunarnav.core.lincov`, the
  filter's joint recursion of :mod:`lunarnav.aiding.filter.covariance`), equal to rounding;
* the closed-loop Monte Carlo's errors are the IMU-only Monte Carlo's of the same histories
  (same seeds, the same noise numbers: :mod:`lunarnav.core.imu`'s streams), equal to the
  rounding of the corrupted increments (the IMU-only kernel corrupts them inside its loop with
  fast-math contraction, the aided one takes :func:`lunarnav.core.imu.corrupt`'s), a relative
  1e-16 per step that the error dynamics carry along: 1e-13 of kilometres of error (the
  attitude once both are in the same definition, the rotation vector against the small-angle
  part);
* and the covariance shows the hold's closed form: the up error is the slope's share of the
  horizontal error, ``du = G . dx_h`` to first order, with ``G`` the plane's own gradient.
"""

import math

import numpy as np
import pytest
from plane_terrain import Plane

from lunarnav.aiding.filter import covariance
from lunarnav.aiding.models import rover as R
from lunarnav.aiding.montecarlo import runner as mc_
from lunarnav.core import imu, lincov, strapdown, tracks
from lunarnav.core.constants import DEG
from lunarnav.terrain import drape as D

PAPER = imu.resolve_imu("paper-best-case")
SLOPE, BETA = math.tan(10.0 * DEG), 30.0 * DEG  # rising towards azimuth 30 deg


@pytest.fixture(scope="module")
def plane_track():
    # the paper's straight track, shortened to 0.05 deg either side of (0 N, 0 E), draped on a
    # 10-deg plane: along a great circle the plane's height is a sinusoid of period 2 pi R, which
    # the drape's 40-m smoothing leaves unchanged (to 3e-10), so the track's ground is the plane
    spec = tracks.preset("straight", duration=3600.0, radius=0.05 * DEG)
    plane = Plane(0.0, 0.0, SLOPE, BETA)
    tr, _ = D.draped_track(spec, plane, tracks.time_grid(3600.0, 1.0), sigma=40.0)
    return tr, plane


@pytest.fixture(scope="module")
def traverse_1h():
    return D.traverse(t=tracks.time_grid(3600.0, 1.0))[0]


def _compare_to_lincov(tr, model):
    lc = lincov.covariance(tr, model, decimate_s=60.0)
    ac = covariance.covariance(tr, model, sources=(), decimate_s=60.0)
    assert lc.position_sigma[-1, 2] > 10.0  # the slope carries the horizontal error up
    np.testing.assert_allclose(ac.position_sigma, lc.position_sigma, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ac.velocity_sigma, lc.velocity_sigma, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ac.attitude_sigma, lc.attitude_sigma, rtol=1e-9, atol=1e-15)
    n = lc.P.shape[1]
    np.testing.assert_allclose(ac.P[:, :n, :n], lc.P, rtol=1e-9, atol=1e-9 * np.abs(lc.P).max())
    return ac


def test_no_measurements_equals_lincov_on_a_plane(plane_track):
    tr, plane = plane_track
    ac = _compare_to_lincov(tr, PAPER)
    # the hold's closed form (docs/physics.md#surface-mode-terrain): du = G . dx_h, G the
    # plane's gradient per metre (tests/plane_terrain.py) at the truth in the error frame; so
    # the covariance of up with anything is G times the horizontal's (1e-3: the gradient is per
    # metre on R_MOON, the track up to 1.6 km above it, and its smoothing)
    k = np.searchsorted(tr.t, ac.t_cov)[1:]
    u = tr.r_i[k] / np.linalg.norm(tr.r_i[k], axis=-1)[:, None]
    grad_i = plane.s * (plane.g0[None, :] - (u @ plane.g0)[:, None] * u)
    C = ac.C_ni[1:]
    G = np.einsum("nij,nj->ni", C, grad_i)[:, :2]
    assert np.all(np.hypot(G[:, 0], G[:, 1]) > 0.99 * SLOPE)
    P = C @ ac.P[1:, 0:3, 0:3] @ np.swapaxes(C, 1, 2)
    up = P[:, :, 2]
    np.testing.assert_allclose(up, np.einsum("nij,nj->ni", P[:, :, :2], G), rtol=1e-3, atol=1e-6)
    assert np.sqrt(P[-1, 2, 2]) > 0.1 * np.sqrt(P[-1, 0, 0] + P[-1, 1, 1])  # the slope's share


def test_no_measurements_equals_lincov_on_the_draped_traverse(traverse_1h):
    _compare_to_lincov(traverse_1h, PAPER)


@pytest.mark.parametrize("gains", mc_.GAIN_MODES)
def test_no_measurements_monte_carlo_is_the_imu_only_monte_carlo(plane_track, traverse_1h, gains):
    hs = np.array([0, 1, 2])
    for tr in (plane_track[0], traverse_1h):
        cov = covariance.covariance(tr, PAPER, sources=(), decimate_s=60.0, store_gains=True)
        mc = mc_.montecarlo(cov, tr, PAPER, (), 11, hs, gains=gains, n_threads=1)
        core = strapdown.propagate(tr, PAPER, 11, hs, n_threads=1)
        k = np.searchsorted(tr.t, cov.t_cov)
        ref = core.position_error[:, k]
        assert np.abs(ref[:, -1, 2]).max() > 10.0  # up: the slope times the horizontal error
        # the increments' rounding carried by the error dynamics (measured 3.5e-13 of the largest
        # error, 2 km, on the plane and 1.3e-14 on the traverse): 1e-11 of it, 20 nm
        vref = core.velocity_error[:, k]
        np.testing.assert_allclose(mc.position_error, ref, rtol=0, atol=1e-11 * np.abs(ref).max())
        np.testing.assert_allclose(mc.velocity_error, vref, rtol=0, atol=1e-11 * np.abs(vref).max())
        # attitude: the IMU-only errors are the rotation vector phi, the closed loop's the
        # small-angle part of C_nav C_true^T, sin|phi| phi / |phi| (runner.MonteCarlo); they
        # differ by |phi|^3 / 6 (4.6e-11 rad at 0.65 mrad), so compare in the closed loop's terms
        phi = core.attitude_error[:, k]
        th = np.linalg.norm(phi, axis=-1, keepdims=True)
        small = phi * np.sinc(th / np.pi)  # sin(th) / th, 1 at th = 0
        np.testing.assert_allclose(mc.attitude_error, small, rtol=0, atol=1e-11 * np.abs(phi).max())
        assert np.abs(mc.attitude_error - phi).max() > 1e-11  # the two definitions do differ


@pytest.mark.parametrize("gains", mc_.GAIN_MODES)
def test_the_closed_loop_stays_on_the_plane_with_measurements(plane_track, gains):
    # the wheels and the non-holonomic constraint from a 30-m prior: the closed loop's navigated
    # point stays on the hold surface, its up error the plane's slope times its horizontal error
    # less the sphere's drop (docs/physics.md#surface-mode-terrain), at epochs too: the feedback
    # is not re-held, its correction lies in the ground's tangent plane at the truth, so it
    # leaves the surface by |correction| |error| / R only (1e-4 m at tens of metres). Held to the
    # start's sphere (before issue 27) the up error was the plane's relief about the start
    tr, plane = plane_track
    sens = R.RoverSensors(sensors=("odometry", "nhc"))
    kw = dict(rover=sens, initial_position_sigma=30.0)
    cov = covariance.covariance(tr, PAPER, (), decimate_s=60.0, store_gains=True, **kw)
    mc = mc_.montecarlo(cov, tr, PAPER, (), 11, [0, 1], gains=gains, n_threads=1, rover=sens)
    k = np.searchsorted(tr.t, cov.t_cov)
    u = tr.r_i[k] / np.linalg.norm(tr.r_i[k], axis=-1)[:, None]
    grad_i = plane.s * (plane.g0[None, :] - (u @ plane.g0)[:, None] * u)
    G = np.einsum("nij,nj->ni", cov.C_ni, grad_i)[:, :2]
    e = mc.position_error
    horizontal = e[..., :2]
    assert np.abs(horizontal).max() > 10.0 and np.ptp(tr.h) > 100.0
    rho = np.linalg.norm(tr.r_i[k], axis=-1)
    predicted = np.einsum("hni,ni->hn", horizontal, G) - np.sum(horizontal**2, axis=-1) / (2.0 * rho)
    # from the first step on (the prior is horizontal on the sphere at the start, where its up
    # error is zero: LinCov's P0); 1e-3 relative: the gradient is per metre on R_MOON, the track
    # up to 1.6 km above it; 1e-3 m: the feedback's second order (measured 2.6e-4 m)
    assert np.abs(e[:, 0, 2]).max() < 1e-6
    np.testing.assert_allclose(e[:, 1:, 2], predicted[:, 1:], rtol=1e-3, atol=1e-3)

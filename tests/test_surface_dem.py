"""The surface-held vertical channel on a draped track holds to the ground, not to a sphere.

docs/physics.md#surface-mode-terrain, :mod:`lunarnav.core.strapdown` (vertical channel): after every
step the navigated position is scaled radially onto ``|r| - G . r = |p|`` (``p`` the true
position, ``G = u - n / (n . u)`` the ground's gradient from its unit normal ``n``), the DEM's
height linearised about the truth, and the Moon-relative velocity loses its component along
that surface's normal; LinCov's projection is its first-order linearisation.

Closed forms: a perfect IMU stays on the truth (``s = 1`` at ``r = p``: only the
mechanization's truncation error, docs/physics.md#perfect-imu); on a plane of slope
``(g_d, q)`` the navigated point's height above the true radius is the slope times its
horizontal error, so its up error is ``G . dx_h - |dx_h|^2 / (2 rho)`` (the sphere's own drop:
a DEM's heights are radial) and its error along the ground normal is that second-order drop
alone; on flat ground the hold is the sphere's. LinCov's map against finite differences of the
mechanization's, and the Monte Carlo against LinCov within the chi-square band of its sample
variance.
"""

import numpy as np
import pytest
from scipy.stats import chi2

from lunarnav.core import imu, lincov, strapdown, tracks
from lunarnav.core.constants import OMEGA_MOON, OMEGA_SCHULER, R_MOON
from lunarnav.core.navigation_errors import C_ni_along
from lunarnav.terrain import drape as D

W = np.array([0.0, 0.0, OMEGA_MOON])


def _plane(g_d, q):
    """A ground of constant along-path slope ``g_d`` and cross slope ``q`` at ``theta = 0``
    (the static track's only angle): ``h = g_d R theta`` on the great circle (``k = R``)."""
    R = R_MOON

    def height(theta, nu):
        theta = np.asarray(theta, float)
        return [g_d * R * theta, np.full_like(theta, g_d * R), np.zeros_like(theta)][nu]

    def cross_slope(theta, nu):
        theta = np.asarray(theta, float)
        return np.full_like(theta, q) if nu == 0 else np.zeros_like(theta)

    return tracks.Relief(f"plane ({g_d}, {q})", height, cross_slope)


def _perfect(track, n=1):
    model = imu.resolve_imu("perfect")
    errors = imu.sample_errors(model, 0, np.arange(n))
    return errors, imu.sample_noise(model, 0, errors.history, track.t.size - 1, track.dt)


@pytest.fixture(scope="module")
def traverse_1h():
    return D.traverse(t=tracks.time_grid(3600.0, 1.0))[0]


@pytest.mark.parametrize("engine", strapdown.ENGINES)
def test_a_perfect_imu_stays_on_the_draped_truth(traverse_1h, engine):
    # the first hour of the Connecting Ridge traverse: 30 m of climb and descent, which the
    # sphere hold of the start's radius turned into vertical error (37 m over 6 h); held to the
    # ground under the truth, the scale is 1 at the truth and only the trapezoid's truncation
    # remains, under the smooth tracks' 1-mm bound (tests/test_strapdown.py)
    tr = traverse_1h
    assert np.ptp(tr.h) > 20.0
    res = strapdown.propagate_errors(tr, *_perfect(tr), vertical="surface", engine=engine)
    assert np.max(np.abs(res.position_error)) < 1e-3
    assert np.max(np.abs(res.velocity_error)) < 1e-6
    assert np.max(np.abs(res.attitude_error)) < 1e-12


@pytest.mark.parametrize("engine", strapdown.ENGINES)
@pytest.mark.parametrize("slope", [(0.1, 0.05), (-0.2, 0.0), (0.0, 0.0)])
def test_on_a_plane_the_up_error_is_the_slope_times_the_horizontal_error(slope, engine):
    g_d, q = slope
    spec = tracks.preset("static", heading=0.0, duration=3600.0)  # forward north, left west
    tr = tracks.make_track(spec, tracks.time_grid(3600.0, 1.0), relief=_plane(g_d, q))
    # the ground's gradient in east/north: g_d along north, q rising to the left (west)
    G = np.array([-q, g_d])
    # a horizontal start error, no Moon-relative velocity error; a perfect IMU: the error
    # Schuler-oscillates (period 108 min) across the plane
    C_in = C_ni_along(tr)[0].T
    dr = np.array([[150.0, -80.0, 0.0]]) @ C_in.T
    start = (dr, np.cross(W, dr), np.zeros((1, 3)))
    res = strapdown.propagate_errors(tr, *_perfect(tr), vertical="surface", engine=engine, start=start)
    e, n, u = (res.position_error[0, 1:, i] for i in range(3))
    rho = np.linalg.norm(tr.r_i[1:], axis=-1)
    horizontal2 = e * e + n * n
    assert horizontal2.min() < 40.0**2 and horizontal2.max() > 140.0**2  # the error moves
    # exactly on the hold surface: the height above the true radius is G times the offset
    height = np.sqrt((rho + u) ** 2 + horizontal2) - rho
    np.testing.assert_allclose(height, G[0] * e + G[1] * n, rtol=0, atol=1e-6)
    # so the up error is the slope's plus the sphere's drop, the normal error the drop alone
    drop = horizontal2 / (2.0 * rho)
    np.testing.assert_allclose(u, G[0] * e + G[1] * n - drop, rtol=0, atol=1e-6)
    normal = (u - G[0] * e - G[1] * n) / np.sqrt(1.0 + G @ G)
    assert np.all(np.abs(normal) <= drop + 1e-6)
    # and the velocity stays along the ground: its normal part is second order, |dv| |dx| / rho
    ve, vn, vu = (res.velocity_error[0, 1:, i] for i in range(3))
    vnorm = (vu - G[0] * ve - G[1] * vn) / np.sqrt(1.0 + G @ G)
    speed = np.sqrt(ve * ve + vn * vn + vu * vu)
    assert np.all(np.abs(vnorm) <= 1.01 * speed * np.sqrt(horizontal2) / rho + 1e-12)


def _period(t, x):
    """Period [s] of an oscillation from its first two zero crossings (linear interpolation)."""
    k = np.flatnonzero(np.sign(x[1:]) != np.sign(x[:-1]))[:2]
    t0, t1 = t[k] + x[k] / (x[k] - x[k + 1]) * (t[k + 1] - t[k])
    return 2.0 * (t1 - t0)


@pytest.mark.parametrize("deg", [10.0, 20.0])
def test_on_a_slope_the_schuler_period_along_it_is_longer(deg):
    # held to a plane tilted by theta, a position error x along the slope rises by x sin(theta):
    # the gravity gradient (g/R)(3 u u^T - I) projected on the plane gives
    # x'' = -(g/R)(cos^2 - 2 sin^2) x, so the Schuler period along the slope is
    # T_s / sqrt(1 - 3 sin^2 theta) (113.6 min at 10 deg, 134.4 min at 20 deg) and across it
    # T_s = 108.3 min, as on the sphere (docs/physics.md#surface-mode-terrain)
    th = np.radians(deg)
    D_s = 4 * 3600.0
    spec = tracks.preset("static", heading=0.0, duration=D_s)  # forward north
    tr = tracks.make_track(spec, tracks.time_grid(D_s, 1.0), relief=_plane(np.tan(th), 0.0))
    C_in = C_ni_along(tr)[0].T
    T_s = 2.0 * np.pi / OMEGA_SCHULER
    for axis, dr_n, expected in (
        (1, [0.0, 100.0, 0.0], T_s / np.sqrt(1.0 - 3.0 * np.sin(th) ** 2)),
        (0, [100.0, 0.0, 0.0], T_s),
    ):
        dr = np.array([dr_n]) @ C_in.T
        start = (dr, np.cross(W, dr), np.zeros((1, 3)))
        res = strapdown.propagate_errors(tr, *_perfect(tr), vertical="surface", start=start)
        assert _period(tr.t, res.position_error[0, :, axis]) == pytest.approx(expected, rel=1e-4)


def test_on_flat_ground_the_hold_is_the_spheres():
    # a draped track on a flat relief is the smooth track (to a few ulps, docs/physics.md,
    # tracks on terrain) and the ground normal is up: the ground hold is the sphere hold of
    # radius |p|, so the paper IMU's errors agree to rounding (they are hundreds of metres)
    spec = tracks.preset("circle", duration=3600.0)
    t = tracks.time_grid(3600.0, 1.0)
    zero = tracks.Relief("flat", lambda th, nu: np.zeros_like(th), lambda th, nu: np.zeros_like(th))
    smooth, flat = (
        strapdown.propagate(tracks.make_track(spec, t, relief), "paper-best-case", 5, [0, 1, 2], n_threads=1)
        for relief in (None, zero)
    )
    assert np.max(np.abs(smooth.position_error)) > 50.0
    np.testing.assert_allclose(flat.position_error, smooth.position_error, rtol=0, atol=1e-6)
    np.testing.assert_allclose(flat.velocity_error, smooth.velocity_error, rtol=0, atol=1e-9)


def test_lincov_ground_projection_is_the_linearised_hold(traverse_1h):
    # central differences of the mechanization's hold (the numpy engine's) at the truth against
    # LinCov's T_k, at samples where the ground is sloped and the rover moves
    tr = traverse_1h
    T = lincov.surface_projection(tr)
    A = lincov.step_matrices(tr, "surface")[0]
    n = tracks.ground_normal(tr)
    for k in (600, 1800, 3000):
        p, v, nk = tr.r_i[k + 1], tr.v_i[k + 1], n[k + 1]
        assert np.degrees(np.arccos(nk @ p / np.linalg.norm(p))) > 1.0  # sloped
        J = np.empty((6, 6))
        for j, h in enumerate([1.0] * 3 + [1e-3] * 3):  # [m] and [m/s]: second order < 1e-6
            cols = []
            for sgn in (1.0, -1.0):
                x = np.concatenate([p, v])[None, :].copy()
                x[0, j] += sgn * h
                r, vv = x[:, 0:3].copy(), x[:, 3:6].copy()
                strapdown._ground(r, vv, p, nk)
                cols.append(np.concatenate([r[0] - p, vv[0] - v]))
            J[:, j] = (cols[0] - cols[1]) / (2.0 * h)
        np.testing.assert_allclose(J, T[k, 0:6, 0:6], rtol=0, atol=2e-7)
        u = p / np.linalg.norm(p)  # not the sphere's dr <- (I - u u^T) dr
        assert np.abs(T[k, 0:3, 0:3] - (np.eye(3) - np.outer(u, u))).max() > 1e-2
        # the one-step transition holds as the covariance analysis does
        F = lincov.discrete_transition(tr, k, "surface")
        np.testing.assert_allclose(F[:9, :9], A[k], rtol=1e-12, atol=1e-15)


def test_the_smooth_sphere_has_no_ground():
    # no relief, no ground normal: the surface map is the sphere's, P = I - u u^T on dr
    tr = tracks.make_track(tracks.preset("circle", duration=600.0), tracks.time_grid(600.0, 1.0))
    assert tracks.ground_normal(tr) is None
    u = tr.r_i[1:] / np.linalg.norm(tr.r_i[1:], axis=-1)[:, None]
    T = lincov.surface_projection(tr)
    np.testing.assert_array_equal(T[:, 0:3, 0:3], np.eye(3) - u[:, :, None] * u[:, None, :])


@pytest.mark.slow
def test_monte_carlo_matches_lincov_on_the_draped_traverse():
    # the 6-h traverse in surface mode, the paper's IMU: N histories' sample variance of the
    # east, north and up position errors at 1, 3 and 6 h against LinCov's; (N - 1) s^2 / sigma^2
    # is chi-square with N - 1 degrees of freedom, tested in its two-sided band with a total
    # false-alarm rate of 1e-3 over the 9 checks. The up error is the ground's slope times the
    # horizontal error (hundreds of metres), which the sphere hold could not show
    tr, _ = D.traverse()
    model = imu.resolve_imu("paper-best-case")
    lc = lincov.covariance(tr, model)
    N = 400
    hours = (1, 3, 6)
    mc = strapdown.propagate_stored(
        tr, model, 2006, np.arange(N), variables=(), checkpoints=[3600.0 * h for h in hours]
    )
    at = mc.stats["position_error"]["at_checkpoint"]  # (N, 3 times, ENU)
    alpha = 1e-3 / 9
    lo, hi = chi2.ppf(alpha / 2, N - 1) / (N - 1), chi2.ppf(1 - alpha / 2, N - 1) / (N - 1)
    for j, h in enumerate(hours):
        k = int(np.argmin(np.abs(tr.t - 3600.0 * h)))
        ratio = at[:, j].var(axis=0, ddof=1) / lc.position_sigma[k] ** 2
        assert np.all((ratio > lo) & (ratio < hi)), (h, ratio, lo, hi)
    assert lc.position_sigma[-1, 2] > 50.0

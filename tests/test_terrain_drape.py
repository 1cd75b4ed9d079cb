"""Tracks draped on terrain (lunarnav.terrain.drape; docs/physics.md, tracks on terrain).

Closed forms: on a plane of slope components (g_d, g_l) along and across the heading the case
is pitched by atan(g_d) and rolled by atan(g_l cos(pitch)), and at rest it feels the specific
force |g| (sin(pitch), sin(roll) cos(pitch), cos(roll) cos(pitch)) (FLU); a flat DEM gives
the smooth-sphere track; the smoothed height stays within sigma^2/2 max|h''| of the DEM.
"""

import math
import re
from dataclasses import replace

import numpy as np
import pytest
from plane_terrain import Plane

from lunarnav.core import frames, strapdown, tracks
from lunarnav.core.constants import DEG, GM_MOON, OMEGA_MOON, R_MOON
from lunarnav.core.errors import ConfigError
from lunarnav.terrain import drape as D
from lunarnav.terrain.grid import unit_vector

LAT, LON = -89.5 * DEG, 200.0 * DEG  # near the pole, where the tracks of issue 27 drive
SIGMA = 40.0


def _spec(kind, **kw):
    radius = {"circle": 2000.0 / R_MOON, "static": 1e-3}.get(kind, 1500.0 / R_MOON)
    kw = {"speed_profile": "constant", "radius": radius, **kw}  # no along-track acceleration unless asked
    return tracks.preset(kind, center_lat=LAT, center_lon=LON, duration=3600.0, **kw)


def _closed_form(tr, plane):
    """Pitch, roll and the at-rest specific force of the plane's closed form at the track's samples."""
    up = tr.r_m / np.linalg.norm(tr.r_m, axis=1, keepdims=True)
    C_mb = np.swapaxes(frames.C_im(tr.t), -1, -2) @ tr.C_ib
    x = C_mb[:, :, 0]
    d = x - np.sum(x * up, axis=1, keepdims=True) * up  # the case's heading, horizontal
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    left = np.cross(up, d)
    _, h, grad = plane.evaluate(up)
    k = R_MOON / (R_MOON + h)  # the DEM's slope per metre on R_MOON -> per metre at the ground
    gd, gl = k * np.sum(grad * d, axis=1), k * np.sum(grad * left, axis=1)
    pitch = np.arctan(gd)
    roll = np.arctan(gl * np.cos(pitch))
    g = GM_MOON / np.sum(tr.r_i**2, axis=1)
    f = g[:, None] * np.stack(
        [np.sin(pitch), np.sin(roll) * np.cos(pitch), np.cos(roll) * np.cos(pitch)], axis=1
    )
    return pitch, roll, f, C_mb, up


def _pitch_roll(C_mb, up):
    x, y, z = (C_mb[:, :, i] for i in range(3))
    xu, yu, zu = (np.sum(v * up, axis=1) for v in (x, y, z))
    return np.arcsin(xu), np.arctan2(yu, zu)


@pytest.mark.parametrize("kind", ["circle", "straight", "static", "leg"])
@pytest.mark.parametrize("slope_deg,beta_deg", [(10.0, 30.0), (20.0, 200.0)])
def test_on_a_tilted_plane_pitch_and_roll_are_the_closed_form(kind, slope_deg, beta_deg):
    plane = Plane(LAT, LON, math.tan(slope_deg * DEG), beta_deg * DEG)
    spec = _spec(kind)
    t = tracks.time_grid(spec.duration, 1.0)
    tr, d = D.draped_track(spec, plane, t, sigma=SIGMA)
    pitch, roll, f, C_mb, up = _closed_form(tr, plane)
    p, r = _pitch_roll(C_mb, up)
    # along a small circle of angular radius rho the plane's height is a sinusoid in theta,
    # which the Gaussian scales by exp(-sigma_theta^2 / 2), sigma_theta = sigma / (R sin rho):
    # the slopes err by at most s sigma_theta^2 / 2 (a great circle: sin rho = 1)
    # and where a straight track ends, the point-symmetric continuation keeps the linear part
    # of the height but flips its curvature h_ss (= h / R^2 on a great circle: a plane on a
    # sphere); the smoothed slope then errs by at most h_ss * 2 sigma / sqrt(2 pi) there
    s = plane.s
    sigma_theta = SIGMA / (R_MOON * tracks.path_sine(spec))
    h_max = np.max(np.abs(d.h_dem))
    tol = (s * sigma_theta**2 / 2 + h_max / R_MOON**2 * 2 * SIGMA / math.sqrt(2 * math.pi)) * 1.5 + 1e-12
    assert np.max(np.abs(p - pitch)) <= tol
    assert np.max(np.abs(r - roll)) <= tol
    # the slope checked at planning is the plane's own, sample by sample
    _, h, grad = plane.evaluate(tracks.path_vectors(spec, d.theta)[0])
    tilt = np.arctan(np.linalg.norm(grad, axis=1) * R_MOON / (R_MOON + h))
    assert np.max(np.abs(d.tilt - tilt)) <= 2 * tol
    assert np.max(np.abs(d.tilt_dem - tilt)) <= 1e-12
    # the specific force: gravity's components in the tilted case plus what the rover's motion
    # and the Moon's rotation add: centrifugal w^2 |r|, Coriolis 2 w v, the path's own
    # curvature v^2 / r_path and the speed profile's acceleration (constant speed: none)
    # (on the plane the horizontal circle climbs and falls, adding at most s v^2 / r_path)
    v = tr.speed
    r_path = R_MOON * tracks.path_sine(spec)
    # and gravity's components err with the attitude, by at most |g| (pitch + roll errors)
    g = GM_MOON / np.sum(tr.r_i**2, axis=1)
    bound = (
        OMEGA_MOON**2 * np.linalg.norm(tr.r_m, axis=1)
        + 2 * OMEGA_MOON * v
        + v**2 / r_path * math.hypot(1, s)
        + g * 2 * tol
    )
    err = np.linalg.norm(tr.f_b - f, axis=1)
    if kind == "straight":  # the constant-speed reversal at the far end: not a plane's matter
        keep = np.abs(t - spec.duration / 2) > spec.turn_duration
        err, bound = err[keep], bound[keep]
    assert np.all(err <= 1.01 * bound + 1e-12)


def test_a_track_shorter_than_the_kernel_keeps_the_plane():
    plane = Plane(LAT, LON, math.tan(15.0 * DEG), 100.0 * DEG)
    spec = _spec("leg", radius=30.0 / R_MOON)  # 60 m, shorter than the kernel's 8 sigma
    tr, _ = D.draped_track(spec, plane, tracks.time_grid(spec.duration, 1.0), sigma=SIGMA)
    pitch, roll, _, C_mb, up = _closed_form(tr, plane)
    p, r = _pitch_roll(C_mb, up)
    assert np.max(np.abs(p - pitch)) <= 1e-9 and np.max(np.abs(r - roll)) <= 1e-9


def test_flat_terrain_gives_the_smooth_sphere_track():
    flat = Plane(LAT, LON, 0.0, 0.0)
    kinds = (("circle", {}), ("straight", {"speed_profile": "half-sine"}), ("static", {}), ("leg", {}))
    for kind, kw in kinds:
        spec = _spec(kind, **kw)
        spec = replace(spec, stop_times=(1000.0,), stop_length=200.0) if kind != "static" else spec
        t = tracks.time_grid(spec.duration, 1.0)
        tr, _ = D.draped_track(spec, flat, t, sigma=SIGMA)
        sm = tracks.make_track(spec, t)
        eps = np.finfo(float).eps
        for name in ("r_m", "r_i", "v_m", "a_m", "f_b", "w_ib_b", "C_ib", "dtheta_b", "dv_b", "h"):
            # rounding relative to the quantity's size; the attitude's entries (and the rotation
            # vectors taken from their products) are O(1) however small the rotation
            scale = 1.0 if name in ("C_ib", "dtheta_b") else np.max(np.abs(getattr(sm, name)))
            err = np.max(np.abs(getattr(tr, name) - getattr(sm, name)))
            assert err <= 16 * eps * scale, name  # to rounding


def test_a_steeper_track_is_refused_in_one_line():
    steep = Plane(LAT, LON, math.tan(30.0 * DEG), 45.0 * DEG)
    spec = replace(_spec("straight"), name="up-the-wall")
    with pytest.raises(ConfigError) as e:
        D.drape(spec, steep, sigma=SIGMA)
    msg = str(e.value)
    assert "\n" not in msg and "up-the-wall" in msg and "30.0 deg" in msg and "25.0 deg" in msg
    assert D.MAX_SLOPE == pytest.approx(25.0 * DEG)
    D.drape(spec, Plane(LAT, LON, math.tan(20.0 * DEG), 45.0 * DEG), sigma=SIGMA)  # gentler passes
    D.drape(spec, steep, sigma=SIGMA, max_slope=35.0 * DEG)  # and a rover rated steeper


@pytest.fixture(scope="module")
def traverse():
    return D.traverse()


def test_the_traverse_follows_the_dem_within_the_smoothing_bound(traverse):
    tr, d = traverse
    assert d.sigma == 40.0  # the path lies on the 40-m grid
    dev = np.abs(d.h - d.h_dem)
    assert np.all(dev <= d.bound)
    assert np.max(dev) > 0.1 * np.max(d.bound)  # the bound is not vacuous
    # at the track's own 1-Hz positions: the ground under the rover, against the stack
    stack = D._bundled.south_pole_stack()
    up = tr.r_m / np.linalg.norm(tr.r_m, axis=1, keepdims=True)
    _, h_dem, _ = stack.evaluate(up)
    assert np.max(np.abs(tr.h - D.TRAVERSE.height - h_dem)) <= np.max(d.bound)
    assert d.max_tilt <= D.MAX_SLOPE
    # the 3-D path is longer than the horizontal one on R_MOON
    L = D.path_length_3d(D.TRAVERSE, d.relief)
    L0 = 2 * D.TRAVERSE.radius * R_MOON
    # |dp/ds| = sqrt(h_s^2 + ((R + h) / R)^2): the climb and the ground's own radius
    stretch = np.hypot(np.gradient(d.h, d.theta) / R_MOON, (R_MOON + d.h) / R_MOON)
    mean_stretch = np.trapezoid(stretch, d.theta) / (d.theta[-1] - d.theta[0])
    assert L / L0 - 1 == pytest.approx(mean_stretch - 1, rel=1e-3)


def test_the_traverse_kinematics_are_its_derivatives(traverse):
    """Velocity, acceleration and angular rate against central differences of the draped track."""
    tr, d = traverse
    spec = D.TRAVERSE
    tc = np.array([300.0, 2000.0, 5000.0, 9000.0, 12345.6, 16000.0, 20000.0])
    h = 2.0

    def at(t):
        return tracks.make_track(spec, t, relief=d.relief)

    m = at(tc)
    R = {k: at(tc + k * h).r_m for k in (-2, -1, 1, 2)}
    v_fd = (8 * (R[1] - R[-1]) - (R[2] - R[-2])) / (12 * h)
    Dd = {k: R[k] - m.r_m for k in R}
    a_fd = (16 * (Dd[1] + Dd[-1]) - (Dd[2] + Dd[-2])) / (12 * h**2)
    assert np.max(np.linalg.norm(v_fd - m.v_m, axis=1)) <= 1e-6 * np.max(m.speed)
    # the spline's third derivative jumps at its knots (every 10 m, 30-60 s at these speeds):
    # a 4-s stencil errs by ~h^2 |jerk jumps|; still far below the terrain's own 1e-4 m/s^2
    assert np.max(np.linalg.norm(a_fd - m.a_m, axis=1)) <= 1e-7
    hw = 0.01
    a, b = at(tc - hw), at(tc + hw)
    w_fd = frames.dcm_to_rotvec(np.swapaxes(a.C_ib, -1, -2) @ b.C_ib) / (2 * hw)
    assert np.max(np.linalg.norm(w_fd - m.w_ib_b, axis=1)) <= 1e-6 * np.max(np.linalg.norm(m.w_ib_b, axis=1))


def test_the_traverse_increments_recompose_its_attitude(traverse):
    tr, _ = traverse
    C = tr.C_ib[0].copy()
    for k in range(tr.dtheta_b.shape[0]):
        C = C @ frames.rotvec_to_dcm(tr.dtheta_b[k])
    assert np.max(np.abs(C - tr.C_ib[-1])) < 1e-11
    # the velocity increments against the trapezoid rule in inertial axes. A C2 height has a
    # jerk that jumps at the spline's knots (every 10 m): over an interval holding a jump J of
    # df/dt the rule errs by at most J dt^2 / 8, and the two second differences D_k, D_k+1
    # (f_k+1 - 2 f_k + f_k-1) sum to J dt there; where f is smooth it errs by dt^3 |f''| / 12
    # with D = f'' dt^2. Both are within dt (|D_k| + |D_k+1|) / 4.
    dt = tr.dt
    f_i = np.einsum("nij,nj->ni", tr.C_ib, tr.f_b)
    dv_i = np.einsum("nij,nj->ni", tr.C_ib[:-1], tr.dv_b)
    D2 = np.linalg.norm(f_i[2:] - 2 * f_i[1:-1] + f_i[:-2], axis=1)  # D_k for k = 1 .. n-2
    err = np.linalg.norm(dv_i - 0.5 * dt * (f_i[:-1] + f_i[1:]), axis=1)[1:-1]  # intervals k = 1 .. n-3
    assert np.all(err <= dt * (D2[:-1] + D2[1:]) / 4 + 5e-15)


def test_a_perfect_imu_navigates_the_draped_traverse():
    """The IMU sees the slopes: its exact increments of the draped truth, mechanised with the
    vertical channel free for 1 h (tests/test_strapdown.py holds the smooth tracks to 1 mm), give
    back the truth's climbs and descents (30 m of relief in the first hour) within the same 1 mm."""
    t = tracks.time_grid(3600.0, 1.0)
    tr, _ = D.traverse(t=t)
    assert np.ptp(tr.h) > 20.0  # it does climb
    res = strapdown.propagate(tr, "perfect", 1, [0], vertical="free")
    assert np.max(np.abs(res.position_error)) < 1e-3
    assert np.max(np.abs(res.attitude_error)) < 1e-12


def test_a_path_off_the_terrain_is_refused_in_one_line():
    class Nowhere(Plane):
        def evaluate(self, u):
            cov, h, g = super().evaluate(u)
            return np.zeros_like(cov), h, g

    with pytest.raises(ConfigError, match=r"^track 'straight': the terrain .* does not cover the path at"):
        D.drape(_spec("straight"), Nowhere(LAT, LON, 0.0, 0.0), sigma=SIGMA)


def test_the_smoothing_length_is_the_covering_cell():
    stack = D._bundled.south_pole_stack()
    u40 = unit_vector(D.TRAVERSE.center_lat, D.TRAVERSE.center_lon)[None]
    assert D.smoothing_length(stack, u40) == 40.0
    u_ldem = unit_vector(-80.0 * DEG, 0.0)[None]  # far from the polar grids: LDEM_4's cell
    assert D.smoothing_length(stack, u_ldem) == pytest.approx(stack.coarsest_cell)


def test_the_drive_from_connecting_ridge_down_to_shackletons_rim_is_refused():
    """The straight line from the ridge's summit to the rim's highest cell crosses the rim's
    inner wall (the DEM's slope passes 40 deg near the rim): refused."""
    sites = D._bundled.sites()
    a = unit_vector(sites["connecting-ridge"]["lat"], sites["connecting-ridge"]["lon"])
    b = unit_vector(sites["shackleton-rim"]["lat"], sites["shackleton-rim"]["lon"])
    mid = (a + b) / np.linalg.norm(a + b)
    lat, lon = math.asin(mid[2]), math.atan2(mid[1], mid[0])
    east = np.array([-math.sin(lon), math.cos(lon), 0.0])
    north = np.cross(mid, east)
    d = b - a
    spec = replace(
        tracks.PRESETS["straight"],
        name="ridge-to-rim",
        center_lat=lat,
        center_lon=lon,
        azimuth=math.atan2(d @ east, d @ north),
        radius=0.5 * math.acos(a @ b),
    )
    with pytest.raises(
        ConfigError, match=r"^track 'ridge-to-rim': drives a slope of (\d+\.\d) deg .* 25\.0 deg"
    ) as e:
        D.drape(spec, D._bundled.south_pole_stack())
    assert "\n" not in str(e.value)
    assert float(re.search(r"slope of (\d+\.\d) deg", str(e.value)).group(1)) > 30.0

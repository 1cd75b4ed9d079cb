"""Tests of the analytic truth tracks. Expected numbers come from the track geometry,
the Moon's rotation and point-mass gravity, computed here independently of the module."""

import dataclasses
import math
from dataclasses import replace

import numpy as np
import pytest

from lunarnav.core import frames, tracks
from lunarnav.core.constants import DEG, GM_MOON, HOUR, OMEGA_MOON, R_MOON
from lunarnav.core.tracks import PRESETS, make_track, preset, time_grid

RHO = 0.496 * DEG
T6 = 6 * HOUR
W = np.array([0.0, 0.0, OMEGA_MOON])

# Paper geometry, in closed form
V_CIRCLE = 2 * math.pi * R_MOON * math.sin(RHO) / T6  # one lap of the small circle in 6 h
L_STRAIGHT = 2 * RHO * R_MOON  # (0N,-0.496E) -> (0N,+0.496E) along the equator
VMAX_STRAIGHT = math.pi * L_STRAIGHT / (2 * 3 * HOUR)  # half-sine over 3 h


@pytest.fixture(scope="module")
def full():
    """The three presets on the default 1-Hz grid."""
    out = {n: make_track(PRESETS[n], time_grid(T6, 1.0)) for n in PRESETS}
    out["circle-stops"] = make_track(STOPPED["circle-stops"], time_grid(T6, 1.0))
    out["straight-stops"] = make_track(STOPPED["straight-stops"], time_grid(T6, 1.0))
    return out


#: Tracks with stops: every 30 min for 5 min (circle), and three explicit stops, one of
#: them across the far-end turn (straight)
STOPPED = {
    "circle-stops": preset("circle", stop_every=1800.0, stop_length=300.0, stop_ramp=60.0),
    "straight-stops": preset(
        "straight", stop_times=(3600.0, 10700.0, 15000.0), stop_length=600.0, stop_ramp=45.0
    ),
}


def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def _up_from_llh(lat, lon):
    return frames.C_mn(lat, lon)[..., :, 2]


# ------------------------------------------------------------------ spec, presets, grid
def test_presets_and_overrides():
    from lunarnav.core.tracks import SITES

    base = {"circle", "straight", "static", "leg"}
    assert set(PRESETS) == base | {f"{b}-{site}" for b in base for site in SITES}
    for site, (lat, lon, _) in SITES.items():
        p = preset(f"straight-{site}")
        assert (p.center_lat, p.center_lon) == (lat * DEG, lon * DEG)
        assert dataclasses.replace(p, name="straight", center_lat=0.0, center_lon=0.0) == preset("straight")
    c = preset("circle")
    assert (c.kind, c.radius, c.duration, c.speed_profile) == ("circle", RHO, T6, "constant")
    s = preset("straight")
    assert (s.kind, s.speed_profile, s.azimuth, s.turn_duration) == (
        "straight",
        "half-sine",
        math.pi / 2,
        60.0,
    )
    assert preset("static").heading == math.pi / 2
    o = preset("straight", turn_duration=120, speed_profile="trapezoid")
    assert o.turn_duration == 120.0 and isinstance(o.turn_duration, float)
    assert PRESETS["straight"].turn_duration == 60.0  # presets untouched
    with pytest.raises(ValueError, match="track preset"):
        preset("spiral")
    with pytest.raises(ValueError, match=r"track\.speed: unknown field"):
        preset("circle", speed=3.0)


def test_time_grid():
    t = time_grid(T6, 1.0)
    assert t.shape == (21601,) and t[0] == 0.0 and t[-1] == T6
    assert np.all(np.diff(t) == 1.0)
    t = time_grid(10.0, 100.0)
    assert t.shape == (1001,) and t[-1] == 10.0
    np.testing.assert_allclose(np.diff(t), 0.01, rtol=1e-9)
    with pytest.raises(ValueError, match="time_grid.rate_hz"):
        time_grid(10.0, 0.0)
    with pytest.raises(ValueError, match="integer"):
        time_grid(10.0, 0.33)


@pytest.mark.parametrize(
    "field, value",
    [
        ("kind", "spiral"),
        ("speed_profile", "sawtooth"),
        ("radius", 0.0),
        ("radius", 2.0),
        ("center_lat", 2.0),
        ("center_lon", 7.0),
        ("duration", -1.0),
        ("duration", float("nan")),
        ("direction", 0),
        ("turn_direction", 2),
        ("height", -2 * R_MOON),
        ("ramp_time", -1.0),
        ("turn_duration", 0.0),
        ("name", ""),
    ],
)
def test_bad_spec_names_the_field(field, value):
    with pytest.raises(ValueError, match=rf"^track\.{field}: must be"):
        replace(PRESETS["circle"], **{field: value})


def test_bad_spec_dependent_ranges():
    # trapezoid ramps must fit in half a leg (3 h on the circle, 1.5 h on the straight)
    preset("circle", speed_profile="trapezoid", ramp_time=3 * HOUR)
    with pytest.raises(ValueError, match=r"^track\.ramp_time: must be in \(0, 10800\]"):
        preset("circle", speed_profile="trapezoid", ramp_time=3 * HOUR + 1)
    with pytest.raises(ValueError, match=r"^track\.ramp_time: must be in \(0, 5400\]"):
        preset("straight", speed_profile="trapezoid", ramp_time=6000.0)
    with pytest.raises(ValueError, match=r"^track\.turn_duration"):
        preset("straight", duration=100.0, turn_duration=101.0)
    with pytest.raises(ValueError, match="^t: must lie in"):
        make_track(preset("circle"), [0.0, T6 + 1.0])
    with pytest.raises(ValueError, match="^t: must be strictly increasing"):
        make_track(preset("circle"), [0.0, 2.0, 1.0])


# ------------------------------------------------------------------ paper geometry
def test_circle_speed_start_and_closure(full):
    tr = full["circle"]
    assert abs(V_CIRCLE - 4.375) < 1e-3  # the paper's 4.375 m/s
    np.testing.assert_allclose(tr.speed, V_CIRCLE, rtol=1e-12)  # to 1e-3 and constant
    assert np.ptp(tr.speed) < 1e-9
    np.testing.assert_allclose([tr.lat[0], tr.lon[0]], [RHO, 0.0], atol=1e-12)
    assert np.max(np.abs(tr.h)) < 1e-6
    # every point 0.496 deg from the centre (0N, 0E) = +x
    ang = np.arccos(np.clip(_unit(tr.r_m)[:, 0], -1, 1))
    np.testing.assert_allclose(ang, RHO, atol=1e-9)
    assert np.linalg.norm(tr.r_m[-1] - tr.r_m[0]) < 1e-3
    # starts heading east, clockwise seen from above: heading increases through one turn
    assert abs(tr.heading[0] - math.pi / 2) < 1e-12
    assert abs(tr.heading[5400] - math.pi) < 1e-9
    # heading follows the course (direction of v_m in ENU)
    v_n = np.einsum("nji,nj->ni", frames.C_mn(tr.lat, tr.lon), tr.v_m)
    course = np.mod(np.arctan2(v_n[:, 0], v_n[:, 1]), 2 * math.pi)
    d = np.angle(np.exp(1j * (course - tr.heading)))
    assert np.max(np.abs(d)) < 1e-9


def test_circle_counter_clockwise():
    tr = make_track(preset("circle", direction=-1), np.array([0.0, 5400.0, T6]))
    assert abs(tr.heading[0] - 3 * math.pi / 2) < 1e-12  # west
    # a quarter lap later the rover is at the west point (0N, -0.496E)
    np.testing.assert_allclose([tr.lat[1], tr.lon[1]], [0.0, -RHO], atol=1e-9)
    assert np.linalg.norm(tr.r_m[-1] - tr.r_m[0]) < 1e-3


def test_straight_speed_profile_and_closure(full):
    tr = full["straight"]
    t = tr.t
    assert abs(VMAX_STRAIGHT - 4.375) < 1e-3
    np.testing.assert_allclose([tr.lat[0], tr.lon[0]], [0.0, -RHO], atol=1e-12)
    np.testing.assert_allclose([tr.lat[10800], tr.lon[10800]], [0.0, RHO], atol=1e-12)
    assert np.max(np.abs(tr.lat)) < 1e-12  # on the equator throughout
    i = np.searchsorted(t, [1.5 * HOUR, 4.5 * HOUR])
    np.testing.assert_allclose(tr.speed[i], VMAX_STRAIGHT, rtol=1e-12)
    assert tr.speed.max() <= VMAX_STRAIGHT * (1 + 1e-12)
    i0 = np.searchsorted(t, [0.0, 3 * HOUR, T6])
    assert np.all(tr.speed[i0] < 1e-12)
    expected = VMAX_STRAIGHT * np.abs(np.sin(math.pi * t / (3 * HOUR)))
    np.testing.assert_allclose(tr.speed, expected, atol=1e-12)
    # mean speed over each leg = L / 3 h  (trapezoid rule on a smooth 1-Hz profile)
    mean = np.sum(0.5 * (tr.speed[1:] + tr.speed[:-1])) / T6
    np.testing.assert_allclose(mean, L_STRAIGHT / (3 * HOUR), rtol=1e-7)
    assert np.linalg.norm(tr.r_m[-1] - tr.r_m[0]) < 1e-3
    # outbound due east, return due west
    e = frames.C_mn(tr.lat, tr.lon)[:, :, 0]
    ve = np.einsum("ni,ni->n", tr.v_m, e)
    assert np.all(ve[1:10800] > 0) and np.all(ve[10801:-1] < 0)
    np.testing.assert_allclose(np.abs(ve), tr.speed, atol=1e-12)


@pytest.mark.parametrize("turn_direction, mid", [(+1, 0.0), (-1, math.pi)])
@pytest.mark.parametrize("turn_duration", [60.0, 120.0])
def test_straight_heading_and_turn(turn_direction, mid, turn_duration):
    spec = preset("straight", turn_direction=turn_direction, turn_duration=turn_duration)
    tr = make_track(spec, time_grid(T6, 1.0))
    t0, t1 = 3 * HOUR - turn_duration / 2, 3 * HOUR + turn_duration / 2
    before, after = tr.t <= t0, tr.t >= t1
    np.testing.assert_allclose(tr.heading[before], math.pi / 2, atol=1e-12)  # east
    np.testing.assert_allclose(tr.heading[after], 3 * math.pi / 2, atol=1e-12)  # west
    assert abs(tr.heading[10800] - mid) < 1e-12  # left turn via north, right via south
    inside = (tr.t > t0) & (tr.t < t1)
    turned = np.unwrap(tr.heading[inside])
    # left = counter-clockwise = heading decreasing
    assert np.all(turn_direction * np.diff(turned) < 0)
    # peak yaw rate of the raised cosine pi^2 / (2 T) about up, at mid-turn
    up_b = np.einsum("nji,nj->ni", tr.C_ib, _unit(tr.r_i))
    yaw_rate = np.einsum("ni,ni->n", tr.w_ib_b, up_b)
    peak = math.pi**2 / (2 * turn_duration)
    assert abs(yaw_rate[10800] - turn_direction * peak) < 1e-8 * peak + 2 * OMEGA_MOON
    # total yaw over the turn: integral of the exact angle increments about up = pi
    k = np.flatnonzero((tr.t[:-1] >= t0 - 1) & (tr.t[1:] <= t1 + 1))
    yaw = np.sum(np.einsum("ni,ni->n", tr.dtheta_b[k], up_b[k]))
    assert abs(yaw - turn_direction * math.pi) < 1e-9  # on the equator Omega has no up component


@pytest.mark.parametrize("kind", ["circle", "straight"])
def test_trapezoid_profile(kind):
    ramp = 600.0
    spec = preset(kind, speed_profile="trapezoid", ramp_time=ramp)
    tr = make_track(spec, time_grid(T6, 1.0))
    T = T6 if kind == "circle" else 3 * HOUR
    L = 2 * math.pi * R_MOON * math.sin(RHO) if kind == "circle" else L_STRAIGHT
    vc = L / (T - ramp)
    tau = np.mod(tr.t, T)
    cruise = (tau >= ramp) & (tau <= T - ramp)
    np.testing.assert_allclose(tr.speed[cruise], vc, rtol=1e-12)
    assert tr.speed[0] < 1e-12 and tr.speed[-1] < 1e-12
    assert tr.speed.max() <= vc * (1 + 1e-12)
    # raised-cosine ramp: v(tau) = vc (1 - cos(pi tau / ramp)) / 2
    r = tau < ramp
    np.testing.assert_allclose(tr.speed[r], 0.5 * vc * (1 - np.cos(math.pi * tau[r] / ramp)), atol=1e-12)
    mean = np.sum(0.5 * (tr.speed[1:] + tr.speed[:-1])) / T6
    np.testing.assert_allclose(mean, L / T, rtol=1e-6)
    assert np.linalg.norm(tr.r_m[-1] - tr.r_m[0]) < 1e-3
    # acceleration continuous: per 1-s step it changes by at most the peak ramp jerk
    # vc (pi/ramp)^2 / 2 (x 2 margin for the centripetal part), far below the peak
    # tangential acceleration vc pi / (2 ramp) that a jump at a ramp end would show
    jerk = 0.5 * vc * (math.pi / ramp) ** 2
    assert np.max(np.linalg.norm(np.diff(tr.a_m, axis=0), axis=1)) < 2 * jerk
    assert 2 * jerk < 0.05 * vc * math.pi / (2 * ramp)


# ------------------------------------------------------------------ analytic derivatives
SPECS = {
    "circle": preset("circle"),
    "straight": preset("straight"),
    "circle-halfsine-ccw": preset("circle", speed_profile="half-sine", direction=-1),
    "straight-trapezoid-ne": preset(
        "straight",
        speed_profile="trapezoid",
        azimuth=math.radians(30),
        center_lat=0.4,
        center_lon=-1.0,
        height=250.0,
    ),
    "circle-trapezoid-south": preset("circle", speed_profile="trapezoid", center_lat=-1.2, radius=0.3),
    "static": preset("static", center_lat=0.5, heading=1.0),
    # rest windows [1000, 1400] and [7000, 7400] s with 120-s ramps: no ramp end within 20 s
    # of a sample below, so the stencils see the smooth pieces only
    "circle-stops": preset("circle", stop_times=(1000.0, 7000.0), stop_length=400.0, stop_ramp=120.0),
    "straight-stops": preset(
        "straight", stop_times=(1000.0, 7000.0, 12000.0), stop_length=400.0, stop_ramp=120.0
    ),
}
# sample times away from the leg ends and ramp/turn boundaries (kinks of jerk / yaw accel)
T_SAMPLES = 123.4 + 597.3 * np.arange(36)


# Fourth-order central differences; steps balance truncation (h^4/30 |d5r|, h^4/90 |d6r|,
# largest in the 600-s trapezoid ramps) against rounding (~ulp(R) / h, ulp(R) / h^2).
FD_STEPS = {
    "static": (50.0, 50.0),
    "circle": (2.0, 10.0),
    "straight": (2.0, 10.0),
    "circle-stops": (2.0, 10.0),
    "straight-stops": (2.0, 10.0),
}


@pytest.mark.parametrize("name", SPECS)
def test_velocity_acceleration_match_central_differences(name):
    spec = SPECS[name]
    hv, ha = FD_STEPS.get(name, (1.0, 3.0))
    tc = T_SAMPLES
    mid = make_track(spec, tc)
    tv = {d: make_track(spec, tc + d * hv) for d in (-2, -1, 1, 2)}
    ta = {d: make_track(spec, tc + d * ha) for d in (-2, -1, 1, 2)}
    for r, v, a in (("r_m", "v_m", "a_m"), ("r_i", "v_i", "a_i")):
        R = {d: getattr(x, r) for d, x in tv.items()}
        v_fd = (8 * (R[1] - R[-1]) - (R[2] - R[-2])) / (12 * hv)  # differences first
        R = {d: getattr(x, r) for d, x in ta.items()}
        R[0] = getattr(mid, r)
        D = {d: R[d] - R[0] for d in (-2, -1, 1, 2)}
        a_fd = (16 * (D[1] + D[-1]) - (D[2] + D[-2])) / (12 * ha**2)
        v_an, a_an = getattr(mid, v), getattr(mid, a)
        assert (
            np.max(np.linalg.norm(v_fd - v_an, axis=1)) <= 1e-6 * np.max(np.linalg.norm(v_an, axis=1)) + 1e-12
        )
        assert (
            np.max(np.linalg.norm(a_fd - a_an, axis=1)) <= 1e-6 * np.max(np.linalg.norm(a_an, axis=1)) + 1e-15
        )


@pytest.mark.parametrize("name", SPECS)
def test_angular_rate_matches_dcm_differences(name):
    spec = SPECS[name]
    h = 0.01
    tc = np.sort(np.concatenate([T_SAMPLES, 10800.0 + np.array([-23.7, -11.1, 0.3, 9.9, 27.2])]))
    a, b = make_track(spec, tc - h), make_track(spec, tc + h)
    w_fd = frames.dcm_to_rotvec(np.swapaxes(a.C_ib, -1, -2) @ b.C_ib) / (2 * h)
    w = make_track(spec, tc).w_ib_b
    err = np.linalg.norm(w_fd - w, axis=1)
    assert np.max(err) <= 1e-6 * np.max(np.linalg.norm(w, axis=1)) + 1e-13


@pytest.mark.parametrize("name", SPECS)
def test_case_frame_level_and_orthonormal(name):
    spec = SPECS[name]
    tr = make_track(spec, time_grid(T6, 0.1))
    z_i = tr.C_ib[:, :, 2]
    assert np.max(np.abs(z_i - _unit(tr.r_i))) < 1e-12
    up_m = _up_from_llh(tr.lat, tr.lon)
    z_m = np.einsum("nji,nj->ni", frames.C_im(tr.t), z_i)
    assert np.max(np.abs(z_m - up_m)) < 1e-12
    assert np.max(np.abs(tr.C_nb[:, :, 2] - [0, 0, 1])) < 1e-12
    eye = np.swapaxes(tr.C_ib, -1, -2) @ tr.C_ib
    assert np.max(np.abs(eye - np.eye(3))) < 1e-14
    assert np.allclose(np.linalg.det(tr.C_ib), 1.0, atol=1e-14)
    np.testing.assert_allclose(tr.h, spec.height, atol=1e-6)


# ------------------------------------------------------------------ specific force
def _expected_f_i(tr, a_m_expected, v_m_expected):
    """Inertial specific force from the path acceleration, Coriolis, centripetal, gravity."""
    r_m = tr.r_m
    a_rel = a_m_expected + 2 * np.cross(W, v_m_expected) + np.cross(W, np.cross(W, r_m))
    a_i = np.einsum("nij,nj->ni", frames.C_im(tr.t), a_rel)
    r = np.linalg.norm(tr.r_i, axis=1, keepdims=True)
    return a_i + GM_MOON * tr.r_i / r**3


def test_specific_force_circle(full):
    tr = full["circle"]
    # uniform motion on the small circle: centripetal v^2 / (R sin rho) toward the axis point
    axis_pt = R_MOON * math.cos(RHO) * np.array([1.0, 0.0, 0.0])
    a_m = -(V_CIRCLE**2) / (R_MOON * math.sin(RHO)) * _unit(tr.r_m - axis_pt)
    # clockwise seen from above (+x): from the north point towards +y (east)
    v_m = V_CIRCLE * np.cross(_unit(tr.r_m - axis_pt), [1.0, 0.0, 0.0])
    f_i = _expected_f_i(tr, a_m, v_m)
    np.testing.assert_allclose(np.linalg.norm(tr.f_b, axis=1), np.linalg.norm(f_i, axis=1), rtol=1e-12)
    np.testing.assert_allclose(tr.f_b, np.einsum("nji,nj->ni", tr.C_ib, f_i), atol=1e-12)


def test_specific_force_straight(full):
    tr = full["straight"]
    T = 3 * HOUR
    out = tr.t < T
    tau = np.where(out, tr.t, tr.t - T)
    sgn = np.where(out, 1.0, -1.0)
    sdot = sgn * VMAX_STRAIGHT * np.sin(math.pi * tau / T)
    sddot = sgn * VMAX_STRAIGHT * math.pi / T * np.cos(math.pi * tau / T)
    east = frames.C_mn(tr.lat, tr.lon)[:, :, 0]
    up = _unit(tr.r_m)
    v_m = sdot[:, None] * east
    a_m = sddot[:, None] * east - (sdot**2 / R_MOON)[:, None] * up
    f_i = _expected_f_i(tr, a_m, v_m)
    np.testing.assert_allclose(tr.f_b, np.einsum("nji,nj->ni", tr.C_ib, f_i), atol=1e-12)
    # up component on the equator: g - v^2/R - 2 Omega v_east - Omega^2 R
    g = GM_MOON / R_MOON**2
    f_up = g - sdot**2 / R_MOON - 2 * OMEGA_MOON * sdot - OMEGA_MOON**2 * R_MOON
    np.testing.assert_allclose(tr.f_b[:, 2], f_up, atol=1e-12)


def _increment_rounding_floor():
    """Absolute rounding error [rad] a component of ``dtheta_b`` can carry, whatever the BLAS.

    ``dtheta_b[k]`` is the antisymmetric part of ``C_ib[k]^T C_ib[k+1]`` (:func:`frames.dcm_to_rotvec`):
    entries of size ``|w| dt = 2.7e-6`` formed by cancellation of 3-term dot products of unit
    vectors, each rounded to ``gamma_3 = 3 u`` (``u = eps / 2``, Higham, *Accuracy and Stability
    of Numerical Algorithms*, 2002, section 3.1), on DCMs that are themselves products
    ``C_im C_mb`` rounded to ``gamma_3`` per entry, felt twice (``k`` and ``k + 1``): ``9 u =
    1.0e-15`` in all. The DCM products are BLAS calls: their rounding depends on the kernel
    (OpenBLAS' Haswell kernel fuses multiply-adds, Sandybridge's does not, and the latter
    misses a tolerance of 1e-16 by 1.5e-16 = 1.3 u: ``docs/testing.md``).
    """
    return 9 * 0.5 * np.finfo(float).eps


@pytest.mark.parametrize("lat", [0.0, math.radians(30.0), math.radians(-75.0)])
def test_static_closed_forms(lat):
    tr = make_track(preset("static", center_lat=lat, center_lon=0.3), time_grid(T6, 1.0))
    g = GM_MOON / R_MOON**2
    c, s = math.cos(lat), math.sin(lat)
    # body = ENU: f = (0, Omega^2 R cos sin, g - Omega^2 R cos^2)
    f = np.array([0.0, OMEGA_MOON**2 * R_MOON * c * s, g - OMEGA_MOON**2 * R_MOON * c * c])
    np.testing.assert_allclose(tr.f_b, np.broadcast_to(f, tr.f_b.shape), atol=1e-13)
    w = np.array([0.0, OMEGA_MOON * c, OMEGA_MOON * s])  # C_bi (0, 0, Omega)
    np.testing.assert_allclose(tr.w_ib_b, np.broadcast_to(w, tr.w_ib_b.shape), atol=1e-19)
    assert np.all(tr.speed == 0) and np.allclose(tr.heading, math.pi / 2, atol=1e-12)
    np.testing.assert_allclose([tr.lat[0], tr.lon[0]], [lat, 0.3], atol=1e-12)
    # the angle increments add up to the Moon's rotation in body axes (a pure rotation about w);
    # each to the rounding floor of the rotation vector of C_ib[k]^T C_ib[k+1] (see
    # _increment_rounding_floor: 1.0e-15 rad, 4e-10 of the increment), their sum over the
    # 21,600 steps to sqrt(21600) times it (1.5e-13; the steps' roundings are independent)
    floor = _increment_rounding_floor()
    np.testing.assert_allclose(tr.dtheta_b.sum(axis=0), w * T6, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.dtheta_b, np.broadcast_to(w * 1.0, tr.dtheta_b.shape), rtol=0, atol=floor)
    # a real error is far above the floor: a 1 ms error of the step (1e-3 of the 2.7e-6 rad
    # increment) by 2,700x, forgetting the Moon's rotation by 2.7e9 x
    assert 1e-3 * OMEGA_MOON * 1.0 > 1000 * floor
    # velocity increments: int_0^dt rotz(Omega tau) dtau f_m mapped to body, closed form
    dt = 1.0
    ph = OMEGA_MOON * dt
    omc = 2 * math.sin(ph / 2) ** 2  # 1 - cos(ph) without cancellation
    M = np.array([[math.sin(ph), -omc, 0], [omc, math.sin(ph), 0], [0, 0, ph]]) / OMEGA_MOON
    C_mb = tr.C_ib[0]  # = C_mb at t = 0
    dv = C_mb.T @ M @ C_mb @ f
    np.testing.assert_allclose(tr.dv_b, np.broadcast_to(dv, tr.dv_b.shape), rtol=0, atol=1e-14)


def test_static_heading_rotates_body():
    psi = 0.7
    tr = make_track(preset("static", heading=psi), np.array([0.0, 100.0]))
    assert abs(tr.heading[0] - psi) < 1e-12
    f_up = GM_MOON / R_MOON**2 - OMEGA_MOON**2 * R_MOON
    np.testing.assert_allclose(tr.f_b[0], [0, 0, f_up], atol=1e-13)
    # Omega along north: body x (heading psi) sees Omega cos(psi), body y (left) sees Omega sin(psi)
    np.testing.assert_allclose(
        tr.w_ib_b[0], OMEGA_MOON * np.array([math.cos(psi), math.sin(psi), 0]), atol=1e-19
    )


# ------------------------------------------------------------------ increments
@pytest.mark.parametrize("name", ["circle", "straight", "circle-stops", "straight-stops", "leg"])
def test_increments(full, name):
    tr = full[name]
    dt = tr.dt
    assert dt == 1.0 and tr.dtheta_b.shape == tr.dv_b.shape == (21600, 3)
    # exact angle increments recompose the attitude history
    C = tr.C_ib[0].copy()
    for k in range(0, 21600, 1):
        C = C @ frames.rotvec_to_dcm(tr.dtheta_b[k])
    assert np.max(np.abs(C - tr.C_ib[-1])) < 1e-11
    f_i = np.einsum("nij,nj->ni", tr.C_ib, tr.f_b)
    dv_i = np.einsum("nij,nj->ni", tr.C_ib[:-1], tr.dv_b)
    # dv_b = dt f_b + O(dt^2): the left rectangle rule errs by at most dt^2/2 max|df_i/dt|
    # over the interval, bounded by the largest difference of it and its neighbours (where
    # the stops' ramps turn df/dt round inside one interval the interval's own mean is not)
    fdot = np.linalg.norm(np.diff(f_i, axis=0), axis=1) / dt
    fmax = fdot.copy()
    fmax[1:] = np.maximum(fmax[1:], fdot[:-1])
    fmax[:-1] = np.maximum(fmax[:-1], fdot[1:])
    err1 = np.linalg.norm(dv_i - dt * f_i[:-1], axis=1)
    assert np.all(err1 <= 0.5 * dt**2 * fmax * 1.05 + 1e-14)
    assert np.max(err1) > 0.1 * 0.5 * dt**2 * np.max(fdot)  # and the O(dt^2) term is really there
    # trapezoid rule in inertial axes errs by dt^3/12 |f_i''|: checks the gravity quadrature
    f2 = np.zeros(21600)
    f2[1:-1] = (
        np.maximum(
            np.linalg.norm(f_i[2:-1] - 2 * f_i[1:-2] + f_i[:-3], axis=1),
            np.linalg.norm(f_i[3:] - 2 * f_i[2:-1] + f_i[1:-2], axis=1),
        )
        / dt**2
    )
    err2 = np.linalg.norm(dv_i - 0.5 * dt * (f_i[:-1] + f_i[1:]), axis=1)
    inner = slice(1, -1)
    assert np.all(err2[inner] <= dt**3 / 12 * f2[inner] * 1.5 + 5e-15)


def test_arrays_read_only_and_shapes(full):
    tr = full["circle"]
    n = 21601
    for name, shape in [
        ("r_m", (n, 3)),
        ("C_ib", (n, 3, 3)),
        ("C_nb", (n, 3, 3)),
        ("lat", (n,)),
        ("dtheta_b", (n - 1, 3)),
        ("dv_b", (n - 1, 3)),
        ("heading", (n,)),
    ]:
        arr = getattr(tr, name)
        assert arr.shape == shape
        with pytest.raises(ValueError):
            arr[0] = 0.0
    assert np.all((tr.heading >= 0) & (tr.heading < 2 * math.pi))
    one = make_track(PRESETS["static"], [5.0])
    assert one.dtheta_b.shape == (0, 3) and math.isnan(one.dt)
    assert "circle" in repr(tr)


def test_point_sampled_rates_lose_the_turn_angle_that_exact_increments_keep():
    """docs/physics.md#increments: with 1-Hz point samples of the yaw rate, the trapezoid rule loses
    about pi^3 / (12 T^2) rad over a raised-cosine 180-deg turn of T seconds (7.2e-4 rad
    for T = 60 s; the Moon's rotation then tilts that heading error into km-level drift).
    The track's exact increments must not lose it: summed over the turn they equal the
    trapezoid integral plus that loss, and they rotate the case by pi about up."""
    T = 60.0
    track = tracks.make_track(tracks.preset("straight"), tracks.time_grid(6 * 3600.0, 1.0))
    k0 = int(round(3 * 3600.0 - T / 2))
    k1 = k0 + int(T)
    exact = track.dtheta_b[k0:k1, 2].sum()
    w = track.w_ib_b[k0 : k1 + 1, 2]
    trapz = 0.5 * (w[:-1] + w[1:]).sum() * track.dt
    loss = np.pi**3 / (12 * T**2)
    assert exact - trapz == pytest.approx(loss, rel=0.02)
    # the exact increments rotate the case by pi about up (plus the Moon's and the
    # transport rate over the turn, which the track's C_ib holds)
    C = track.C_ib[k0].T @ track.C_ib[k1]
    moon = 2.6617e-6 * T  # the Moon's rotation over the turn [rad]
    assert np.arccos(np.clip((np.trace(C) - 1) / 2, -1, 1)) == pytest.approx(np.pi, abs=2 * moon)


# ------------------------------------------------------------------ stops
def test_periodic_stops_rest_and_same_path(full):
    spec = STOPPED["circle-stops"]
    # every 30 min for 5 min, while the window and its 60-s start-up end by 6 h: 11 stops
    assert spec.rest_windows == tuple((k * 1800.0, k * 1800.0 + 300.0) for k in range(1, 12))
    tr, ref = full["circle-stops"], full["circle"]
    rest = np.zeros(tr.t.size, bool)
    for a, b in spec.rest_windows:
        rest |= (tr.t >= a) & (tr.t <= b)
        k = np.flatnonzero((tr.t >= a) & (tr.t <= b))
        assert np.max(np.abs(tr.r_m[k] - tr.r_m[k[0]])) == 0.0  # parked
    assert np.all(tr.speed[rest] == 0.0) and np.max(np.abs(tr.a_m[rest])) < 1e-15  # sin(pi) at the ends
    # parked: the case turns with the Moon only
    np.testing.assert_allclose(np.linalg.norm(tr.w_ib_b[rest], axis=1), OMEGA_MOON, rtol=1e-12)
    # same lap in the same 6 h, c = D / (D - 11 (300 + 60)) times faster while driving
    L = 2 * math.pi * R_MOON * math.sin(RHO)
    V = L / (T6 - 11 * 360.0)
    drive = np.ones(tr.t.size, bool)
    for a, b in spec.rest_windows:
        drive &= (tr.t <= a - 60.0) | (tr.t >= b + 60.0)
    np.testing.assert_allclose(tr.speed[drive], V, rtol=1e-12)
    dist = np.sum(0.5 * (tr.speed[1:] + tr.speed[:-1]))
    np.testing.assert_allclose(dist, L, rtol=1e-6)
    assert np.linalg.norm(tr.r_m[-1] - ref.r_m[-1]) < 1e-3
    # finite jerk: per 1-s step the acceleration changes by at most the raised-cosine ramp's
    # peak jerk V (pi / r)^2 / 2 plus the centripetal change, far below the peak ramp
    # acceleration V pi / (2 r) that a speed step (infinite jerk) would show at once
    r = spec.stop_ramp
    jerk = 0.5 * V * (math.pi / r) ** 2
    assert np.max(np.linalg.norm(np.diff(tr.a_m, axis=0), axis=1)) < 1.1 * jerk
    assert 1.1 * jerk < 0.1 * V * math.pi / (2 * r)


def test_parks_replace_the_periodic_stops_they_cover():
    # a stop every 30 min for 5 min and a 2-h park from 1 h: the stops at 1.5, 2 and 2.5 h lie in
    # it (with their ramps), the one at 3 h starts 60 s (two ramps) after the park ends -- made
    spec = preset("circle", stop_every=1800.0, stop_length=300.0, stop_ramp=30.0, parks=((3600.0, 7140.0),))
    periodic = [(k * 1800.0, k * 1800.0 + 300.0) for k in range(1, 12)]
    kept = [w for w in periodic if w[0] not in (3600.0, 5400.0, 7200.0, 9000.0)]
    assert spec.rest_windows == tuple(sorted([*kept, (3600.0, 10740.0)]))
    tr = make_track(spec, time_grid(T6, 1.0))
    k = (tr.t >= 3600.0) & (tr.t <= 10740.0)
    assert np.all(tr.speed[k] == 0.0) and np.max(tr.speed[tr.t > 10800.0]) > 0.0
    # the same lap in the same 6 h: c = D / (D - sum(window + ramp)) times faster while driving
    lost = sum(b - a + 30.0 for a, b in spec.rest_windows)
    L = 2 * math.pi * R_MOON * math.sin(RHO)
    assert np.max(tr.speed) == pytest.approx(L / (T6 - lost), rel=1e-12)
    assert np.sum(0.5 * (tr.speed[1:] + tr.speed[:-1])) == pytest.approx(L, rel=1e-6)


def test_motion_clock_closed_form():
    spec = STOPPED["straight-stops"]
    t = time_grid(T6, 10.0)
    u, du, ddu = tracks.motion_clock(spec, t)
    assert abs(u[-1] - T6) < 1e-9 and u[0] == 0.0
    # u is the integral of u' and u' the integral of u'' (trapezoid rule at 0.1 s)
    np.testing.assert_allclose(np.cumsum(0.5 * (du[1:] + du[:-1]) * 0.1), u[1:], atol=1e-6)
    # the trapezoid rule errs by h^2/12 (f'(t) - f'(0)) for f = u'', |f'| <= c (pi/r)^2 / 2
    c = T6 / (T6 - 3 * (600.0 + 45.0))
    bound = 0.1**2 / 12 * c * (math.pi / 45.0) ** 2
    np.testing.assert_allclose(np.cumsum(0.5 * (ddu[1:] + ddu[:-1]) * 0.1), du[1:] - du[0], atol=1.01 * bound)
    c = T6 / (T6 - 3 * (600.0 + 45.0))
    assert np.max(du) == pytest.approx(c, rel=1e-15) and np.min(du) == 0.0
    # the far-end turn happens (paused) inside the second stop: the case yaws by 180 deg
    tr = make_track(spec, time_grid(T6, 1.0))
    assert abs(tr.heading[10000] - math.pi / 2) < 1e-9 and abs(tr.heading[12000] - 3 * math.pi / 2) < 1e-9
    # without stops the clock is the identity
    u0, du0, ddu0 = tracks.motion_clock(preset("straight"), t)
    assert np.array_equal(u0, t) and np.all(du0 == 1.0) and np.all(ddu0 == 0.0)


@pytest.mark.parametrize(
    "changes, match",
    [
        (dict(stop_times=(100.0, 300.0)), r"^track\.stop_times: must be stops at least"),
        (dict(stop_times=(21500.0,)), r"^track\.stop_times: must be times in"),
        (dict(stop_times=(10.0,)), r"^track\.stop_times: must be times in"),
        (dict(stop_times="noon"), r"^track\.stop_times"),
        (dict(stop_every=100.0), r"^track\.stop_every: must be 0 or >= stop_length \+ 2 stop_ramp = 360 s"),
        (dict(stop_every=-1.0), r"^track\.stop_every"),
        (dict(stop_length=0.0), r"^track\.stop_length"),
        (dict(stop_ramp=0.0), r"^track\.stop_ramp"),
        (dict(parks=((10.0, 600.0),)), r"^track\.parks: must be parks in"),
        (dict(parks=((21000.0, 600.0),)), r"^track\.parks: must be parks in"),
        (dict(parks=((1000.0, 0.0),)), r"^track\.parks: must be a list of"),
        (dict(parks=((1000.0,),)), r"^track\.parks: must be a list of"),
        (dict(parks="night"), r"^track\.parks: must be a list of"),
        (dict(stop_times=(1000.0,), parks=((1320.0, 600.0),)), r"^track\.parks: must be parks at least"),
    ],
)
def test_bad_stops_name_the_field(changes, match):
    with pytest.raises(ValueError, match=match):
        preset("circle", **changes)

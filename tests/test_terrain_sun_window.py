"""A shipped window where the terrain hides the Sun (config/extras.yaml, ``ridge-flank-sun-terrain``).

A rover parked on the flank of Connecting Ridge (the 200-m grid's cell at 89.4748 S,
215.2867 E) for 6 h from 2026-01-17T12:00Z: the Sun's centre is above the smooth sphere's
horizon the whole window, and a knoll ~2 km away hides it for the first part. Checked
against physics, not against the horizon kernel:

* the Sun's direction from the ephemeris (:func:`lunarnav.sky.geometry.body_states`, DE421,
  IAU-2009 Moon orientation) seen from the observer 2 m above the DEM: its elevation is the
  angle of the observer-to-Sun vector above the plane normal to the site's radius (no
  azimuth convention involved);
* the skyline toward it, computed here independently along the ray through the Sun's own
  horizontal direction (not a bin centre): the terrain point at arc ``s`` (central angle
  ``theta = s / R``) and height ``h`` from the DEM (the stack's interpolation: that *is*
  the DEM) seen from the observer at radius ``H0`` has the exact elevation
  ``atan2((R + h) cos theta - H0, (R + h) sin theta)``; the skyline is its maximum over
  ``s`` from 10 m (every 10 m to 12 km, then 1 % steps) to 300 km.

The tolerance, from the mask's resolution. The case's mask has 720 azimuth bins (0.5 deg),
its skyline linearly interpolated between the two bin centres ``a0 <= a < a1`` that bracket
the Sun's azimuth ``a``, and range samples every 100 m (half the 200-m cell) near the site.
So the mask's skyline at ``a`` lies between the two centres' skylines, each within what
100-m samples miss of the ray sampled every 10 m. The band is
``[min(S(a0), S(a1)) - e, max(S(a0), S(a1)) + e]`` with ``S`` the 10-m ray's skyline at a
bin centre (computed here along that centre's own ray) and ``e`` the largest difference
of the 10-m and 100-m samplings of the two rays. Below the band the flag must say hidden,
above it seen; the window is chosen so that the Sun is outside the band, on each side,
for over an hour. (The bin centres are placed with the sky's azimuth of the Sun, in the
mask's frame; each centre's ray direction is checked against its azimuth in that frame.)
"""

import math

import numpy as np
import pytest
import yaml
from conftest import ROOT
from snakemake.utils import update_config

from lunarnav.aiding.models import rover as R
from lunarnav.core.constants import DEG, R_MOON
from lunarnav.sky import geometry as sky
from lunarnav.sky.geometry import body_states
from lunarnav.study import aiding_config, check
from lunarnav.study import scenario as lscen
from lunarnav.study import sky_config as sc
from lunarnav.terrain.grid import unit_vector

CASE, TWIN, TRACK = "ridge-flank-sun-terrain", "ridge-flank-sun-smooth", "static-ridge-flank"
STEP_S = 120.0  # the physics check every 2 min of the window


@pytest.fixture(scope="module")
def study():
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    update_config(cfg, yaml.safe_load((ROOT / "config" / "extras.yaml").read_text()))
    # a Sun-heading rover on each scenario (its position is not what the window is about: a
    # parked rover's position does not see its heading); the start's heading configured, as
    # with terrain the Sun is hidden at the start and gyrocompassing is refused near the pole
    for name in (CASE, TWIN):
        cfg["aiding"]["cases"][name] = {
            "scenario": name,
            "geometry": "sky",
            "initial_heading_sigma_deg": 5,
            "architectures": ["imu+zupt+zaru+sun"],
        }
    return check.check_study(cfg)


def _track(study, name):
    p = lscen.track_params(study.scenarios[name], TRACK)
    return lscen.track_from_params(p), p["epoch"]


def _sun(study, name, track, epoch):
    skyc = study.scenario_sky[name]
    spec = next(s for s in sc.sky_sources(skyc) if s.kind == "sun")
    return sky.sky_geometry(track, epoch, [spec], terrain=sc.sky_terrain(skyc))[spec.name]


def _ray_skyline(stack, up, H0, d, fine):
    """The terrain's highest elevation [rad] along the great circle from ``up`` toward ``d``."""
    if fine:
        s = np.concatenate([np.arange(10.0, 12e3, 10.0), 12e3 * 1.01 ** np.arange(0, 330)])
    else:
        s = np.concatenate([np.arange(100.0, 12e3, 100.0), 12e3 * 1.01 ** np.arange(0, 330)])
    s = s[s <= 300e3]
    th = s / R_MOON
    u = np.cos(th)[:, None] * up + np.sin(th)[:, None] * d
    cov, h, _ = stack.evaluate(u)
    r = R_MOON + h[cov]
    return float(np.max(np.arctan2(r * np.cos(th[cov]) - H0, r * np.sin(th[cov]))))


def _rotate(v, axis, angle):
    """``v`` rotated about the unit ``axis`` by ``angle`` (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * (axis @ v) * (1.0 - c)


@pytest.fixture(scope="module")
def window(study):
    track, epoch = _track(study, CASE)
    option = sc.sky_terrain(study.scenario_sky[CASE])
    geo = _sun(study, CASE, track, epoch)
    k = np.arange(0, len(track.t), int(STEP_S))
    up = track.r_m[0] / np.linalg.norm(track.r_m[0])
    lat, lon = math.asin(up[2]), math.atan2(up[1], up[0])
    assert np.allclose(unit_vector(lat, lon), up)
    h_site = float(option.stack.evaluate(up[None])[1][0])
    H0 = R_MOON + h_site + option.height
    st = body_states(epoch, track.t[k])
    sun_m = np.einsum("nij,nj->ni", st["C_mc"], st["sun"][0])
    C = geo.extra["terrain_masks"].masks[0].C_mn  # the mask's frame: east, north, up
    assert np.allclose(C[:, 2], up, atol=1e-12)
    n_bin = geo.extra["terrain_masks"].horizons.shape[1]
    step = 2.0 * math.pi / n_bin
    rows = []
    for s_m, a in zip(sun_m, geo.azimuth[k]):
        los = s_m - H0 * up
        vert = los @ up
        horiz = los - vert * up
        el = math.atan2(vert, np.linalg.norm(horiz))
        d = horiz / np.linalg.norm(horiz)
        ray = _ray_skyline(option.stack, up, H0, d, fine=True)
        a0 = (math.floor(a / step - 0.5) + 0.5) * step
        centres, miss = [], 0.0
        for ac in (a0, a0 + step):
            dd = _rotate(d, up, -(ac - a))  # azimuth clockwise from north: about -up
            assert abs(np.angle(np.exp(1j * (math.atan2(dd @ C[:, 0], dd @ C[:, 1]) - ac)))) < 1e-9
            fine = _ray_skyline(option.stack, up, H0, dd, fine=True)
            centres.append(fine)
            miss = max(miss, abs(fine - _ray_skyline(option.stack, up, H0, dd, fine=False)))
        el_smooth = math.atan2((s_m - R_MOON * up) @ up, np.linalg.norm(horiz))
        rows.append((el, el_smooth, ray, min(centres) - miss, max(centres) + miss))
    el, el_smooth, ray, lo, hi = map(np.array, zip(*rows))
    return dict(track=track, geo=geo, k=k, el=el, el_smooth=el_smooth, ray=ray, lo=lo, hi=hi, h_site=h_site)


def test_the_sphere_sees_the_sun_all_window_and_the_terrain_hides_it_for_part(study, window):
    w = window
    # the site is the stated cell: 1418 m above the sphere
    assert w["h_site"] == pytest.approx(1418.0, abs=5.0)
    # the sphere sees the Sun's centre throughout (the ephemeris, from the foot on the sphere)
    assert np.all(w["el_smooth"] > 1.5 * DEG)
    track, epoch = _track(study, TWIN)
    twin = _sun(study, TWIN, track, epoch)
    assert np.all(twin.visible)
    # the ray's skyline toward the Sun: above it at the start, below it at the end, one crossing
    margin = w["el"] - w["ray"]
    assert margin[0] < -0.8 * DEG and margin[-1] > 1.2 * DEG
    assert np.count_nonzero(np.diff(np.sign(margin))) == 1
    t_cross = w["k"][np.argmax(margin > 0)]
    assert 2.5 * 3600 < t_cross < 3.3 * 3600
    # outside the mask's resolution band for over an hour on each side
    assert np.sum(w["el"] < w["lo"]) * STEP_S > 3600 and np.sum(w["el"] > w["hi"]) * STEP_S > 3600


def test_the_case_flag_is_the_rays_skyline_within_the_masks_resolution(window):
    w = window
    hidden = w["geo"].extra["blocked_by_terrain"][w["k"]]
    assert np.array_equal(hidden, ~w["geo"].visible[w["k"]])  # the Sun's mask is 0: the skyline alone
    below, above = w["el"] < w["lo"], w["el"] > w["hi"]
    assert np.all(hidden[below]) and not np.any(hidden[above])
    assert np.sum(below | above) >= 0.6 * len(below)  # two thirds of the window: the band is ~0.36 deg
    # the sky's own Sun elevation is the ephemeris' (the 1418-m parallax at 1 au: 1e-8 rad)
    assert np.allclose(w["geo"].elevation[w["k"]], w["el"], atol=1e-6)
    # the sunlit fraction of the track: the centre's share is the hidden flag's complement
    assert np.array_equal(w["geo"].extra["sunlit"]["centre"], w["geo"].visible)
    share = np.mean(w["geo"].visible)
    assert 0.45 < share < 0.60


def test_the_sun_heading_follows_the_terrain(study, window):
    w = window
    track = w["track"]
    vis = w["geo"].visible
    k = np.arange(len(track.t))
    rv = aiding_config.case_rover(study.aiding[CASE], track)
    usable = R.sun_usable(rv, k)
    assert np.array_equal(usable, vis)  # Sun below sun_max_elevation, skyline + sun_mask_deg 0
    smooth = aiding_config.case_rover(study.aiding[TWIN], track)
    assert smooth.sun_visible is None and np.all(R.sun_usable(smooth, k))
    # no Sun fix while the knoll hides the Sun, every one after it clears the skyline
    assert not np.any(usable[: int(2.5 * 3600)]) and np.all(usable[int(3.3 * 3600) :])

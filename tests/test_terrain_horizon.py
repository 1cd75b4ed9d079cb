"""Horizon masks in closed form: a flat DEM's dip, a spherical-cap crater's rim, range masks, coverage.

On a sphere of radius R a terrain point at central angle theta and height h, seen from the
observer at radius H0, has the elevation ``atan2((R + h) cos theta - H0, (R + h) sin theta)``;
on a smooth sphere the maximum is the dip ``-acos((R + h) / H0)`` (``docs/physics.md``,
terrain). The synthetic grids are polar stereographic around 88 S, where a flat-Earth
horizon would be off by the curvature (20 km: 0.33 deg).
"""

import math

import numpy as np
import pytest

from lunarnav.core.constants import DEG, R_MOON
from lunarnav.core.errors import ConfigError
from lunarnav.terrain import bundled
from lunarnav.terrain.grid import Grid, lat_lon
from lunarnav.terrain.horizon import horizon_mask
from lunarnav.terrain.stack import TerrainStack

TOL = 0.01 * DEG
SITE_Y = -60.0e3  # m: the site at x = 0, y = -60 km of the south pole (about 88.02 S, 180 E)


def _grid(height_of_distance, half_width, cell):
    """A south polar stereographic grid around the site, heights as a function of the arc distance."""
    n = int(round(2 * half_width / cell)) + 1
    g = Grid(
        "synthetic",
        "polar-stereographic-south",
        np.zeros((n, n)),
        -half_width,
        SITE_Y + half_width,
        cell,
        -cell,
        cell,
    )
    u = g.cell_vectors()
    site = _site_vector()
    d = R_MOON * np.arccos(np.clip(u @ site, -1.0, 1.0))
    return Grid("synthetic", g.projection, height_of_distance(d), g.q1_0, g.q2_0, cell, -cell, cell)


def _site_vector():
    c = 2.0 * math.atan(abs(SITE_Y) / (2.0 * R_MOON))  # colatitude from the south pole
    return np.array(
        [-math.sin(c), 0.0, -math.cos(c)]
    )  # lon 180 E: x = rho sin(lon) = 0, y = rho cos(lon) < 0


def _site_lat_lon():
    lat, lon = lat_lon(_site_vector())
    return float(lat), float(lon)


def _elevation(h, s, H0):
    th = s / R_MOON
    return math.atan2((R_MOON + h) * math.cos(th) - H0, (R_MOON + h) * math.sin(th))


@pytest.mark.parametrize("observer", [2.0, 10.0])
def test_a_flat_dem_gives_the_smooth_sphere_dip(observer):
    h0 = 300.0
    stack = TerrainStack.of([_grid(lambda d: np.full_like(d, h0), 12e3, 50.0)])
    lat, lon = _site_lat_lon()
    m = horizon_mask(stack, lat, lon, observer, max_range=11e3, n_azimuth=72)
    dip = -math.acos((R_MOON + h0) / (R_MOON + h0 + observer))
    assert m.terrain_height == pytest.approx(h0)
    assert np.all(np.abs(m.horizon - dip) < TOL)
    assert np.all(np.abs(m.horizon - dip) < 1e-3 * abs(dip))  # in fact much closer


def test_a_spherical_cap_crater_gives_its_rim_elevation():
    a, depth, floor = 5e3, 200.0, -500.0
    rc = (a * a + depth * depth) / (2 * depth)  # radius of the bowl's sphere

    def bowl(d):
        inside = floor + rc - np.sqrt(np.maximum(rc * rc - np.minimum(d, a) ** 2, 0.0))
        return np.where(d <= a, inside, floor + depth)  # a plateau at the rim's height outside

    stack = TerrainStack.of([_grid(bowl, 9e3, 20.0)])
    lat, lon = _site_lat_lon()
    observer = 2.0
    m = horizon_mask(stack, lat, lon, observer, max_range=8e3, n_azimuth=90)
    H0 = R_MOON + floor + observer
    rim = _elevation(floor + depth, a, H0)
    assert rim > 2.0 * DEG
    assert np.all(np.abs(m.horizon - rim) < TOL)
    # for a target inside the bowl the mask is the wall in front of it, not the rim
    for s in (1.5e3, 3e3, 4.5e3):
        h_wall = float(bowl(np.array([s]))[0])
        got = m.at(m.azimuth, np.full(len(m.azimuth), s))
        assert np.all(np.abs(got - _elevation(h_wall, s, H0)) < TOL)


def test_the_mask_against_range_is_a_running_maximum():
    stack = TerrainStack.of([_grid(lambda d: 400.0 * np.exp(-(((d - 3e3) / 500.0) ** 2)), 9e3, 20.0)])
    lat, lon = _site_lat_lon()
    m = horizon_mask(stack, lat, lon, 2.0, max_range=8e3, n_azimuth=36)
    assert np.all(np.diff(m.elevation, axis=1) >= 0.0)
    # a ring ridge 400 m high at 3 km: seen from behind it nothing at 8 km changes the mask
    assert np.all(m.horizon == m.at(m.azimuth, np.full(36, 4e3)))
    assert np.all(m.at(m.azimuth, np.full(36, 1e3)) < 0.0) and np.all(m.horizon > 0.0)


def test_a_site_not_covered_is_refused_in_one_line():
    stack = TerrainStack.of([_grid(lambda d: np.zeros_like(d), 5e3, 50.0)])
    with pytest.raises(ConfigError) as exc:
        horizon_mask(stack, -80.0 * DEG, 10.0 * DEG, 2.0, where="sky.terrain.site")
    assert "\n" not in str(exc.value) and str(exc.value).startswith(
        "sky.terrain.site: no terrain source covers"
    )


def test_rays_stop_where_the_stack_ends():
    stack = TerrainStack.of([_grid(lambda d: np.zeros_like(d), 5e3, 50.0)])
    lat, lon = _site_lat_lon()
    m = horizon_mask(stack, lat, lon, 2.0, n_azimuth=8)
    assert np.all(m.reached < 5e3 * math.sqrt(2)) and np.all(m.reached > 4.5e3)
    assert np.all(np.isfinite(m.horizon))


def test_the_mask_is_the_running_maximum_of_every_sample_bit_for_bit():
    """The compiled rays skip the atan2 of a sample provably below the running maximum
    (:func:`lunarnav.terrain._horizon_kernel._below`): the mask must still be the running
    maximum of every sample's exact elevation, here recomputed in numpy from the stack's
    heights (:meth:`TerrainStack.evaluate`) at every sample, on the shipped south-pole grids
    at Connecting Ridge's summit (its own ridges, the crater walls and the far massifs)."""
    stack = bundled.south_pole_stack(("LDEM_4", "south_pole_200m"))
    site = bundled.sites()["connecting-ridge"]
    m = horizon_mask(stack, site["lat"], site["lon"], 2.0, n_azimuth=48)
    C = m.C_mn
    th = m.range / R_MOON
    d = np.cos(m.azimuth)[:, None] * C[:, 1] + np.sin(m.azimuth)[:, None] * C[:, 0]
    u = np.cos(th)[None, :, None] * C[:, 2] + np.sin(th)[None, :, None] * d[:, None, :]
    cov, h, _ = stack.evaluate(u.reshape(-1, 3))
    assert cov.all()
    r = R_MOON + h.reshape(u.shape[:2])
    el = np.arctan2(r * np.cos(th) - m.observer_radius, r * np.sin(th))
    assert np.array_equal(m.elevation, np.maximum.accumulate(el, axis=1))
    assert np.all(m.reach == len(m.range))

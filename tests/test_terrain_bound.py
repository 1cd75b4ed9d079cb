"""Upper bounds of the far terrain (``lunarnav.terrain.height_bound``) and the flags they settle.

The sky settles a source above the near skyline without the far rays when it is also above
a bound of the far field (``lunarnav.sky.terrain_masks._Columns.far_bounds``): the heights'
bound over blocks (Catmull-Rom overshoots its stencil's highest node by at most 0.28125 of
the stencil's range), the exact elevation of a point at radius rho and central angle theta
from an observer at H0 (``docs/physics.md#terrain``), and the parallax window of the anchor
rays that can bracket an azimuth. Checked here against the whole far field's band points and
the whole masks (``farfield.far_field`` over every bin, ``combine``), and the flags of a
beacon beyond the near field against the whole masks' profiles.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from terrain_stretch import beacon_flags, circle_stretch, whole_mask

from lunarnav.core import navigation_errors as ne
from lunarnav.core import tracks
from lunarnav.core.constants import R_MOON
from lunarnav.sky import terrain_masks as tmk
from lunarnav.terrain import _interp_kernel as ik
from lunarnav.terrain import farfield as ff
from lunarnav.terrain import height_bound as hb

DURATION = 1200.0  # s of the paper's circle at 1 Hz: 53 masks on 9 anchors


@pytest.fixture(scope="module")
def stretch():
    option, track, C = circle_stretch(DURATION)
    return option, track, C, tmk.track_masks(option, track, C)


def test_catmull_rom_overshoot_bound():
    # the 1-D weights sum to one; their absolute values to at most 1.25 (at t = 1/2), so the
    # 2-D product's negative weights sum to at most (1.25^2 - 1) / 2 = 0.28125
    t = np.linspace(0.0, 1.0, 20001)
    w = np.array(ik._weights_h.py_func(t))
    assert np.allclose(w.sum(axis=0), 1.0, atol=1e-15)
    worst = np.abs(w).sum(axis=0).max()
    assert worst == pytest.approx(1.25, abs=1e-9)
    assert (worst**2 - 1.0) / 2.0 <= hb.OVERSHOOT


def test_block_heights_bound_the_stack(stretch):
    option, track, _, tm = stretch
    blocks = tm.columns._height_blocks()
    rng = np.random.default_rng(27)
    # points within 60 km of the track's start: each below every block whose cap holds it
    u0 = track.r_m[0] / np.linalg.norm(track.r_m[0])
    e = np.cross(u0, [0.0, 0.0, 1.0])
    e /= np.linalg.norm(e)
    n = np.cross(u0, e)
    s = 60e3 / R_MOON * np.sqrt(rng.random(1000))
    a = 2.0 * math.pi * rng.random(1000)
    u = np.cos(s)[:, None] * u0 + np.sin(s)[:, None] * (np.cos(a)[:, None] * n + np.sin(a)[:, None] * e)
    cov, h, _ = option.stack.evaluate(u)
    th = np.arccos(np.clip(u[cov] @ blocks.centre.T, -1.0, 1.0))  # (points, blocks)
    inside = th <= blocks.radius[None, :]
    assert inside.any(axis=1).all()  # every covered point lies in a kept block
    top = np.where(inside, blocks.height[None, :], -np.inf).max(axis=1)
    assert np.all(h[cov] <= top)


def test_far_bounds_hold_the_whole_masks(stretch):
    option, _, _, tm = stretch
    cols = tm.columns
    for j in (0, 5, len(tm.masks) // 2, len(tm.masks) - 1):
        near, far, whole = whole_mask(option, tm, j)
        obs, *_ = cols._geometry(j)
        # every band point of the whole far field, seen from the mask's observer, is under its ray's bound
        _, dshift = ff.moved(far, obs, cols.sites[j][2])
        ends = np.append(far.band_start[1:], len(far.range))
        last = np.clip(far.reach[None, :] - 1, far.band_start[:, None], ends[:, None] - 1)
        top = far.elevation[np.arange(far.elevation.shape[0])[None, :], last]
        reached = far.reach[None, :] > far.band_start[:, None]
        seen = np.where(reached, top + dshift, -np.inf)
        rays = cols._ray_bound(cols.sites[j][3])
        assert np.all(seen <= rays[None, :])
        # and the whole mask's horizon is under the near horizon and the far bound, at every bin
        U = cols.far_bounds({j: np.arange(cols.n_az)})[j]
        nh = near.horizon
        assert np.all(whole.horizon <= np.maximum(nh, U))
        # resolved in azimuth: below the highest far-set horizon (which one bound for every
        # azimuth would be above) at a third of the bins or more (measured 0.35 to 0.45 here:
        # the ridge rises 3 km within 8 km of the crater floor, a 20-deg far skyline)
        sets = whole.horizon > nh
        assert sets.any() and np.mean(U < whole.horizon[sets].max()) > 0.3


def test_far_beacon_flags_are_the_whole_masks(stretch):
    option, _, _, _ = stretch
    spec = tracks.PRESETS["circle-connecting-ridge"]
    track = tracks.make_track(spec, tracks.time_grid(400.0, 1.0))  # 18 masks on 3 anchors
    C = ne.C_mn_along(track)
    tm = tmk.track_masks(option, track, C)
    up = track.r_m / np.linalg.norm(track.r_m, axis=1, keepdims=True)
    # a beacon 12 km from the first point (beyond the 6-km near field), toward the circle's centre
    north = C[:, :, 1]
    got, ref, ground = beacon_flags(option, tm, up, north, 12e3, lambda j: whole_mask(option, tm, j)[2])
    assert ground.min() > 7e3
    assert np.array_equal(got, ref)


def test_ray_bounds_hold_a_block_across_north():
    # one block (a cap of 3 km radius, 20 km due north of the anchor, heights up to 1 km): the
    # rays it spans lie on both sides of the north axis (bins 0... and ...719); every point of the
    # cap is under the bound of the ray (bin) through it, seen from the observer 2 m up, the exact
    # elevation atan2(r cos theta - H0, r sin theta) of docs/physics.md#terrain
    C = np.eye(3)  # columns east, north, up
    up, north = C[:, 2], C[:, 1]
    th_c, rad = 20e3 / R_MOON, 3e3 / R_MOON
    centre = math.cos(th_c) * up + math.sin(th_c) * north

    block = SimpleNamespace(height=np.array([1000.0]), centre=centre[None, :].copy(), radius=np.array([rad]))

    H0 = R_MOON + 2.0
    n_az = 720
    out = hb.ray_bounds(block, C, n_az, 6e3 / R_MOON, 300e3 / R_MOON, H0, 0.0)
    assert out[0] > -0.5 * math.pi and out[-1] > -0.5 * math.pi  # the wrap at north
    assert out[n_az // 2] == -0.5 * math.pi  # due south: no terrain
    rng = np.random.default_rng(5)
    # random points of the cap: tangent offsets within its angular radius, heights up to 1 km
    e1 = np.array([1.0, 0.0, 0.0])
    e2 = np.cross(centre, e1)
    rho = rad * np.sqrt(rng.random(20000))
    phi = 2.0 * math.pi * rng.random(20000)
    v = np.cos(rho)[:, None] * centre + np.sin(rho)[:, None] * (
        np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    )
    r = R_MOON + 1000.0 * rng.random(20000)
    theta = np.arccos(np.clip(v @ up, -1.0, 1.0))
    el = np.arctan2(r * np.cos(theta) - H0, r * np.sin(theta))
    az = np.mod(np.arctan2(v @ C[:, 0], v @ north), 2.0 * math.pi)
    bins = np.floor(az / (2.0 * math.pi / n_az)).astype(int) % n_az
    assert len(np.unique(bins)) >= 34  # the cap spans 2 asin(3 / 20) = 17.3 deg of azimuth: 35 bins
    assert np.all(el <= out[bins])

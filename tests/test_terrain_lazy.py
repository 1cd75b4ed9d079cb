"""Masks along a track computed column by column (``lunarnav.sky.terrain_masks``) against whole masks.

Each azimuth ray of a mask is computed on its own by the same compiled kernel, and the far
field's re-projection (``lunarnav.terrain.farfield.combine``) interpolates each near azimuth
between the two anchor rays whose moved directions bracket it, per band. So the columns the
sky asks for, computed alone from the near ray and the anchor rays that can bracket it
(``far_window``, ``far_missing``: every far point of a ray is seen within the parallax
bound of ``parallax_window`` of its own direction), must be the whole mask's bit for bit
(``docs/physics.md#terrain``), and so must every flag of ``blocked`` along the paper's
15-km circle on the bundled south-pole stack.
"""

import dataclasses
import math

import numpy as np
import pytest
from terrain_stretch import beacon_flags, circle_stretch, whole_mask

from lunarnav.sky import terrain_masks as tmk
from lunarnav.terrain import farfield as ff
from lunarnav.terrain.visibility import angles, blocked_by_terrain

DURATION = 1200.0  # s of the circle at 1 Hz: 5.3 km, 53 masks on 9 anchors


@pytest.fixture(scope="module")
def stretch():
    return circle_stretch(DURATION)


def _whole(option, tm, j):
    """Mask j as the whole-mask path computes it (its near field's terrain height the mask's)."""
    near, _, whole = whole_mask(option, tm, j)
    assert tm.masks[j].terrain_height == near.terrain_height
    return whole


def test_columns_are_the_whole_masks_bit_for_bit(stretch):
    option, track, C = stretch
    tm = tmk.track_masks(option, track, C)
    rng = np.random.default_rng(27)
    js = [0, 5, len(tm.masks) // 2, len(tm.masks) - 1]  # an anchor, the farthest from one, two more
    for j in js:
        whole = _whole(option, tm, j)
        cols = np.sort(rng.choice(tm.columns.n_az, 12, replace=False))
        el, reach = tm.columns.compute(j, cols)
        assert np.array_equal(el, whole.elevation[cols], equal_nan=True)
        assert np.array_equal(reach, whole.reach[cols])
        assert np.array_equal(tm.masks[j].range, whole.range)
        # the horizon at every bin, computed column by column in the order the sky asks
        assert np.array_equal(tm.masks[j].horizon, whole.horizon, equal_nan=True)


def test_far_points_move_within_the_parallax_bound(stretch):
    option, track, C = stretch
    tm = tmk.track_masks(option, track, C)
    cols = tm.columns
    for j in range(0, len(tm.masks), 4):
        far = cols.anchors[cols.sites[j][3]]
        obs, g, shift, gap = cols._geometry(j)
        assert math.isfinite(shift) and gap < 1.01 * 2.0 * math.pi / cols.n_az
        sub = far.field(far.ensure(np.arange(cols.n_az)))
        seen_az, _ = ff.moved(sub, obs, cols.sites[j][2])
        off = np.abs(np.mod(seen_az - g[far.ids][None, :] + math.pi, 2.0 * math.pi) - math.pi)
        dist = float(np.linalg.norm(obs - far.observer))
        assert np.all(off <= shift + 1e-12)  # at the anchor itself: to rounding
        if dist > 100.0:  # and it is tight: the lateral parallax of the nearest far points
            assert np.max(off) > 0.9 * math.asin(dist / ff.R_NEAR)


def test_blocked_along_the_circle_is_the_whole_masks(stretch):
    option, track, C = stretch
    tm = tmk.track_masks(option, track, C)
    wholes = [_whole(option, tm, j) for j in range(len(tm.masks))]
    n = len(track.t)
    t = np.arange(n)
    # the Earth (fixed azimuth) and the Sun (turning) rising through the first mask's skyline by
    # 6 deg over the stretch, a fast relay crossing the skyline, and a beacon 3 km away
    up = track.r_m / np.linalg.norm(track.r_m, axis=1, keepdims=True)
    east, north = C[:, :, 0], C[:, :, 1]
    far_dirs = {
        "earth": (np.radians(40.0), wholes[0].at(np.radians(40.0)) + np.radians(6.0 * t / n - 3.0), 3.8e8),
        "sun": (
            np.radians(200.0) + 1e-3 * t,
            wholes[0].at(np.radians(200.0)) + np.radians(6.0 * t / n - 3.0),
            1.5e11,
        ),
        "relay": (np.radians(300.0) + 2e-3 * t, np.radians(-3.0) + 2e-4 * t, 5e6),
    }
    for kind, (az, el, dist) in far_dirs.items():
        az, el = np.broadcast_to(az, (n,)), np.broadcast_to(el, (n,))
        d = (np.cos(el) * np.sin(az))[:, None] * east + (np.cos(el) * np.cos(az))[:, None] * north
        d = d + np.sin(el)[:, None] * up
        r_src = track.r_m + dist * d
        for disc in ("centre", "limb"):
            got = tmk.blocked(tm, dataclasses.replace(option, disc=disc), kind, r_src)
            ref = np.zeros(n, dtype=bool)
            for j, sel in tm.slices():
                w = wholes[j]
                dd = r_src[sel] - w.C_mn[:, 2] * w.observer_radius
                a_, e_ = angles(w, dd)
                rad = np.arcsin(np.clip(tmk._RADII.get(kind, 0.0) / np.linalg.norm(dd, axis=-1), 0.0, 1.0))
                ref[sel] = blocked_by_terrain(
                    w, a_, e_, disc=disc if kind in tmk._RADII else "centre", radius=rad
                )
            assert np.array_equal(got, ref)
            assert 0 < ref.sum() < n  # the terrain hides it some of the time
    # a beacon on the terrain 3 km from the first point, toward the circle's centre
    got, ref, _ = beacon_flags(option, tm, up, north, 3e3, wholes.__getitem__)
    assert np.array_equal(got, ref)
    # only what the sky asked for was computed: a small share of the bins and of the far rays
    assert tm.columns._have.mean() < 0.2
    assert np.mean([a.n for a in tm.columns.anchors]) < 0.8 * tm.columns.n_az


def test_batched_columns_are_the_per_mask_ones(stretch):
    """The sky's batched calls (every (mask, bin) pair at once) against the per-mask path.

    ``ensure_near_pairs`` casts all pairs' near rays in one compiled call, ``far_bound_pairs``
    reads all pairs' windows in one, ``parallax_windows`` takes an anchor's masks together:
    each number must be the one the mask alone gets (the same per-ray arithmetic), on random
    pairs of the circle, bins repeated and out of order.
    """
    option, track, C = stretch
    batched = tmk.track_masks(option, track, C).columns
    alone = tmk.track_masks(option, track, C).columns
    rng = np.random.default_rng(2027)
    n = len(batched.sites)
    jj = rng.integers(0, n, 400)
    bins = rng.integers(0, batched.n_az, 400)
    batched.ensure_near_pairs(jj, bins)
    for j in np.unique(jj):
        cols = bins[jj == j]
        alone.ensure_near_many({int(j): cols})
        near = ff.near_field(
            option.stack,
            *alone.sites[j][:2],
            option.height,
            alone.sites[j][4],
            C_mn=alone.sites[j][2],
            columns=np.unique(cols),
        )
        el, reach = (
            batched._near(int(j), np.unique(cols)).elevation,
            batched._near(int(j), np.unique(cols)).reach,
        )
        assert np.array_equal(el, near.elevation, equal_nan=True) and np.array_equal(reach, near.reach)
    assert np.array_equal(batched.near_horizon, alone.near_horizon, equal_nan=True)
    assert np.array_equal(batched._have_near, alone._have_near)
    U = batched.far_bound_pairs(jj, bins)
    V = alone.far_bounds({int(j): np.unique(bins[jj == j]) for j in np.unique(jj)})
    assert np.isfinite(U[jj, bins]).all()
    assert np.array_equal(U, V, equal_nan=True)
    batched._geometries(list(range(n)))  # the masks not in the pairs, an anchor's together
    for j in range(n):
        obs, g, shift, gap = batched._geometry(j)
        one = tmk.parallax_window(alone.anchors[alone.sites[j][3]], alone.sites[j][2], obs)
        assert np.array_equal(g, one[0]) and (shift, gap) == one[1:]

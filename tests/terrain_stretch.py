"""The south-pole circle's first stretch with the bundled DEM, and a mask as the whole-mask path computes it.

One copy for tests/test_terrain_lazy.py (the columns on demand) and tests/test_terrain_bound.py
(the far field's ceiling): the circle at Connecting Ridge for ``duration`` s at 1 Hz
(1,200 s: 5.3 km, 53 masks on 9 anchors) and, for mask ``j`` of a track's masks, its near field,
its anchor's far field over every bin and their combination.
"""

import numpy as np

from lunarnav.core import navigation_errors as ne
from lunarnav.core import tracks
from lunarnav.core.constants import R_MOON
from lunarnav.sky import terrain_masks as tmk
from lunarnav.study import sky_config as sc
from lunarnav.terrain import farfield as ff
from lunarnav.terrain.visibility import angles, blocked_by_terrain


def circle_stretch(duration):
    """``option, track, C_mn``: the sky's terrain option on the bundled south-pole stack, the
    circle at Connecting Ridge for ``duration`` [s] at 1 Hz and its local-level frames."""
    option = sc.sky_terrain(sc.sky_config({"sky": {"terrain": {"dem": "south-pole"}}}))
    spec = tracks.PRESETS["circle-connecting-ridge"]
    track = tracks.make_track(spec, tracks.time_grid(duration, 1.0))
    return option, track, ne.C_mn_along(track)


def whole_mask(option, tm, j):
    """``near, far, whole`` of mask ``j`` of ``tm`` (:func:`lunarnav.sky.terrain_masks.track_masks`):
    ``near_field`` at its point, ``far_field`` at its anchor's point over every bin, combined."""
    sites = tm.columns.sites
    lat, lon, C, a, reach_m = sites[j]
    la, lo, Ca = sites[next(i for i, site in enumerate(sites) if site[3] == a)][:3]  # the anchor's point
    far = ff.far_field(option.stack, la, lo, option.height, option.r_near, C_mn=Ca)
    near = ff.near_field(option.stack, lat, lon, option.height, reach_m, C_mn=C)
    return near, far, ff.combine(near, far)


def beacon_flags(option, tm, up, north, distance_m, whole):
    """A beacon on the terrain ``distance_m`` [m] from the track's first point toward ``north[0]``:
    ``got, ref, ground`` -- the sky's blocked flags (:func:`lunarnav.sky.terrain_masks.blocked`),
    the flags of the whole masks ``whole(j)`` at the beacon's own distance, and that distance
    along the ground [m] at each sample (``up`` (n, 3) the track's verticals)."""
    n = up.shape[0]
    b = up[0] * R_MOON
    b = np.cos(distance_m / R_MOON) * b + np.sin(distance_m / R_MOON) * R_MOON * north[0]
    r_b = np.repeat(b[None], n, axis=0)
    ground = R_MOON * np.arccos(np.clip(up @ (b / np.linalg.norm(b)), -1.0, 1.0))
    got = tmk.blocked(tm, option, "beacon", r_b, ground)
    norm = np.linalg.norm(r_b[:1], axis=-1)
    _, h, _ = option.stack.evaluate(r_b[:1] / norm[:, None])
    r_b = r_b * ((norm[0] + h[0]) / norm[0])
    ref = np.zeros(n, dtype=bool)
    for j, sel in tm.slices():
        w = whole(j)
        a_, e_ = angles(w, r_b[sel] - w.C_mn[:, 2] * w.observer_radius)
        ref[sel] = blocked_by_terrain(w, a_, e_, distance=ground[sel])
    return got, ref, ground

"""Near and far fields of a horizon mask: the far terrain computed once for many observer points.

Along a track (:func:`lunarnav.sky.terrain_masks.track_masks`) a mask is needed every 100 m,
but the terrain far away hardly moves in the sky when the rover moves that much. Each ray
is split at ``R_NEAR``: the near field (arc length below ``R_NEAR`` plus the distance to the
anchor) is computed at every mask point (:func:`near_field`), the far field (from
``R_NEAR`` to 300 km) at an anchor every ``FAR_SPACING`` of ground (:func:`far_field`) and
reused (:func:`combine`); the mask is the maximum of the two. Both use the full mask's own
range samples (:func:`lunarnav.terrain.horizon.range_grid`), so at its anchor the combined
mask is the full one to rounding.

Parallax (``docs/physics.md#terrain``). A terrain point at distance rho >= ``R_NEAR`` from
the anchor's observer, seen from an observer Delta away (3-D: ground, the curvature's tilt
and the change of the terrain's height under the mast included), moves in the sky by at
most ``delta = |Delta| / (R_NEAR - |Delta|)`` (:func:`azimuth_shift`). Of that move:

* the part along the point's line of sight toward the new vertical -- the radial parallax
  ``d sin(e) / rho``, the height change ``dh cos(e) / rho`` and the tilt of the vertical by
  the curvature, ``d / R`` (0.033 deg per km) -- is exact for the highest point of each ray
  in each band of ranges ``[R_NEAR BAND_RATIO^m, R_NEAR BAND_RATIO^(m+1))``: that Moon-fixed
  point (recovered from its elevation, ``r = H0 / (cos t - sin t tan e)``) is re-projected
  into the new observer's frame and the band's profile shifted by its elevation change and
  moved to its new azimuth. One shift for a whole ray would be wrong: a 220-m change of the
  mast moves a point 6 km away by 2.1 deg and one 135 km away by 0.09 deg. Within a band
  two points' parallaxes differ by at most ``(1 - 1 / BAND_RATIO) |Delta| / rho``;
* what is left is the lateral move (the new ray at azimuth a crosses terrain the anchor saw
  within ``delta`` of a) and that within-band difference, for a point that overtakes the
  band's highest one. So the combined mask at a lies within the full mask's spread over
  ``[a - delta, a + delta]`` plus ``delta |sin e|`` (tested,
  ``tests/test_terrain_farfield.py``); near a skyline smooth in azimuth the error is second
  order: on a flat sphere the anchor's tangent point seen from a mast 100 m lower and 600 m
  away is 0.013 deg below the true dip.

The choice. The parallax ratio ``q = FAR_SPACING / R_NEAR = 0.1`` (delta <= 6.4 deg) is set by
the accuracy the re-projection leaves on the south-pole stack: over all 940 masks of the 6-h
circle around Connecting Ridge the combined horizon is within 0.23 deg of the full mask's
(per mask maximum: median 0.04 deg, 99th percentile 0.15 deg; with octave bands 0.31 deg,
with one band 1.36 deg), under the 0.5-deg azimuth bin and the Earth's 0.95-deg radius. A
stated bound of 0.05 deg from the bare parallax ``|Delta| / R_NEAR`` would need ``R_NEAR`` >=
1150 |Delta|: with anchors 100 m apart the far field would start at 115 km and nothing
would be saved. At fixed q the cost per metre of track is ``a R_NEAR / 100 m`` (near:
100-m range steps on the 200-m grid) plus ``b / (q R_NEAR)`` (far: about 380 samples per ray
per anchor); the two balance at about 6 km for the LDEM_4 + 200-m stack, hence
``R_NEAR = 6 km``, ``FAR_SPACING = 600 m``.

Range masks (beacons) beyond the near field use the far profile at the anchor's ranges: a
target's distance is then off by at most ``|Delta|``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lunarnav.core import frames
from lunarnav.core.constants import R_MOON
from lunarnav.terrain._horizon_kernel import horizon_bands, horizon_columns, merge_far
from lunarnav.terrain.horizon import HorizonMask, range_grid

__all__ = [
    "FarField",
    "FarRays",
    "far_field",
    "near_field",
    "combine",
    "moved",
    "near_rays",
    "near_columns",
    "near_count",
    "azimuth_shift",
    "R_NEAR",
    "FAR_SPACING",
]

#: The near field's reach and the ground between far-field anchors [m] (see the module).
R_NEAR = 6e3
FAR_SPACING = 600.0
#: The far field's bands: ``[r_near BAND_RATIO**m, r_near BAND_RATIO**(m + 1))``.
BAND_RATIO = 2.0**0.5


def azimuth_shift(distance, r_near):
    """The largest angle [rad] a far terrain direction moves: ``distance / (r_near - distance)``.

    A point at range rho >= ``r_near`` from the anchor, seen from an observer ``distance`` [m]
    (3-D, heights included) away, is at least ``r_near - distance`` away from it.
    """
    return distance / (r_near - distance)


@dataclass(frozen=True, eq=False)
class FarField:
    """The mask of the terrain beyond ``r_near`` from an anchor, with its highest points (SI).

    ``elevation[i, k]`` is the running maximum along the anchor's azimuth ``azimuth[i]`` (in
    its frame ``C_mn``) from the start of the band of ``range[k]`` to ``range[k]``;
    ``points[b, i]`` the Moon-fixed position [m] of the terrain point that sets band b's
    maximum on ray i (NaN if the ray does not reach the band).
    """

    observer: np.ndarray  # (3,) m, Moon-fixed anchor observer position
    C_mn: np.ndarray  # (3, 3)
    r_near: float  # m
    azimuth: np.ndarray  # (n_az,) rad
    range: np.ndarray  # (n_far,) m
    elevation: np.ndarray  # (n_az, n_far) rad
    reach: np.ndarray  # (n_az,) int
    band_start: np.ndarray  # (n_bands,) int, the first sample of each band
    points: np.ndarray  # (n_bands, n_az, 3) m


def _site(stack, lat, lon, height, C_mn, where, h_site=None):
    if h_site is None:
        h_site, _ = stack.height(lat, lon, where)
    C = frames.C_mn(lat, lon) if C_mn is None else np.asarray(C_mn, float)
    return h_site, C, R_MOON + h_site + height


def near_rays(stack, C, H0, az, rng):
    """The rays along azimuths ``az`` [rad] from the observer at ``H0`` [m] on ``C[:, 2]``: elevation, reach.

    Each ray is computed on its own (the same arithmetic whatever the other azimuths).
    """
    # horizon_rays' own kernel (no restart of the running maximum), called directly: one
    # compiled kernel for the near and the far fields, one cache load per process
    return horizon_bands(
        np.ascontiguousarray(C[:, 2]),
        np.ascontiguousarray(C[:, 0]),
        np.ascontiguousarray(C[:, 1]),
        H0,
        az,
        np.ascontiguousarray(rng),
        np.zeros(len(rng), dtype=np.bool_),
        *stack.packed,
    )


def near_columns(stack, up, east, north, H0, az, n_r):
    """:func:`near_rays` of many observers, one ray each, in one compiled call: elevation, reach.

    Ray c: along ``az[c]`` [rad] from the observer at ``H0[c]`` [m] on ``up[c]`` (its frame's
    ``east[c]``, ``north[c]``; each (n, 3)) over the first ``n_r[c]`` samples of
    :func:`near_ranges`' grid. Row c of the elevation is, over those samples, the row
    :func:`near_rays` gives, bit for bit (the same kernel's per-ray arithmetic), NaN beyond.
    """
    return horizon_columns(
        np.ascontiguousarray(up),
        np.ascontiguousarray(east),
        np.ascontiguousarray(north),
        np.ascontiguousarray(H0, dtype=float),
        np.ascontiguousarray(az, dtype=float),
        np.ascontiguousarray(n_r, dtype=np.int64),
        np.ascontiguousarray(range_grid(stack)),
        *stack.packed,
    )


def near_count(stack, reach_m):
    """The number of :func:`near_ranges`' samples for the reach(es) ``reach_m`` [m] (at least one)."""
    return np.maximum(np.searchsorted(range_grid(stack), reach_m, side="right"), 1)


def near_ranges(stack, reach_m):
    """The near field's range samples [m]: :func:`range_grid`'s up to ``reach_m`` (at least one)."""
    return range_grid(stack)[: int(near_count(stack, reach_m))]


def _azimuths(n_azimuth):
    return (np.arange(n_azimuth) + 0.5) * (2.0 * math.pi / n_azimuth)


def near_field(
    stack, lat, lon, height, reach_m, *, C_mn=None, n_azimuth=720, columns=None, where="terrain.site"
) -> HorizonMask:
    """The mask of the terrain nearer than ``reach_m`` [m]: :func:`horizon_mask`'s samples below it.

    ``columns``: only those azimuth bins (indices; the mask's ``azimuth`` is then theirs),
    each ray bit for bit the one of the whole mask; ``reach_m`` ``inf``: the whole mask.
    """
    h_site, C, H0 = _site(stack, lat, lon, height, C_mn, where)
    rng = near_ranges(stack, reach_m)
    az = _azimuths(n_azimuth)
    if columns is not None:
        az = az[np.asarray(columns, dtype=np.int64)]
    el, reach = near_rays(stack, C, H0, az, rng)
    return HorizonMask(float(lat), float(lon), float(height), h_site, C, az, rng, el, reach, stack.describe())


def _far_grid(stack, r_near, max_range=None):
    """The far field's range samples [m] (:func:`range_grid`'s from ``r_near`` on) and the band resets."""
    rng = range_grid(stack) if max_range is None else range_grid(stack, max_range=max_range)
    rng = np.ascontiguousarray(rng[rng >= r_near])
    # read-only as range_grid's own samples (the near rays'): the kernel has one specialisation
    # to load per process, not a second for writable ranges (about 0.25 s of CPU each)
    rng.setflags(write=False)
    band = np.floor(np.log(rng / r_near) / math.log(BAND_RATIO) + 1e-12).astype(np.int64)
    reset = np.concatenate([[True], band[1:] != band[:-1]])
    return rng, reset


def _far_rays(stack, C, H0, az, rng, reset):
    """The far rays along azimuths ``az``, their band profiles and each band's highest point.

    Each ray is computed on its own (the same arithmetic whatever the other azimuths), so a
    subset of :func:`far_field`'s rays is its rays bit for bit (:class:`FarRays`).
    """
    el, reach = horizon_bands(
        np.ascontiguousarray(C[:, 2]),
        np.ascontiguousarray(C[:, 0]),
        np.ascontiguousarray(C[:, 1]),
        H0,
        np.ascontiguousarray(az),
        rng,
        reset,
        *stack.packed,
    )
    starts = np.flatnonzero(reset)
    ends = np.append(starts[1:], len(rng))
    # the point that sets each band's maximum along each ray, from its elevation e at arc s
    # (theta = s/R): r cos(theta) - H0 = r sin(theta) tan(e), so r = H0 / (cos(theta) - sin(theta) tan(e))
    # (all bands at once: each element by the same operations as band by band)
    n, m = el.shape
    d = np.cos(az)[:, None] * C[:, 1] + np.sin(az)[:, None] * C[:, 0]
    last = np.clip(reach[None, :] - 1, starts[:, None], ends[:, None] - 1)  # (n_bands, n)
    top = el[np.arange(n)[None, :], last]
    # the first sample of each band at its maximum (the band's first if none: not reached)
    band = np.cumsum(reset) - 1
    first = np.where(el >= top.T[:, band], np.arange(m)[None, :], m)
    k = np.minimum.reduceat(first, starts, axis=1).T
    k = np.where(k == m, starts[:, None], k)
    th = rng[k] / R_MOON
    r = H0 / (np.cos(th) - np.sin(th) * np.tan(top))
    pts = r[..., None] * (np.cos(th)[..., None] * C[:, 2] + np.sin(th)[..., None] * d[None, :, :])
    pts[reach[None, :] <= starts[:, None]] = np.nan
    return el, reach, starts, pts


def far_field(
    stack, lat, lon, height, r_near, *, C_mn=None, n_azimuth=720, max_range=None, where="terrain.site"
) -> FarField:
    """The far field of an anchor: :func:`horizon_mask`'s samples from ``r_near`` [m] on, in bands.

    The running maximum restarts at ``r_near * BAND_RATIO**m``, so each band has its own
    highest point per ray (re-projected on its own by :func:`combine`).
    """
    h_site, C, H0 = _site(stack, lat, lon, height, C_mn, where)
    rng, reset = _far_grid(stack, r_near, max_range)
    az = _azimuths(n_azimuth)
    el, reach, starts, pts = _far_rays(stack, C, H0, az, rng, reset)
    return FarField(H0 * C[:, 2], C, float(r_near), az, rng, el, reach, starts, pts)


class FarRays:
    """An anchor's :func:`far_field` computed ray by ray, only the rays asked for (:meth:`ensure`).

    The rays computed so far are kept in the order they were asked for (``ids``, their
    indices among the ``n_azimuth`` bins; ``done[i]`` the row of bin i, -1 if not computed);
    :meth:`field` hands rows of them over as a :class:`FarField`, each row bit for bit the
    whole far field's row of that ray. Along a track
    (:class:`lunarnav.sky.terrain_masks.TrackMasks`) the sky asks only for the rays that can
    bracket its sources' azimuths.
    """

    def __init__(
        self, stack, lat, lon, height, r_near, *, C_mn=None, n_azimuth=720, where="terrain.site", h_site=None
    ):
        self.stack = stack
        # h_site: the terrain height [m] at the site if at hand (stack.height's)
        _, self.C_mn, self.H0 = _site(stack, lat, lon, height, C_mn, where, h_site)
        self.observer = self.H0 * self.C_mn[:, 2]
        self.r_near = float(r_near)
        self.range, self._reset = _far_grid(stack, r_near)
        self.band_start = np.flatnonzero(self._reset)
        self.azimuth = _azimuths(n_azimuth)
        self.done = np.full(n_azimuth, -1, dtype=np.int64)  # row of each computed ray, -1: not yet
        self.n = 0  # rays computed
        self._ids = np.zeros(0, dtype=np.int64)
        self._el = np.zeros((0, len(self.range)))
        self._reach = np.zeros(0, dtype=np.int64)
        self._points = np.zeros((len(self.band_start), 0, 3))

    @property
    def ids(self):
        return self._ids[: self.n]

    def ensure(self, rays):
        """Compute the rays (bin indices) not computed yet; return the rows of ``rays``."""
        rays = np.asarray(rays, dtype=np.int64)
        new = np.unique(rays[self.done[rays] < 0])
        if len(new):
            el, reach, _, pts = _far_rays(
                self.stack, self.C_mn, self.H0, self.azimuth[new], self.range, self._reset
            )
            n0, n1 = self.n, self.n + len(new)
            if n1 > len(self._ids):  # room for twice as many (the rows are kept in place)
                cap = min(max(2 * n1, 64), len(self.azimuth))
                grow = cap - len(self._ids)
                self._ids = np.concatenate([self._ids, np.zeros(grow, dtype=np.int64)])
                self._el = np.concatenate([self._el, np.zeros((grow, self._el.shape[1]))])
                self._reach = np.concatenate([self._reach, np.zeros(grow, dtype=np.int64)])
                self._points = np.concatenate(
                    [self._points, np.zeros((self._points.shape[0], grow, 3))], axis=1
                )
            self._ids[n0:n1] = new
            self._el[n0:n1] = el
            self._reach[n0:n1] = reach
            self._points[:, n0:n1] = pts
            self.done[new] = np.arange(n0, n1)
            self.n = n1
        return self.done[rays]

    def field(self, rows=None) -> FarField:
        """The computed rays (or ``rows`` of them) as a :class:`FarField` (its rays a subset of the bins)."""
        rows = np.arange(self.n) if rows is None else np.asarray(rows, dtype=np.int64)
        return FarField(
            self.observer,
            self.C_mn,
            self.r_near,
            self.azimuth[self._ids[rows]],
            self.range,
            self._el[rows],
            self._reach[rows],
            self.band_start,
            self._points[:, rows],
        )


def moved(far: FarField, observer, C):
    """The far rays' band points seen from ``observer`` (3,) [m] in the frame ``C`` (3, 3).

    Returns their azimuths [0, 2 pi) and elevation changes [rad], each (n_bands, n_rays): a
    band a ray does not reach keeps its direction at the anchor's horizon, unshifted. Several
    observers at once: ``observer`` (m, 1, 1, 3) and ``C`` (m, 1, 3, 3) give (m, n_bands, n_rays),
    each the same numbers as alone.
    """
    n = far.points.shape[1]
    dirs = np.cos(far.azimuth)[:, None] * far.C_mn[:, 1] + np.sin(far.azimuth)[:, None] * far.C_mn[:, 0]
    ok = ~np.isnan(far.points[:, :, 0])
    v = np.where(ok[:, :, None], far.points - observer, dirs[None, :, :])
    e = v @ C  # east, north, up in the near frame
    az = np.mod(np.arctan2(e[..., 0], e[..., 1]), 2.0 * math.pi)
    el = np.arctan2(e[..., 2], np.hypot(e[..., 0], e[..., 1]))
    ends = np.append(far.band_start[1:], len(far.range))
    last = np.clip(far.reach[None, :] - 1, far.band_start[:, None], ends[:, None] - 1)
    top = far.elevation[np.arange(n)[None, :], last]
    return az, np.where(ok, el - top, 0.0)


def combine(near: HorizonMask, far: FarField, seen=None) -> HorizonMask:
    """The mask at the near field's observer: its own near terrain and the anchor's far terrain.

    In each far band, each ray's highest point is re-projected into the near mask's frame from
    the near observer (its azimuth and elevation, exactly), the ray's band profile shifted by
    that point's elevation change and moved to its new azimuth, then interpolated (linearly,
    periodically) onto the near mask's azimuths; beyond the near field's last sample the mask
    is the running maximum of the near horizon and the bands (the far samples' ranges from
    the anchor). The terrain the two fields cover overlaps if the near field reaches
    ``r_near`` plus the distance between the observers
    (:func:`lunarnav.sky.terrain_masks.track_masks`). ``seen``: :func:`moved` of ``far`` from
    the near observer, if at hand. Each near column is computed on its own: with ``near`` a
    subset of the azimuths and ``far`` a subset of the rays holding, for each band, the two
    whose moved azimuths bracket each near one, the columns are the whole masks' bit for bit.
    """
    C = near.C_mn
    az, shift = moved(far, near.observer_radius * C[:, 2], C) if seen is None else seen
    order = np.argsort(az, axis=1)
    k0 = int(np.searchsorted(far.range, near.range[-1], side="right"))
    el_out, reach_out = merge_far(
        near.elevation,
        near.reach,
        far.elevation,
        far.reach,
        far.band_start,
        order,
        np.ascontiguousarray(np.take_along_axis(az, order, axis=1)),
        shift,
        near.azimuth,
        k0,
    )
    rng = np.concatenate([near.range, far.range[k0:]])
    return HorizonMask(
        near.lat,
        near.lon,
        near.height,
        near.terrain_height,
        C,
        near.azimuth,
        rng,
        el_out,
        reach_out,
        near.sources,
    )

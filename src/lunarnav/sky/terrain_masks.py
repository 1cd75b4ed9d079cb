"""Terrain masks along a track for the sky (``sky.terrain``): which sources the terrain hides.

A :class:`TerrainOption` (built from the config by :func:`lunarnav.study.sky_config.sky_terrain`)
holds the DEM stack, the disc test (``centre`` or ``limb``), the antenna height above the
terrain and the spacing of the cached masks. Along a track a horizon mask
(:func:`lunarnav.terrain.horizon.horizon_mask`) is computed at the first sample and again each
time the rover has moved ``spacing`` (default 100 m) of ground from the last mask point;
every sample uses the mask of its last mask point, in that point's track error frame (the
sky's azimuth frame). Each mask is a near field computed at its point (out to
``r_near`` plus the distance to the anchor, default 6 km) and a far field beyond ``r_near``
computed at an anchor every ``far_spacing`` (default 600 m) of ground and re-projected
(:mod:`lunarnav.terrain.farfield`: the parallax bound and the choice of both, within 0.23 deg
of the full mask along the circle around Connecting Ridge); ``r_near=None`` computes the full
mask at every point. The track itself is not draped on the terrain (its own height above
the sphere is not used): the observer is ``height`` above the DEM under the mask point.

The masks are computed azimuth column by column, only where :func:`blocked` reads them
(:class:`TrackMasks`, :class:`MaskPoint`): for each sample the two bins around each source's
azimuth; the near rays of those bins, the anchor's far rays whose re-projected points can
bracket them (:func:`parallax_window`, :func:`far_window`, :func:`far_missing`), and first
the near fields alone, whose skyline bounds the whole mask's from below (a source below it
is hidden whatever lies farther), then a bound of the far field per bin
(:meth:`_Columns.far_bounds`, :mod:`lunarnav.terrain.height_bound`: a source above it and the
near skyline is seen whatever the far rays would find, so they are not computed; beacons
beyond the near field likewise, and below the near horizon they are hidden).
Each kept value is the whole mask's bit for bit; a mask
keeps its horizon at the bins asked for and a beacon's profiles, not its 720 x 442 profile.

Per source, :func:`blocked` says where the terrain hides it: the Earth, the Sun, DSN
stations and relay satellites are tested against the mask at infinity (a relay a few
thousand km away is beyond any 300-km ray), the disc of the Earth and the Sun by their
centre or limb (apparent radius ``asin(R_body / range)``), a beacon against the terrain in
front of it at its own ground distance (the running maximum against range), its mast
standing on the DEM (the smooth radio-horizon test of :mod:`lunarnav.sky.geometry` still
applies on top). :func:`sunlit` says where the Sun's centre and its upper limb are above
the skyline (no elevation mask): the sunlit fraction of a track. With
``sky.terrain: none`` none of this runs and the sky is the smooth sphere's, bit for bit.

Why one module (about 920 lines)
--------------------------------
It is one concept: the lazy terrain masks of one track as the sky reads them. The mask
points and their anchors (:class:`TrackMasks`, :class:`MaskPoint`), the cache of computed
columns (``_Columns``: near columns, far rays, far bounds) and the per-source tests
(:func:`blocked`, :func:`sunlit`) share one invariant, that every value kept is the whole
mask's bit for bit and is computed only when a test reads it; the tests decide which columns
exist and the cache decides what a test may skip. Split apart, that invariant would be held
by two modules reading each other's private state.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from lunarnav.core.constants import R_EARTH, R_MOON, R_SUN
from lunarnav.core.errors import ConfigError
from lunarnav.core.jit import njit
from lunarnav.terrain.farfield import (
    FAR_SPACING,
    R_NEAR,
    FarRays,
    combine,
    moved,
    near_columns,
    near_count,
    near_rays,
)
from lunarnav.terrain.grid import lat_lon, unit_vector
from lunarnav.terrain.height_bound import height_blocks, ray_bounds
from lunarnav.terrain.horizon import N_AZIMUTH, HorizonMask, azimuth_bins, range_grid
from lunarnav.terrain.visibility import DISCS, apparent_radius, blocked_by_terrain

__all__ = [
    "TerrainOption",
    "TrackMasks",
    "MaskPoint",
    "parallax_window",
    "far_window",
    "far_missing",
    "track_masks",
    "blocked",
    "sunlit",
]

_RADII = {"earth": R_EARTH, "sun": R_SUN}
WHERE = "config.sky.terrain"


@dataclass(frozen=True, eq=False)
class TerrainOption:
    """The ``sky.terrain`` option in SI: a stack, the disc test, the antenna height, the mask spacing."""

    stack: object  # lunarnav.terrain.stack.TerrainStack
    disc: str = "centre"
    height: float = 2.0  # m above the terrain
    spacing: float = 100.0  # m of ground between cached masks
    r_near: float | None = R_NEAR  # m, the near field's reach (None: a full mask at every point)
    far_spacing: float = FAR_SPACING  # m of ground between far-field anchors
    dem: str = ""  # what the stack is, for the product's attributes


@dataclass(frozen=True, eq=False)
class TrackMasks:
    """The cached masks of a track and, per sample, the index of the mask it uses.

    The masks are computed azimuth column by column as the sky asks for them
    (:class:`MaskPoint`, :class:`_Columns`): only the horizon at infinity and the beacons'
    range profiles at the bins the sources cross are kept, each bit for bit the full mask's.
    """

    masks: tuple  # of MaskPoint (a lunarnav.terrain.horizon.HorizonMask computed on demand)
    index: np.ndarray  # (n,) int, non-decreasing: mask j serves the samples points[j]:points[j + 1]
    points: np.ndarray  # (n_masks,) int, the sample of each mask point
    columns: object = None  # the _Columns computing and keeping the masks' columns

    @functools.cached_property
    def observers(self) -> np.ndarray:
        """(n_masks, 3) [m] every mask's Moon-fixed observer position."""
        return np.stack([m.C_mn[:, 2] * m.observer_radius for m in self.masks])

    @property
    def horizons(self) -> np.ndarray:
        """(n_masks, n_az) [rad] every mask's horizon at infinity (all bins: the whole masks' cost)."""
        cols = np.arange(self.columns.n_az)
        for j in range(len(self.masks)):
            self.columns.ensure(j, cols)
        return self.columns.horizon

    def slices(self):
        """``(j, slice)`` of the samples each mask serves (contiguous: ``index`` is non-decreasing)."""
        return self._slices

    @functools.cached_property
    def _slices(self):
        ends = np.append(self.points[1:], len(self.index))
        return [(j, slice(int(a), int(b))) for j, (a, b) in enumerate(zip(self.points, ends))]


#: The span [m] of the Moon's terrain heights about ``R_MOON`` held by a bound (its lowest
#: point, in the South Pole-Aitken basin, about 9.1 km below, its highest about 10.8 km above)
#: and the most its terrain lies below ``R_MOON``.
RELIEF_SPAN = 21e3
RELIEF_LOW = 10e3
#: Slack [rad] on the angles compared in the window (their roundings are ~1e-15).
_SLACK = 1e-9
#: Slack [rad] on the angle between two verticals (acos near 1: ~1e-12 of rounding).
_TAU_SLACK = 1e-10


def parallax_window(far, C, observer):
    """How far an anchor ray's far points can move in azimuth seen from ``observer`` in frame ``C``.

    :func:`lunarnav.terrain.farfield.combine` moves each anchor ray's band point to its
    azimuth m_r seen from ``observer`` (3,) [m] in the frame ``C`` and interpolates, per band,
    between the two rays whose m_r bracket each near azimuth. The anchor ray's own direction
    has the azimuth g_r there, and every point of its far half-plane (horizontal distance at
    least ``rho = (R_MOON - RELIEF_LOW) sin(r_near / R_MOON)`` from the anchor's vertical,
    height within ``RELIEF_SPAN`` of it) is seen within ``shift = asin(k tan(tau) + D / (rho
    cos(tau)))`` of g_r: D the distance between the observers, tau the angle between their
    verticals, k the largest vertical-to-horizontal ratio of such a point (the vertical's tilt
    leans it by ``tan(tau)`` per unit height, the observer's offset by at most ``D / rho``).

    Returns ``g`` (n_rays,) [rad], ``shift`` [rad] (``inf``: no bound) and ``gap`` [rad], the
    largest step between neighbouring g_r.
    """
    g, shift, gap = parallax_windows(far, np.asarray(C, float)[None], np.asarray(observer, float)[None])
    return g[0], float(shift[0]), float(gap[0])


def parallax_windows(far, C, observer):
    """:func:`parallax_window` of several observers ``observer`` (m, 3) in frames ``C`` (m, 3, 3) of one
    anchor at once: ``g`` (m, n_rays), ``shift`` (m,), ``gap`` (m,), each the same numbers as alone."""
    dirs = np.cos(far.azimuth)[:, None] * far.C_mn[:, 1] + np.sin(far.azimuth)[:, None] * far.C_mn[:, 0]
    e = dirs @ C
    g = np.mod(np.arctan2(e[..., 0], e[..., 1]), 2.0 * math.pi)
    gs = np.sort(g, axis=-1, kind="stable")  # the same values; a rotation: two runs
    gap = np.maximum(np.max(np.diff(gs, axis=-1), axis=-1), gs[:, 0] + 2.0 * math.pi - gs[:, -1])
    rho = (R_MOON - RELIEF_LOW) * math.sin(far.r_near / R_MOON)
    shift = np.empty(len(C))
    for m in range(len(C)):
        tau = math.acos(min(max(float(C[m, :, 2] @ far.C_mn[:, 2]), -1.0), 1.0))
        height = abs(float(np.linalg.norm(observer[m])) - R_MOON) + abs(far.H0 - R_MOON)
        k = (RELIEF_SPAN + height) / rho + math.tan(0.5 * far.range[-1] / R_MOON)
        x = k * math.tan(tau) + float(np.linalg.norm(observer[m] - far.observer)) / (rho * math.cos(tau))
        shift[m] = math.asin(x) if x < 0.7 else math.inf
    return g, shift, gap


@njit(cache=True)
def _first_window(g, width, azimuth):
    """Rays (bool (n,)) whose g [rad] lies within ``width`` of one of ``azimuth`` (circularly)."""
    n = g.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for r in range(n):
        for a in azimuth:
            if abs(_signed(g[r] - a)) <= width:
                out[r] = True
                break
    return out


@njit(cache=True)
def _signed(o):
    """A difference of two angles in [0, 2 pi) brought into (-pi, pi]."""
    if o > math.pi:
        return o - 2.0 * math.pi
    if o <= -math.pi:
        return o + 2.0 * math.pi
    return o


@njit(cache=True)
def _missing(g, shift, computed, seen_az, azimuth, slack):
    """:func:`far_missing`'s rays (bool (n,)); all if no arc is narrower than the circle."""
    n = g.shape[0]
    two_pi = 2.0 * math.pi
    need = np.zeros(n, dtype=np.bool_)
    for a in azimuth:
        lo = 0.0
        hi = 0.0
        for b in range(seen_az.shape[0]):
            behind = math.inf
            ahead = math.inf
            for r in range(seen_az.shape[1]):
                d = a - seen_az[b, r]
                if d < 0.0:
                    d += two_pi
                e = seen_az[b, r] - a
                if e <= 0.0:
                    e += two_pi
                behind = min(behind, d)
                ahead = min(ahead, e)
            lo = max(lo, behind)
            hi = max(hi, ahead)
        if lo + hi + 2.0 * shift >= two_pi - slack:
            need[:] = True
            break
        for r in range(n):
            o = _signed(g[r] - a)
            if o >= -(lo + shift) - slack and o <= hi + shift + slack:
                need[r] = True
    for r in range(n):
        if computed[r]:
            need[r] = False
    return need


@njit(cache=True)
def _window_max_pairs(g, width, values, row, anchor, azimuth):
    """:func:`_window_max` of many (mask, bin) pairs: pair p reads ``g[row[p]]``, ``width[row[p]]``
    and ``values[anchor[p]]`` at ``azimuth[p]`` (the largest value if the width is not below pi)."""
    n = azimuth.shape[0]
    out = np.full(n, -0.5 * math.pi)
    for p in range(n):
        gr = g[row[p]]
        vals = values[anchor[p]]
        wd = width[row[p]]
        if not (wd < math.pi):  # every ray (np.max of them in far_bounds)
            out[p] = np.max(vals)
            continue
        for r in range(gr.shape[0]):
            if abs(_signed(gr[r] - azimuth[p])) <= wd and vals[r] > out[p]:
                out[p] = vals[r]
    return out


@njit(cache=True)
def _window_max(g, width, values, azimuth):
    """Per azimuth (m,): the largest of ``values`` (n,) over the rays whose g lies within ``width`` of it."""
    out = np.full(azimuth.shape[0], -0.5 * math.pi)
    for i in range(azimuth.shape[0]):
        for r in range(g.shape[0]):
            if abs(_signed(g[r] - azimuth[i])) <= width and values[r] > out[i]:
                out[i] = values[r]
    return out


def _angle(u, v):
    """The angle [rad] between two unit vectors."""
    return math.acos(min(max(float(np.dot(u, v)), -1.0), 1.0))


def far_window(g, shift, gap, azimuth):
    """The anchor rays (indices) to compute first for the near ``azimuth`` (m,): g within ``shift + 2 gap``.

    Among them, for each near azimuth a, one ray's g lies in ``[a - shift - gap, a - shift]``,
    so its point is seen at or before a (:func:`parallax_window`); :func:`far_missing` then
    says which further rays can still fall between the bracketing ones.
    """
    if not math.isfinite(shift) or 2.0 * (shift + 2.0 * gap) >= math.pi:
        return np.arange(len(g))
    az = np.ascontiguousarray(azimuth, dtype=float)
    return np.flatnonzero(_first_window(g, shift + 2.0 * gap + _SLACK, az))


def far_missing(g, shift, computed, seen_az, azimuth):
    """The rays not in ``computed`` that may bracket a near azimuth in some band (indices).

    ``seen_az`` (n_bands, k) the moved azimuths of the ``computed`` rays
    (:func:`lunarnav.terrain.farfield.moved`). For each near azimuth a and band, the computed
    ray seen last at or before a (searchsorted's side: at a counts as before) is ``lo``
    behind, the first after it ``hi`` ahead; another ray brackets a closer only if its
    point is seen within ``[a - lo, a + hi]``, so only if its g lies within ``shift`` of that
    arc. Those rays with the computed ones hold, in every band, the two the whole far field
    brackets each near azimuth with (ties of moved azimuths aside), so :func:`combine` on
    them gives the whole mask's columns bit for bit.
    """
    n = len(g)
    done = np.zeros(n, dtype=bool)
    done[computed] = True
    if done.all():
        return np.zeros(0, dtype=np.int64)
    if not math.isfinite(shift):
        return np.flatnonzero(~done)
    az = np.ascontiguousarray(azimuth, dtype=float)
    return np.flatnonzero(_missing(g, shift, done, np.ascontiguousarray(seen_az), az, _SLACK))


class _Columns:
    """The masks of a track computed azimuth column by column (near rays and the anchors' far rays).

    ``horizon[j, i]`` the horizon at infinity of mask j at bin i (NaN until asked for),
    ``profiles[j][i]`` its range profile ``(elevation, reach)`` where a beacon asked for it.
    Each column is the one the whole mask (:func:`lunarnav.terrain.farfield.combine` of
    :func:`near_field` and :func:`far_field`, or :func:`horizon_mask` with ``r_near=None``)
    has, bit for bit: its near ray is computed alone by the same kernel, and its far
    interpolation reads the anchor rays :func:`far_window` and :func:`far_missing` return
    (``tests/test_terrain_lazy.py``).
    """

    def __init__(self, option, sites, anchors, n_az, heights):
        self.option = option
        self.sites = sites  # per mask: (lat, lon, C_mn, anchor index or -1, near reach [m])
        self.anchors = anchors  # FarRays
        self.n_az = n_az
        self.azimuth = (np.arange(n_az) + 0.5) * (2.0 * math.pi / n_az)
        self.heights = heights  # terrain height [m] under each mask point
        self.horizon = np.full((len(sites), n_az), np.nan)
        self._have = np.zeros((len(sites), n_az), dtype=bool)
        self.profiles = [dict() for _ in sites]
        # the near fields' columns alone: a lower bound of the horizon, the profile below r_near
        self.near_horizon = np.full((len(sites), n_az), np.nan)
        self._have_near = np.zeros((len(sites), n_az), dtype=bool)
        self.near_profiles = [dict() for _ in sites]
        self._window = [None] * len(sites)
        self._scratch = {}  # near rays of the current query {j: (bins, elevation, reach)}, then dropped
        # the same of ensure_near_pairs: (sorted keys j n_az + bin of its rows, elevation, reach)
        self._batch = None
        # the masks' frames and observers stacked for the batched kernels
        self._up = np.ascontiguousarray([s[2][:, 2] for s in sites], dtype=float).reshape(-1, 3)
        self._east = np.ascontiguousarray([s[2][:, 0] for s in sites], dtype=float).reshape(-1, 3)
        self._north = np.ascontiguousarray([s[2][:, 1] for s in sites], dtype=float).reshape(-1, 3)
        self._C = np.ascontiguousarray([s[2] for s in sites], dtype=float).reshape(-1, 3, 3)
        self._H0 = R_MOON + np.asarray(heights, dtype=float) + option.height
        # the near range samples: farfield.near_ranges' of each mask's reach, views of one grid
        self._grid = range_grid(option.stack)
        reach_m = np.array([s[4] for s in sites], dtype=float)
        self._nr = near_count(option.stack, reach_m).astype(np.int64)
        self._anchor = np.array([s[3] for s in sites], dtype=np.int64)
        self._full = self._anchor < 0
        self.sources = option.stack.describe()
        self.far_bound = np.full((len(sites), n_az), np.nan)  # far_bounds (NaN: not asked yet)
        # the masks' parallax windows stacked (row j set once _window[j] is) and their widths
        # 3 shift + gap + slack (far_bounds); per anchor its rays' height_bound.ray_bounds
        self._g = np.empty((len(sites), n_az))
        self._width = np.full(len(sites), np.nan)
        self._rays = np.empty((len(anchors), n_az))
        self._rays_done = np.zeros(len(anchors), dtype=bool)
        self._blocks = None
        self._last_source = None  # _source_angles' last (position, azimuth, elevation, distance)
        self._far_start = None  # far_start()
        self._by_length = None  # by_length()

    def _near(self, j, cols):
        lat, lon, C = self.sites[j][:3]
        o = self.option
        rng = self._near_ranges(j)
        az = self.azimuth[cols]
        kept = self._scratch.get(j)
        pos = None if kept is None else np.searchsorted(kept[0], cols)
        if (
            pos is not None
            and np.all(pos < len(kept[0]))
            and np.array_equal(kept[0][np.minimum(pos, len(kept[0]) - 1)], cols)
        ):
            el, reach = kept[1][pos], kept[2][pos]  # the rays ensure_near_many has just computed
        elif self._batch is not None and len(self._batch[0]) and self._in_batch(j, cols):
            rows = np.searchsorted(self._batch[0], j * self.n_az + cols)  # those ensure_near_pairs computed
            el, reach = self._batch[1][rows, : len(rng)], self._batch[2][rows]
        else:
            el, reach = near_rays(o.stack, C, R_MOON + self.heights[j] + o.height, az, rng)
        return HorizonMask(lat, lon, o.height, self.heights[j], C, az, rng, el, reach, self.sources)

    def _in_batch(self, j, cols):
        """Whether ensure_near_pairs' last batch holds every column ``cols`` of mask j."""
        keys = self._batch[0]
        want = j * self.n_az + np.asarray(cols, dtype=np.int64)
        pos = np.minimum(np.searchsorted(keys, want), len(keys) - 1)
        return bool(np.array_equal(keys[pos], want))

    def _geometry(self, j):
        if self._window[j] is None:
            self._geometries([j])
        return self._window[j]

    def _geometries(self, js):
        """:func:`parallax_window` of the masks ``js`` not done yet, those of one anchor at once (kept)."""
        todo = [j for j in js if self._window[j] is None]
        groups = {}
        for j in todo:
            groups.setdefault(self.sites[j][3], []).append(j)
        for a, group in groups.items():
            C = self._C[group]
            obs = self._H0[group][:, None] * self._up[group]
            g, shift, gap = parallax_windows(self.anchors[a], C, obs)
            self._g[group] = g
            self._width[group] = 3.0 * shift + gap + _SLACK
            for m, j in enumerate(group):
                self._window[j] = (obs[m], self._g[j], float(shift[m]), float(gap[m]))

    def compute_many(self, need):
        """Columns of several masks, ``need`` {j: bin indices}: {j: (elevation (m, n_r), reach (m,))}.

        The masks of one anchor share its far rays (computed in one call) and their moved
        directions (:func:`lunarnav.terrain.farfield.moved`, stacked over the masks).
        """
        out = {}
        groups = {}
        for j, cols in need.items():
            a = self.sites[j][3]
            if a < 0:
                near = self._near(j, cols)
                out[j] = (near.elevation, near.reach)
            else:
                groups.setdefault(a, []).append(j)
        for a, js in groups.items():
            far = self.anchors[a]
            geo = [self._geometry(j) for j in js]
            rays = np.unique(
                np.concatenate(
                    [far_window(g, sh, gap, self.azimuth[need[j]]) for j, (_, g, sh, gap) in zip(js, geo)]
                )
            )
            if 2 * len(rays) > self.n_az or far.n == self.n_az:  # most or all done: all, none to find
                rays = np.arange(self.n_az)
            obs = np.stack([o for o, *_ in geo])[:, None, None, :]
            C = np.stack([self.sites[j][2] for j in js])[:, None]
            sub = far.field(far.ensure(rays))
            seen = moved(sub, obs, C)
            extra = [
                far_missing(g, sh, rays, seen[0][m], self.azimuth[need[j]])
                for m, (j, (_, g, sh, _)) in enumerate(zip(js, geo))
            ]
            extra = np.unique(np.concatenate(extra))
            if len(extra):  # their moved directions alone (each ray's the same as with the others)
                more = moved(far.field(far.ensure(extra)), obs, C)
                seen = tuple(np.concatenate([x, y], axis=-1) for x, y in zip(seen, more))
                sub = far.field(far.ensure(np.concatenate([rays, extra])))
            for m, j in enumerate(js):
                comb = combine(self._near(j, need[j]), sub, (seen[0][m], seen[1][m]))
                out[j] = (comb.elevation, comb.reach)
        return out

    def compute(self, j, cols):
        """Mask j's columns ``cols`` (bin indices): elevation (m, n_r) [rad] and reach (m,)."""
        return self.compute_many({j: np.asarray(cols, dtype=np.int64)})[j]

    def ensure_many(self, asked, profile=False):
        """Compute the columns ``asked`` {j: bin indices} not kept yet (range profiles too if ``profile``)."""
        need = {}
        for j, cols in asked.items():
            cols = self._bins(cols)
            if profile:
                cols = np.array([c for c in cols if c not in self.profiles[j]], dtype=np.int64)
            else:
                cols = cols[~self._have[j, cols]]
            if len(cols):
                need[j] = cols
        for j, (el, reach) in self.compute_many(need).items():
            cols = need[j]
            self.horizon[j, cols] = el[np.arange(len(cols)), np.maximum(reach - 1, 0)]
            self._have[j, cols] = True
            if profile:
                for c, row, r in zip(cols, el, reach):
                    self.profiles[j][int(c)] = (row, int(r))

    def ensure(self, j, cols, profile=False):
        """:meth:`ensure_many` of one mask."""
        self.ensure_many({j: cols}, profile)

    def ensure_near_many(self, asked, profile=False):
        """:meth:`ensure_many` of the near fields alone (``near_horizon``, ``near_profiles``).

        The combined mask is the near one up to the near field's last sample and never lower
        beyond it (:func:`lunarnav.terrain._horizon_kernel.merge_far`: a running maximum from
        the near horizon on), so the near horizon bounds the horizon from below and the near
        profile is the profile there. With ``r_near=None`` the near field is the whole mask.
        """
        for j, cols in asked.items():
            cols = self._bins(cols)
            if profile:
                cols = np.array([c for c in cols if c not in self.near_profiles[j]], dtype=np.int64)
            else:
                cols = cols[~self._have_near[j, cols]]
            if not len(cols):
                continue
            near = self._near(j, cols)
            h = near.elevation[np.arange(len(cols)), np.maximum(near.reach - 1, 0)]
            self.near_horizon[j, cols] = h
            self._have_near[j, cols] = True
            self._scratch[j] = (cols, near.elevation, near.reach)
            full = self.sites[j][3] < 0
            if full:
                self.horizon[j, cols] = h
                self._have[j, cols] = True
            if profile:
                for c, row, r in zip(cols, near.elevation, near.reach):
                    self.near_profiles[j][int(c)] = (row, int(r))
                    if full:
                        self.profiles[j][int(c)] = (row, int(r))

    def ensure_near_pairs(self, jj, bins):
        """:meth:`ensure_near_many` (no profiles) of the pairs (mask ``jj[i]``, bin ``bins[i]``), all at once.

        The columns not kept yet are computed in one call of
        :func:`lunarnav.terrain.farfield.near_columns`, each the ray
        :meth:`ensure_near_many` computes for it, bit for bit (the same per-ray arithmetic).
        """
        keys = np.asarray(jj, dtype=np.int64) * self.n_az + np.asarray(bins, dtype=np.int64)
        keys = np.unique(keys[~self._have_near.reshape(-1)[keys]])  # the pairs not kept, ascending
        j, b = keys // self.n_az, keys % self.n_az
        self._batch = None
        if not len(j):
            return
        el, reach = near_columns(
            self.option.stack,
            self._up[j],
            self._east[j],
            self._north[j],
            self._H0[j],
            self.azimuth[b],
            self._nr[j],
        )
        h = el[np.arange(len(j)), np.maximum(reach - 1, 0)]
        self.near_horizon[j, b] = h
        self._have_near[j, b] = True
        self._batch = (keys, el, reach)
        full = self._full[j]
        self.horizon[j[full], b[full]] = h[full]
        self._have[j[full], b[full]] = True

    def _drop(self):
        """Drop the near rays kept for the query (:meth:`ensure_near_many`, :meth:`ensure_near_pairs`)."""
        self._scratch.clear()
        self._batch = None

    def far_bounds(self, asked):
        """Upper bounds [rad] of the far fields' contribution to the horizons at the bins ``asked``
        {j: bin indices}; ``far_bound[j, i]`` (NaN where not asked yet).

        :func:`lunarnav.terrain._horizon_kernel.merge_far` raises the near horizon at azimuth a
        only by ``(1 - w)(e_0 + s_0) + w (e_1 + s_1)``: ``e + s`` a far sample of a band plus
        the band's shift is at most the band's highest point's elevation seen from the mask's
        observer (:func:`lunarnav.terrain.farfield.moved`; ``e`` at most the band's maximum),
        and the two rays are those whose moved azimuths bracket a. Every ray's points are seen
        within ``shift`` of its g (:func:`parallax_window`) and a ray's g lies in every arc of
        length ``gap``, so a moved azimuth lies in ``[a - 2 shift - gap, a]`` and the two rays'
        g within ``3 shift + gap`` of a: the bound is the largest of their
        :func:`lunarnav.terrain.height_bound.ray_bounds`. A mask with no anchor
        (``r_near=None``) has no far field: -inf.
        """
        for j, cols in asked.items():
            cols = cols[np.isnan(self.far_bound[j, cols])]
            if not len(cols):
                continue
            a = self.sites[j][3]
            if a < 0:
                self.far_bound[j, cols] = -math.inf
                continue
            _, g, shift, gap = self._geometry(j)
            width = 3.0 * shift + gap + _SLACK
            rays = self._ray_bound(a)
            if not math.isfinite(width) or width >= math.pi:
                self.far_bound[j, cols] = float(np.max(rays))
            else:
                self.far_bound[j, cols] = _window_max(g, width, rays, self.azimuth[cols])
        return self.far_bound

    def far_bound_pairs(self, jj, bins):
        """:meth:`far_bounds` of the pairs (mask ``jj[i]``, bin ``bins[i]``), all at once (one compiled call).

        The same numbers as :meth:`far_bounds` pair by pair: the masks' windows
        (:func:`parallax_windows`) and their anchors' :meth:`_ray_bound` stacked.
        """
        keys = np.asarray(jj, dtype=np.int64) * self.n_az + np.asarray(bins, dtype=np.int64)
        keys = np.unique(keys[np.isnan(self.far_bound.reshape(-1)[keys])])  # not asked yet, ascending
        j, b = keys // self.n_az, keys % self.n_az
        if not len(j):
            return self.far_bound
        anchor = self._anchor[j]
        none = anchor < 0
        self.far_bound[j[none], b[none]] = -math.inf
        j, b, anchor = j[~none], b[~none], anchor[~none]
        if not len(j):
            return self.far_bound
        self._geometries(np.unique(j).tolist())
        for a in np.unique(anchor).tolist():
            self._ray_bound(a)
        self.far_bound[j, b] = _window_max_pairs(self._g, self._width, self._rays, j, anchor, self.azimuth[b])
        return self.far_bound

    def _ray_bound(self, a):
        """:func:`lunarnav.terrain.height_bound.ray_bounds` of anchor a for all its masks (kept)."""
        if not self._rays_done[a]:
            far = self.anchors[a]
            js = np.flatnonzero(self._anchor == a).tolist()
            H0 = min(R_MOON + self.heights[j] + self.option.height for j in js)
            tau = max(_angle(self.sites[j][2][:, 2], far.C_mn[:, 2]) for j in js) + _TAU_SLACK
            self._rays[a] = ray_bounds(
                self._height_blocks(),
                far.C_mn,
                self.n_az,
                far.range[0] / R_MOON,
                far.range[-1] / R_MOON,
                H0,
                tau,
            )
            self._rays_done[a] = True
        return self._rays[a]

    def _height_blocks(self):
        """The stack's :class:`~lunarnav.terrain.height_bound.HeightBlocks` the anchors' rays can reach."""
        if self._blocks is None:
            ups = np.stack([s[2][:, 2] / np.linalg.norm(s[2][:, 2]) for s in self.sites])
            c = ups.sum(axis=0)
            c /= np.linalg.norm(c)
            spread = max(_angle(u, c) for u in ups)
            reach = 2.0 * spread + max(f.range[-1] for f in self.anchors) / R_MOON + 0.01
            self._blocks = height_blocks(self.option.stack, c, reach)
        return self._blocks

    def _bins(self, cols):
        """The distinct bins of ``cols``, sorted (a mark per bin: samples read the same bins often)."""
        mark = np.zeros(self.n_az, dtype=bool)
        mark[np.asarray(cols, dtype=np.int64)] = True
        return np.flatnonzero(mark)

    def by_length(self, points, n):
        """The masks grouped by how many samples they serve (mask j: ``points[j]`` up to the next,
        the last up to ``n``): per length k, the samples (m, k) of its m masks and their frames (m, 3, 3).
        """
        if self._by_length is None:
            ends = np.append(points[1:], n)
            lengths = ends - points
            groups = []
            for k in np.unique(lengths).tolist():
                js = np.flatnonzero(lengths == k)
                groups.append((points[js][:, None] + np.arange(k), self._C[js]))
            self._by_length = groups
        return self._by_length

    def far_start(self):
        """(n_masks,) [m] each mask's first range sample beyond its near field (``inf``: none).

        A target at ground distance d reads mask j's profile past its near field exactly when
        ``d`` is beyond it (``searchsorted(range, d, "left") - 1 >= n_near(j)``).
        """
        if self._far_start is None:
            start = np.full(len(self.sites), math.inf)
            for j in range(len(self.sites)):
                rg = self.ranges(j)
                if len(rg) > self.n_near(j):
                    start[j] = rg[self.n_near(j)]
            self._far_start = start
        return self._far_start

    def n_near(self, j):
        """The number of mask j's near range samples."""
        return len(self._near_ranges(j))

    def _near_ranges(self, j):
        return self._grid[: self._nr[j]]

    def ranges(self, j):
        """Mask j's range samples [m] (its near ones, then the anchor's far ones beyond)."""
        a = self.sites[j][3]
        near = self._near_ranges(j)
        if a < 0:
            return near
        far = self.anchors[a].range
        return np.concatenate([near, far[int(np.searchsorted(far, near[-1], side="right")) :]])


class MaskPoint:
    """One cached mask of a track: a :class:`~lunarnav.terrain.horizon.HorizonMask` computed on demand.

    Its site, frame and bins are at hand; :meth:`at` (as ``HorizonMask.at``) computes only
    the columns it reads; ``horizon`` computes every bin, :meth:`full` the whole mask (not kept).
    """

    def __init__(self, columns, j, height, terrain_height, sources):
        self._cols = columns
        self._j = j
        self.lat, self.lon, self.C_mn = columns.sites[j][:3]
        self.height = height
        self.terrain_height = terrain_height
        self.azimuth = columns.azimuth
        self.sources = sources

    @property
    def observer_radius(self) -> float:
        return R_MOON + self.terrain_height + self.height

    @property
    def range(self) -> np.ndarray:
        return self._cols.ranges(self._j)

    @property
    def horizon(self) -> np.ndarray:
        """(n_az,) [rad] the horizon at infinity at every bin."""
        self._cols.ensure(self._j, np.arange(self._cols.n_az))
        return self._cols.horizon[self._j].copy()

    def full(self) -> HorizonMask:
        """The whole mask (every column, every range sample)."""
        el, reach = self._cols.compute(self._j, np.arange(self._cols.n_az))
        return HorizonMask(
            self.lat,
            self.lon,
            self.height,
            self.terrain_height,
            self.C_mn,
            self.azimuth,
            self.range,
            el,
            reach,
            self.sources,
        )

    @property
    def elevation(self) -> np.ndarray:
        return self.full().elevation

    @property
    def reach(self) -> np.ndarray:
        return self.full().reach

    def at(self, azimuth, rng=None):
        """:meth:`lunarnav.terrain.horizon.HorizonMask.at`, the same arithmetic, on the columns it reads."""
        i0, i1, w = azimuth_bins(azimuth, self.azimuth[0], len(self.azimuth))
        cols = np.concatenate([np.ravel(i0), np.ravel(i1)])
        if rng is None:
            self._cols.ensure(self._j, cols)
            m = self._cols.horizon[self._j]
            return (1.0 - w) * m[i0] + w * m[i1]
        rg = self.range
        k = np.searchsorted(rg, np.asarray(rng, float), side="left") - 1
        kk = np.clip(k, 0, len(rg) - 1)
        # a target within the near field reads the near profile (the whole mask's there)
        close = kk <= self._cols.n_near(self._j) - 1
        e0 = np.empty(np.shape(kk))
        e1 = np.empty(np.shape(kk))
        for part, profiles, ensure in (
            (close, self._cols.near_profiles, self._cols.ensure_near_many),
            (~close, self._cols.profiles, self._cols.ensure_many),
        ):
            if not np.any(part):
                continue
            ensure({self._j: np.concatenate([i0[part], i1[part]])}, profile=True)
            e0[part] = _profile_at(profiles[self._j], i0[part], kk[part])
            e1[part] = _profile_at(profiles[self._j], i1[part], kk[part])
        self._cols._drop()
        return np.where(k >= 0, (1.0 - w) * e0 + w * e1, -math.pi / 2)


def _profile_at(profiles, cols, kk):
    """``HorizonMask.at``'s ``fmax(elevation[i, min(kk, max(reach[i] - 1, 0))], -pi / 2)`` (kept columns)."""
    u = np.unique(cols)
    el = np.stack([profiles[int(c)][0] for c in u])
    reach = np.array([profiles[int(c)][1] for c in u], dtype=np.int64)
    p = np.searchsorted(u, cols)
    return np.fmax(el[p, np.minimum(kk, np.maximum(reach[p] - 1, 0))], -math.pi / 2)


@njit(cache=True)
def mask_points(u, spacing):
    """The samples of the mask points along unit vectors ``u`` (n, 3): the first, then each one
    at least ``spacing`` [m] of ground (arc on ``R_MOON``) from the previous mask point."""
    n = u.shape[0]
    out = np.empty(n, dtype=np.int64)
    out[0] = 0
    m = 1
    p = 0
    for k in range(1, n):
        c = u[k, 0] * u[p, 0] + u[k, 1] * u[p, 1] + u[k, 2] * u[p, 2]
        c = min(max(c, -1.0), 1.0)
        if R_MOON * math.acos(c) >= spacing:
            out[m] = k
            m += 1
            p = k
    return out[:m].copy()


def track_masks(option: TerrainOption, track, C_mn, n_azimuth=N_AZIMUTH) -> TrackMasks:
    """Masks along ``track`` every ``option.spacing`` of ground, in the frames ``C_mn`` (n, 3, 3).

    Only the mask points, their anchors and frames are set here; the rays are computed when
    :func:`blocked` (or a mask's ``horizon``, ``at``, ``full``) asks for them.
    """
    u = np.asarray(track.r_m, float)
    u = np.ascontiguousarray(u / np.linalg.norm(u, axis=-1, keepdims=True))
    points = mask_points(u, float(option.spacing))
    sites, anchors = [], []
    anchor = 0
    lats, lons = lat_lon(u[points])
    cov, heights, _ = option.stack.evaluate(unit_vector(lats, lons))  # each point's as stack.height
    if not cov.all():
        j = int(np.flatnonzero(~cov)[0])
        option.stack.height(float(lats[j]), float(lons[j]), WHERE)  # says which point, and raises
    heights = heights.tolist()
    for j, k in enumerate(points.tolist()):
        lat, lon = float(lats[j]), float(lons[j])
        C = np.asarray(C_mn[k], float)
        if option.r_near is None:
            sites.append((lat, lon, C, -1, math.inf))
            continue
        ground = 0.0 if not anchors else R_MOON * np.arccos(np.clip(u[k] @ u[anchor], -1.0, 1.0))
        if not anchors or ground >= option.far_spacing:
            anchor, ground = k, 0.0
            anchors.append(
                FarRays(
                    option.stack,
                    lat,
                    lon,
                    option.height,
                    option.r_near,
                    C_mn=C,
                    n_azimuth=n_azimuth,
                    where=WHERE,
                    h_site=heights[j],
                )
            )
        # the near field reaches past everything the anchor's far field leaves out
        sites.append((lat, lon, C, len(anchors) - 1, option.r_near + ground))
    cols = _Columns(option, sites, anchors, n_azimuth, heights)
    masks = tuple(MaskPoint(cols, j, option.height, h, cols.sources) for j, h in enumerate(heights))
    index = np.searchsorted(points, np.arange(len(u)), side="right") - 1
    return TrackMasks(masks, index, points, cols)


def blocked(tm: TrackMasks, option: TerrainOption, kind, r_src_m, ground_distance=None, margin=0.0):
    """Where the terrain hides a source along the track: bool (n,).

    ``r_src_m`` (n, 3) [m] Moon-fixed source positions; ``ground_distance`` (n,) [m] for a
    surface source (a beacon): tested against the terrain in front of it; ``margin`` [rad]
    the source's elevation mask taken above the skyline.
    """
    r_src_m = np.asarray(r_src_m, float)
    if kind == "beacon":  # the mast stands on the terrain, not on the sphere
        norm = np.linalg.norm(r_src_m[:1], axis=-1)
        cov, h, _ = option.stack.evaluate(r_src_m[:1] / norm[:, None])
        if not cov[0]:
            raise ConfigError(f"{WHERE}: no terrain source covers the beacon")
        r_src_m = r_src_m * ((norm[0] + h[0]) / norm[0])
    disc = option.disc if kind in _RADII else "centre"
    if ground_distance is None:  # a source at infinity: every sample against its mask's horizon at once
        az, el, dist = _source_angles(tm, r_src_m)
        radius = apparent_radius(_RADII[kind], dist) if kind in _RADII else 0.0
        return _below_horizon(tm, az, el - margin, disc, radius)
    # a surface source: against each mask's terrain in front of it, every sample at once first
    cols = tm.columns
    az, el, reach = _source_angles(tm, r_src_m)
    radius = apparent_radius(_RADII[kind], reach) if kind in _RADII else np.zeros(len(az))
    dist = np.asarray(ground_distance, float)
    # beyond the near field the profile is the running maximum from the near horizon on
    # (merge_far): at least the near horizon, at most it and the far bound (far_bounds).
    # Below the one (the same interpolation, rounding monotonically) the source is
    # blocked, above the other not, the same flags as against the whole profile
    top = el - margin + (radius if disc == "limb" else 0.0)
    i0, i1, w = azimuth_bins(az, cols.azimuth[0], cols.n_az)
    far = dist > cols.far_start()[tm.index]  # beyond mask j's last near range sample
    out = np.zeros(len(tm.index), dtype=bool)
    known = np.zeros(len(az), dtype=bool)
    if far.any():
        jf, a0, a1, wf = tm.index[far], i0[far], i1[far], w[far]
        cols.ensure_near_pairs(np.concatenate([jf, jf]), np.concatenate([a0, a1]))
        h = cols.near_horizon
        low = top[far] < (1.0 - wf) * h[jf, a0] + wf * h[jf, a1]
        high = np.zeros(len(low), dtype=bool)
        if not low.all():
            r = ~low
            U = cols.far_bound_pairs(np.concatenate([jf[r], jf[r]]), np.concatenate([a0[r], a1[r]]))
            hb0 = np.maximum(h[jf[r], a0[r]], U[jf[r], a0[r]])
            hb1 = np.maximum(h[jf[r], a1[r]], U[jf[r], a1[r]])
            high[r] = top[far][r] >= (1.0 - wf[r]) * hb0 + wf[r] * hb1
        out[far] = low
        known[far] = low | high
    cols._drop()
    keep = ~known
    for j, sel in tm.slices():  # the rest against each mask's whole profile
        k = keep[sel]
        if not k.any():
            continue
        ks = np.flatnonzero(k) + sel.start
        out[ks] = blocked_by_terrain(
            tm.masks[j], az[ks], el[ks] - margin, disc=disc, radius=radius[ks], distance=dist[ks]
        )
    return out


def _source_angles(tm, r_src_m):
    """Azimuth, elevation (:func:`_angles`) and distance [m] of the source at ``r_src_m`` (n, 3) from
    each sample's mask observer; the last source's kept (the Sun's three tests read the same)."""
    cols = tm.columns
    last = cols._last_source
    if last is not None and last[0].shape == r_src_m.shape and np.array_equal(last[0], r_src_m):
        return last[1:]
    d = r_src_m - tm.observers[tm.index]
    az, el = _angles(tm, d)
    dist = np.linalg.norm(d, axis=-1)
    cols._last_source = (r_src_m.copy(), az, el, dist)
    return az, el, dist


def _angles(tm, d):
    """Azimuth [0, 2 pi) and elevation [rad] of directions ``d`` (n, 3), each sample in its mask's
    frame (:func:`lunarnav.terrain.visibility.angles` on each mask's samples)."""
    e = np.empty_like(d)
    # the masks serving as many samples k stacked: matmul multiplies each (k, 3) by its (3, 3)
    # as the product of the two alone (the same call per matrix of the stack)
    for rows, C in tm.columns.by_length(tm.points, len(tm.index)):
        e[rows] = np.matmul(d[rows], C)
    az = np.mod(np.arctan2(e[:, 0], e[:, 1]), 2.0 * np.pi)
    el = np.arctan2(e[:, 2], np.hypot(e[:, 0], e[:, 1]))
    return az, el


def _per_mask(index, keep, i0, i1):
    """{j: the bins ``i0`` then ``i1`` of the samples ``keep`` mask j serves} (``index`` non-decreasing)."""
    idx = np.flatnonzero(keep)
    if not len(idx):
        return {}
    js = index[idx]
    cut = np.flatnonzero(np.diff(js)) + 1
    starts = np.concatenate([[0], cut])
    ends = np.concatenate([cut, [len(idx)]])
    spans = zip(starts.tolist(), ends.tolist())
    return {int(js[a]): np.concatenate([i0[idx[a:b]], i1[idx[a:b]]]) for a, b in spans}


def _below_horizon(tm, azimuth, elevation, disc, radius):
    """:func:`lunarnav.terrain.visibility.blocked_by_terrain` at infinity, each sample against its
    own mask's horizon (:meth:`lunarnav.terrain.horizon.HorizonMask.at`, the same interpolation)."""
    if disc not in DISCS:
        raise ValueError(f"terrain.disc: must be one of {', '.join(DISCS)}, got {disc!r}")
    a0 = tm.masks[0].azimuth[0]
    n = tm.columns.n_az
    i0, i1, w = azimuth_bins(azimuth, a0, n)
    top = np.asarray(elevation, float) + (np.asarray(radius, float) if disc == "limb" else 0.0)
    # the near fields first: below their skyline a source is below the whole mask's (never
    # lower, and (1 - w) a + w b rounds monotonically in a and b), the same flag bit for bit
    cols = tm.columns
    cols.ensure_near_pairs(np.concatenate([tm.index, tm.index]), np.concatenate([i0, i1]))
    h = cols.near_horizon
    below = top < (1.0 - w) * h[tm.index, i0] + w * h[tm.index, i1]
    # above the far terrain's bound and the near skyline a source is above the whole mask
    # (merge_far's far values never exceed the band points' elevations seen from the mask's
    # observer, :func:`far_bounds`; the same monotone rounding), not blocked: no far rays
    rest = ~below
    U = cols.far_bound_pairs(
        np.concatenate([tm.index[rest], tm.index[rest]]), np.concatenate([i0[rest], i1[rest]])
    )
    ir, a0, a1 = tm.index[rest], i0[rest], i1[rest]
    hb0 = np.maximum(h[ir, a0], U[ir, a0])
    hb1 = np.maximum(h[ir, a1], U[ir, a1])
    rest[rest] = ~(top[rest] >= (1.0 - w[rest]) * hb0 + w[rest] * hb1)
    # the rest against the whole masks, only the bins those samples read
    cols.ensure_many(_per_mask(tm.index, rest, i0, i1))
    cols._drop()
    h = cols.horizon
    below[rest] = (
        top[rest] < (1.0 - w[rest]) * h[tm.index[rest], i0[rest]] + w[rest] * h[tm.index[rest], i1[rest]]
    )
    return below


def sunlit(tm: TrackMasks, option: TerrainOption, r_sun_m):
    """Where the Sun is above the terrain's skyline along the track, per disc test: dict disc -> bool (n,).

    ``"centre"``: the Sun's centre above the mask; ``"limb"``: its upper limb (any part of
    the disc) above it (:func:`lunarnav.terrain.visibility.blocked_by_terrain`); no elevation
    mask is taken above the skyline. ``r_sun_m`` (n, 3) [m] Moon-fixed.
    """
    return {d: ~blocked(tm, replace(option, disc=d), "sun", r_sun_m) for d in DISCS}

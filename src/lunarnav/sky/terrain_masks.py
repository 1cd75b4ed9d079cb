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

Per source, :func:`blocked` says where the terrain hides it: the Earth, the Sun, DSN
stations and relay satellites are tested against the mask at infinity (a relay a few
thousand km away is beyond any 300-km ray), the disc of the Earth and the Sun by their
centre or limb (apparent radius ``asin(R_body / range)``), a beacon against the terrain in
front of it at its own ground distance (the running maximum against range), its mast
standing on the DEM (the smooth radio-horizon test of :mod:`lunarnav.sky.geometry` still
applies on top). :func:`sunlit` says where the Sun's centre and its upper limb are above
the skyline (no elevation mask): the sunlit fraction of a track. With
``sky.terrain: none`` none of this runs and the sky is the smooth sphere's, bit for bit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from lunarnav.core.constants import R_EARTH, R_MOON, R_SUN
from lunarnav.core.errors import ConfigError
from lunarnav.core.jit import njit
from lunarnav.terrain.farfield import FAR_SPACING, R_NEAR, combine, far_field, near_field
from lunarnav.terrain.grid import lat_lon
from lunarnav.terrain.horizon import horizon_mask
from lunarnav.terrain.visibility import DISCS, angles, apparent_radius, blocked_by_terrain

__all__ = ["TerrainOption", "TrackMasks", "track_masks", "blocked", "sunlit"]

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
    """The cached masks of a track and, per sample, the index of the mask it uses."""

    masks: tuple  # of lunarnav.terrain.horizon.HorizonMask
    index: np.ndarray  # (n,) int, non-decreasing: mask j serves the samples points[j]:points[j + 1]
    points: np.ndarray  # (n_masks,) int, the sample of each mask point

    @functools.cached_property
    def observers(self) -> np.ndarray:
        """(n_masks, 3) [m] every mask's Moon-fixed observer position."""
        return np.stack([m.C_mn[:, 2] * m.observer_radius for m in self.masks])

    @functools.cached_property
    def horizons(self) -> np.ndarray:
        """(n_masks, n_az) [rad] every mask's horizon at infinity (all on the same azimuth bins)."""
        az = self.masks[0].azimuth
        if any(len(m.azimuth) != len(az) or m.azimuth[0] != az[0] for m in self.masks):
            raise ValueError("TrackMasks: masks on different azimuth bins")
        return np.stack([m.horizon for m in self.masks])

    def slices(self):
        """``(j, slice)`` of the samples each mask serves (contiguous: ``index`` is non-decreasing)."""
        return self._slices

    @functools.cached_property
    def _slices(self):
        ends = np.append(self.points[1:], len(self.index))
        return [(j, slice(int(a), int(b))) for j, (a, b) in enumerate(zip(self.points, ends))]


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


def track_masks(option: TerrainOption, track, C_mn) -> TrackMasks:
    """Masks along ``track`` every ``option.spacing`` of ground, in the frames ``C_mn`` (n, 3, 3)."""
    u = np.asarray(track.r_m, float)
    u = np.ascontiguousarray(u / np.linalg.norm(u, axis=-1, keepdims=True))
    points = mask_points(u, float(option.spacing))
    masks = []
    far, anchor = None, 0
    for k in points:
        lat, lon = lat_lon(u[k])
        if option.r_near is None:
            masks.append(
                horizon_mask(option.stack, float(lat), float(lon), option.height, C_mn=C_mn[k], where=WHERE)
            )
            continue
        ground = 0.0 if far is None else R_MOON * np.arccos(np.clip(u[k] @ u[anchor], -1.0, 1.0))
        if far is None or ground >= option.far_spacing:
            anchor, ground = k, 0.0
            far = far_field(
                option.stack, float(lat), float(lon), option.height, option.r_near, C_mn=C_mn[k], where=WHERE
            )
        # the near field reaches past everything the anchor's far field leaves out
        near = near_field(
            option.stack,
            float(lat),
            float(lon),
            option.height,
            option.r_near + ground,
            C_mn=C_mn[k],
            where=WHERE,
        )
        masks.append(combine(near, far))
    index = np.searchsorted(points, np.arange(len(u)), side="right") - 1
    return TrackMasks(tuple(masks), index, points)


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
        d = r_src_m - tm.observers[tm.index]
        az, el = _angles(tm, d)
        radius = apparent_radius(_RADII[kind], np.linalg.norm(d, axis=-1)) if kind in _RADII else 0.0
        return _below_horizon(tm, az, el - margin, disc, radius)
    out = np.zeros(len(tm.index), dtype=bool)
    for j, sel in tm.slices():  # a surface source: against each mask's terrain in front of it
        m = tm.masks[j]
        d = r_src_m[sel] - m.C_mn[:, 2] * m.observer_radius
        az, el = angles(m, d)
        radius = apparent_radius(_RADII[kind], np.linalg.norm(d, axis=-1)) if kind in _RADII else 0.0
        dist = np.asarray(ground_distance, float)[sel]
        out[sel] = blocked_by_terrain(m, az, el - margin, disc=disc, radius=radius, distance=dist)
    return out


def _angles(tm, d):
    """Azimuth [0, 2 pi) and elevation [rad] of directions ``d`` (n, 3), each sample in its mask's
    frame (:func:`lunarnav.terrain.visibility.angles` on each mask's samples)."""
    e = np.empty_like(d)
    for j, sel in tm.slices():
        e[sel] = d[sel] @ tm.masks[j].C_mn
    az = np.mod(np.arctan2(e[:, 0], e[:, 1]), 2.0 * np.pi)
    el = np.arctan2(e[:, 2], np.hypot(e[:, 0], e[:, 1]))
    return az, el


def _below_horizon(tm, azimuth, elevation, disc, radius):
    """:func:`lunarnav.terrain.visibility.blocked_by_terrain` at infinity, each sample against its
    own mask's horizon (:meth:`lunarnav.terrain.horizon.HorizonMask.at`, the same interpolation)."""
    if disc not in DISCS:
        raise ValueError(f"terrain.disc: must be one of {', '.join(DISCS)}, got {disc!r}")
    a0 = tm.masks[0].azimuth[0]
    n = tm.horizons.shape[1]
    f = np.mod(azimuth - a0, 2.0 * math.pi) / (2.0 * math.pi / n)
    i0 = np.floor(f).astype(np.int64) % n
    i1 = (i0 + 1) % n
    w = f - np.floor(f)
    skyline = (1.0 - w) * tm.horizons[tm.index, i0] + w * tm.horizons[tm.index, i1]
    top = np.asarray(elevation, float) + (np.asarray(radius, float) if disc == "limb" else 0.0)
    return top < skyline


def sunlit(tm: TrackMasks, option: TerrainOption, r_sun_m):
    """Where the Sun is above the terrain's skyline along the track, per disc test: dict disc -> bool (n,).

    ``"centre"``: the Sun's centre above the mask; ``"limb"``: its upper limb (any part of
    the disc) above it (:func:`lunarnav.terrain.visibility.blocked_by_terrain`); no elevation
    mask is taken above the skyline. ``r_sun_m`` (n, 3) [m] Moon-fixed.
    """
    return {d: ~blocked(tm, replace(option, disc=d), "sun", r_sun_m) for d in DISCS}

"""Horizon masks: the terrain's elevation angle seen from a site, per azimuth and against range.

Exact spherical curvature: a terrain point at arc length s (central angle theta = s / R on
the sphere R = ``R_MOON``) and height h, seen from an observer at radius ``H0 = R + h_site +
height``, has the elevation ``atan2((R + h) cos theta - H0, (R + h) sin theta)``
(``docs/physics.md``, terrain). On a smooth sphere of height h the maximum over theta is the
dip ``-acos((R + h) / H0)``. The mask is the running maximum along each azimuth: at range
index k it is the highest terrain angle closer than ``range[k]``, so a surface target
(a beacon, another rover) is tested against the terrain in front of it, a body at infinity
against the whole ray. The fine sources answer near, the coarse far (the stack's priority);
rays go out to ``max_range`` (default 300 km) or to the end of the stack's coverage.

Range samples: ``step_min`` (half the finest cell) while ``growth * s`` is smaller, then
``growth * s`` (1 %) up to ``step_max`` (half the coarsest cell); one ray per azimuth bin
at its centre (720 bins: 0.5 deg). The compiled rays are in
:mod:`lunarnav.terrain._horizon_kernel`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from lunarnav.core import frames
from lunarnav.core.constants import DEG, R_MOON
from lunarnav.terrain._horizon_kernel import horizon_rays

__all__ = ["HorizonMask", "horizon_mask", "range_samples", "range_grid", "N_AZIMUTH", "MAX_RANGE"]

#: Default azimuth bins (0.5 deg) and the reach of the rays [m].
N_AZIMUTH = 720
MAX_RANGE = 300e3


def range_samples(step_min, step_max, growth, max_range, min_range=0.0):
    """Arc lengths [m] from ``s_0 = min_range + step_min`` to ``max_range``.

    ``s_{k+1} = s_k + clip(growth s_k, step_min, step_max)``.
    """
    s = min_range + step_min
    out = [s]
    while s < max_range:
        s += min(max(growth * s, step_min), step_max)
        out.append(min(s, max_range))
    return np.array(out)


def range_grid(stack, *, step_min=None, step_max=None, growth=0.01, max_range=MAX_RANGE):
    """The default range samples [m] of a stack's masks (:func:`range_samples` from 0).

    ``step_min`` half the finest cell, ``step_max`` half the coarsest (at least ``step_min``).
    """
    step_min = 0.5 * stack.finest_cell if step_min is None else float(step_min)
    step_max = max(0.5 * stack.coarsest_cell, step_min) if step_max is None else float(step_max)
    return _range_grid(step_min, step_max, float(growth), float(max_range))


@functools.lru_cache(maxsize=16)
def _range_grid(step_min, step_max, growth, max_range):
    out = range_samples(step_min, step_max, growth, max_range)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class HorizonMask:
    """The terrain's elevation angle seen from a site (SI), in the site's local frame ``C_mn``.

    ``elevation[i, k]`` is the running maximum along azimuth ``azimuth[i]`` (from the frame's
    north axis, clockwise) up to arc length ``range[k]``; NaN beyond ``reach[i]`` samples (no
    source covers the ray further).
    """

    lat: float  # rad
    lon: float  # rad
    height: float  # m, observer above the terrain
    terrain_height: float  # m above R_MOON at the site
    C_mn: np.ndarray  # (3, 3), columns east, north, up in m
    azimuth: np.ndarray  # (n_az,) rad, bin centres
    range: np.ndarray  # (n_r,) m, arc length on R_MOON
    elevation: np.ndarray  # (n_az, n_r) rad
    reach: np.ndarray  # (n_az,) int
    sources: str

    @property
    def observer_radius(self) -> float:
        return R_MOON + self.terrain_height + self.height

    @property
    def horizon(self) -> np.ndarray:
        """(n_az,) [rad] the mask at the farthest covered range (the horizon for a body at infinity)."""
        idx = np.maximum(self.reach - 1, 0)
        return self.elevation[np.arange(len(idx)), idx]

    @property
    def reached(self) -> np.ndarray:
        """(n_az,) [m] the farthest range each ray reached."""
        return np.where(self.reach > 0, self.range[np.maximum(self.reach - 1, 0)], 0.0)

    def at(self, azimuth, rng=None):
        """The mask [rad] at azimuths (linear between bin centres, periodic) and, optionally, ranges [m].

        ``rng`` None: the horizon at infinity. Otherwise the running maximum over the samples
        strictly closer than ``rng`` (the terrain in front of a surface target); -pi/2 when
        there is none.
        """
        i0, i1, w = azimuth_bins(azimuth, self.azimuth[0], len(self.azimuth))
        if rng is None:
            m = self.horizon
            return (1.0 - w) * m[i0] + w * m[i1]
        k = np.searchsorted(self.range, np.asarray(rng, float), side="left") - 1
        kk = np.clip(k, 0, len(self.range) - 1)
        e0 = np.fmax(self.elevation[i0, np.minimum(kk, np.maximum(self.reach[i0] - 1, 0))], -math.pi / 2)
        e1 = np.fmax(self.elevation[i1, np.minimum(kk, np.maximum(self.reach[i1] - 1, 0))], -math.pi / 2)
        return np.where(k >= 0, (1.0 - w) * e0 + w * e1, -math.pi / 2)


def azimuth_bins(azimuth, a0, n):
    """The two of ``n`` periodic azimuth bins (centres ``a0 + i 2 pi / n``) around each azimuth.

    Returns ``(i0, i1, w)``: the bin at or below (int64), the next one (periodic) and the
    weight of ``i1`` in the linear interpolation between their centres. The one home of the
    masks' azimuth interpolation (:meth:`HorizonMask.at`, the track masks of
    :mod:`lunarnav.sky.terrain_masks`).
    """
    f = np.mod(np.asarray(azimuth, float) - a0, 2.0 * math.pi) / (2.0 * math.pi / n)
    i0 = np.floor(f).astype(np.int64) % n
    i1 = (i0 + 1) % n
    w = f - np.floor(f)
    return i0, i1, w


def horizon_mask(
    stack,
    lat,
    lon,
    height=2.0,
    *,
    n_azimuth=N_AZIMUTH,
    max_range=MAX_RANGE,
    step_min=None,
    step_max=None,
    growth=0.01,
    C_mn=None,
    min_range=0.0,
    where="terrain.site",
) -> HorizonMask:
    """The horizon mask of a site (lat, lon [rad], ``height`` [m] above the terrain) on a stack.

    ``C_mn`` (3, 3) is the local frame of the azimuths (default true east/north/up); a site
    no source covers is refused in one line. ``min_range`` [m] > 0 ignores the terrain
    nearer than that (the far-field mask: where a coarse grid cannot resolve the near one).
    """
    h_site, _ = stack.height(lat, lon, where)
    C = frames.C_mn(lat, lon) if C_mn is None else np.asarray(C_mn, float)
    step_min = 0.5 * stack.finest_cell if step_min is None else float(step_min)
    step_max = max(0.5 * stack.coarsest_cell, step_min) if step_max is None else float(step_max)
    rng = range_samples(step_min, step_max, growth, max_range, min_range)
    az = (np.arange(n_azimuth) + 0.5) * (2.0 * math.pi / n_azimuth)
    H0 = R_MOON + h_site + height
    u0 = np.ascontiguousarray(C[:, 2])
    el, reach = horizon_rays(
        u0, np.ascontiguousarray(C[:, 0]), np.ascontiguousarray(C[:, 1]), H0, az, rng, *stack.packed
    )
    return HorizonMask(float(lat), float(lon), float(height), h_site, C, az, rng, el, reach, stack.describe())


def describe_site(lat, lon):
    """``"85.8750 S 2.3750 E"`` of a site [rad]."""
    return f"{abs(lat) / DEG:.4f} {'S' if lat < 0 else 'N'} {(lon / DEG) % 360:.4f} E"

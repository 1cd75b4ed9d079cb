"""DEM height (:mod:`lunarnav.aiding.models.rover`; terrain-referenced, zero clearance): the rover
stands on the ground, so its navigated height against the DEM's height under the navigated
position is a measurement of zero. The truth is the ground the track drives (its case's ``z``
axis is the surface normal ``n``: :func:`lunarnav.core.tracks.make_track`, a draped track's
relief or the smooth sphere); the filter's DEM near the true position is the tangent plane
there, so the row is ``N . dr`` with ``N = n / (n . u)`` (:func:`dem_normal`), in east, north,
up ``(-g_E, -g_N, +1)`` for the gradient ``g`` (``dr = r_nav - r``: a navigated position above
the ground reads high). It constrains the vertical and, through the gradient, the horizontal
along the gradient only: with the height known (the surface mode's prior at the start),
``sigma = sigma_h / tan(slope)`` along it and nothing across it; on a flat floor the vertical only
(the surface-held case). After the first step a surface-held draped track is held to the ground
(docs/physics.md#surface-mode-terrain), ``N . dr = 0``: the row then adds nothing. The DEM's own
error is the noise, ``sigma_h^2 = dem_sigma^2 + (tan(slope) dem_cell)^2 / 12``: the product's
stated vertical accuracy and the height change over a uniform position error within one cell
(U: a modelling choice). ``dem_sigma`` 10 m (U: the LOLA radial accuracy issue 27 quotes, Smith
et al. 2010 GRL 37 L18204 and 2017 Icarus 283 not read here; the shipped grids' README states
no vertical accuracy and warns that the derived 40-m/200-m grids are offset by up to 140 m and
registered to +-200 m, a bias this white model does not hold); ``dem_cell`` the cell of the
finest DEM under a draped track (0 on the smooth sphere); every ``dem_interval`` 60 s (U: a DEM
error is correlated over its cells and a rover at 0.35 m/s crosses a 40-m cell in about two
minutes, so updates closer than a cell average one cell's error as if independent --
optimistic, said so). The curvature of the DEM over the navigation error is neglected (exact on
a plane).
"""

import numpy as np

from lunarnav.aiding.models.sensors._spec import Kind, Sensor, Setting, no_extra

__all__ = ["SENSOR", "dem_noise", "dem_normal"]


def dem_normal(track):
    """``N = n / (n . u)`` (n, 3), inertial: the ground's normal ``n`` (the case's ``z`` axis,
    :func:`lunarnav.core.tracks.make_track`) scaled to unit vertical, ``u = r / |r|``; in east,
    north, up ``(-g_E, -g_N, 1)`` with ``g`` the ground's gradient [m/m] (module docstring)."""
    z = track.C_ib[:, :, 2]
    u = track.r_i / np.linalg.norm(track.r_i, axis=1, keepdims=True)
    return z / np.sum(z * u, axis=1, keepdims=True)


def dem_noise(sensors, N):
    """1-sigma [m] of a DEM height where the DEM's normal is ``N`` (..., 3) (:func:`dem_normal`,
    any frame): ``sqrt(dem_sigma^2 + tan(slope)^2 dem_cell^2 / 12)``, ``|N|^2 = 1 + tan(slope)^2``
    (module docstring)."""
    tan2 = np.maximum(np.sum(N * N, axis=-1) - 1.0, 0.0)
    return np.sqrt(sensors.dem_sigma**2 + tan2 * sensors.dem_cell**2 / 12.0)


def _rows(ctx):
    k = ctx.steps(ctx.sensors.dem_interval, "dem")
    N = dem_normal(ctx.track)[k]
    hn = np.zeros((k.size, 9))
    hn[:, 0:3] = N
    ctx.add(k, "dem_height", hn, *no_extra(k.size, ctx.K), dem_noise(ctx.sensors, N))


def _row_parameters(track, sched, k, axis):
    """The ground at the true position and the DEM's normal ``N`` there."""
    return track.r_i[k], dem_normal(track)[k]


SENSOR = Sensor(
    name="dem",
    kinds=(Kind("dem_height", 19, "m", "terrain_height"),),
    settings=(
        Setting("dem_sigma", 10.0, "[m] the DEM's stated vertical accuracy", "positive", "m"),
        Setting("dem_interval", 60.0, "[s]"),
        Setting("dem_cell", 0.0, "[m] the DEM's cell under the track (0: the smooth sphere)", "nonnegative"),
    ),
    config=(("dem_sigma_m", "dem_sigma", float), ("dem_interval_s", "dem_interval", float)),
    derived=("dem_cell",),
    interval="dem_interval",
    rows=_rows,
    row_parameters=_row_parameters,
)

"""Sun-sensor heading (:mod:`lunarnav.aiding.models.rover`).

While the Sun is above ``sun_mask`` (and below ``sun_max_elevation``: at the zenith the Sun's
azimuth fixes no heading; with terrain, ``sun_visible`` -- the Sun above the terrain's skyline
plus ``sun_mask``, :func:`sun_usable` -- replaces the smooth sphere's ``elevation >=
sun_mask``: the Sun behind a ridge gives no fix); heading error ``= (C_ni psi)_up``, noise
``sigma_sun / cos(elevation)`` (U: the Sun's azimuth error grows as the Sun climbs); 1.5 deg
(V: MER Pancam Sun heading, Maimone, Cheng & Matthies 2007), down to 0.1 deg for a dedicated
Sun sensor; every 600 s (U: a Sun-sensor look per leg of driving); 85 deg the highest Sun (U).
The Sun's elevation along the track is the study's to supply (``sun_elevation``, from the
ephemeris; None: no Sun sensor updates).
"""

import numpy as np

from lunarnav.aiding.models.sensors._spec import Kind, Sensor, Setting, no_extra
from lunarnav.core.constants import DEG

__all__ = ["SENSOR", "sun_usable"]


def sun_usable(sensors, k):
    """Where a Sun fix is possible at samples ``k``: bool (len(k),).

    The Sun below ``sun_max_elevation`` and, on the smooth sphere (``sun_visible`` None),
    above ``sun_mask``; with terrain, not hidden by it (``sun_visible``: the skyline plus
    ``sun_mask``). Needs ``sun_elevation``.
    """
    el = np.asarray(sensors.sun_elevation, float)[k]
    if sensors.sun_visible is None:
        up = el >= sensors.sun_mask
    else:
        vis = np.asarray(sensors.sun_visible, bool)
        if vis.shape != np.shape(sensors.sun_elevation):
            shape = np.shape(sensors.sun_elevation)
            raise ValueError(f"rover sun_visible: must have shape {shape}, got {vis.shape}")
        up = vis[k]
    return up & (el <= sensors.sun_max_elevation)


def _rows(ctx):
    s = ctx.sensors
    if s.sun_elevation is None:
        return
    el = np.asarray(s.sun_elevation, float)
    if el.shape != (ctx.n,):
        raise ValueError(f"rover sun_elevation: must have shape ({ctx.n},), got {el.shape}")
    k = ctx.steps(s.sun_interval, "sun")
    k = k[sun_usable(s, k)]
    C_ni = ctx.level_frame(k)  # true local level (east, north, up) <- inertial
    hn = np.zeros((k.size, 9))
    hn[:, 6:9] = C_ni[:, 2, :]  # heading error = up component of the attitude error
    ctx.add(k, "sun_heading", hn, *no_extra(k.size, ctx.K), s.sun_sigma / np.cos(el[k]))


def _row_parameters(track, sched, k, axis):
    """``rs, vs`` the north and up of the true local level (inertial)."""
    C_ni = track.C_nb[k] @ np.swapaxes(track.C_ib[k], -1, -2)  # rows e, n, u
    return C_ni[:, 1, :], C_ni[:, 2, :]


SENSOR = Sensor(
    name="sun",
    kinds=(Kind("sun_heading", 15, "rad", "level_heading"),),
    settings=(
        Setting("sun_sigma", 1.5 * DEG, "[rad]"),
        Setting("sun_interval", 600.0, "[s]"),
        Setting("sun_mask", 0.0, "[rad]"),
        Setting("sun_max_elevation", 85.0 * DEG, "[rad]"),
        Setting(
            "sun_elevation",
            None,
            "(n_time,) [rad] or None: the Sun's elevation at the rover along the track (e.g. from "
            ":func:`lunarnav.sky.geometry.body_states`); None: no Sun sensor updates",
        ),
        Setting(
            "sun_visible",
            None,
            "(n_time,) bool or None: where the terrain does not hide the Sun, its skyline plus "
            "``sun_mask`` (:func:`lunarnav.sky.terrain_masks.blocked`); None: the smooth sphere",
        ),
    ),
    config=(
        ("sun_sigma_deg", "sun_sigma", lambda x: float(x) * DEG),
        ("sun_interval_s", "sun_interval", float),
        ("sun_mask_deg", "sun_mask", lambda x: float(x) * DEG),
    ),
    derived=("sun_elevation", "sun_visible"),
    interval="sun_interval",
    rows=_rows,
    row_parameters=_row_parameters,
)

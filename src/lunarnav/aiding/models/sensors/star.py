"""Star-tracker attitude (:mod:`lunarnav.aiding.models.rover`): three inertial axes of ``psi``,
5 arcsec (U: "arcsecond class" trackers quote 1-10 arcsec cross-boresight), every 10 s,
boresight at the zenith, not used while the Sun is within ``star_sun_exclusion`` (30 deg, U)
of the boresight (the Sun's elevation: ``sun_elevation``, the Sun sensor's setting)."""

import math

import numpy as np

from lunarnav.aiding.models.sensors._spec import Kind, Sensor, Setting, no_extra
from lunarnav.core.constants import DEG

__all__ = ["SENSOR"]


def _rows(ctx):
    s = ctx.sensors
    k = ctx.steps(s.star_interval, "star")
    if s.sun_elevation is not None:
        el = np.asarray(s.sun_elevation, float)
        k = k[(0.5 * math.pi - el[k]) > s.star_sun_exclusion]  # Sun off the boresight
    for axis in range(3):
        hn = np.zeros((k.size, 9))
        hn[:, 6 + axis] = 1.0
        ctx.add(k, "star_attitude", hn, *no_extra(k.size, ctx.K), s.star_sigma, axis)


def _row_parameters(track, sched, k, axis):
    """``rs = C_bi p`` and ``vs = q`` with ``p, q`` inertial axes, ``p x q = e_axis``."""
    eye = np.eye(3)
    p, q = eye[(axis + 1) % 3], eye[(axis + 2) % 3]  # p x q = e_a
    return np.einsum("nji,nj->ni", track.C_ib[k], p), q  # C_true^T p


SENSOR = Sensor(
    name="star",
    kinds=(Kind("star_attitude", 16, "rad", "attitude_component"),),
    settings=(
        Setting("star_sigma", 5.0 * DEG / 3600.0, "[rad]"),
        Setting("star_interval", 10.0, "[s]"),
        Setting("star_sun_exclusion", 30.0 * DEG, "[rad]"),
    ),
    config=(
        ("star_sigma_arcsec", "star_sigma", lambda x: float(x) * DEG / 3600.0),
        ("star_sun_exclusion_deg", "star_sun_exclusion", lambda x: float(x) * DEG),
    ),
    derived=("sun_elevation",),
    interval="star_interval",
    rows=_rows,
    row_parameters=_row_parameters,
)

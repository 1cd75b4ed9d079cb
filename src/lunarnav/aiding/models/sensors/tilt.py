"""Tilt (a dual-axis inclinometer) while stopped (:mod:`lunarnav.aiding.models.rover`).

At rest the inclinometer's proof masses see gravity alone, so it measures the body's roll and
pitch against the local vertical: the level-frame east and north components of the attitude
error, ``(C_ni psi)_E`` and ``(C_ni psi)_N`` (``C_ni`` the true local level, east, north, up),
one row each -- the Sun heading's ``(C_ni psi)_U`` is the third component. A white error
``tilt_sigma`` per reading and axis, 0.01 deg (V: Murata's SCA121T dual-axis inclinometer
modules, data sheet doc. 82 1274 00 rev. A, quote 0.0025 deg resolution at 10 Hz bandwidth; U:
0.01 deg as the white error of one reading, its offset and temperature drift not modelled -- a
bias the white model does not hold, optimistic over many readings, said so), every
``tilt_interval`` 10 s at rest (U; no configuration key, as the star tracker's, so checked at
planning only where the tilt flies; the rover's own acceleration while driving, ~0.01 m/s^2 on
1.62 m/s^2, would bend the measured vertical by ~0.4 deg, so no rows while moving). The plumb
line is taken as the track's local up: the Moon's centrifugal term, ``w^2 R / g`` ~ 8e-6 rad,
and gravity anomalies (deflections of the vertical) are not modelled.

A row of the family ``attitude_component`` (the star tracker's compiled function,
:func:`lunarnav.aiding.models._observation_kernels.star_attitude_value`) about a level axis:
its row parameters ``rs = C_bi p``, ``vs = q`` with ``p x q`` the axis observed
(:func:`lunarnav.aiding.models.sensors._spec.level_attitude_parameters`). See
``docs/physics.md#measurement-models``.
"""

import numpy as np

from lunarnav.aiding.models.sensors._spec import Kind, Sensor, Setting, level_attitude_parameters, no_extra
from lunarnav.core.constants import DEG

__all__ = ["SENSOR"]


def _rows(ctx):
    k = ctx.steps(ctx.sensors.tilt_interval, "tilt", at_rest=True)
    C_ni = ctx.level_frame(k)  # true local level (east, north, up) <- inertial
    for axis in (0, 1):  # east, north
        hn = np.zeros((k.size, 9))
        hn[:, 6:9] = C_ni[:, axis, :]
        ctx.add(k, "tilt", hn, *no_extra(k.size, ctx.K), ctx.sensors.tilt_sigma, axis)


def _row_parameters(track, sched, k, axis):
    return level_attitude_parameters(track, k, axis)


SENSOR = Sensor(
    name="tilt",
    kinds=(Kind("tilt", 21, "rad", "attitude_component"),),
    settings=(
        Setting("tilt_sigma", 0.01 * DEG, "[rad] the inclinometer's white error per axis", "positive", "rad"),
        Setting("tilt_interval", 10.0, "[s]"),
    ),
    config=(("tilt_sigma_deg", "tilt_sigma", lambda x: float(x) * DEG),),
    interval="tilt_interval",
    rows=_rows,
    row_parameters=_row_parameters,
)

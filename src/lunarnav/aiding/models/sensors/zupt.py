"""Zero-velocity update (:mod:`lunarnav.aiding.models.rover`): zero ground velocity while
stopped, three inertial axes, 0.02 m/s (V: ``corenav`` zeroUpd.m), every 1 s at rest."""

import numpy as np

from lunarnav.aiding.models.sensors._spec import Kind, Sensor, Setting, no_extra
from lunarnav.aiding.models.sensors.odometry import body_axis_parameters

__all__ = ["SENSOR"]


def _rows(ctx):
    k = ctx.steps(ctx.sensors.zupt_interval, "zupt", at_rest=True)
    for axis in range(3):
        hn = np.zeros((k.size, 9))
        hn[:, 0:3] = -ctx.W[axis]
        hn[:, 3 + axis] = 1.0
        ctx.add(k, "zupt", hn, *no_extra(k.size, ctx.K), ctx.sensors.zupt_sigma, axis)


SENSOR = Sensor(
    name="zupt",
    kinds=(Kind("zupt", 13, "m s-1", "ground_velocity"),),
    settings=(Setting("zupt_sigma", 0.02, "[m/s]"), Setting("zupt_interval", 1.0, "[s]")),
    config=(("zupt_sigma_m_s", "zupt_sigma", float),),
    interval="zupt_interval",
    rows=_rows,
    row_parameters=body_axis_parameters,
)

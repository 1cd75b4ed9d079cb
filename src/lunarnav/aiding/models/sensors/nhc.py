"""Non-holonomic constraint (:mod:`lunarnav.aiding.models.rover`): lateral and vertical body
velocity zero while driving, 0.05 m/s (V: WVU ``corenav``, Kilic et al., nonHolonomic.m,
R = 0.05 as coded; whether that is a variance or a sigma there is U), a row pair every 1 s."""

from lunarnav.aiding.models.sensors._spec import Kind, Sensor, Setting, no_extra
from lunarnav.aiding.models.sensors.odometry import body_axis_parameters

__all__ = ["SENSOR"]


def _rows(ctx):
    k = ctx.steps(ctx.sensors.nhc_interval, "nhc", at_rest=False)
    for axis, ty in ((1, "nhc_lateral"), (2, "nhc_vertical")):
        hn = ctx.body_velocity_rows(k, axis)
        ctx.add(k, ty, hn, *no_extra(k.size, ctx.K), ctx.sensors.nhc_sigma, axis)


SENSOR = Sensor(
    name="nhc",
    kinds=(
        Kind("nhc_lateral", 11, "m s-1", "body_velocity"),
        Kind("nhc_vertical", 12, "m s-1", "body_velocity"),
    ),
    settings=(Setting("nhc_sigma", 0.05, "[m/s]"), Setting("nhc_interval", 1.0, "[s]")),
    config=(("nhc_sigma_m_s", "nhc_sigma", float),),
    interval="nhc_interval",
    rows=_rows,
    row_parameters=body_axis_parameters,
)

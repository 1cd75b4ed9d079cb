"""Zero angular rate update (:mod:`lunarnav.aiding.models.rover`), with the ZUPT's interval at rest.

The gyro output minus the Moon's rate in body axes observes the gyro biases (and the attitude
through the Moon's rate), 0.01 rad/s on x, y and 0.0025 rad/s on z (V: ``corenav``
parameters.yaml), plus the gyro's own white noise ``ARW^2 / dt``. The row is written as
*measured minus predicted*: the gyro output over one IMU interval ``dtheta~ / dt`` compensated
with the estimated gyro errors, less the Moon's rate ``w`` in the navigated body axes, errs by
``d + m_g + s_g w_b + (c x w) . psi + w_g / dt`` (``c`` the body axis in frame ``i``;
``C_bi,nav w = C_bi w - C_bi [w x] psi``), so its entries are ``+1`` on the gyro bias and
Gauss-Markov bias, ``w_b`` on the scale factor (sensor errors are true minus estimated) and
``C_bi [w x]`` on ``psi``. The ARW sample ``w_g`` of that interval also drove the attitude
(``psi' = psi - C e_g``, cross-covariance ``-C ARW^2`` with the row's noise): the covariance
analysis ignores that correlation. Using it would remove at most the fraction
``(ARW^2 / dt) / R`` of one step's attitude noise ``ARW^2 dt`` per update, and it biases the
filter's own covariance only through the ``psi`` entries (``OMEGA_MOON`` class), so it is
negligible wherever ``R = zaru_sigma^2 + ARW^2 / dt >> ARW^2 / dt``
(``docs/physics.md#aided-monte-carlo``). The Monte Carlo's truth is the IMU's own gyro output,
taken from the history's increments (:func:`zaru_interval`).
"""

import math

import numpy as np

from lunarnav.aiding.models.sensors._spec import AT_REST, Kind, Sensor, Setting, no_extra

__all__ = ["SENSOR", "zaru_interval"]


def _rows(ctx):
    k = ctx.steps(ctx.sensors.zupt_interval, "zaru", at_rest=True)
    w_b = np.einsum("nij,j->ni", ctx.C_bi[k], ctx.w)
    names, K = ctx.names, ctx.K
    for axis, a in enumerate("xyz"):
        hn = np.zeros((k.size, 9))
        # measured minus predicted: the predicted Moon rate in body axes C_bi,nav w =
        # C_bi (I + [psi x]) w errs by -C_bi [w x] psi, so the row's entry is +C_bi [w x]
        hn[:, 6:9] = ctx.C_bi[k, axis, :] @ ctx.W
        idx, val = no_extra(k.size, K)
        idx[:, 0], val[:, 0] = names.index(f"gyro_bias_{a}"), 1.0
        if f"gyro_gm_{a}" in names:
            idx[:, 1], val[:, 1] = names.index(f"gyro_gm_{a}"), 1.0
        idx[:, 2], val[:, 2] = names.index(f"gyro_scale_factor_{a}"), w_b[:, axis]
        sig = math.sqrt(ctx.sensors.zaru_sigma[axis] ** 2 + ctx.model.gyro_arw**2 / ctx.dt)
        ctx.add(k, "zaru", hn, idx, val, sig, axis)


def zaru_interval(track, step):
    """The IMU interval (n,) int64 whose gyro output a ZARU row at sample ``step`` (n,) uses.

    The interval that ends at the row's sample (the data a causal filter has then) while
    the rover was at rest over it; at the first sample of a stop (the interval before it
    still moving: raised-cosine ramp) the one that starts there; at the last sample of the
    track, the one that ends there. So the interval lies inside the stop unless the stop is a
    single sample.
    """
    step = np.asarray(step, np.int64)
    last = track.t.size - 1
    before = np.maximum(step - 1, 0)
    rest_before = (step >= 1) & (track.speed[before] <= AT_REST)
    return np.where(rest_before | (step == last), before, step).astype(np.int64)


def _row_parameters(track, sched, k, axis):
    """``rs`` the body axis, ``vs = (interval, axis, 0)`` (:func:`zaru_interval`)."""
    vs = np.zeros((k.size, 3))
    vs[:, 0] = zaru_interval(track, k)
    vs[:, 1] = axis
    return np.eye(3)[axis], vs


SENSOR = Sensor(
    name="zaru",
    kinds=(Kind("zaru", 14, "rad s-1", "none"),),
    settings=(Setting("zaru_sigma", (0.01, 0.01, 0.0025), "(3,) [rad/s]"),),
    interval="zupt_interval",
    rows=_rows,
    row_parameters=_row_parameters,
)

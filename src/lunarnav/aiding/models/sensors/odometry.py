"""Odometry: the forward body speed ``(1 + s) v_bx + n`` (:mod:`lunarnav.aiding.models.rover`).

An odometer scale-factor error ``s`` (an augmented random constant, ``odometer_scale_factor``;
its row entry is ``v_bx``), noise 0.05 m/s (V: the wheel-speed sensor of a NAVIGATION journal
rover paper, rover-anchors sec. 2), scale factor 1 % (U: wheel-only dead reckoning of MER is
quoted at ~10 % of distance, with slip; 1 % is a calibrated wheel on firm ground), a row every
1 s. Optional slip bursts (``odometer_slip_rate`` > 0, off by default): bursts start as a
Poisson process of that rate, last ``odometer_slip_duration`` each, and while one (or more) is
active the odometer over-reads by ``odometer_slip_fraction`` x the true speed (the wheels turn
more than the ground goes by). They are part of the Monte Carlo's *truth* only
(:func:`lunarnav.aiding.montecarlo.measurement_errors.measurement_errors`): the covariance
analysis and the filter assume white noise, a mis-modelled case, unless
``odometer_slip_in_filter`` inflates the odometer variance by the white noise of the same power
at zero frequency: ``(f v_bx)^2 S_0 / dt_odo``, with ``S_0`` the bursts' autocovariance
integrated over all lags (:func:`slip_psd0`; about ``rate duration^2``). Matching the spectrum
at zero frequency is what makes the integrated error -- the distance over-read over a leg, the
part that grows into position -- as large in the filter as in the truth (the equivalent white
noise of a correlated process, Maybeck 1979, Stochastic Models, Estimation and Control vol. 1,
sec. 4.11). The per-row variance is then larger than any single row's error (the bursts are
rare and long), and the bursts' mean ``f v p`` acts as a scale factor the filter's
``odometer_scale_factor`` takes up (U: modelling choices, no published burst statistics used).
"""

import math

import numpy as np

from lunarnav.aiding.models.sensors._spec import Kind, Sensor, Setting, every
from lunarnav.core.constants import HOUR

__all__ = ["SENSOR", "slip_active_fraction", "slip_bursts", "slip_psd0"]


def slip_bursts(self):
    """Whether the odometer's truth has slip bursts."""
    return (
        "odometry" in self.sensors
        and self.odometer_slip_rate > 0
        and self.odometer_slip_duration > 0
        and self.odometer_slip_fraction > 0
    )


def slip_active_fraction(self):
    """Share of the time at least one slip burst is active, ``1 - exp(-rate duration)``."""
    if not slip_bursts(self):
        return 0.0
    return -math.expm1(-self.odometer_slip_rate * self.odometer_slip_duration)


def slip_psd0(self):
    """Two-sided spectral density at zero frequency of the slip indicator [s].

    The indicator is 1 while at least one burst (Poisson starts of rate ``lam``, each
    ``d`` long) is active. With ``q = exp(-lam d)`` the probability of no burst at a time,
    its autocovariance at lag ``|tau| < d`` is ``q (exp(-lam |tau|) - q)`` and 0 beyond,
    so the integral over all lags is ``2 q ((1 - q) / lam - d q)``; for rare bursts
    (``lam d << 1``) it is ``lam d^2``, the compound-Poisson value.
    """
    if not slip_bursts(self):
        return 0.0
    lam, d = self.odometer_slip_rate, self.odometer_slip_duration
    q = math.exp(-lam * d)
    return 2.0 * q * (-math.expm1(-lam * d) / lam - d * q)


def _rows(ctx):
    s = ctx.sensors
    n_every = every(s.odometer_interval, ctx.dt, "odometry")
    k = np.arange(0, ctx.n, n_every)
    idx = np.full((k.size, ctx.K), -1, np.int64)
    val = np.zeros((k.size, ctx.K))
    idx[:, 0] = ctx.names.index("odometer_scale_factor")
    val[:, 0] = np.einsum("nj,nj->n", ctx.C_bi[k, 0, :], ctx.v_rel[k])  # v_bx
    sig = s.odometer_sigma
    if s.odometer_slip_in_filter and s.slip_bursts:
        burst = s.odometer_slip_fraction * val[:, 0]
        sig = np.sqrt(sig**2 + burst**2 * s.slip_psd0 / (n_every * ctx.dt))
    ctx.add(k, "odometer_speed", ctx.body_velocity_rows(k, 0), idx, val, sig)


def body_axis_parameters(track, sched, k, axis):
    """Row parameters of a body-axis row (family ``body_velocity``, the ZUPT's inertial axis
    too): ``rs`` the unit axis ``axis``, ``vs`` 0."""
    return np.eye(3)[axis], np.zeros((k.size, 3))


SENSOR = Sensor(
    name="odometry",
    kinds=(Kind("odometer_speed", 10, "m s-1", "body_velocity"),),
    settings=(
        Setting("odometer_sigma", 0.05, "[m/s]"),
        Setting("odometer_scale_factor", 0.01, "[-]"),
        Setting("odometer_interval", 1.0, "[s]"),
        Setting("odometer_slip_rate", 0.0, "[1/s] slip bursts per second (0: none)", "nonnegative"),
        Setting("odometer_slip_duration", 30.0, "[s]", "nonnegative"),
        Setting(
            "odometer_slip_fraction",
            0.2,
            "[-] extra odometer speed error during a burst, as a fraction of the true speed",
            "nonnegative",
        ),
        Setting(
            "odometer_slip_in_filter",
            False,
            "(bool) the filter's odometer variance gains the bursts' white noise of the same power at "
            "zero frequency",
        ),
    ),
    config=(
        ("odometer_sigma_m_s", "odometer_sigma", float),
        ("odometer_scale_factor_ppm", "odometer_scale_factor", lambda x: float(x) * 1e-6),
        ("odometer_slip_bursts_per_h", "odometer_slip_rate", lambda x: float(x) / HOUR),
        ("odometer_slip_burst_s", "odometer_slip_duration", float),
        ("odometer_slip_fraction", "odometer_slip_fraction", float),
        ("odometer_slip_in_filter", "odometer_slip_in_filter", bool),
    ),
    interval="odometer_interval",
    rows=_rows,
    row_parameters=body_axis_parameters,
    properties={
        "slip_bursts": slip_bursts,
        "slip_active_fraction": slip_active_fraction,
        "slip_psd0": slip_psd0,
    },
)

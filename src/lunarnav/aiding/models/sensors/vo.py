"""Visual odometry (:mod:`lunarnav.aiding.models.rover`) as a relative pose between cloned states
(stochastic cloning, Roumeliotis & Burdick 2002, ICRA; Mourikis & Roumeliotis 2007, ICRA): over
each baseline of ``vo_interval`` (10 s) from ``t0`` to ``t1`` the ground-fixed displacement in
the start's body axes, ``C_bi(t0) (Rz(-w (t1 - t0)) r_i(t1) - r_i(t0))`` (the Moon carries the
ground ~46 m in 10 s at the equator in inertial axes), one row per body axis. Its Jacobian:
``Rz(w dt)^T``-turned start axis on ``dr(t1)``, minus the start axis on the cloned ``dr(t0)``
and ``D x c`` on the cloned ``psi(t0)`` -- six augmented clone states
(:data:`lunarnav.aiding.models.sensors._relative.VO_CLONE_STATES`) copied from ``dr, psi`` at
the end of every baseline start (:mod:`lunarnav.aiding.models.states`). Error per axis
``vo_fraction`` x the baseline's distance (1 %, the 1-2 % class of MER and Yutu, rover-anchors
sec. 1: U as a per-baseline white error), floored at :data:`VO_FLOOR` x the baseline (1 mm/s,
as the velocity rows before); a baseline in which the rover does not move gives no row;
``vo_dropout`` (0-1) of the others none (every ``1 / vo_dropout``-th, a deterministic pattern,
so the covariance analysis stays reproducible); a dropped baseline does not stretch the next
one (the pose is re-cloned at every start: :func:`vo_baselines`). The VO cannot see the
heading: a heading error turns the track (cross-track ``psi_0`` x distance from the start). A
white per-baseline error integrates to ``p sqrt(d L)`` for baselines of length ``L``, below the
``p d`` a systematic VO scale error would give: still optimistic there, said so (U). See
``docs/physics.md#visual-odometry-a-relative-pose-between-cloned-states``.
"""

import numpy as np

from lunarnav.aiding.models.sensors._relative import relative_parameters, relative_rows
from lunarnav.aiding.models.sensors._spec import AT_REST, Kind, Sensor, Setting, every

__all__ = ["SENSOR", "VO_FLOOR", "vo_baselines", "vo_starts"]

#: Floor of the visual odometry's per-axis error rate [m/s]: ``sigma >= VO_FLOOR * baseline``.
VO_FLOOR = 1e-3


def vo_starts(track, sensors):
    """IMU steps where a visual-odometry baseline starts (the pose is cloned): every
    ``vo_interval``, those whose baseline ends within the run (int64)."""
    n = track.t.size
    n_every = every(sensors.vo_interval, float(track.dt), "vo")
    return np.arange(0, n - n_every, n_every, dtype=np.int64)


def vo_baselines(track, sensors):
    """The visual-odometry baselines that give a measurement: start and end steps ``k0, k1``
    (int64) and the distance driven over each [m] (trapezoid of the speed).

    Every baseline between :func:`vo_starts` and the next start; one in which the rover
    does not move gives none (as the velocity rows did at rest), and ``vo_dropout`` of the
    others none either (every ``1 / vo_dropout``-th, deterministic). A dropped baseline does
    not stretch the next one: the pose is re-cloned at every start, so the next measurement
    spans only its own baseline (the convention of a frame-to-frame VO that lost track).
    """
    k0 = vo_starts(track, sensors)
    n_every = every(sensors.vo_interval, float(track.dt), "vo")
    k1 = k0 + n_every
    sp = np.asarray(track.speed, float)
    cum = np.r_[0.0, np.cumsum(0.5 * (sp[1:] + sp[:-1]) * float(track.dt))]
    dist = cum[k1] - cum[k0]
    keep = dist > AT_REST * n_every * float(track.dt)
    k0, k1, dist = k0[keep], k1[keep], dist[keep]
    if sensors.vo_dropout > 0.0:
        j = np.arange(k1.size)
        keep = np.floor(j * sensors.vo_dropout) == np.floor((j + 1) * sensors.vo_dropout)
        k0, k1, dist = k0[keep], k1[keep], dist[keep]
    return k0, k1, dist


def _rows(ctx):
    k0, k1, dist = vo_baselines(ctx.track, ctx.sensors)
    # ground-fixed displacement in the start's body axes (module docstring)
    sig = np.maximum(ctx.sensors.vo_fraction * dist, VO_FLOOR * (k1 - k0) * ctx.dt)
    relative_rows(ctx, k0, k1, sig, "vo_displacement")


SENSOR = Sensor(
    name="vo",
    kinds=(Kind("vo_displacement", 18, "m", "relative_position"),),  # 17 retired: the VO as a body velocity
    settings=(
        Setting("vo_fraction", 0.01, "[-]"),
        Setting("vo_interval", 10.0, "[s]"),
        Setting("vo_dropout", 0.0, "[-], in [0, 1)", "fraction"),
    ),
    config=(("vo_fraction", "vo_fraction", float), ("vo_dropout", "vo_dropout", float)),
    interval="vo_interval",
    rows=_rows,
    row_parameters=relative_parameters,
)

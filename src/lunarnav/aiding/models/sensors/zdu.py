"""Zero-displacement update at rest (:mod:`lunarnav.aiding.models.rover`): a rover that has not
moved knows it, so over each rest (a stop or a park, ``speed <= AT_REST``) of at least
``zdu_min_rest`` its ground-fixed displacement is measured as zero, a relative-position row as
the visual odometry's (the same clone states
:data:`lunarnav.aiding.models.sensors._relative.VO_CLONE_STATES`, copied at the rest's first
sample; the same measurement function,
:func:`lunarnav.aiding.models._observation_kernels.relative_position_value`, one row per body
axis of the clone). One set of rows at the rest's last sample, not a row every second: what the
rover does not know is one displacement (the wheels settling in the regolith, the suspension
and the mast flexing thermally over a night), so rows through the rest against the same clone
would count that one error as many independent ones. Noise ``zdu_sigma`` 1 cm per axis (U:
settling of the order of mm-cm, no published value used). With visual odometry the clone is
shared: the rest's clone waits for the end of a VO baseline still measured across the rest's
start, and its row comes before the start of the VO baseline that drives off
(:func:`clone_plan`). Between the clone and the row the filter's position sigma grows as
without the update (at most ``dt^2 (R_zupt + q)`` per step under a ZUPT,
``tests/test_rover_stops.py``); at the row, a position variance ``P0`` at the clone comes back
to at most ``P0 + sigma^2`` per axis, and to ``P0 + G sigma^2 / (G + sigma^2)`` (``G`` the
growth over the rest) where nothing else the rest observes tells about the start. See
``docs/physics.md#zero-displacement-update-at-rest``.
"""

import numpy as np

from lunarnav.aiding.models.sensors._relative import relative_parameters, relative_rows
from lunarnav.aiding.models.sensors._spec import AT_REST, Kind, Sensor, Setting
from lunarnav.aiding.models.sensors.vo import vo_baselines, vo_starts

__all__ = ["SENSOR", "clone_plan", "rest_windows"]


def rest_windows(track):
    """The rests of ``track``: first and last IMU step of each run of samples at rest
    (``speed <= AT_REST``), (n_rest, 2) int64, in time order."""
    rest = np.asarray(track.speed) <= AT_REST
    edge = np.diff(rest.astype(np.int8))
    first = np.flatnonzero(edge == 1) + 1
    last = np.flatnonzero(edge == -1)
    if rest.size and rest[0]:
        first = np.r_[0, first]
    if rest.size and rest[-1]:
        last = np.r_[last, rest.size - 1]
    return np.stack([first, last], axis=1).astype(np.int64)


def clone_plan(track, sensors):
    """The steps the pose is cloned at and the zero-displacement rows: ``(copies, k0, k1)``.

    ``copies`` (int64, sorted): the IMU steps at whose end
    :data:`lunarnav.aiding.models.sensors._relative.VO_CLONE_STATES` copy the pose
    (:mod:`lunarnav.aiding.models.states`); a row at step ``k`` measures against the copy of
    the latest of them before ``k``. Without ``zdu``: :func:`vo_starts` (unchanged). With it,
    for each rest ``[a, b]`` (:func:`rest_windows`) of at least ``zdu_min_rest``: the clone
    ``k0`` at ``a`` or, when a visual-odometry baseline with a row (:func:`vo_baselines`)
    spans ``a``, at that baseline's end (which is also a VO start); the row ``k1`` at ``b``
    or, when a measured VO baseline starts inside the rest (the one that drives off), at its
    start; the VO starts in between dropped (their baselines do not move and give no row).
    Every VO row still sees its own baseline's clone.
    """
    vo, zdu = "vo" in sensors.sensors, "zdu" in sensors.sensors
    none = np.zeros(0, np.int64)
    starts = vo_starts(track, sensors) if vo else none
    if not zdu:
        return starts, none, none
    v0, v1 = vo_baselines(track, sensors)[0:2] if vo else (none, none)
    dt = float(track.dt)
    drop = np.zeros(starts.size, bool)
    k0, k1 = [], []
    for a, b in rest_windows(track):
        if b <= a or (b - a) * dt < sensors.zdu_min_rest * (1.0 - 1e-12):
            continue
        spans = (v0 < a) & (v1 > a)
        c = int(v1[spans].max()) if spans.any() else int(a)
        inside = v0[(v0 > c) & (v0 < b)]
        r = int(inside.min()) if inside.size else int(b)
        if r <= c:
            continue
        drop |= (starts > c) & (starts < r)
        k0.append(c)
        k1.append(r)
    k0, k1 = np.array(k0, np.int64), np.array(k1, np.int64)
    return np.union1d(starts[~drop], k0).astype(np.int64), k0, k1


def _rows(ctx):
    _, k0, k1 = clone_plan(ctx.track, ctx.sensors)
    relative_rows(ctx, k0, k1, ctx.sensors.zdu_sigma, "zero_displacement")


SENSOR = Sensor(
    name="zdu",
    kinds=(Kind("zero_displacement", 20, "m", "relative_position"),),
    settings=(
        Setting("zdu_sigma", 0.01, "[m] the zero-displacement update's noise per axis", "positive", "m"),
        Setting("zdu_min_rest", 0.0, "[s] the shortest rest updated (0: every one)", "nonnegative"),
    ),
    config=(("zdu_sigma_m", "zdu_sigma", float), ("zdu_min_rest_s", "zdu_min_rest", float)),
    rows=_rows,
    row_parameters=relative_parameters,
)

"""What a rover sensor declares (:class:`Sensor`) and the row helpers every sensor's rows share.

A sensor module (:mod:`lunarnav.aiding.models.sensors`) holds one :class:`Sensor`: its
measurement types (name, type code, unit, measurement *family*), its settings on
:class:`lunarnav.aiding.models.rover.RoverSensors` (field, default, the one-line refusal of a
bad value), the configuration keys that set them (``aiding_keys.rover`` of
``workflow/schemas/config.schema.yaml``, with their conversion to SI), its covariance rows
(:func:`lunarnav.aiding.models.rover.rover_rows` calls ``rows``) and the Monte Carlo's row
parameters of its rows (``row_parameters``, what the compiled measurement function of its
family reads: :mod:`lunarnav.aiding.models._observation_kernels`).

Families (:data:`FAMILIES`) are the compiled measurement functions: numba cannot dispatch
through a Python registry at run time, so the kernels' ``evaluate`` branches once per family
and a sensor of an existing family (say a tilt, two attitude components in the local level)
needs no compiled code of its own. A new family is a new function in
:mod:`lunarnav.aiding.models._observation_kernels` (``docs/aiding.md#adding-a-sensor``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lunarnav.core.constants import OMEGA_MOON

__all__ = [
    "AT_REST",
    "FAMILIES",
    "Kind",
    "RowContext",
    "Sensor",
    "Setting",
    "every",
    "level_attitude_parameters",
    "no_extra",
]

#: The compiled measurement functions of :mod:`lunarnav.aiding.models._observation_kernels`,
#: one per family (append only: the kernels hold their indices). ``none``: not dispatched by
#: ``evaluate`` (the ZARU: its innovation also needs the IMU's increment).
FAMILIES = (
    "none",
    "range",  # |rs - r|: range_value
    "range_rate",  # range_rate_value
    "body_velocity",  # ground velocity along a body axis: body_velocity_value
    "ground_velocity",  # ground velocity along an inertial axis: ground_velocity_value
    "level_heading",  # heading in a local level frame: sun_heading_value
    "attitude_component",  # a component of the attitude error: star_attitude_value
    "terrain_height",  # height above the DEM's tangent plane: dem_height_value
    "relative_position",  # displacement since a cloned pose: relative_position_value
)
#: Speed below which the rover counts as stopped [m/s] (tracks park exactly: 0).
AT_REST = 1e-6


@dataclass(frozen=True)
class Kind:
    """One measurement type of a sensor: its name, its type code (never reuse a retired one,
    :data:`lunarnav.aiding.models.measurements.TYPE_CODES`), its unit (as in the observables
    product) and its family (:data:`FAMILIES`)."""

    name: str
    code: int
    unit: str
    family: str

    def __post_init__(self):
        if self.family not in FAMILIES:
            raise ValueError(f"sensor kind {self.name}: unknown family {self.family!r}")


@dataclass(frozen=True)
class Setting:
    """A field of :class:`lunarnav.aiding.models.rover.RoverSensors` (SI).

    ``check``: ``None``, ``"positive"`` (a finite number > 0 ``unit``), ``"nonnegative"`` (a
    finite number >= 0) or ``"fraction"`` (in [0, 1)); the refusal is one line naming the
    field. ``doc``: the attribute's line (unit, meaning; the defaults are cited in the
    sensor's module docstring).
    """

    name: str
    default: object
    doc: str = ""
    check: str | None = None
    unit: str = ""

    def refuse(self, value):
        """Raise the one-line ``ValueError`` if ``value`` breaks :attr:`check`."""
        if self.check == "positive" and not (np.isfinite(value) and value > 0):
            unit = f" {self.unit}" if self.unit else ""
            raise ValueError(f"rover {self.name}: must be a finite number > 0{unit}, got {value!r}")
        if self.check == "nonnegative" and not (np.isfinite(value) and value >= 0):
            raise ValueError(f"rover {self.name}: must be a finite number >= 0, got {value!r}")
        if self.check == "fraction" and not 0.0 <= value < 1.0:
            raise ValueError(f"rover {self.name}: must be in [0, 1), got {value!r}")


@dataclass(frozen=True)
class Sensor:
    """A rover sensor (module docstring).

    Attributes
    ----------
    name : str
        As in the architectures (``imu+odometry+...``) and :data:`lunarnav.aiding.models.rover.SENSORS`.
    kinds : tuple of Kind
    settings : tuple of Setting
    config : tuple of (key, field, convert)
        The ``aiding_keys.rover`` key, the setting it sets and the conversion of the
        configured value to SI (``convert(value)``).
    derived : tuple of str
        Settings the study layer supplies from the case (the Sun's elevation, the DEM's cell),
        not from a key.
    interval : str or None
        The setting holding the interval of the sensor's rows (checked at planning to be a
        multiple of the IMU step, :func:`lunarnav.study.aiding_config._check_rover_schedule`).
    rows : callable ``rows(ctx)``
        Adds the sensor's covariance rows through ``ctx.add`` (:class:`RowContext`).
    row_parameters : callable ``row_parameters(track, sched, k, axis) -> (rs, vs)`` or None
        The Monte Carlo's row parameters of the sensor's rows at steps ``k`` with their axes.
    properties : dict of str -> callable
        Read-only properties the sensor adds to :class:`lunarnav.aiding.models.rover.RoverSensors`
        (the odometer's ``slip_bursts``, ``slip_psd0``, ...).
    """

    name: str
    kinds: tuple
    settings: tuple = ()
    config: tuple = ()
    derived: tuple = ()
    interval: str | None = None
    rows: object = None
    row_parameters: object = None
    properties: dict = field(default_factory=dict)

    @property
    def types(self):
        """Names of :attr:`kinds`."""
        return tuple(k.name for k in self.kinds)


def every(interval, dt, name):
    """The sensor's interval in IMU steps; one line unless ``interval`` is a multiple of ``dt``."""
    n = int(round(interval / dt))
    if n < 1 or abs(n * dt - interval) > 1e-6 * interval:
        raise ValueError(
            f"rover {name} interval: must be a multiple of the IMU step {dt:g} s, got {interval:g}"
        )
    return n


def no_extra(m, K):
    """No extra Jacobian entries for ``m`` rows: ``idx`` -1, ``val`` 0, each (m, K)."""
    return np.full((m, K), -1, np.int64), np.zeros((m, K))


class RowContext:
    """What a sensor's ``rows`` reads: the track and its derived quantities, the IMU model, the
    layout's state names, the settings, ``K`` (extra entries per row), and :meth:`add`.

    Ground velocity in body axes is ``v_b = C_bi (v_i - w x r_i)``; its navigated value errs by
    ``C_bi (dv - [w x] dr) - C_bi [v_rel x] psi`` (:meth:`body_velocity_rows`).
    """

    def __init__(self, track, model, layout_names, sensors, K, type_codes):
        self.track, self.model, self.sensors, self.K = track, model, sensors, K
        self.names = list(layout_names)
        self.dt = float(track.dt)
        self.n = track.t.size
        self.C_bi = np.swapaxes(track.C_ib, -1, -2)
        self.w = np.array([0.0, 0.0, OMEGA_MOON])
        self.W = np.array([[0.0, -OMEGA_MOON, 0.0], [OMEGA_MOON, 0.0, 0.0], [0.0, 0.0, 0.0]])
        self.v_rel = track.v_i - np.cross(self.w, track.r_i)
        self.at_rest = track.speed <= AT_REST
        self.rows = []
        self._codes = type_codes

    def add(self, k, ty, hn, idx, val, sig, axis=0):
        """Append rows of type ``ty`` at steps ``k`` (source -1: a rover sensor)."""
        self.rows.append(
            (
                k,
                np.full(k.size, -1),
                np.full(k.size, self._codes[ty]),
                hn,
                idx,
                val,
                np.broadcast_to(sig, k.size).copy(),
                np.full(k.size, axis, np.int64),
            )
        )

    def body_velocity_rows(self, k, axis):
        """``h_nav`` of body-axis ``axis`` of the ground velocity, (k.size, 9)."""
        c = self.C_bi[k, axis, :]  # row of C_bi
        hn = np.zeros((k.size, 9))
        hn[:, 0:3] = -c @ self.W
        hn[:, 3:6] = c
        # -c^T [v_rel x] psi = (v_rel x c) . psi
        hn[:, 6:9] = np.cross(self.v_rel[k], c)
        return hn

    def steps(self, interval, name, at_rest=None):
        """Steps every ``interval`` from 0; only at rest (True), only moving (False) or all (None)."""
        k = np.arange(0, self.n, every(interval, self.dt, name))
        if at_rest is None:
            return k
        return k[self.at_rest[k]] if at_rest else k[~self.at_rest[k]]

    def level_frame(self, k):
        """The true local level (east, north, up) <- inertial at steps ``k``, (k.size, 3, 3)."""
        return self.track.C_nb[k] @ self.C_bi[k]


def level_attitude_parameters(track, k, axis):
    """Row parameters of an attitude component about the local level's axis ``axis`` (0 east,
    1 north, 2 up) at steps ``k``, for the family ``attitude_component``: ``rs = C_bi p`` and
    ``vs = q`` with ``p, q`` level axes and ``p x q`` the axis observed (east = north x up,
    north = up x east, up = east x north)."""
    C_ni = track.C_nb[k] @ np.swapaxes(track.C_ib[k], -1, -2)  # rows e, n, u (inertial)
    a = np.asarray(axis)
    n = np.arange(a.size)
    p, q = C_ni[n, (a + 1) % 3, :], C_ni[n, (a + 2) % 3, :]
    rs = np.einsum("nji,nj->ni", track.C_ib[k], p)  # C_true^T p
    return rs, q

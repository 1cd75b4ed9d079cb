"""The rover's own sensors as scalar measurement rows of the aided filter (covariance analysis).

Each sensor adds rows to the :class:`lunarnav.aiding.filter.schedule.Schedule` (Jacobian ``h_nav``
on ``[dr_i, dv_i, psi_i]`` at the true state, sparse extra entries, noise ``R``), with the
error-state conventions of :mod:`lunarnav.core.lincov` (``dr = r_nav - r``, ``dv = v_nav -
v`` inertial, ``C_ib,nav = (I - [psi x]) C_ib``). Ground velocity in body axes is
``v_b = C_bi (v_i - w x r_i)``; its navigated value errs by::

    d v_b = C_bi (dv - [w x] dr) - C_bi [v_rel x] psi,      v_rel = v_i - w x r_i

Each sensor lives in a module of its own (:mod:`lunarnav.aiding.models.sensors`, the
registry :data:`SENSORS` follows), which cites every default of its settings (V = read in the
source named, U = not verified, a placeholder) and builds its rows: ``odometry``
(:mod:`~lunarnav.aiding.models.sensors.odometry`, the forward speed with a scale factor and
optional slip bursts), ``nhc`` (lateral and vertical body velocity zero while driving),
``zupt`` (zero velocity at rest), ``zaru`` (zero angular rate at rest, on the gyro errors),
``sun`` (Sun heading), ``star`` (star-tracker attitude), ``vo`` (visual odometry as a relative
pose between cloned states), ``dem`` (DEM height, zero clearance), ``zdu`` (zero displacement
over a rest, against the rest's clone). This module holds what they share: the settings'
dataclass :class:`RoverSensors` (its fields are the sensors' settings), the augmented states
they need (:func:`augmented_states`) and the rows of the flown sensors (:func:`rover_rows`).

The closed-loop Monte Carlo (:mod:`lunarnav.aiding.montecarlo`) flies every sensor from
the same measurement functions (:mod:`lunarnav.aiding.models._observation_kernels`, one per
family; the VO against each history's clone of its navigated pose); the ZARU's truth is the
IMU's own gyro output, taken from the history's increments.
"""

from __future__ import annotations

import dataclasses

from lunarnav.aiding.models import sensors as _sensors
from lunarnav.aiding.models import states as _states
from lunarnav.aiding.models.measurements import MEASUREMENT_KINDS as _KINDS
from lunarnav.aiding.models.measurements import TYPE_CODES as _TYPES
from lunarnav.aiding.models.sensors._relative import VO_CLONE_STATES
from lunarnav.aiding.models.sensors._spec import AT_REST, RowContext
from lunarnav.aiding.models.sensors._spec import every as _every  # noqa: F401 (the sensors' interval check, as before)
from lunarnav.aiding.models.sensors.dem import dem_noise, dem_normal
from lunarnav.aiding.models.sensors.sun import sun_usable
from lunarnav.aiding.models.sensors.vo import VO_FLOOR, vo_baselines, vo_starts
from lunarnav.aiding.models.sensors.zdu import clone_plan, rest_windows
from lunarnav.core import lincov as _lincov

__all__ = [
    "AT_REST",
    "SENSORS",
    "SENSOR_OF_CODE",
    "TYPE_CODES",
    "VO_CLONE_STATES",
    "VO_FLOOR",
    "RoverSensors",
    "augmented_states",
    "clone_plan",
    "dem_noise",
    "dem_normal",
    "rest_windows",
    "rover_rows",
    "sun_usable",
    "vo_baselines",
    "vo_starts",
]

#: The rover sensors, in the order of their rows (:data:`lunarnav.aiding.models.sensors.REGISTRY`).
SENSORS = _sensors.SENSORS
#: Type codes of the rover rows: those of the ONE registry,
#: :data:`lunarnav.aiding.models.measurements.TYPE_CODES`, of the types each sensor delivers
#: (:data:`lunarnav.aiding.models.measurements.MEASUREMENT_KINDS`).
TYPE_CODES = {ty: _TYPES[ty] for s in SENSORS for ty in _KINDS[s]}
#: The sensor each rover type code belongs to (its Monte Carlo stream, :mod:`lunarnav.aiding.montecarlo`).
SENSOR_OF_CODE = {_TYPES[ty]: s for s in SENSORS for ty in _KINDS[s]}


def _post_init(self):
    bad = [s for s in self.sensors if s not in SENSORS]
    if bad:
        raise ValueError(f"rover sensors: unknown {bad[0]!r}; allowed: {', '.join(SENSORS)}")
    for spec in _sensors.REGISTRY:
        for setting in spec.settings:
            setting.refuse(getattr(self, setting.name))


def _rover_sensors_class():
    """:class:`RoverSensors`, a frozen dataclass whose fields are ``sensors`` and every
    sensor's settings in the registry's order (their defaults from the sensors' modules)."""
    fields = [("sensors", tuple, dataclasses.field(default=()))]
    lines = ["sensors : tuple of str", "    Names of :data:`SENSORS`."]
    namespace = {"__module__": __name__, "__qualname__": "RoverSensors", "__post_init__": _post_init}
    for spec in _sensors.REGISTRY:
        for st in spec.settings:
            fields.append((st.name, object, dataclasses.field(default=st.default)))
            lines += [f"{st.name} : {st.doc}"]
        namespace.update({k: property(f) for k, f in spec.properties.items()})
    namespace["__doc__"] = (
        "Which rover sensors fly and their settings (SI; defaults cited in the sensors' modules,\n"
        ":mod:`lunarnav.aiding.models.sensors`).\n\nAttributes\n----------\n" + "\n".join(lines) + "\n"
    )
    return dataclasses.make_dataclass("RoverSensors", fields, namespace=namespace, frozen=True)


#: Which rover sensors fly and their settings (:func:`_rover_sensors_class`).
RoverSensors = _rover_sensors_class()


def augmented_states(sensors, track=None):
    """The augmented states the sensors need: the odometer scale factor; the clone of the pose
    at each visual-odometry baseline start and each zero-displacement rest's start
    (:func:`clone_plan`, ``track`` needed), six states :data:`VO_CLONE_STATES` copying ``dr_i``
    and ``psi_i`` (:mod:`lunarnav.aiding.models.states`)."""
    out = []
    if "odometry" in sensors.sensors:
        out.append(_states.AugmentedState("odometer_scale_factor", "1", sensors.odometer_scale_factor))
    if "vo" in sensors.sensors or "zdu" in sensors.sensors:
        if track is None:
            name = "vo" if "vo" in sensors.sensors else "zdu"
            raise ValueError(f"rover {name}: its clone states need the track (the baseline starts)")
        starts = tuple(int(x) for x in clone_plan(track, sensors)[0])
        for name, src in zip(VO_CLONE_STATES, _lincov.NAV_NAMES[0:3] + _lincov.NAV_NAMES[6:9]):
            units = "m" if "dr" in name else "rad"
            out.append(_states.AugmentedState(name, units, 0.0, copies=src, copy_steps=starts))
    return out


def rover_rows(track, model, layout_names, sensors, K):
    """Rows ``(step, source, mtype, h_nav, idx, val, sigma, axis)`` of the rover sensors.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    model : lunarnav.core.imu.ImuModel (resolved)
    layout_names : sequence of str
        State names of the layout (to find the gyro biases and the scale factor).
    sensors : RoverSensors
    K : int
        Extra Jacobian entries per row.

    Returns
    -------
    list of tuples of arrays, as :func:`lunarnav.aiding.filter.schedule.schedule` concatenates them
    (source -1: no radio source; ``axis`` the body axis of a body-velocity row, the inertial
    axis of a ZUPT, ZARU or star-tracker row, 0 otherwise).
    """
    ctx = RowContext(track, model, layout_names, sensors, K, TYPE_CODES)
    for spec in _sensors.REGISTRY:
        if spec.name in sensors.sensors:
            spec.rows(ctx)
    return ctx.rows

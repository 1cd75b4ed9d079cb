"""The rover's own sensors, one module each, and their registry
(``docs/aiding.md#adding-a-sensor``).

Each module declares one :class:`lunarnav.aiding.models.sensors._spec.Sensor` (``SENSOR``): its
measurement types (type code, unit, family of compiled measurement function), its settings with
their cited defaults and refusals, the configuration keys that set them, its covariance rows
and its Monte Carlo row parameters. :data:`REGISTRY` lists them in a fixed, append-only order:
sensor ``i`` draws from Monte Carlo stream ``n_sources + 4 + i``
(:mod:`lunarnav.aiding.montecarlo.measurement_errors`), so a new sensor goes at the end and
leaves every other sensor's draws unchanged. Everything that lists sensors reads this:
:class:`lunarnav.aiding.models.rover.RoverSensors` (its fields),
:func:`lunarnav.aiding.models.rover.rover_rows`, the type codes of
:mod:`lunarnav.aiding.models.measurements`, the compiled kernels' family of each code
(:mod:`lunarnav.aiding.models._observation_kernels`), the Monte Carlo's row parameters
(:func:`lunarnav.aiding.montecarlo.runner.row_parameters`), the observables product's units and
the configuration (:func:`lunarnav.study.aiding_config.case_rover`).
"""

from lunarnav.aiding.models.sensors import dem, nhc, odometry, star, sun, tilt, vo, zaru, zdu, zupt
from lunarnav.aiding.models.sensors._spec import AT_REST, FAMILIES, Kind, RowContext, Sensor, Setting

__all__ = [
    "AT_REST",
    "FAMILIES",
    "KINDS",
    "REGISTRY",
    "SENSORS",
    "Kind",
    "RowContext",
    "Sensor",
    "Setting",
    "by_name",
]

#: The rover sensors in their fixed order (append only: the Monte Carlo streams follow it).
REGISTRY = (
    odometry.SENSOR,
    nhc.SENSOR,
    zupt.SENSOR,
    zaru.SENSOR,
    sun.SENSOR,
    star.SENSOR,
    vo.SENSOR,
    dem.SENSOR,
    zdu.SENSOR,
    tilt.SENSOR,
)
#: Their names.
SENSORS = tuple(s.name for s in REGISTRY)
#: Every rover measurement type: name -> :class:`Kind`, in the sensors' order.
KINDS = {k.name: k for s in REGISTRY for k in s.kinds}


def by_name(name):
    """The :class:`Sensor` called ``name``."""
    return REGISTRY[SENSORS.index(name)]


def _check():
    codes = [k.code for k in KINDS.values()]
    if len(set(codes)) != len(codes) or len(KINDS) != sum(len(s.kinds) for s in REGISTRY):
        raise ValueError("rover sensors: two kinds share a name or a type code")
    fields = [x.name for s in REGISTRY for x in s.settings]
    if len(set(fields)) != len(fields):
        raise ValueError("rover sensors: two settings share a name")


_check()

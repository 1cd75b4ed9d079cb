"""The rover sensors' registry (lunarnav.aiding.models.sensors; docs/aiding.md, adding a sensor):
one home per sensor, read by everything that lists sensors.

The order is the Monte Carlo's stream order (sensor ``i`` draws from ``n_sources + 4 + i``), so
the first nine are frozen as they were when the streams were keyed; every type code is its
sensor's and never a retired one; the configuration schema's defaults, converted to SI by the
sensor's own conversion, are the module's defaults (the schema is the users' home of a default,
the module the engine's: this test is what keeps them one fact); every ``aiding_keys.rover`` key
is some sensor's and every sensor's key is in the schema.
"""

import dataclasses

import pytest

from lunarnav.aiding.models import measurements, rover, sensors
from lunarnav.study import aiding_config as acfg
from lunarnav.study import config as scfg
from lunarnav.study import observables_product as op

ROVER_SCHEMA = scfg.load_schema()["$defs"]["aiding_keys"]["rover"]["properties"]


def test_the_order_of_the_first_sensors_is_the_monte_carlo_streams_order():
    first = ("odometry", "nhc", "zupt", "zaru", "sun", "star", "vo", "dem", "zdu")
    assert rover.SENSORS[: len(first)] == first
    assert rover.SENSORS == tuple(s.name for s in sensors.REGISTRY)


def test_every_type_code_is_its_sensors_and_none_is_retired():
    for s in sensors.REGISTRY:
        for kind in s.kinds:
            assert measurements.TYPE_CODES[kind.name] == kind.code == rover.TYPE_CODES[kind.name]
            assert rover.SENSOR_OF_CODE[kind.code] == s.name
            assert op.TYPE_UNITS[kind.name] == kind.unit
            assert measurements.FAMILY_OF_CODE[kind.code] == sensors.FAMILIES.index(kind.family)
            assert kind.code not in measurements.RETIRED_CODES
        assert measurements.MEASUREMENT_KINDS[s.name] == s.types


def test_the_schema_defaults_are_the_modules_defaults():
    defaults = {f.name: f.default for f in dataclasses.fields(rover.RoverSensors)}
    for key, (_, field, convert) in acfg.ROVER_KEYS.items():
        assert convert(ROVER_SCHEMA[key]["default"]) == pytest.approx(defaults[field], rel=1e-12), key


def test_every_rover_key_belongs_to_one_sensor():
    assert set(acfg.ROVER_KEYS) == set(ROVER_SCHEMA)
    assert {f for _, f, _ in acfg.ROVER_KEYS.values()} <= {
        x.name for s in sensors.REGISTRY for x in s.settings
    }
    order = [x.name for s in sensors.REGISTRY for x in s.settings]  # RoverSensors' fields
    assert [f.name for f in dataclasses.fields(rover.RoverSensors)] == ["sensors", *order]


def test_a_setting_out_of_range_is_refused_in_one_line():
    for s in sensors.REGISTRY:
        for x in s.settings:
            bad = {"positive": 0.0, "nonnegative": -1.0, "fraction": 1.0}.get(x.check)
            if bad is not None:
                with pytest.raises(ValueError, match=rf"^rover {x.name}: must be"):
                    rover.RoverSensors(sensors=(s.name,), **{x.name: bad})

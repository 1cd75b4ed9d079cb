"""The physical upper bounds of the schema's noise, time and interval keys, and the leniency list.

Issue 30's hostile probe (``benchmarks/hostile_probe.py``) found 91 keys documented as
``[0, inf]`` that took 1e300. Each now has a finite maximum in the schema (the one home of
ranges, ``workflow/schemas/config.schema.yaml``) with its reason, checked here against the
physics it states (constants of :mod:`lunarnav.core.constants`, not the schema's own numbers);
a key left open on purpose would carry an ``x-leniency`` note, listed in ``config/README.md``
and counted by the probe as a leniency (the list is empty today).
"""

import copy
import math
import sys
from pathlib import Path

import pytest
import yaml

from lunarnav.core.constants import C_LIGHT, EARTH_MOON_DISTANCE, GM_MOON, HOUR, R_MOON
from lunarnav.study import check as study
from lunarnav.study import config as C

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = C.load_schema()
LINK = SCHEMA["$defs"]["aiding_link"]["properties"]
KEYS = SCHEMA["$defs"]["aiding_keys"]
#: The longest run: duration_h's maximum [s].
LONGEST_RUN_S = SCHEMA["$defs"]["duration_h"]["maximum"] * HOUR
#: The Moon's orbital eccentricity (mean, 0.0549): the Earth at apogee is (1 + e) a away.
MOON_ECCENTRICITY = 0.0549


def _max(node):
    return float(node["maximum"])


def test_lengths_reach_beyond_the_earth_at_apogee_and_no_further_than_needed():
    apogee = EARTH_MOON_DISTANCE * (1.0 + MOON_ECCENTRICITY)  # 4.06e8 m
    for node in (LINK["range_m"], LINK["bias_m"], LINK["sat_clock_m"], LINK["min_range_m"]):
        assert apogee < _max(node) < 10 * apogee
    assert apogee < _max(KEYS["clock"]["properties"]["bias_m"]) < 10 * apogee
    # the message-age growth reaches that length after the longest run, not before
    for node in (LINK["bias_growth_m_sqrt_h"], LINK["sat_clock_growth_m_sqrt_h"]):
        reach = _max(node) * math.sqrt(LONGEST_RUN_S / HOUR)
        assert apogee < reach <= _max(LINK["range_m"])


def test_speeds_stop_at_light_and_the_velocity_prior_at_the_escape_speed():
    assert _max(LINK["range_rate_mm_s"]) == pytest.approx(C_LIGHT * 1e3, rel=1e-12)  # mm/s
    assert _max(KEYS["clock"]["properties"]["drift_m_s"]) == pytest.approx(C_LIGHT, rel=1e-12)
    escape = math.sqrt(2.0 * GM_MOON / R_MOON)  # 2,375.6 m/s
    assert escape < _max(KEYS["initial_velocity_sigma_m_s"]) < 1.05 * escape


def test_the_position_prior_and_the_convergence_threshold_stay_on_the_moon():
    assert _max(KEYS["initial_position_sigma_m"]) == pytest.approx(R_MOON, rel=1e-12)
    circumference = 2.0 * math.pi * R_MOON
    assert circumference < _max(KEYS["converge_threshold_m"]) < 1.05 * circumference


def test_the_clock_noise_stops_at_a_unit_fractional_frequency_deviation_at_one_second():
    # Allan variance of white FM h0 / (2 tau) and of random-walk FM (2 pi^2 / 3) h_-2 tau
    # (Brown & Hwang 2012, ch. 9): at tau = 1 s the bound's deviation is 1 (a 100 % error)
    clock = KEYS["clock"]["properties"]
    assert math.sqrt(_max(clock["h0"]) / 2.0) == pytest.approx(1.0, rel=1e-12)
    dev = math.sqrt(2.0 * math.pi**2 / 3.0 * _max(clock["h_minus2"]))
    assert 0.95 < dev <= 1.0


def test_intervals_and_fault_times_stop_at_the_longest_run():
    faults = SCHEMA["$defs"]["aiding_fault"]["properties"]
    rover = KEYS["rover"]["properties"]
    for node in (
        LINK["interval_s"],
        KEYS["output_interval_s"],
        rover["sun_interval_s"],
        rover["dem_interval_s"],
        rover["zdu_min_rest_s"],
        faults["start_s"],
        faults["end_s"],
    ):
        assert _max(node) == LONGEST_RUN_S
    assert _max(LINK["upload_interval_h"]) * HOUR == LONGEST_RUN_S


def test_the_links_correlation_times_stop_where_the_imus_do():
    # one rule for every Gauss-Markov correlation time: beyond it the process is a constant
    imu = C._resolve_ref(SCHEMA, SCHEMA["$defs"]["imu_mapping"]["properties"]["gyro_bias_tau_s"])
    for key in ("bias_tau_s", "sat_clock_tau_s"):
        assert _max(LINK[key]) == _max(imu)


def _bounded_leaves(node, path=()):
    """``(path, node)`` of every numeric key reachable from ``node`` (names as ``*``)."""
    node = C._resolve_ref(SCHEMA, node)
    if len(path) > 12:
        return
    for alt in node.get("anyOf", ()):
        yield from _bounded_leaves(alt, path)
    for k, sub in (node.get("properties") or {}).items():
        yield from _bounded_leaves(sub, (*path, k))
    if isinstance(node.get("additionalProperties"), dict):
        yield from _bounded_leaves(node["additionalProperties"], (*path, "*"))
    if isinstance(node.get("items"), dict):
        yield from _bounded_leaves(node["items"], (*path, "[]"))
    t = node.get("type")
    if t in ("number", "integer") or (isinstance(t, list) and {"number", "integer"} & set(t)):
        yield path, node


def test_every_number_has_a_finite_maximum_or_a_documented_leniency():
    open_ = [
        ".".join(p)
        for p, node in _bounded_leaves(SCHEMA)
        if "maximum" not in node and "exclusiveMaximum" not in node and "x-leniency" not in node
    ]
    # what stays open here is bounded across keys at planning: the sensitivity time and the
    # stored step by the run's length, the kept digits by the dtype, a sweep's values by the
    # key each one sets (tests/test_config_front_door.py, tests/test_config_invalid.py)
    assert set(open_) == {
        "aiding.cases.*.sensitivity.at_s",
        "scenarios.*.archive.significant_digits",
        "scenarios.*.archive.store_every_s",
        "sweeps.*.fixed.*",
        "sweeps.*.grid.*.[]",
    }, open_


def test_a_leniency_note_is_listed_in_the_catalogue_and_counted_by_the_probe(tmp_path):
    schema = copy.deepcopy(SCHEMA)
    node = schema["$defs"]["aiding_link"]["properties"]["bias_tau_s"]
    del node["maximum"]
    node["x-leniency"] = "a test note"
    path = tmp_path / "schema.yaml"
    path.write_text(yaml.safe_dump(schema))
    text = C.catalogue_markdown(path)
    assert "- `aiding.links.KIND.bias_tau_s`: a test note" in text.split("## Documented leniencies")[1]
    assert "None today" in C.catalogue_markdown().split("## Documented leniencies")[1]
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import hostile_probe

    hostile_probe.SCHEMA = schema
    try:
        notes = {label: note for label, _cfg, _text, note in hostile_probe.catalogue() if note}
    finally:
        hostile_probe.SCHEMA = SCHEMA
    assert set(notes) == {
        f"{p}.{k}.bias_tau_s = huge 1e300"
        for p in ("aiding.links", "aiding.cases.c.links")
        for k in ("dsn", "relay", "beacon")
    }


@pytest.mark.parametrize(
    "keys, start",
    [
        (
            {"links": {"relay": {"range_m": 1e300}}},
            "config.aiding.cases.c.links.relay.range_m: must be a number in [0, 1e9]",
        ),
        ({"clock": {"h0": 3.0}}, "config.aiding.cases.c.clock.h0:"),
        ({"initial_position_sigma_m": 2.0e6}, "config.aiding.cases.c.initial_position_sigma_m:"),
        ({"rover": {"sun_interval_s": 1e300}}, "config.aiding.cases.c.rover.sun_interval_s:"),
    ],
)
def test_a_value_beyond_its_physical_bound_is_refused_in_one_line(keys, start):
    cfg = {
        "maxima_histories": 0,
        "scenarios": {"s": {"tracks": ["circle"], "histories": 2, "duration_h": 0.5, "histories_per_job": 2}},
        "aiding": {"cases": {"c": {"scenario": "s", **keys}}},
    }
    with pytest.raises(ValueError) as err:
        study.check_study(cfg)
    assert "\n" not in str(err.value) and str(err.value).startswith(start), str(err.value)

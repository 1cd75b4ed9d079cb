"""The aiding and sky defaults live in the schema; the numeric core's cited defaults agree with them."""

import numpy as np
import pytest

from lunarnav.aiding import montecarlo
from lunarnav.aiding.models import measurements, sources
from lunarnav.aiding.trades import trades
from lunarnav.core import tracks
from lunarnav.core.constants import KM
from lunarnav.sky import geometry as sky
from lunarnav.sky import orbits as relay
from lunarnav.study import aiding_config as acfg
from lunarnav.study import config as C
from lunarnav.study import sky_config as sky_scenario

SCHEMA = C.load_schema()


def _leaves(props, prefix):
    for key, node in props.items():
        node = C._resolve_ref(SCHEMA, node)
        if "properties" in node and "default" not in node:
            yield from _leaves(node["properties"], f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", node


_D = SCHEMA["$defs"]
LEAVES = [
    *_leaves(SCHEMA["properties"]["aiding"]["properties"], "aiding."),
    *_leaves(_D["aiding_link"]["properties"], "aiding.links.KIND."),
    *_leaves(SCHEMA["properties"]["sky"]["properties"], "sky."),
    *_leaves(_D["sky_source"]["properties"], "sky.sources.NAME."),
]


@pytest.mark.parametrize("kind", ["dsn", "relay", "beacon"])
def test_schema_link_defaults_are_the_cited_numeric_core_defaults(kind):
    """Schema (config units) == measurements.DEFAULT_LINKS (SI) / the unit factor of each key."""
    link = measurements.DEFAULT_LINKS[kind]
    expected = {k: getattr(link, field) / factor for k, (field, factor) in acfg.LINK_KEYS.items()}
    got = C.schema_node("aiding", "links", kind)["default"]
    assert set(got) == set(expected) | set(acfg.LINK_CHOICES)
    for key, value in expected.items():
        assert got[key] == pytest.approx(value, rel=1e-12, abs=0.0), f"aiding.links.{kind}.{key}"
    for key, field in acfg.LINK_CHOICES.items():
        assert got[key] == getattr(link, field), f"aiding.links.{kind}.{key}"
        assert tuple(C.schema_node("aiding", "links", kind, key)["enum"]) == measurements.ERROR_MODELS


def test_schema_clock_and_relay_defaults_are_the_cited_ones():
    d = C.aiding_defaults()
    ck = measurements.DEFAULT_CLOCK
    assert d["clock"] == pytest.approx(
        {"h0": ck.h0, "h_minus2": ck.hm2, "bias_m": ck.bias_sigma, "drift_m_s": ck.drift_sigma}, rel=1e-12
    )
    el = sources.LNCSS_ELEMENTS
    assert d["relay"]["a_km"] == pytest.approx(el["a"] / KM, rel=1e-12)
    assert d["relay"]["e"] == pytest.approx(el["e"], rel=1e-12)
    assert np.radians(d["relay"]["inc_deg"]) == pytest.approx(el["inc"], rel=1e-12)
    assert np.radians(d["relay"]["argp_deg"]) == pytest.approx(el["argp"], rel=1e-12)


def test_config_defaults_come_from_the_schema():
    assert acfg.DEFAULTS == C.aiding_defaults()
    assert sky_scenario.DEFAULT_SKY == C.sky_defaults()
    assert sky_scenario.SOURCE_DEFAULTS == C.sky_source_defaults()
    # a case that sets nothing gets the schema's defaults
    cfg = {
        "scenarios": {"s": {"tracks": ["circle"], "duration_h": 0.1}},
        "aiding": {"cases": {"c": {"scenario": "s"}}},
    }
    p = acfg.resolve_cases(cfg)["c"]
    # the default architectures fly no rover sensor: the known start, whose params carry no
    # honest-start keys (so the products of such cases are those of before the keys)
    honest_only = {"initial", "alignment_s"}
    for key, value in C.aiding_defaults().items():
        if key in honest_only or key in acfg.FAULT_KEYS:
            # honest-start keys: the default architectures fly no rover sensor (the known start);
            # fault keys: kept only when set. Either way the params of such a case are unchanged
            assert key not in p, key
            continue
        assert p[key] == value, key
    assert acfg.case_gate(p) == C.aiding_defaults()["gate"]["p_false"] and acfg.case_faults(p) == ()
    cfg["aiding"]["cases"]["c"]["architectures"] = ["imu", "imu+odometry"]
    p = acfg.resolve_cases(cfg)["c"]
    assert p["initial"] == "honest" and p["alignment_s"] == C.aiding_defaults()["alignment_s"]


def test_schema_mode_lists_match_their_homes():
    """Names the schema lists (for its defaults and enums) are the code's own lists."""
    assert C.aiding_defaults()["architectures"] == list(trades.ARCHITECTURES)
    assert C.schema_node("aiding", "initial")["enum"] == list(acfg.INITIAL_MODES)
    assert tuple(C.schema_node("aiding", "montecarlo", "range_update")["enum"]) == montecarlo.RANGE_UPDATES
    assert C.schema_node("sky", "month_sites", "[]")["enum"] == list(tracks.SITES)
    assert C.schema_node("sky", "sources", "*", "station")["enum"] == list(sky.DSN_STATIONS)
    assert tuple(C.schema_node("sky", "sources", "*", "propagator")["enum"]) == tuple(relay.PROPAGATORS)
    assert tuple(C.schema_node("sky", "constellations", "*", "frame")["enum"]) == tuple(relay.ELEMENT_FRAMES)
    assert C.sky_source_defaults()["constellation"] in relay.CONSTELLATIONS
    assert set(C.schema_node("aiding", "links")["properties"]) == {"dsn", "relay", "beacon"}


@pytest.mark.parametrize("key, node", LEAVES, ids=[k for k, _ in LEAVES])
def test_every_aiding_and_sky_number_has_a_range_with_its_reason(key, node):
    assert node.get("description"), key
    if node.get("type") in ("number", "integer"):
        assert "minimum" in node or "exclusiveMinimum" in node, key
        assert " -- " in node["description"], f"{key}: the description gives no reason for the range"


@pytest.mark.parametrize(
    "block, message",
    [
        (
            {"aiding": {"links": {"relay": {"range_m": -1}}}},
            "config.aiding.links.relay.range_m: must be a number in [0, 1e9]",
        ),
        (
            {"aiding": {"relay": {"satellites": 65}}},
            "config.aiding.relay.satellites: must be an integer in [0, 64]",
        ),
        ({"aiding": {"bogus": 1}}, "config.aiding: unknown key 'bogus'"),
        (
            {"sky": {"sources": {"r": {"kind": "relay", "occultation_margin_km": 2000}}}},
            "config.sky.sources.r.occultation_margin_km: must be a number of km in [0, 1000]",
        ),
    ],
)
def test_schema_check_refuses_bad_aiding_and_sky_values_in_one_line(block, message):
    cfg = {"scenarios": {"s": {"tracks": ["circle"]}}, **block}
    with pytest.raises(ValueError) as exc:
        C.check_config(cfg)
    text = str(exc.value)
    assert "\n" not in text and text.startswith(message), text

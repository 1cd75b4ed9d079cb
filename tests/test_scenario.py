"""Scenario resolution: the shipped config is the paper's run; overrides, batches, errors."""

import copy
import json
import math
from pathlib import Path

import pytest

from lunarnav.core import imu, tracks
from lunarnav.core.constants import DEG, HOUR
from lunarnav.study import config as C
from lunarnav.study import scenario as S

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "config.yaml"
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"


@pytest.fixture()
def config():
    return S.load_config(CONFIG)


def test_shipped_config_is_the_paper(config):
    # NASA/TM-2006-214354: both tracks, 20 noise histories, tables 1-3 IMU, 6 h, updated every second
    C.check_config(config, SCHEMA)
    sc = S.resolve_scenario(config, "paper")
    assert sc.track_names == ("circle", "straight")
    assert sc.histories == 20
    assert sc.imu == imu.PRESETS["paper-best-case"]
    assert sc.duration_s == 6 * HOUR and sc.rate_hz == 1.0 and sc.n_time == 21601
    assert sc.vertical == "surface"
    assert sc.histories_per_job == 10
    assert sc.track("circle") == tracks.PRESETS["circle"]
    assert sc.track("straight") == tracks.PRESETS["straight"]
    assert sc.time_grid()[-1] == 6 * HOUR


def test_defaults_fill_a_minimal_scenario():
    sc = S.resolve_scenario({"scenarios": {"x": {"tracks": ["circle"]}}}, "x")
    assert (sc.histories, sc.duration_s, sc.rate_hz, sc.vertical, sc.histories_per_job) == (
        20,
        21600.0,
        1.0,
        "surface",
        10,
    )
    assert sc.seed == S.DEFAULT_SEED and sc.epoch == S.DEFAULT_EPOCH
    assert sc.imu_label == "paper-best-case"


@pytest.mark.parametrize("n, k", [(20, 10), (1, 10), (7, 3), (10, 1), (5, 5), (101, 10)])
def test_job_batches_cover_every_history_once(n, k):
    sc = S.resolve_scenario(
        {"scenarios": {"x": {"tracks": ["circle"], "histories": n, "histories_per_job": k}}}, "x"
    )
    batches = S.job_batches(sc)
    covered = [h for first, stop in batches for h in range(first, stop)]
    assert covered == list(range(n))
    assert all(0 < stop - first <= k for first, stop in batches)
    assert len(batches) == math.ceil(n / k)


def test_resolved_config_round_trips_through_json(config):
    config = copy.deepcopy(config)
    config["tracks"] = {
        **(config.get("tracks") or {}),
        "cruise": {"preset": "straight", "speed_profile": "trapezoid", "ramp_time_s": 600},
    }
    config["scenarios"]["extra"] = {
        "tracks": ["circle", "cruise"],
        "histories": 3,
        "duration_h": 1 / 6,
        "rate_hz": 2,
        "imu": {"preset": "tactical-grade", "gyro_bias_deg_per_h": 0.5},
        "vertical": "free",
        "histories_per_job": 2,
    }
    for sc in S.resolve_all(config).values():
        r = json.loads(json.dumps(S.resolved_config(sc)))
        assert S.scenario_from_resolved(r) == sc
        # engineering values are the ones written (no 0.49600000000000005): the configured
        # radius where a track sets one (named or inline), else the paper's 0.496 deg
        inline = config["scenarios"][sc.name]["tracks"]
        for name, track in r["tracks"].items():
            given = inline.get(name, {}) if isinstance(inline, dict) else config["tracks"].get(name, {})
            assert track["radius_deg"] == (given or {}).get("radius_deg", 0.496), name


def test_stops_config_reaches_the_track_and_round_trips():
    config = {
        "tracks": {"halting": {"preset": "circle", "stops": {"every_s": 1800, "for_s": 600}}},
        "scenarios": {
            "a": {"tracks": ["halting", "straight"]},
            "b": {"tracks": ["circle"], "stops": {"at_s": [3600, 7200], "ramp_s": 60}},
        },
    }
    a = S.resolve_scenario(config, "a")
    h = a.track("halting")
    assert (h.stop_every, h.stop_length, h.stop_ramp, h.stop_times) == (1800.0, 600.0, 30.0, ())
    assert h.rest_windows[0] == (1800.0, 2400.0)
    assert a.track("straight").rest_windows == ()
    assert "stops" not in S.track_to_config(a.track("straight"))  # tracks without stops: params as before
    b = S.resolve_scenario(config, "b")
    assert b.track("circle").rest_windows == ((3600.0, 3900.0), (7200.0, 7500.0))
    for sc in (a, b):
        assert S.scenario_from_resolved(json.loads(json.dumps(S.resolved_config(sc)))) == sc
    bad = copy.deepcopy(config)
    bad["scenarios"]["b"]["stops"] = {"at_s": [3600, 3700]}
    with pytest.raises(ValueError, match=r"^config\.scenarios\.b\.stops\.at_s: must be stops at least"):
        S.resolve_scenario(bad, "b")
    bad["scenarios"]["b"]["stops"] = {"often": 3}
    with pytest.raises(ValueError, match=r"^config\.scenarios\.b\.stops: unknown key 'often'"):
        S.resolve_scenario(bad, "b")


def test_parks_config_reaches_the_track_and_round_trips():
    # a night parked between two driving shifts (stops: parks_s), periodic stops around it
    config = {
        "tracks": {
            "shifts": {
                "preset": "leg",
                "duration_h": 12,
                "stops": {"every_s": 1800, "for_s": 300, "parks_s": [[14400, 18300]]},
            }
        },
        "scenarios": {"a": {"tracks": ["shifts"]}},
    }
    a = S.resolve_scenario(config, "a")
    h = a.track("shifts")
    assert h.parks == ((14400.0, 18300.0),)
    parked = [w for w in h.rest_windows if w[1] - w[0] > 300.0]
    assert parked == [(14400.0, 32700.0)]
    # the periodic stops at 4 h ... 9 h lie in the park; the one at 9.5 h starts 1500 s after it
    assert not any(14400.0 <= w[0] <= 32700.0 for w in h.rest_windows if w not in parked)
    assert (34200.0, 34500.0) in h.rest_windows
    assert S.track_to_config(h)["stops"]["parks_s"] == [[14400.0, 18300.0]]
    assert S.scenario_from_resolved(json.loads(json.dumps(S.resolved_config(a)))) == a
    bad = copy.deepcopy(config)
    bad["tracks"]["shifts"]["stops"]["parks_s"] = [[14400]]
    with pytest.raises(ValueError, match=r"^config\.tracks\.shifts\.stops\.parks_s: must be a list of"):
        S.resolve_scenario(bad, "a")


def test_track_override_precedence():
    config = {
        "tracks": {
            "straight": {"turn_duration_s": 120},
            "cruise": {"preset": "straight", "speed_profile": "trapezoid"},
        },
        "scenarios": {
            "a": {"tracks": ["straight", "cruise"]},
            "b": {"tracks": ["straight"], "turn_duration_s": 30},
        },
    }
    a = S.resolve_scenario(config, "a")
    assert a.track("straight").turn_duration == 120.0  # tracks.<name> over the preset
    assert a.track("cruise").kind == "straight" and a.track("cruise").speed_profile == "trapezoid"
    assert a.track("cruise").name == "cruise"
    b = S.resolve_scenario(config, "b")
    assert b.track("straight").turn_duration == 30.0  # scenario keys over tracks.<name>


def test_inline_imu_mapping_and_label():
    sc = S.resolve_scenario(
        {
            "scenarios": {
                "x": {"tracks": ["circle"], "imu": {"preset": "paper-best-case", "gyro_bias_deg_per_h": 0.1}}
            }
        },
        "x",
    )
    assert sc.imu.gyro_bias == pytest.approx(0.1 * DEG / HOUR, rel=1e-15)
    assert sc.imu.accel_scale_factor == imu.PRESETS["paper-best-case"].accel_scale_factor
    assert sc.imu_label == "paper-best-case (modified: gyro_bias_deg_per_h)"


def test_stage_params_depend_only_on_what_they_use(config):
    base = S.resolve_scenario(config, "paper")
    more = copy.deepcopy(config)
    more["scenarios"]["paper"]["histories"] = 40
    more = S.resolve_scenario(more, "paper")
    # a batch's content does not depend on the number of histories: existing batches stay valid
    assert S.propagate_params(base, "circle") == S.propagate_params(more, "circle")
    assert S.track_params(base, "circle") == S.track_params(more, "circle")
    assert S.noise_params(base) != S.noise_params(more)
    free = copy.deepcopy(config)
    free["scenarios"]["paper"]["vertical"] = "free"
    free = S.resolve_scenario(free, "paper")
    assert S.propagate_params(base, "circle") != S.propagate_params(free, "circle")
    assert S.noise_params(base) == S.noise_params(free)
    spec, t = S.spec_from_params(S.propagate_params(base, "straight"))
    assert spec == base.track("straight") and t.size == base.n_time


@pytest.mark.parametrize(
    "mutate, message",
    [
        (
            lambda c: c["scenarios"]["paper"].update(histories=0),
            "config.scenarios.paper.histories: must be an integer in [1, 1000000], got 0",
        ),
        (
            lambda c: c["scenarios"]["paper"].update(vertical="up"),
            "config.scenarios.paper.vertical: must be one of surface, free, got 'up'",
        ),
        (
            lambda c: c["scenarios"]["paper"].update(rate_hz=0),
            "config.scenarios.paper.rate_hz: must be a rate in Hz in [0.1, 1000], got 0",
        ),
        (lambda c: c.update(seed=-1), "config.seed: must be an integer in [0, 18446744073709551615]"),
        (
            lambda c: c["scenarios"]["paper"].update(histories_per_job=1.5),
            "config.scenarios.paper.histories_per_job: must be an integer in [1, 100000]",
        ),
        (
            lambda c: c["scenarios"]["paper"].update(colour="red"),
            "config.scenarios.paper: unknown key 'colour'",
        ),
        (
            lambda c: c["scenarios"]["paper"].pop("tracks"),
            "config.scenarios.paper: missing required key 'tracks'",
        ),
        (
            lambda c: c["scenarios"]["paper"].update(imu={"gyro_bias": 1}),
            "config.scenarios.paper.imu: unknown key 'gyro_bias'",
        ),
        (
            lambda c: c["scenarios"]["paper"].update(speed_profile="fast"),
            "config.scenarios.paper.speed_profile: must be one of constant, half-sine, trapezoid",
        ),
        (lambda c: c.update(epoch="yesterday"), "config.epoch: must be an ISO 8601 UTC time"),
    ],
)
def test_schema_errors_are_one_line_and_name_the_key(config, mutate, message):
    mutate(config)
    with pytest.raises(ValueError) as err:
        C.check_config(config, SCHEMA)
    text = str(err.value)
    assert text.startswith(message)
    assert "\n" not in text


@pytest.mark.parametrize(
    "mutate, message",
    [
        (
            lambda c: c["scenarios"]["paper"].update(tracks=["circle", "strait"]),
            "config.scenarios.paper.tracks[1]: unknown track 'strait'",
        ),
        (
            lambda c: c["scenarios"]["paper"].update(imu="best"),
            "config.scenarios.paper.imu: unknown preset 'best'",
        ),
        (
            lambda c: c["scenarios"]["paper"].update(imu={"accel_bias_mg": -1.0}),
            "config.scenarios.paper.imu.accel_bias_mg: must be",
        ),
        (
            lambda c: c["scenarios"]["paper"].update(duration_h=7),
            "config.scenarios.paper.duration_h: must be <= 6 h",
        ),
        (
            lambda c: c["scenarios"]["paper"].update(duration_h=1.0001),
            "config.scenarios.paper.duration_h: must be a whole number of IMU intervals",
        ),
        (
            lambda c: c["scenarios"].update(tracks={"tracks": ["circle"]}),
            "config.scenarios: scenario name 'tracks' is reserved",
        ),
        (
            lambda c: (
                c.update(tracks={"c2": {"preset": "circle", "radius_deg": "x"}})
                or c["scenarios"]["paper"].update(tracks=["c2"])
            ),
            "config.tracks.c2.radius_deg: must be a finite number",
        ),
        (
            lambda c: c["scenarios"]["paper"].update(speed_profile="trapezoid", ramp_time_s=1e5),
            "config.scenarios.paper.ramp_time_s: must be in (0,",
        ),
    ],
)
def test_semantic_errors_are_one_line_and_name_the_key(config, mutate, message):
    mutate(config)
    with pytest.raises(ValueError) as err:
        S.resolve_all(config)
    text = str(err.value)
    assert text.startswith(message), text
    assert "\n" not in text


def test_epoch_is_normalised_to_utc_z():
    for given in ("2006-05-01T00:00:00Z", "2006-05-01T00:00:00+00:00", "2006-05-01 00:00:00"):
        sc = S.resolve_scenario({"epoch": given, "scenarios": {"x": {"tracks": ["static"]}}}, "x")
        assert sc.epoch == "2006-05-01T00:00:00Z"
    with pytest.raises(ValueError, match="config.epoch: must be in UTC"):
        S.resolve_scenario(
            {"epoch": "2006-05-01T00:00:00+02:00", "scenarios": {"x": {"tracks": ["static"]}}}, "x"
        )

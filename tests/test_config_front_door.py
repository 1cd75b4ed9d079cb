"""The configuration's front door: every rule a job's engine applies to a configured value is
refused at planning (:func:`lunarnav.study.check.check_study`), in one line naming the key.

:data:`ENGINE_RULES` lists the rules found in the engines (``raise ValueError`` in
``lunarnav.aiding``, ``lunarnav.core`` and ``lunarnav.sky`` reachable from a configuration
value), each with the engine that applies it, one bad configuration and the key the refusal
must start with. The first rows were job-time failures before the planning check held them
(the rover sensors' step rule, the ephemeris span of the Sun sensors, sensitivity variants and
aiding sweep points); the others were already mirrored at planning and are kept listed here.
Rules of the engines not in the list guard programming errors (array shapes, arguments no
configuration sets).
"""

import copy
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from lunarnav.aiding import montecarlo
from lunarnav.study import aiding_config as acfg
from lunarnav.study import check as study
from lunarnav.study import scenario
from lunarnav.terrain import drape

ROOT = Path(__file__).resolve().parents[1]

#: A small valid study: one scenario, one aiding case of the IMU and a rover sensor.
BASE = {
    "maxima_histories": 0,
    "scenarios": {"s": {"tracks": ["circle"], "histories": 2, "duration_h": 0.5, "histories_per_job": 2}},
    "aiding": {"cases": {"c": {"scenario": "s", "architectures": ["imu", "imu+odometry"]}}},
}


def _case(**keys):
    out = copy.deepcopy(BASE)
    out["aiding"]["cases"]["c"].update(keys)
    return out


def _scenario(**keys):
    out = copy.deepcopy(BASE)
    out["scenarios"]["s"].update(keys)
    return out


#: Radio links every 10 s (a multiple of the slow IMU steps below: the links are checked too).
_LINKS_10S = {kind: {"interval_s": 10} for kind in ("dsn", "relay", "beacon")}
_LINKS_20S = {kind: {"interval_s": 20} for kind in ("dsn", "relay", "beacon")}


def _with(**blocks):
    return {**copy.deepcopy(BASE), **blocks}


_SENS = {"architecture": "imu+odometry", "at_s": 600, "variants": {"slow sun": {"rover.sun_interval_s": 2.5}}}
_SWEEP = {
    "w": {
        "base": "s",
        "method": "aiding",
        "aiding": {"case": "c", "architecture": "imu+odometry"},
        "grid": {"aiding.rover.sun_interval_s": [600, 2.5]},
    }
}

#: The traverse preset of lunarnav.terrain.drape as a configured track (a DEM that does not
#: cover a draped track: tests/test_config_drape.py, with a DEM file of its own).
_TRAVERSE = scenario.track_to_config(drape.TRAVERSE)

#: (engine rule, bad configuration, the key the one-line refusal starts with)
ENGINE_RULES = [
    # job-time failures before: now refused at planning
    (
        "aiding.models.rover._every: sun interval a multiple of the IMU step",
        _case(architectures=["imu", "imu+sun"], rover={"sun_interval_s": 2.5}),
        "config.aiding.cases.c.rover.sun_interval_s: must be a multiple of the IMU step 1 s",
    ),
    (
        "aiding.models.rover._every: odometer/NHC/ZUPT/ZARU 1 s, star/VO 10 s rows on the IMU step",
        _case(links=_LINKS_10S) | {"scenarios": {"s": {**BASE["scenarios"]["s"], "rate_hz": 0.4}}},
        "config.scenarios.s.rate_hz: the IMU step 2.5 s must divide the 1 s interval of the odometry rows",
    ),
    (
        "aiding.models.rover._every: the VO baseline (10 s) on the IMU step",
        _case(architectures=["imu", "imu+vo"], output_interval_s=20, links=_LINKS_20S)
        | {"scenarios": {"s": {**BASE["scenarios"]["s"], "rate_hz": 0.15}}},
        "config.scenarios.s.rate_hz: the IMU step 6.66667 s must divide the 10 s interval of the vo rows",
    ),
    (
        "sky.geometry.check_span: the Sun's elevation for the Sun heading, in the DE421 span",
        _case(architectures=["imu", "imu+sun"])
        | {"scenarios": {"s": {**BASE["scenarios"]["s"], "epoch": "1890-01-01T00:00:00Z"}}},
        "config.scenarios.s.epoch: must lie in",
    ),
    (
        "sky.geometry.check_span: geometry: sky sources along the run, in the DE421 span",
        _case(geometry="sky")
        | {"scenarios": {"s": {**BASE["scenarios"]["s"], "epoch": "2051-01-01T00:00:00Z"}}},
        "config.scenarios.s.epoch: must lie in",
    ),
    (
        "aiding.models.rover._every in a sensitivity variant (built in the job's params)",
        _case(sensitivity=_SENS),
        "config.aiding.cases.c.sensitivity.variants.slow sun: config.aiding.cases.c.rover.sun_interval_s",
    ),
    (
        "aiding.models.rover._every at an aiding sweep point (built in the job's params)",
        _with(sweeps=_SWEEP),
        "config.sweeps.w: config.aiding.cases.c.rover.sun_interval_s: must be a multiple",
    ),
    (
        "sky.geometry.epoch_datetime: the published navi.613 epoch",
        _with(published={"navi613": {"epoch": "Tuesday"}}),
        "config.published.navi613.epoch: must be an ISO 8601 UTC time",
    ),
    (
        "sky.geometry.epoch_datetime: the month figure's start",
        _with(sky={"month_start": "next month"}),
        "config.sky.month_start: must be an ISO 8601 UTC time",
    ),
    (
        "sky.orbits.propagate: the published propagator",
        _with(published={"navi613": {"propagator": "n-body"}}),
        "config.published.navi613.propagator: must be one of",
    ),
    (
        "sky.geometry.SourceSpec: a sky source's kind",
        _with(sky={"sources": {"x": {"kind": "quasar"}}}),
        "config.sky.sources.x.kind: must be one of",
    ),
    (
        "sky.geometry.check_span: a sky: true scenario's run in the DE421 span",
        _scenario(sky=True, epoch="2049-12-31T23:45:00Z"),
        "config.scenarios.s.epoch: must lie in",
    ),
    (
        "terrain.checksums.read: a track's drape.sha256sums file, opened by the job's DEM reader",
        _with(tracks={"trav": {**_TRAVERSE, "drape": {"sha256sums": "no/such/SHA256SUMS"}}})
        | {"scenarios": {"s": {**BASE["scenarios"]["s"], "tracks": ["trav"]}}},
        "config.tracks.trav.drape.sha256sums: must be an existing SHA256SUMS file, got 'no/such/SHA256SUMS'",
    ),
    (
        "terrain.checksums.read: a scenario's drape.sha256sums file",
        _scenario(tracks=["trav"], drape={"sha256sums": "no/such/SHA256SUMS"})
        | {"tracks": {"trav": _TRAVERSE}},
        "config.scenarios.s.drape.sha256sums: must be an existing SHA256SUMS file",
    ),
    (
        "terrain.checksums.read: sky.terrain's sha256sums file, opened by the sky job",
        _with(sky={"terrain": {"dem": "south-pole", "sha256sums": "no/such/SHA256SUMS"}}),
        "config.sky.terrain.sha256sums: must be an existing SHA256SUMS file",
    ),
    (
        "study.terrain_config.dem_stack: sky.terrain's DEM files, read by the sky job",
        _with(sky={"terrain": {"dem": ["no/such.lbl"]}}),
        "config.sky.terrain.dem[0]: must be an existing DEM file",
    ),
    (
        "study.aiding_config.case_faults: a fault of the aiding defaults on a source they do not have",
        _with(
            aiding={
                "faults": [{"kind": "outlier", "target": "relay9", "rate": 0.01, "size": 20.0}],
                "cases": {"c": {**BASE["aiding"]["cases"]["c"], "faults": []}},  # inherited by no case
            }
        ),
        "config.aiding.faults[0].target: must be one of the case's sources (dsn, relay1,",
    ),
    (
        "study.run.batch: a stored step longer than the run stores no last sample",
        _scenario(archive={"store_every_s": 3600}),  # the run is 1,800 s
        "config.scenarios.s.archive.store_every_s: must divide the run length (1800 s)",
    ),
    # mirrored at planning already (kept listed)
    (
        "aiding.filter.schedule.schedule: a radio link interval a multiple of the IMU step",
        _case(links={"relay": {"interval_s": 1.5}}),
        "config.aiding.cases.c.links.relay.interval_s: must be a multiple of the IMU step 1 s",
    ),
    (
        "aiding.trades.trades.parse_architecture: architecture names",
        _case(architectures=["imu+lidar"]),
        "config.aiding.cases.c.architectures: unknown 'imu+lidar'",
    ),
    (
        "aiding.models.rover.RoverSensors: vo_dropout in [0, 1)",
        _case(rover={"vo_dropout": 1.0}),
        "config.aiding.cases.c.rover.vo_dropout:",
    ),
    (
        "aiding.models.rover.RoverSensors: slip numbers >= 0",
        _case(rover={"odometer_slip_fraction": -0.1}),
        "config.aiding.cases.c.rover.odometer_slip_fraction:",
    ),
    (
        "aiding.models.measurements.LinkModel: the elevation mask in [-90, 90] deg",
        _case(links={"dsn": {"elevation_mask_deg": 95}}),
        "config.aiding.cases.c.links.dsn.elevation_mask_deg:",
    ),
    (
        "aiding.models.measurements.LinkModel: the error models",
        _case(links={"dsn": {"bias_model": "pink"}}),
        "config.aiding.cases.c.links.dsn.bias_model: must be one of",
    ),
    (
        "aiding.models.measurements.LinkModel: correlation times > 0",
        _case(links={"relay": {"bias_tau_s": 0}}),
        "config.aiding.cases.c.links.relay.bias_tau_s:",
    ),
    (
        "aiding.montecarlo.runner: iterations in [0, 20]",
        _case(montecarlo={"iterations": 21}),
        "config.aiding.cases.c.montecarlo.iterations:",
    ),
    (
        "sky.orbits.KeplerElements: a synthetic relay's periapsis above the surface",
        _case(relay={"a_km": 1800, "e": 0.5}),
        "config.aiding.cases.c.relay: periapsis",
    ),
    (
        "aiding.trades.published.polar_grid: the navi.613 grid",
        _with(published={"navi613": {"lat_min_deg": 0}}),
        "config.published.navi613.lat_min_deg:",
    ),
    (
        "terrain.drape.drape: a draped track no steeper than its max_slope (the traverse: 11.6 deg)",
        _with(tracks={"trav": {**_TRAVERSE, "drape": {"max_slope_deg": 5}}})
        | {"scenarios": {"s": {**BASE["scenarios"]["s"], "tracks": ["trav"]}}},
        "config.tracks.trav.drape.max_slope_deg: track 'trav' drives a slope of",
    ),
]


def test_the_base_study_passes_and_is_resolved_once():
    st = study.check_study(BASE)
    assert list(st.aiding) == ["c"] and st.sensitivity == {}
    assert st.published["navi613"]["propagator"] and st.sky["sources"]
    assert st.aiding["c"]["architectures"] == ["imu", "imu+odometry"]


@pytest.mark.parametrize("rule, cfg, start", ENGINE_RULES, ids=[r[0] for r in ENGINE_RULES])
def test_every_engine_rule_is_refused_at_planning_in_one_line(rule, cfg, start):
    with pytest.raises(ValueError) as err:
        study.check_study(cfg)
    text = str(err.value)
    assert "\n" not in text and len(text) < 1000, text
    assert text.startswith(start), f"{rule}: expected {start!r}, got {text!r}"
    assert re.match(r"^config[.\[:]", text)


def test_a_value_that_passes_planning_passes_the_engine():
    """The planning test is the stricter one: a step the rover model accepts at 1e-6 is
    refused at 1e-9, never the other way round (a sun interval just off the step)."""
    from lunarnav.aiding.models import rover

    off = 600.0 + 1e-7
    with pytest.raises(ValueError, match="sun_interval_s: must be a multiple"):
        study.check_study(_case(architectures=["imu", "imu+sun"], rover={"sun_interval_s": off}))
    assert rover._every(off, 1.0, "sun") == 600  # the engine's tolerance would have taken it
    with pytest.raises(ValueError, match=r"^rover sun interval: must be a multiple of the IMU step"):
        rover._every(2.5, 1.0, "sun")  # the job-time failure the planning check now holds


#: Whole lines ``workflow/rules/common.smk`` writes for two engine rules (``check_study``'s
#: text, then ``sys.exit(1)``).
WHOLE_LINES = [
    pytest.param(
        _case(architectures=["imu", "imu+sun"], rover={"sun_interval_s": 2.5}),
        "config.aiding.cases.c.rover.sun_interval_s: must be a multiple of the IMU step 1 s, got 2.5",
        id="sun interval",
    ),
    pytest.param(
        _with(tracks={"trav": {**_TRAVERSE, "drape": {"sha256sums": "no/such/SHA256SUMS"}}})
        | {"scenarios": {"s": {**BASE["scenarios"]["s"], "tracks": ["trav"]}}},
        "config.tracks.trav.drape.sha256sums: must be an existing SHA256SUMS file, got 'no/such/SHA256SUMS'",
        id="drape sha256sums",
    ),
]


@pytest.mark.parametrize("cfg, line", WHOLE_LINES)
def test_the_refusal_is_the_whole_line_the_snakefile_writes(cfg, line):
    with pytest.raises(ValueError) as err:
        study.check_study(cfg)
    assert str(err.value) == line


# Through a real ``snakemake -n``: the one that reads a path relative to the working
# directory (the sun interval takes the same path through common.smk, checked above in
# process; tests/test_config_invalid.py runs the other refusals through Snakemake).
@pytest.mark.slow
@pytest.mark.parametrize("cfg, line", [p for p in WHOLE_LINES if p.id == "drape sha256sums"])
def test_snakemake_refuses_a_bad_value_before_any_job(tmp_path, cfg, line):
    (tmp_path / "workflow").symlink_to(ROOT / "workflow")
    (tmp_path / "Snakefile").symlink_to(ROOT / "Snakefile")
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "config.yaml").write_text(yaml.safe_dump(cfg))
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "-n", "--cores", "1"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
        check=False,
        env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "PYTHONPATH": str(ROOT / "src")},
    )
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert lines == [line], proc.stderr[-2000:]
    assert not (tmp_path / "results").exists()


def test_the_monte_carlo_filter_is_named_extended_or_linearised_and_the_old_spelling_still_works():
    # each filter is one of the runner's gains modes, and every mode has its filter name
    assert sorted(acfg.FILTERS.values()) == sorted(montecarlo.GAIN_MODES)
    assert study.check_study(BASE).aiding["c"]["montecarlo"]["filter"] == "extended"
    for old, new in (("own", "extended"), ("covariance", "linearised")):
        st = study.check_study(_case(montecarlo={"gains": old}))
        assert st.aiding == study.check_study(_case(montecarlo={"filter": new})).aiding
        assert st.notices == (
            f"config.aiding.cases.c.montecarlo.gains: {old} is deprecated, write montecarlo.filter: {new}",
        )
    top = copy.deepcopy(BASE)
    top["aiding"]["montecarlo"] = {"gains": "covariance"}
    assert study.check_study(top).aiding["c"]["montecarlo"]["filter"] == "linearised"
    assert study.check_study(BASE).notices == ()
    for bad, start in (
        (
            {"gains": "own", "filter": "extended"},
            "config.aiding.cases.c.montecarlo.gains: is the old spelling",
        ),
        ({"filter": "own"}, "config.aiding.cases.c.montecarlo.filter: must be one of"),
    ):
        with pytest.raises(ValueError) as err:
            study.check_study(_case(montecarlo=bad))
        assert str(err.value).startswith(start) and "\n" not in str(err.value), str(err.value)

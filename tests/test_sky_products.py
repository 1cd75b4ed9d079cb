"""The sky product and its configuration: layout, CF/ACDD compliance, one-line config errors."""

import json

import numpy as np
import pytest

from lunarnav.core import tracks
from lunarnav.core.constants import DEG, KM
from lunarnav.io import netcdf, products
from lunarnav.report.plots.sky import visibility_figure
from lunarnav.report.plots.style import save_figure
from lunarnav.sky import geometry as sky
from lunarnav.sky import orbits as relay
from lunarnav.study import sky_config as sky_scenario

EPOCH = "2026-01-28T10:00:00Z"


@pytest.fixture(scope="module")
def sky_file(tmp_path_factory):
    spec = tracks.PRESETS["straight-south-pole"]
    track = tracks.make_track(spec, np.linspace(0.0, spec.duration, 217))
    srcs = sky_scenario.sky_sources(sky_scenario.sky_config({}))
    geo = sky.sky_geometry(track, EPOCH, srcs)
    ds = products.sky_dataset(geo, track, {"name": "t", "epoch": EPOCH}, snakemake_job=False)
    path = tmp_path_factory.mktemp("sky") / "sky.nc"
    netcdf.write_netcdf(ds, path)
    return path, geo, track


def test_layout_and_round_trip(sky_file):
    path, geo, track = sky_file
    ds = netcdf.open_product(path)
    assert ds["elevation"].dims == ("source", "time")
    names = [str(s) for s in ds["source"].values]
    assert names[:5] == ["earth", "sun", "dss14", "dss43", "dss63"] and names[-1] == "beacon"
    assert len([n for n in names if n.startswith("relay-")]) == 12
    np.testing.assert_array_equal(ds["elevation"].sel(source="earth").values, geo["earth"].elevation)
    np.testing.assert_array_equal(
        ds["visible"].sel(source="relay-3").values.astype(bool), geo["relay-3"].visible
    )
    assert ds.attrs["error_frame"] == "grid" and ds["azimuth"].attrs["error_frame"] == "grid"
    for var in ("azimuth", "elevation", "range", "range_rate", "visible"):
        assert ds[var].attrs["units"] and ds[var].attrs["long_name"]
    assert json.loads(ds.attrs["visible_fraction"])["earth"] == 1.0  # Earth +6.4 deg over the run


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_sky_file_passes_cf_1_11_and_acdd(sky_file):
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    path = sky_file[0]
    CheckSuite.load_all_available_checkers()
    out = path.with_suffix(".json")
    passed, errors = ComplianceChecker.run_checker(
        str(path), ["cf:1.11"], 0, "normal", output_filename=str(out), output_format="json"
    )
    report = json.loads(out.read_text())["cf:1.11"]
    assert not errors and passed, (report.get("high_priorities"), report.get("medium_priorities"))
    assert report["high_count"] == 0 and report["medium_count"] == 0
    ComplianceChecker.run_checker(
        str(path), ["acdd:1.3"], 0, "normal", output_filename=str(out), output_format="json"
    )
    report = json.loads(out.read_text())["acdd:1.3"]
    for item in report["high_priorities"]:
        if item["value"][0] != item["value"][1]:  # only CF standard names may be missing
            assert item["msgs"] == ["standard_name"], item


def test_visibility_figure(sky_file, tmp_path):
    ds = netcdf.open_product(sky_file[0])
    fig = visibility_figure(ds, title="t")
    assert [t.get_text() for t in fig.axes[0].get_yticklabels()][0] == "earth"
    save_figure(fig, tmp_path / "v.png")
    assert (tmp_path / "v.png").read_bytes()[:4] == b"\x89PNG"


def test_default_sources_from_config():
    srcs = sky_scenario.sky_sources(sky_scenario.sky_config({}))
    kinds = [s.kind for s in srcs]
    assert kinds == ["earth", "sun", "dsn", "dsn", "dsn", "relay", "beacon"]
    rel = srcs[5]
    assert rel.elements == relay.CONSTELLATIONS["navi613-12"][1] and rel.mask == pytest.approx(5 * DEG)


def test_user_constellation():
    cfg = sky_scenario.sky_config(
        {
            "sky": {
                "sources": {"r": {"kind": "relay", "constellation": "mine", "propagator": "j2"}},
                "constellations": {
                    "mine": {"frame": "me", "satellites": [{"a_km": 3000, "e": 0.1, "i_deg": 90}]}
                },
            }
        }
    )
    (src,) = sky_scenario.sky_sources(cfg)
    assert src.element_frame == "me" and src.propagator == "j2"
    assert src.elements[0].a == 3000 * KM and src.elements[0].i == pytest.approx(90 * DEG)


@pytest.mark.parametrize(
    "block, message",
    [
        ({"sources": {"x": {"kind": "laser"}}}, "config.sky.sources.x.kind: must be one of"),
        (
            {"sources": {"d": {"kind": "dsn", "station": "DSS-99"}}},
            "config.sky.sources.d.station: must be one of",
        ),
        (
            {"sources": {"e": {"kind": "earth", "mask_deg": 95}}},
            "config.sky.sources.e.mask_deg: must be a number in",
        ),
        (
            {"sources": {"r": {"kind": "relay", "constellation": "nope"}}},
            "config.sky.sources.r.constellation: must be one of",
        ),
        (
            {"sources": {"r": {"kind": "relay", "propagator": "nbody"}}},
            "config.sky.sources.r.propagator: must be one of",
        ),
        (
            {"sources": {"b": {"kind": "beacon", "lat_deg": 3}}},
            "config.sky.sources.b: must be given both lat_deg",
        ),
        ({"month_sites": ["mars"]}, "config.sky.month_sites: must be a list of sites"),
        (
            {
                "constellations": {"c": {"satellites": [{"a_km": 1000, "e": 0.0}]}},
                "sources": {"r": {"kind": "relay", "constellation": "c"}},
            },
            "config.sky.constellations.c.satellites[0].a_km",
        ),
    ],
)
def test_bad_sky_config_is_one_line(block, message):
    with pytest.raises(ValueError) as exc:
        sky_scenario.sky_sources(sky_scenario.sky_config({"sky": block}))
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_sky_scenarios_and_per_scenario_epoch():
    from lunarnav.study import scenario as lscen

    config = {
        "epoch": "2006-05-01T00:00:00Z",
        "scenarios": {
            "a": {"tracks": ["circle"], "sky": True, "epoch": "2026-01-28T10:00:00Z"},
            "b": {"tracks": ["circle-far-side"]},
        },
    }
    assert sky_scenario.sky_scenarios(config) == ["a"]
    assert lscen.resolve_scenario(config, "a").epoch == "2026-01-28T10:00:00Z"
    assert lscen.resolve_scenario(config, "b").epoch == "2006-05-01T00:00:00Z"
    late = {"scenarios": {"a": {"tracks": ["circle"], "sky": True, "epoch": "2049-12-31T20:00:00Z"}}}
    with pytest.raises(
        ValueError, match=r"^config.scenarios.a.epoch: must lie in 1900-01-01T00:00:00Z .. 2050"
    ):
        sky_scenario.check_epoch(lscen.resolve_scenario(late, "a"), "config.scenarios.a.epoch")
    with pytest.raises(ValueError, match=r"^config.scenarios.a.epoch: must be an ISO 8601"):
        lscen.resolve_scenario({"scenarios": {"a": {"tracks": ["circle"], "epoch": "soon"}}}, "a")


@pytest.mark.slow
def test_sky_rule_in_a_tiny_workflow(tmp_path):
    """The sky rule end to end: a 10-min far-side scenario with its own epoch -> the .nc
    (CF time from the scenario's epoch, Earth never visible) and the visibility figure."""
    from conftest import make_workdir, snakemake

    config = {
        "seed": 1,
        "epoch": "2006-05-01T00:00:00Z",
        "scenarios": {
            "fs": {
                "tracks": ["static-far-side"],
                "histories": 1,
                "duration_h": 1 / 6,
                "histories_per_job": 1,
                "epoch": EPOCH,
                "sky": True,
            }
        },
        "sky": {
            "sources": {
                "earth": {"kind": "earth"},
                "dss43": {"kind": "dsn", "station": "DSS-43"},
                "relay": {"kind": "relay", "constellation": "ely-elfo-3"},
            }
        },
    }
    work = make_workdir(tmp_path, config)
    snakemake(work, "--cores", "1", "results/sky/fs/static-far-side.nc", "results/sky/fs/static-far-side.png")
    ds = netcdf.open_product(work / "results/sky/fs/static-far-side.nc", decode_times=False)
    assert ds["time"].attrs["units"] == "seconds since 2026-01-28T10:00:00Z"
    assert [str(s) for s in ds["source"].values] == ["earth", "dss43", "relay-1", "relay-2", "relay-3"]
    assert not ds["visible"].sel(source=["earth", "dss43"]).values.any()
    assert (work / "results/sky/fs/static-far-side.png").read_bytes()[:4] == b"\x89PNG"

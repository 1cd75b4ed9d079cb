"""Aiding edges: config resolution (one-line errors), the NetCDF product, the summary table, the workflow."""

import json

import numpy as np
import pandas as pd
import pytest
from conftest import make_workdir, snakemake

from lunarnav.aiding import montecarlo
from lunarnav.aiding.trades import trades
from lunarnav.core import tracks
from lunarnav.io import netcdf, products
from lunarnav.report import aiding_tables
from lunarnav.study import aiding_config as acfg

BASE = {
    "scenarios": {
        "s": {"tracks": ["circle", "straight"], "duration_h": 0.25, "histories": 2, "histories_per_job": 1}
    }
}


def _config(**case):
    return {**BASE, "aiding": {"cases": {"c": {"scenario": "s", **case}}}}


@pytest.mark.parametrize(
    "case, message",
    [
        ({"architectures": ["imu", "gps"]}, "config.aiding.cases.c.architectures: unknown 'gps'"),
        (
            {"links": {"relay": {"interval_s": 1.5}}},
            "config.aiding.cases.c.links.relay.interval_s: must be a multiple",
        ),
        (
            {"links": {"relay": {"range_m": -1}}},
            "config.aiding.cases.c.links.relay.range_m: must be a number in [0, 1e+09]",
        ),
        (
            {"relay": {"satellites": 2.5}},
            "config.aiding.cases.c.relay.satellites: must be an integer in [0, 64]",
        ),
        (
            {"center_lat_deg": -89.5, "montecarlo": {"architectures": ["imu+all"], "tracks": ["circle"]}},
            "config.aiding.cases.c.montecarlo: needs the scenario's own tracks",
        ),
        ({"bogus": 1}, "config.aiding.cases.c: unknown key 'bogus'"),
    ],
)
def test_bad_config_is_one_line(case, message):
    with pytest.raises(ValueError) as exc:
        acfg.resolve_cases(_config(**case))
    text = str(exc.value)
    assert "\n" not in text and text.startswith(message), text


def test_case_moves_tracks_and_keeps_defaults():
    p = acfg.resolve_cases(_config(center_lat_deg=-89.5, relay={"satellites": 3}))["c"]
    assert all(t["center_lat_deg"] == -89.5 for t in p["scenario"]["tracks"].values())
    assert p["relay"]["satellites"] == 3 and p["relay"]["e"] == 0.6
    json.dumps(p)  # rule params are JSON-able
    sc = acfg.case_scenario(p)
    assert sc.track("circle").center_lat == pytest.approx(np.radians(-89.5))


@pytest.fixture(scope="module")
def product(tmp_path_factory):
    p = acfg.resolve_cases(_config(smoother=True))["c"]
    sc = acfg.case_scenario(p)
    tr = tracks.make_track(sc.track("circle"), sc.time_grid())
    links, clock = acfg.case_objects(p)
    res = trades.run(
        tr,
        sc.imu,
        acfg.case_sources(p, tr),
        links,
        clock,
        trades.ARCHITECTURES,
        output_interval_s=60.0,
        smooth=p["smoother"],
    )
    fix3d = trades.relay_fix_3d(tr, acfg.case_sources(p, tr), links, 60.0)
    ds = products.aiding_dataset(res, tr, p, fix3d=fix3d)
    path = tmp_path_factory.mktemp("aiding") / "circle.nc"
    netcdf.write_netcdf(ds, path)
    return path, p


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_product_passes_cf_1_11(product, tmp_path):
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    CheckSuite.load_all_available_checkers()
    out = tmp_path / "r.json"
    passed, errors = ComplianceChecker.run_checker(
        str(product[0]), ["cf:1.11"], 0, "normal", output_filename=str(out), output_format="json"
    )
    report = json.loads(out.read_text())["cf:1.11"]
    assert not errors and passed
    assert report["high_count"] == 0 and report["medium_count"] == 0


def test_product_holds_the_smoothed_sigma_beside_the_filtered(product):
    ds = netcdf.open_product(product[0])
    f, s = ds["horizontal_3sigma"].values, ds["smoothed_horizontal_3sigma"].values
    imu_rows = [i for i, a in enumerate(ds["architecture"].values) if str(a).startswith("imu")]
    radio_rows = [i for i in range(f.shape[0]) if i not in imu_rows]
    assert np.all(np.isnan(s[radio_rows]))  # nothing to smooth without a filter
    fi, si = f[imu_rows], s[imu_rows]
    assert np.all(si <= fi * (1 + 1e-9) + 1e-9 * np.nanmax(fi))
    np.testing.assert_allclose(si[:, -1], fi[:, -1], rtol=1e-9)
    assert ds["smoothed_position_sigma"].attrs["units"] == "m"
    # the default keeps the products as they were: no smoothed variables
    assert acfg.resolve_cases(_config())["c"]["smoother"] is False


def test_summary_rows_and_paper_site_physics(product):
    path, p = product
    ds = netcdf.open_product(path, decode_times=False)
    assert ds["position_sigma"].dims == ("architecture", "enu", "time")
    for v in ds.data_vars:
        assert "units" in ds[v].attrs and "long_name" in ds[v].attrs, v
    df = aiding_tables.aiding_summary_table([ds], p["converge_threshold_m"])
    assert list(df["architecture"]) == list(trades.ARCHITECTURES)
    for col in (
        "track",
        "architecture",
        "horizontal_3sigma_1h_m",
        "horizontal_3sigma_3h_m",
        "horizontal_3sigma_6h_m",
        "horizontal_3sigma_peak_m",
        "fix_fraction",
    ):
        assert col in df.columns
    row = df.set_index("architecture")
    # the Earth at the zenith gives no horizontal epoch fix, a lone beacon neither
    assert row.loc["radio-earth", "fix_fraction"] == 0.0
    assert row.loc["radio-beacon", "fix_fraction"] == 0.0
    # every aided architecture is at least as good as the IMU alone (information never hurts)
    for a in ("imu+earth", "imu+constellation", "imu+beacon", "imu+all"):
        assert row.loc[a, "horizontal_3sigma_peak_m"] <= row.loc["imu", "horizontal_3sigma_peak_m"] * (
            1 + 1e-9
        )
    assert (
        row.loc["imu+all", "horizontal_3sigma_final_m"] <= row.loc["imu+beacon", "horizontal_3sigma_final_m"]
    )


@pytest.fixture(scope="module")
def polar_product():
    p = acfg.resolve_cases(_config(center_lat_deg=-89.5))["c"]
    sc = acfg.case_scenario(p)
    tr = tracks.make_track(sc.track("circle"), sc.time_grid())
    links, clock = acfg.case_objects(p)
    srcs = acfg.case_sources(p, tr)
    res = trades.run(tr, sc.imu, srcs, links, clock, ["radio-constellation"], output_interval_s=60.0)
    return products.aiding_dataset(res, tr, p, fix3d=trades.relay_fix_3d(tr, srcs, links, 60.0)), p


def test_product_relay_dop_beside_the_surface_fix(polar_product):
    """The relays' 3-D fix beside the surface-held one at 89.5 S (synthetic ELFO relays)."""
    ds, p = polar_product
    for v in ("relays_in_view", "gdop", "pdop", "hdop", "vdop", "tdop", "fix3d_position_sigma"):
        assert v in ds and ds[v].attrs["units"] and ds[v].attrs["long_name"], v
    ok = np.isfinite(ds["hdop"].values)
    assert ok.all() and (ds["relays_in_view"].values >= 4).all()
    # PDOP^2 = HDOP^2 + VDOP^2, GDOP^2 = PDOP^2 + TDOP^2 (the trace of (G^T G)^-1)
    np.testing.assert_allclose(ds["pdop"] ** 2, ds["hdop"] ** 2 + ds["vdop"] ** 2, rtol=1e-9)
    np.testing.assert_allclose(ds["gdop"] ** 2, ds["pdop"] ** 2 + ds["tdop"] ** 2, rtol=1e-9)
    # equal weights on every relay: the 3-D fix's horizontal sigma is the link sigma times HDOP
    lk = acfg.case_objects(p)[0]["relay"]  # receiver noise and the source-side (SISE) variance
    sig = np.sqrt(lk.range_sigma**2 + lk.source_error_variance)
    np.testing.assert_allclose(ds["fix3d_horizontal_sigma"], sig * ds["hdop"], rtol=1e-9)
    # the surface-held radio-constellation fix (height from the track) is tighter horizontally
    surf = ds["position_sigma"].sel(architecture="radio-constellation")
    h_surf = np.hypot(surf.sel(enu="east"), surf.sel(enu="north")).values
    assert (h_surf <= ds["fix3d_horizontal_sigma"].values * (1 + 1e-9)).all()


def test_polar_aiding_product_names_the_grid_frame(polar_product):
    ds, _ = polar_product
    for v in ("position_sigma", "fix3d_position_sigma"):
        assert ds[v].attrs["error_frame"] == "grid"
        assert "grid east/north/up" in ds[v].attrs["long_name"]
        assert "true local" not in ds[v].attrs["long_name"]
    assert ds["enu"].attrs["error_frame"] == "grid"


def test_mean_over_finite_is_nanmean_without_the_warning():
    import warnings

    from lunarnav.io.products.aiding import _mean_over_finite

    x = np.random.default_rng(18).standard_normal((50, 30))
    x[x > 1.2] = np.nan
    x[:, 0] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ref = np.nanmean(x, axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = _mean_over_finite(x)
    np.testing.assert_array_equal(got, ref)


@pytest.mark.slow
@pytest.mark.parametrize("mc_filter", ["extended", "linearised"])
def test_workflow_aiding_case_with_monte_carlo(tmp_path, mc_filter):
    # the linearised filter with the smoother: the per-history smoothed errors are archived
    config = {
        "seed": 3,
        "epoch": "2006-05-01T00:00:00Z",
        "maxima_histories": 0,
        "scenarios": {
            "s": {"tracks": ["circle"], "duration_h": 0.25, "histories": 2, "histories_per_job": 2}
        },
        "aiding": {
            "cases": {
                "c": {
                    "scenario": "s",
                    "initial_position_sigma_m": 0,
                    "montecarlo": {
                        "histories": 100,
                        "architectures": ["imu+all"],
                        "tracks": ["circle"],
                        "filter": mc_filter,
                    },
                    "smoother": mc_filter == "linearised",
                }
            }
        },
    }
    work = make_workdir(tmp_path, config)
    snakemake(work, "--cores", "2", "results/aiding/REPORT.md")
    df = pd.read_csv(work / "results/aiding/c/summary.csv")
    mc = df[df["montecarlo_histories"] > 0]
    assert list(mc["architecture"]) == ["imu+all"]
    assert float(mc["nees_in_band_fraction"].iloc[0]) >= 0.7
    assert float(mc["within_3sigma_fraction"].iloc[0]) >= 0.98
    text = (work / "results/aiding/REPORT.md").read_text()
    assert "## c:" in text and "the IMU alone drifts" in text
    assert (work / "results/aiding/c/horizontal_3sigma.png").read_bytes()[:4] == b"\x89PNG"
    ds = netcdf.open_product(work / "results/aiding/c/circle.nc")
    assert ("mc_smoothed_position_error" in ds) == (mc_filter == "linearised")
    if mc_filter == "linearised":
        i = list(ds["architecture"].values).index("imu+all")
        sm = ds["mc_smoothed_position_error_rms"].values[i, :2]
        fi = ds["mc_position_error_rms"].values[i, :2]
        assert ds["mc_smoothed_position_error"].shape[1] == 100
        np.testing.assert_array_equal(sm[:, -1], fi[:, -1])
        assert np.nanmean(sm[:, 1:-1]) < np.nanmean(fi[:, 1:-1])  # the smoother helps


def _sweep_config(grid, **extra):
    cfg = _config()
    cfg["sweeps"] = {
        "sw": {
            "base": "s",
            "method": "aiding",
            "tracks": ["circle"],
            "aiding": {"case": "c", "architecture": "imu+constellation"},
            "grid": grid,
            **extra,
        }
    }
    return cfg


def test_aiding_sweep_more_satellites_never_hurt():
    """The 8-satellite constellation contains the 2-satellite one: more information, smaller sigma."""
    from lunarnav.study import sweep_points, sweeps

    cfg = _sweep_config({"aiding.relay.satellites": [2, 8]})
    sw = sweeps.resolve_sweeps(cfg)["sw"]
    res = [sweep_points.compute_point(sweeps.point_params(cfg, sw, p))["circle"][1] for p in sw.points]
    h2, h8 = (np.hypot(r.position_sigma[:, 0], r.position_sigma[:, 1]) for r in res)
    assert np.all(h8 <= h2 * (1 + 1e-9) + 1e-9)
    assert h8[-1] < h2[-1]


@pytest.mark.parametrize(
    "grid, extra, message",
    [
        (
            {"aiding.relay.colour": [1]},
            {},
            "config.sweeps.sw.grid.aiding.relay.colour: unknown aiding parameter",
        ),
        (
            {"aiding.relay.satellites": [-1]},
            {},
            "config.sweeps.sw: config.aiding.cases.c.relay.satellites: must be",
        ),
        (
            {"aiding.relay.satellites": [2]},
            {"aiding": {"case": "c", "architecture": "radio-earth"}},
            "config.sweeps.sw.aiding.architecture: must be one of imu, imu+earth",
        ),
    ],
)
def test_aiding_sweep_bad_input_is_one_line(grid, extra, message):
    from lunarnav.study import sweeps

    with pytest.raises(ValueError) as exc:
        sweeps.resolve_sweeps(_sweep_config(grid, **extra))
    text = str(exc.value)
    assert "\n" not in text and text.startswith(message), text


def test_sky_geometry_far_side_has_no_dsn_and_relays_are_measured():
    """geometry: sky -- the ephemeris DSN stations never see a far-side rover; relays and the beacon do."""
    cfg = {
        "scenarios": {
            "fs": {
                "tracks": ["circle"],
                "duration_h": 0.5,
                "center_lon_deg": 180,
                "epoch": "2026-01-28T10:00:00Z",
            }
        },
        "aiding": {"cases": {"c": {"scenario": "fs", "geometry": "sky"}}},
    }
    p = acfg.resolve_cases(cfg)["c"]
    sc = acfg.case_scenario(p)
    tr = tracks.make_track(sc.track("circle"), sc.time_grid())
    srcs = acfg.case_sources(p, tr)
    kinds = {s.kind for s in srcs}
    assert kinds <= {"dsn", "relay", "beacon"} and {"dsn", "relay", "beacon"} <= kinds
    assert not any(s.visible.any() for s in srcs if s.kind == "dsn")
    links, clock = acfg.case_objects(p)
    res = trades.run(tr, sc.imu, srcs, links, clock, ["imu", "imu+earth", "imu+all"])
    np.testing.assert_allclose(
        res["imu+earth"].position_sigma, res["imu"].position_sigma, rtol=1e-9, atol=1e-6
    )
    assert res["imu+all"].position_sigma[-1, :2].max() < res["imu"].position_sigma[-1, :2].max()


@pytest.fixture(scope="module")
def smoothed_mc_product(tmp_path_factory):
    mc_case = {"architectures": ["imu+all"], "tracks": ["circle"], "histories": 4, "filter": "linearised"}
    p = acfg.resolve_cases(_config(smoother=True, architectures=["imu", "imu+all"], montecarlo=mc_case))["c"]
    sc = acfg.case_scenario(p)
    tr = tracks.make_track(sc.track("circle"), sc.time_grid())
    links, clock = acfg.case_objects(p)
    srcs = acfg.case_sources(p, tr)
    res = trades.run(
        tr,
        sc.imu,
        srcs,
        links,
        clock,
        p["architectures"],
        output_interval_s=60.0,
        smooth=True,
        store_gains=["imu+all"],
    )
    a = res["imu+all"]
    mc = montecarlo.montecarlo(
        a.covariance,
        tr,
        sc.imu,
        a.sources,
        p["seed"],
        np.arange(4),
        clock=clock,
        gains="covariance",
        smooth=True,
    )
    ds = products.aiding_dataset(res, tr, p, {"imu+all": mc})
    path = tmp_path_factory.mktemp("aiding-mc") / "circle.nc"
    netcdf.write_netcdf(ds, path)
    return path, mc


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_aiding_figure_draws_the_smoothed_monte_carlo_rms_of_the_product(smoothed_mc_product):
    # the figure reads the product: its smoothed Monte Carlo line is 3 sqrt(rms_e^2 + rms_n^2)
    # of mc_smoothed_position_error_rms (the RMS over the histories of the archived smoothed
    # errors), only for the architecture that has a Monte Carlo
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lunarnav.report.plots import aiding as aiding_plot

    path, mc = smoothed_mc_product
    ds = netcdf.open_product(path)
    fig = aiding_plot.aiding_figure([ds])
    lines = {ln.get_gid(): ln for ln in fig.axes[0].get_lines() if ln.get_gid()}
    assert set(lines) == {"mc-smoothed:imu+all"}
    i = list(ds["architecture"].values).index("imu+all")
    per = ds["mc_smoothed_position_error"].values[i]  # (history, enu, time)
    rms = np.sqrt(np.mean(per**2, axis=0))
    np.testing.assert_allclose(ds["mc_smoothed_position_error_rms"].values[i], rms, rtol=1e-12)
    want = 3.0 * np.hypot(rms[0], rms[1])
    y = np.asarray(lines["mc-smoothed:imu+all"].get_ydata(), float)
    ok = want > 0
    np.testing.assert_allclose(y[ok], want[ok], rtol=1e-12)
    plt.close(fig)


def test_smoothed_monte_carlo_product_is_archived_and_compliant(smoothed_mc_product, tmp_path):
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    path, mc = smoothed_mc_product
    ds = netcdf.open_product(path)
    v = ds["mc_smoothed_position_error"]
    assert v.dims == ("architecture", "history", "enu", "time")
    assert v.attrs["units"] == "m" and "RTS-smoothed" in v.attrs["long_name"]
    i = list(ds["architecture"].values).index("imu+all")
    np.testing.assert_array_equal(v.values[i], np.transpose(mc.smoothed_position_error, (0, 2, 1)))
    assert np.all(np.isnan(v.values[1 - i]))  # no Monte Carlo for imu
    np.testing.assert_array_equal(ds["history"].values, np.arange(4))
    # the last time: smoothed = filtered
    last = ds["mc_smoothed_position_error"].values[i, :, :, -1]
    np.testing.assert_array_equal(last, mc.position_error[:, -1])
    CheckSuite.load_all_available_checkers()
    for checker in ("cf:1.11", "acdd:1.3"):
        out = tmp_path / f"{checker}.json"
        passed, errors = ComplianceChecker.run_checker(
            str(path), [checker], 0, "normal", output_filename=str(out), output_format="json"
        )
        report = json.loads(out.read_text())[checker]
        assert not errors
        if checker == "cf:1.11":
            assert passed and report["high_count"] == 0 and report["medium_count"] == 0
        else:  # ACDD: only the CF standard names navigation errors have none of
            for item in report["high_priorities"]:
                if item["value"][0] != item["value"][1]:
                    assert item["msgs"] == ["standard_name"], item

"""Parameter sweeps (lunarnav.study.sweeps and the sweep rules) on tiny sweeps.

Expected numbers come from the engine run alone on the equivalent scenario written out
by hand, from closed-form sample statistics, and from the linearity of LinCov in the
error variances (independent sources add: sigma^2 is affine in each sigma_source^2).
The workflow test runs a 2-point LinCov sweep with Snakemake in a temporary directory
(about 15 s) and shows that adding one grid value schedules only the new point and the
summary.
"""

import copy
import math
import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import make_workdir, planned_outputs, snakemake

from lunarnav.core import lincov, strapdown, tracks
from lunarnav.io import netcdf
from lunarnav.report.plots.sweeps import sweep_summary_figure
from lunarnav.study import scenario as lscen
from lunarnav.study import sweep_points as SP
from lunarnav.study import sweeps as S

ROOT = Path(__file__).resolve().parents[1]
DURATION_H = 0.25  # 15 minutes at 1 Hz

CONFIG = {
    "seed": 11,
    "epoch": "2006-05-01T00:00:00Z",
    "scenarios": {
        "tiny": {
            "tracks": ["circle", "straight"],
            "histories": 2,
            "imu": "paper-best-case",
            "duration_h": DURATION_H,
            "rate_hz": 1,
            "vertical": "surface",
            "histories_per_job": 1,
        },
    },
    "sweeps": {
        "grades": {
            "base": "tiny",
            "method": "lincov",
            "grid": {"imu.gyro_bias_deg_per_h": [0.01, 0.1, 1.0], "imu.accel_bias_mg": [0.06, 0.6]},
        },
        "profiles": {
            "base": "tiny",
            "method": "montecarlo",
            "tracks": ["straight"],
            "fixed": {"histories": 4},
            "grid": {"speed_profile": ["constant", "half-sine"]},
        },
    },
}


def _sweep(config, name):
    return S.resolve_sweep(config, name)


def _with_grid(name, grid, **entry):
    config = copy.deepcopy(CONFIG)
    config["sweeps"][name] = {"base": "tiny", "method": "lincov", "grid": grid, **entry}
    return config


# ----------------------------------------------------------------------- grid and paths
def test_point_count_is_the_grid_size_in_cross_product_order():
    sw = _sweep(CONFIG, "grades")
    assert sw.size == 3 * 2 == len(set(sw.paths))
    assert [tuple(p.values()) for p in sw.points] == [(g, a) for g in (0.01, 0.1, 1.0) for a in (0.06, 0.6)]
    assert sw.paths[0] == "gyro_bias_deg_per_h~0.01/accel_bias_mg~0.06"
    assert _sweep(CONFIG, "profiles").paths == ("speed_profile~constant", "speed_profile~half-sine")


def test_point_paths_round_trip_and_match_the_wildcard_regex():
    for name in CONFIG["sweeps"]:
        sw = _sweep(CONFIG, name)
        for point, path in zip(sw.points, sw.paths):
            assert re.fullmatch(S.POINT_REGEX, path)
            back = S.point_from_path(sw, path)
            assert back == point and list(back) == list(point)
            assert S.point_path(back) == path
            assert {k: S.parse_value(v) for k, v in S.parse_point_path(path).items()} == point
    with pytest.raises(ValueError, match="no point"):
        S.point_from_path(_sweep(CONFIG, "grades"), "gyro_bias_deg_per_h~0.5/accel_bias_mg~0.06")


def test_value_formatting_is_canonical():
    # the same value gives the same text whatever its spelling; shortest round-trip digits
    assert S.format_value(1) == S.format_value(1.0) == S.format_value(1e0) == "1"
    assert S.format_value(0.001) == S.format_value(1e-3) == S.format_value(float("1.000e-03")) == "0.001"
    assert S.format_value(1e-5) == "0.00001" and float(S.format_value(2.5e-7)) == 2.5e-7
    assert S.format_value(0.1 + 0.2) == repr(0.1 + 0.2)  # a different float, a different path
    assert S.format_value("half-sine") == "half-sine"
    for bad in (True, float("nan"), math.inf, "a/b", "x~y", [1]):
        with pytest.raises(ValueError):
            S.format_value(bad)
    with pytest.raises(
        ValueError, match=r"^config\.sweeps\.dup\.grid\.imu\.accel_bias_mg: values must be distinct"
    ):
        S.resolve_sweep(_with_grid("dup", {"imu.accel_bias_mg": [0.06, 6e-2]}), "dup")


def test_adding_a_value_keeps_every_other_point_and_its_params():
    sw = _sweep(CONFIG, "grades")
    bigger = _with_grid(
        "grades", {"imu.gyro_bias_deg_per_h": [0.01, 0.1, 1.0, 0.001], "imu.accel_bias_mg": [0.06, 0.6]}
    )
    sw2 = _sweep(bigger, "grades")
    assert sw2.size == 8 and set(sw.paths) < set(sw2.paths)
    for point in sw.points:
        assert S.point_params(CONFIG, sw, point) == S.point_params(bigger, sw2, point)
    # the base's Monte Carlo-only fields do not touch a LinCov point
    other = copy.deepcopy(CONFIG)
    other["scenarios"]["tiny"]["histories"] = 50
    assert S.point_params(other, _sweep(other, "grades"), sw.points[0]) == S.point_params(
        CONFIG, sw, sw.points[0]
    )


def test_unknown_parameter_and_bad_values_give_one_line_errors():
    with pytest.raises(ValueError) as exc:
        S.resolve_sweep(_with_grid("bad", {"imu.gyro_bias": [0.1]}), "bad")
    msg = str(exc.value)
    assert msg.startswith("config.sweeps.bad.grid.imu.gyro_bias: unknown parameter; allowed: histories, imu,")
    assert "imu.gyro_bias_deg_per_h" in msg and "speed_profile" in msg and "\n" not in msg
    cases = {
        ("imu.accel_bias_mg", -1.0): "config.sweeps.bad.grid.imu.accel_bias_mg: must be a finite number >= 0",
        ("imu", "consumer-grade"): "config.sweeps.bad.grid.imu: unknown preset 'consumer-grade'",
        ("histories", 0): "config.sweeps.bad.grid.histories: must be an integer in [1, 1000000], got 0",
        (
            "speed_profile",
            "zigzag",
        ): "config.sweeps.bad.grid.speed_profile: must be one of constant, half-sine, trapezoid",
        ("tracks", "circle"): "config.sweeps.bad.grid.tracks: unknown parameter",
    }
    for (param, value), start in cases.items():
        with pytest.raises(ValueError) as exc:
            S.resolve_sweep(_with_grid("bad", {param: [value]}, method="montecarlo"), "bad")
        assert str(exc.value).startswith(start) and "\n" not in str(exc.value), str(exc.value)
    for entry, start in (
        ({"method": "kalman"}, "config.sweeps.bad.method: must be one of lincov, montecarlo"),
        ({"base": "nope"}, "config.sweeps.bad.base: must be one of the scenarios (tiny)"),
        (
            {"fixed": {"imu.accel_bias_mg": 1}},
            "config.sweeps.bad.grid.imu.accel_bias_mg: must not also be in fixed",
        ),
        ({"fixed": {"histories": 5}}, "config.sweeps.bad.fixed.histories: has no effect on a lincov sweep"),
        ({"tracks": ["moon-loop"]}, "config.sweeps.bad.tracks[0]: unknown track 'moon-loop'"),
    ):
        with pytest.raises(ValueError, match="^" + re.escape(start)):
            S.resolve_sweep(_with_grid("bad", {"imu.accel_bias_mg": [0.1]}, **entry), "bad")


# ---------------------------------------------------------------------------- results
@pytest.fixture(scope="module")
def grades():
    sw = _sweep(CONFIG, "grades")
    params = [S.point_params(CONFIG, sw, p) for p in sw.points]
    return sw, params, [SP.compute_point(p) for p in params]


def test_lincov_point_equals_the_equivalent_scenario_run_alone(grades):
    sw, params, results = grades
    k = sw.paths.index("gyro_bias_deg_per_h~0.1/accel_bias_mg~0.6")
    alone = {
        "scenarios": {
            "alone": {
                "tracks": ["circle", "straight"],
                "duration_h": DURATION_H,
                "imu": {"preset": "paper-best-case", "gyro_bias_deg_per_h": 0.1, "accel_bias_mg": 0.6},
            }
        }
    }
    sc = lscen.resolve_scenario(alone, "alone")
    assert list(results[k]) == ["circle", "straight"]
    for spec in sc.tracks:
        ref = lincov.covariance(tracks.make_track(spec, sc.time_grid()), sc.imu, vertical="surface")
        got = results[k][spec.name][1]
        np.testing.assert_array_equal(got.t, ref.t)
        for var in ("position_sigma", "velocity_sigma", "attitude_sigma"):
            a, b = getattr(got, var), getattr(ref, var)
            assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b)), var
        assert np.max(np.hypot(*ref.position_sigma[-1, :2].T)) > 10.0  # a real error, metres


def test_lincov_variance_is_affine_in_the_gyro_bias_variance(grades):
    # independent error sources add in variance: sigma_e^2(t) = A(t) + B(t) g^2 for gyro bias g
    sw, params, results = grades
    for track in ("circle", "straight"):
        for accel in (0.06, 0.6):
            g = np.array([0.01, 0.1, 1.0])
            v = np.array(
                [
                    results[sw.paths.index(f"gyro_bias_deg_per_h~{S.format_value(x)}/accel_bias_mg~{accel}")][
                        track
                    ][1].position_sigma[-1, :2]
                    ** 2
                    for x in g
                ]
            )
            slope = (v[1] - v[0]) / (g[1] ** 2 - g[0] ** 2)
            predicted = v[0] + slope * (g[2] ** 2 - g[0] ** 2)
            np.testing.assert_allclose(v[2], predicted, rtol=1e-8)
            assert np.all(slope > 0)


def test_summary_rows_are_points_times_tracks(grades):
    sw, params, results = grades
    points = []
    for p, res in zip(params, results):
        points.append(
            (p, {name: SP.point_stats("lincov", r.t, r.position_sigma) for name, (_, r) in res.items()})
        )
    rows = SP.summary_rows(points)
    assert len(rows) == sw.size * 2
    assert sorted((r["point"], r["track"]) for r in rows) == sorted(
        (p, t) for p in sw.paths for t in ("circle", "straight")
    )
    for row in rows:
        lc = results[sw.paths.index(row["point"])][row["track"]][1]
        h = np.hypot(lc.position_sigma[:, 0], lc.position_sigma[:, 1])
        assert row["horizontal_1sigma_final_m"] == pytest.approx(h[-1], rel=1e-12)
        assert row["horizontal_3sigma_peak_m"] == pytest.approx(3 * h.max(), rel=1e-12)
        assert row["horizontal_1sigma_peak_m"] >= row["horizontal_1sigma_final_m"]
        assert row["up_3sigma_final_m"] == pytest.approx(3 * lc.position_sigma[-1, 2], rel=1e-12, abs=1e-12)
        assert row["imu.gyro_bias_deg_per_h"] in (0.01, 0.1, 1.0) and math.isnan(row["max_abs_east_m"])
        assert row["duration_h"] == DURATION_H and row["histories"] is None


def test_montecarlo_point_equals_propagate_and_its_sample_statistics():
    sw = _sweep(CONFIG, "profiles")
    params = S.point_params(CONFIG, sw, sw.point("speed_profile~half-sine"))
    assert params["scenario"]["histories"] == 4 and list(params["scenario"]["tracks"]) == ["straight"]
    res = SP.compute_point(params)
    assert list(res) == ["straight"]
    track, prop = res["straight"]
    assert track.spec.speed_profile == "half-sine"
    spec = tracks.preset("straight", speed_profile="half-sine")
    ref = strapdown.propagate(
        tracks.make_track(spec, tracks.time_grid(DURATION_H * 3600, 1.0)),
        "paper-best-case",
        11,
        np.arange(4),
        vertical="surface",
    )
    np.testing.assert_array_equal(prop.position_error, ref.position_error)
    st = SP.montecarlo_stats(prop.t, prop.position_error)
    assert st["max_abs_horizontal_m"] >= max(st["max_abs_east_m"], st["max_abs_north_m"]) > 0


def test_montecarlo_stats_closed_form():
    # two histories +f(t), -f(t) on east and 3 f on north: sample std (ddof=1) = sqrt(2)|f|
    t = np.linspace(0.0, 3600.0, 61)
    f = np.sin(np.pi * t / 3600.0) * 100.0  # peak 100 m at 0.5 h
    e = np.zeros((2, t.size, 3))
    e[0, :, 0], e[1, :, 0] = f, -f
    e[0, :, 1], e[1, :, 1] = 3 * f, -3 * f
    e[:, :, 2] = 5.0  # the same in both: zero spread
    st = SP.montecarlo_stats(t, e)
    assert st["horizontal_1sigma_peak_m"] == pytest.approx(math.sqrt(2) * math.sqrt(10) * 100.0, rel=1e-12)
    assert st["horizontal_1sigma_peak_time_h"] == pytest.approx(0.5)
    assert st["horizontal_3sigma_final_m"] == pytest.approx(0.0, abs=1e-9)
    assert st["up_3sigma_peak_m"] == pytest.approx(0.0, abs=1e-12)
    assert (st["max_abs_east_m"], st["max_abs_north_m"], st["max_abs_up_m"]) == pytest.approx((100, 300, 5))
    assert st["max_abs_horizontal_m"] == pytest.approx(math.sqrt(10) * 100.0)
    with pytest.raises(ValueError, match=">= 2 histories"):
        SP.montecarlo_stats(t, e[:1])


# --------------------------------------------------------------------------- workflow
def _planned(workdir, *args):
    return sorted(planned_outputs(workdir, *args)[0])


@pytest.mark.slow
@pytest.mark.skipif(not (ROOT / "workflow" / "rules" / "sweeps.smk").is_file(), reason="no sweep rules")
def test_workflow_sweep_runs_and_adding_a_value_schedules_only_the_new_point(tmp_path):
    config = copy.deepcopy(CONFIG)
    config["sweeps"] = {
        "tw": {
            "base": "tiny",
            "method": "lincov",
            "grid": {"imu.gyro_bias_deg_per_h": [0.01, 0.1], "imu.accel_bias_mg": [0.06]},
        }
    }
    make_workdir(tmp_path, config)
    cfg = tmp_path / "config" / "config.yaml"
    base = "results/sweeps/tw"
    summary = [f"{base}/summary.{ext}" for ext in ("csv", "nc", "png")]
    points = [f"{base}/points/gyro_bias_deg_per_h~{g}/accel_bias_mg~0.06.nc" for g in ("0.01", "0.1")]
    assert set(points + summary) <= set(_planned(tmp_path))  # rule all asks for the sweep

    snakemake(tmp_path, "--cores", "2", f"{base}/summary.csv")
    for path in points + summary + ["results/logs/sweep_summary/tw.log"]:
        assert (tmp_path / path).is_file(), path
    df = pd.read_csv(tmp_path / base / "summary.csv")
    assert len(df) == 2 * 2 and set(df["track"]) == {"circle", "straight"}
    assert list(df["point"].unique()) == [p.split("/points/")[1][:-3] for p in points]
    # the file of a point equals the LinCov of the equivalent scenario run alone
    ds = netcdf.open_product(tmp_path / points[1], decode_times=False)
    sc = lscen.resolve_scenario(
        {
            "scenarios": {
                "a": {
                    "tracks": ["straight"],
                    "duration_h": DURATION_H,
                    "imu": {"preset": "paper-best-case", "gyro_bias_deg_per_h": 0.1, "accel_bias_mg": 0.06},
                }
            }
        },
        "a",
    )
    ref = lincov.covariance(tracks.make_track(sc.tracks[0], sc.time_grid()), sc.imu)
    got = ds["position_sigma"].sel(track="straight").transpose("time", "enu").values
    assert np.max(np.abs(got - ref.position_sigma)) <= 1e-12 * np.max(ref.position_sigma)
    row = df[
        (df["point"] == "gyro_bias_deg_per_h~0.1/accel_bias_mg~0.06") & (df["track"] == "straight")
    ].iloc[0]
    assert row["horizontal_3sigma_final_m"] == pytest.approx(
        3 * np.hypot(*ref.position_sigma[-1, :2]), rel=1e-12
    )
    summ = netcdf.open_product(tmp_path / base / "summary.nc")
    assert dict(summ.sizes) == {"point": 2, "track": 2}
    assert _planned(tmp_path, f"{base}/summary.csv") == []  # nothing left to do

    config["sweeps"]["tw"]["grid"]["imu.gyro_bias_deg_per_h"].append(1)
    cfg.write_text(yaml.safe_dump(config, sort_keys=False))
    assert _planned(tmp_path, f"{base}/summary.csv") == sorted(
        [f"{base}/points/gyro_bias_deg_per_h~1/accel_bias_mg~0.06.nc"] + summary
    )


@pytest.mark.parametrize("final_m, unit", [(0.25, "m"), (450.0, "m"), (600.0, "km")])
def test_summary_figure_unit_follows_the_errors(final_m, unit):
    """Aided filters reach centimetres: their sweep figure reads in metres; IMU-only studies in km.
    The plotted values are the rows' metres divided by that unit, whatever it is."""
    rows = [
        {
            "point": f"range_m~{x:g}",
            "track": "circle",
            "duration_h": 6.0,
            "aiding.links.relay.range_m": x,
            "horizontal_3sigma_final_m": final_m * x,
            "horizontal_3sigma_peak_m": final_m * x,
            "max_abs_horizontal_m": math.nan,
        }
        for x in (1.0, 2.0)
    ]
    fig = sweep_summary_figure(rows, ["aiding.links.relay.range_m"], "aiding", title="t " * 80)
    ax = fig.axes[0]
    assert ax.get_ylabel().endswith(f"[{unit}]")
    scale = 1000.0 if unit == "km" else 1.0
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [final_m / scale, 2 * final_m / scale])
    assert "\n" in fig.get_suptitle()  # a long title wraps to the figure's width
    plt.close(fig)


def test_a_point_reports_each_track_done_to_its_progress_and_its_results_do_not_change(grades):
    """compute_point tells its progress add(1) once per track of the point, and a point run with
    progress gives the same sigmas, bit for bit, as without."""
    _sw, params, results = grades

    class Count:
        def __init__(self):
            self.n = 0

        def add(self, n=1):
            self.n += n

    count = Count()
    res = SP.compute_point(params[0], progress=count)
    assert count.n == len(SP.point_scenario(params[0]).tracks) == len(res) >= 1
    for name, (_track, lc) in res.items():
        np.testing.assert_array_equal(lc.position_sigma, results[0][name][1].position_sigma)


#: Attributes that name the moment or the instance a file was written (lunarnav.io.netcdf's
#: provenance), not its content.
_WRITTEN_ATTRS = ("date_created", "date_modified", "date_issued", "history", "id")


def _content(path):
    ds = netcdf.open_product(path, decode_times=False).load()
    ds.attrs = {k: v for k, v in ds.attrs.items() if k not in _WRITTEN_ATTRS}
    return ds


@pytest.mark.slow
@pytest.mark.skipif(not (ROOT / "workflow" / "rules" / "sweeps.smk").is_file(), reason="no sweep rules")
def test_one_job_per_sweep_writes_the_point_files_of_one_job_per_point(tmp_path):
    # the same two-point sweep as above, run per point (the schema's default) and then as one
    # job (sweep_jobs: sweep, config/config.yaml's choice): every point file the same
    config = copy.deepcopy(CONFIG)
    config["sweeps"] = {
        "tw": {"base": "tiny", "method": "lincov", "grid": {"imu.gyro_bias_deg_per_h": [0.01, 0.1]}}
    }
    make_workdir(tmp_path, config)
    base = "results/sweeps/tw"
    points = [f"{base}/points/gyro_bias_deg_per_h~{g}.nc" for g in ("0.01", "0.1")]
    snakemake(tmp_path, "--cores", "2", *points)
    per_point = [_content(tmp_path / p) for p in points]
    for p in points:
        assert (tmp_path / "results/benchmarks/sweep_point/tw" / Path(p).name).with_suffix(".tsv").is_file()

    config["sweep_jobs"] = "sweep"
    (tmp_path / "config" / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    for p in points:
        (tmp_path / p).unlink()
    out, proc = planned_outputs(tmp_path, *points)
    text = proc.stdout + proc.stderr
    # one job (rule sweep_points_tw) plans both points
    assert sorted(out) == sorted(points) and text.count("rule sweep_points_tw:") == 1, text[-3000:]
    assert "rule sweep_point:" not in text
    snakemake(tmp_path, "--cores", "2", *points)
    for p, ref in zip(points, per_point):
        got = _content(tmp_path / p)
        assert got.identical(ref), p
    log = (tmp_path / "results/logs/sweep_points/tw.log").read_text()
    assert log.count("wrote ") == 2
    assert (tmp_path / "results/benchmarks/sweep_points/tw.tsv").is_file()  # benchmarks/rule_table.py
    assert planned_outputs(tmp_path, *points)[0] == []  # nothing left to do

    # a new grid value: the sweep's one job again, all its points
    config["sweeps"]["tw"]["grid"]["imu.gyro_bias_deg_per_h"].append(1)
    (tmp_path / "config" / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    new = f"{base}/points/gyro_bias_deg_per_h~1.nc"
    assert sorted(planned_outputs(tmp_path, new)[0]) == sorted(points + [new])

"""Summary tables and the paper report on synthetic cubes with known statistics."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from lunarnav.core import paper, tracks
from lunarnav.core.constants import HOUR, KM
from lunarnav.core.error_statistics import history_statistics
from lunarnav.core.frames import ENU
from lunarnav.io import products
from lunarnav.report import markdown as report
from lunarnav.report import tables as T
from lunarnav.report.table_writer import write_table
from lunarnav.study.scenario import track_to_config

EPOCH = "2006-05-01T00:00:00Z"


def synthetic_cube(track, err, t):
    """A minimal cube: position_error (history, enu, time) [m] from err (n_hist, n_time, 3), with
    the full-rate statistics the propagation job stores beside it."""
    checks = T.checkpoint_times(t)
    stats = products.statistics_variables({"position_error": history_statistics(t, err, checks)}, EPOCH)
    return xr.Dataset(
        {
            "position_error": (("history", "enu", "time"), np.transpose(err, (0, 2, 1)), {"units": "m"}),
            **stats,
        },
        coords={
            "history": np.arange(err.shape[0]),
            "enu": ["east", "north", "up"],
            "time": ("time", t, {"units": f"seconds since {EPOCH}"}),
            "checkpoint": products.checkpoint_coordinate(checks, EPOCH),
        },
        attrs={"lunarnav_track": track},
    )


@pytest.fixture(scope="module")
def cubes():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 6 * HOUR + 1, 60.0)  # 6 h at one sample a minute
    growth = (t / t[-1])[None, :, None]
    circle = rng.normal(size=(20, t.size, 3)) * growth * np.array([1500.0, 2000.0, 10.0])
    straight = rng.normal(size=(20, t.size, 3)) * growth * np.array([2500.0, 1000.0, 10.0])
    return {
        "circle": synthetic_cube("circle", circle, t),
        "straight": synthetic_cube("straight", straight, t),
    }, t


def test_paper_bounds_are_the_papers_numbers():
    """PAPER_BOUNDS_KM against the paper's own sentences (tests/data/paper_results_quote.txt)."""
    quote = (Path(__file__).parent / "data" / "paper_results_quote.txt").read_text()
    pattern = (
        r"for the (circular|straight) .*? is less than ([\d.]+) km in the topocentric x dimension, "
        r"([\d.]+) km in the topocentric y dimension, and ([\d.]+) km in the topocentric z dimension"
    )
    quoted = {
        ("circle" if m[0] == "circular" else "straight"): dict(zip(ENU, map(float, m[1:])))
        for m in re.findall(pattern, quote)
    }
    assert set(quoted) == {"circle", "straight"}
    assert paper.PAPER_BOUNDS_KM == quoted
    assert paper.paper_bounds("circle", 6 * HOUR) == paper.PAPER_BOUNDS_KM["circle"]
    assert paper.paper_bounds("circle", 600.0) is None and paper.paper_bounds("static", 6 * HOUR) is None


def test_checkpoints_use_the_times_the_run_has():
    assert T.checkpoint_times(np.arange(0.0, 21601.0)) == [3600.0, 10800.0, 21600.0]
    assert T.checkpoint_times(np.arange(0.0, 7201.0)) == [3600.0, 7200.0]
    assert T.checkpoint_times(np.arange(0.0, 601.0)) == [600.0]
    assert [T.checkpoint_label(s) for s in (3600.0, 21600.0, 600.0, 90.0)] == ["1h", "6h", "10min", "90s"]


def test_summary_numbers_equal_direct_recomputation(cubes):
    cubes, t = cubes
    df = T.summary_table(cubes, scenario="synthetic")
    assert len(df) == 2 * 4
    assert list(df["axis"][:4]) == ["east", "north", "up", "horizontal"]
    for track, cube in cubes.items():
        err = cube["position_error"].transpose("history", "time", "enu").values  # m
        hor = np.sqrt(err[..., 0] ** 2 + err[..., 1] ** 2)
        for j, axis in enumerate(["east", "north", "up", "horizontal"]):
            row = df[(df.track == track) & (df.axis == axis)].iloc[0]
            val = hor if axis == "horizontal" else np.abs(err[..., j])
            assert row["max_abs_km"] == pytest.approx(val.max() / KM, rel=1e-12)
            k, i = np.unravel_index(np.argmax(val), val.shape)
            assert row["history_max"] == k and row["t_max_h"] == pytest.approx(t[i] / HOUR)
            end = err[:, -1, :2] if axis == "horizontal" else err[:, -1, j : j + 1]
            assert row["rms_end_km"] == pytest.approx(
                np.sqrt(np.mean(np.sum(end**2, axis=1))) / KM, rel=1e-12
            )
            for hours in (1, 3, 6):
                i = int(np.argmin(np.abs(t - hours * HOUR)))
                for q in (50, 95, 99):
                    assert row[f"p{q}_{hours}h_km"] == pytest.approx(
                        np.percentile(val[:, i], q) / KM, rel=1e-12
                    )
            bound = paper.PAPER_BOUNDS_KM[track].get(axis)
            if bound:
                assert row["paper_bound_km"] == bound
                assert row["ratio_to_paper"] == pytest.approx(row["max_abs_km"] / bound)
            else:
                assert np.isnan(row["paper_bound_km"]) and row["verdict"] == ""


def test_verdict_thresholds():
    assert [T.verdict(r) for r in (0.2, 0.5, 0.9, 1.0, 1.01, float("nan"))] == [
        "smaller",
        "agrees",
        "agrees",
        "agrees",
        "exceeds",
        "",
    ]


def test_csv_and_markdown_round_trip(cubes, tmp_path):
    cubes, _ = cubes
    df = T.summary_table(cubes, scenario="synthetic")
    write_table(df, tmp_path / "s.csv", tmp_path / "s.md", T.summary_markdown(df, "synthetic"))
    back = pd.read_csv(tmp_path / "s.csv")
    np.testing.assert_allclose(back["max_abs_km"], df["max_abs_km"], rtol=1e-8)
    md = (tmp_path / "s.md").read_text()
    table_rows = [ln for ln in md.splitlines() if ln.startswith("| circle") or ln.startswith("| straight")]
    assert len(table_rows) == 2 * len(df)  # the comparison table and the statistics table
    assert "| track | axis | max abs error [km]" in md


def _row(track, axis, vmax, bound):
    ratio = vmax / bound if bound else np.nan
    return {
        "scenario": "paper",
        "track": track,
        "axis": axis,
        "histories": 20,
        "max_abs_km": vmax,
        "t_max_h": 5.0,
        "history_max": 3,
        "paper_bound_km": bound if bound else np.nan,
        "ratio_to_paper": ratio,
        "verdict": T.verdict(ratio),
        "rms_end_km": vmax / 2,
        "p50_6h_km": vmax / 3,
    }


def test_report_states_agreement_and_the_vertical_axis():
    df = pd.DataFrame(
        [
            _row("circle", "east", 3.6, 4.5),
            _row("circle", "north", 6.6, 5.5),
            _row("circle", "up", 0.002, 5.0),
            _row("circle", "horizontal", 7.0, None),
        ]
    )
    resolved = {
        "name": "paper",
        "histories": 20,
        "imu_label": "paper-best-case",
        "duration_h": 6.0,
        "rate_hz": 1.0,
        "vertical": "surface",
        "seed": 1,
        "tracks": {"circle": track_to_config(tracks.preset("circle"))},
    }
    text = report.scenario_report(df, resolved)
    agrees = text.split("## Where the reproduction agrees with the paper")[1].split("## Where it does not")[0]
    does_not = text.split("## Where it does not")[1].split("### Maximum")[0]
    assert "east: max |error| 3.60 km" in agrees and "ratio 0.80" in agrees
    assert "north: max |error| 6.60 km" in does_not and "exceeds" in does_not
    assert "cannot produce" in does_not and "circle < 5 km" in does_not and "circle 2.0 m" in does_not
    # geometric drop of a 7-km horizontal error below the local level: d^2 / (2 R) = 14.1 m
    assert "14.1 m" in does_not
    assert "Set-up: the same as the paper's figures 3 and 4." in text

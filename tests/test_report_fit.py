"""Reports that fit the study they describe: the paper only where the scenario has something
of it, the run's own checkpoints, the end of any run, a rover's speed, ratios outside their band.

The user scenario of these tests is what a new user writes: their own IMU, their own site,
a 2-h lap of the preset circle (which makes a 13.1 m/s "rover").
"""

import copy
import math
import re
import sys

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import ROOT, make_workdir, snakemake
from scipy.stats import chi2
from snakemake.utils import update_config

from lunarnav.core import paper, tracks
from lunarnav.core.constants import DEG, HOUR, R_MOON
from lunarnav.report import aiding_tables, paper_scope, tables
from lunarnav.report import markdown as report
from lunarnav.study import plausibility
from lunarnav.study import scenario as S
from lunarnav.study.check import check_study

#: A user's own study: an IMU of their own, a site of their own (30 N, 20 E) and a 2-h lap
#: of the preset circle.
USER = {
    "seed": 11,
    "epoch": "2026-01-28T10:00:00Z",
    "maxima_histories": 0,
    "tracks": {"loop": {"preset": "circle", "duration_h": 2, "center_lat_deg": 30, "center_lon_deg": 20}},
    "scenarios": {
        "mine": {
            "tracks": ["loop"],
            "histories": 3,
            "imu": {"preset": "tactical-grade", "gyro_bias_deg_per_h": 0.5},
            "duration_h": 2,
            "rate_hz": 1,
            "histories_per_job": 3,
        }
    },
}
#: Words that name the paper (its report number, its authors, its figures and bounds).
PAPER_WORDS = re.compile(r"paper|NASA|TM-2006|Welch|Connolly|figure [34]\b", re.IGNORECASE)


def _resolved(config, name):
    return S.resolved_config(S.resolve_all(config)[name])


def _shipped(extras=False):
    """The shipped configuration (with ``config/extras.yaml`` merged in as ``--configfile``
    merges it: Snakemake's own ``update_config``), checked and with the schema's defaults."""
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    if extras:
        update_config(cfg, yaml.safe_load((ROOT / "config" / "extras.yaml").read_text()))
    return check_study(cfg).config


def test_only_the_papers_own_scenario_is_a_reproduction():
    cfg = _shipped()
    assert paper_scope.paper_relation(_resolved(cfg, "paper")) == "reproduction"
    # the paper's IMU on its track shapes elsewhere, or for 1 h: variants, never a reproduction
    for name in ("south-pole-earth-up", "chelmins-2009"):
        assert paper_scope.paper_relation(_resolved(cfg, name)) == "variant"
    assert paper_scope.paper_relation(_resolved(_shipped(extras=True), "far-side")) == "variant"
    assert paper_scope.paper_relation(_resolved(USER, "mine")) == "own"
    # a track called "circle" that is not the paper's circle gets no bounds and no figure number
    moved = copy.deepcopy(USER)
    moved["tracks"] = {"circle": {"center_lat_deg": 30}}
    moved["scenarios"]["mine"].update(tracks=["circle"], imu="paper-best-case", duration_h=6)
    r = _resolved(moved, "mine")
    assert not paper_scope.is_paper_track("circle", r["tracks"]["circle"])
    assert paper_scope.track_bounds(r, "circle") is None and paper_scope.paper_figure(r, "circle") is None
    r = _resolved(cfg, "paper")
    assert paper_scope.track_bounds(r, "circle") == paper.PAPER_BOUNDS_KM["circle"]
    assert paper_scope.paper_figure(r, "straight") == 4


def test_top_speed_of_a_circle_lap_is_its_circumference_over_its_duration():
    # a small circle of angular radius rho on a sphere of radius R is 2 pi R sin(rho) round
    rho = paper.CIRCLE_START_LAT_DEG * DEG
    for hours in (6.0, 2.0):
        spec = tracks.preset("circle", duration=hours * HOUR)
        v = plausibility.track_top_speed(spec, hours * HOUR)
        assert v == pytest.approx(2 * math.pi * R_MOON * math.sin(rho) / (hours * HOUR), rel=1e-9)
    assert plausibility.track_top_speed(tracks.preset("circle"), 6 * HOUR) == pytest.approx(
        paper.CIRCLE_SPEED_M_S, abs=5e-4
    )
    # the half-sine straight track peaks at pi/2 times its mean speed, in the middle of each leg
    spec = tracks.preset("straight")
    mean = 2 * rho * R_MOON / (paper.STRAIGHT_LEG_H * HOUR)
    assert plausibility.track_top_speed(spec, 6 * HOUR) == pytest.approx(math.pi / 2 * mean, rel=1e-6)


def test_speed_warnings_name_the_fast_track_only():
    sc = S.resolve_all(USER)["mine"]
    (w,) = plausibility.speed_warnings(sc, 5.0)
    assert (w.scenario, w.track) == ("mine", "loop") and w.speed_m_per_s == pytest.approx(13.12, abs=0.01)
    assert "13.1 m/s" in str(w) and "implausible_speed_m_per_s" in str(w)
    assert plausibility.speed_warnings(sc, 20.0) == []
    shipped = S.resolve_all(_shipped())
    assert all(plausibility.speed_warnings(s, 5.0) == [] for s in shipped.values())  # 4.375 m/s < 5


def _summary_rows(track, checks_h, histories=3):
    rows = []
    for axis in tables.AXES:
        row = {
            "scenario": "mine",
            "track": track,
            "axis": axis,
            "error_frame": "enu",
            "histories": histories,
            "max_abs_km": 0.8,
            "t_max_h": 1.9,
            "history_max": 1,
            "paper_bound_km": math.nan,
            "ratio_to_paper": math.nan,
            "verdict": "",
            "rms_end_km": 0.5,
        }
        for h in checks_h:
            for q in tables.QUANTILES:
                row[f"p{q:g}_{tables.checkpoint_label(h * HOUR)}_km"] = 0.1 * h
        rows.append(row)
    return pd.DataFrame(rows)


def _comparison(ratios, n):
    rows = []
    for (axis, h), ratio in ratios.items():
        rows.append(
            {
                "track": "loop",
                "axis": axis,
                "time_h": h,
                "lincov_sigma_m": 100.0,
                "mc_std_m": 100.0 * ratio,
                "ratio": ratio,
                "histories": n,
                "ratio_se": 1 / math.sqrt(2 * (n - 1)),
                "error_frame": "enu",
            }
        )
    return pd.DataFrame(rows)


def _budget(h):
    return pd.DataFrame(
        [
            {"track": "loop", "source": s, "axis": a, "time_h": h, "sigma_m": 1.0, "share": sh}
            for a in ("east", "north")
            for s, sh in (("accel_bias", 0.7), ("gyro_bias", 0.3), ("TOTAL", 1.0))
        ]
    )


def test_a_users_own_scenario_report_says_nothing_of_the_paper():
    r = _resolved(USER, "mine")
    sc = S.resolve_all(USER)["mine"]
    lc = report.lincov_markdown(_comparison({("east", 1.0): 1.0, ("east", 2.0): 1.0}, 3), _budget(2.0))
    text = report.scenario_report(
        _summary_rows("loop", (1.0, 2.0)),
        r,
        sections=[lc],
        warnings=plausibility.speed_warnings(sc, 5.0),
    )
    assert not PAPER_WORDS.search(text), PAPER_WORDS.search(text)
    assert text.startswith("# Scenario `mine`: IMU `")
    # the run's own checkpoints, never "1, 3 and 6 h"
    assert "at 1 h and 2 h (the checkpoints of this run)" in text
    assert not re.search(r"\b[36] ?h\b", text)
    assert "p50 at 2h [km]" in text
    # the speed warning, with its number
    assert "## Warning: not a rover's speed" in text and "13.1 m/s (47 km/h)" in text


def test_ratios_outside_their_band_are_flagged():
    n = 20  # the paper's histories: band sqrt(chi2_{19}(q) / 19)
    lo, hi = (math.sqrt(chi2.ppf(q, n - 1) / (n - 1)) for q in (0.025, 0.975))
    assert (round(lo, 2), round(hi, 2)) == (0.68, 1.31)
    ratios = {("east", 1.0): 1.336, ("north", 1.0): 1.0, ("east", 6.0): 0.9, ("north", 6.0): 0.7}
    text = report.lincov_markdown(_comparison(ratios, n), _budget(6.0))
    assert "in its 95 % band 0.68-1.31" in text
    row = next(line for line in text.splitlines() if "| 1.336 |" in line)
    assert row.endswith("| **no** |")
    assert "**Outside the band: 1 of 4 ratios**: loop east at 1h (1.336)" in text
    assert "no evidence against the LinCov on its own" in text
    text = report.lincov_markdown(_comparison({k: 1.0 for k in ratios}, n), _budget(6.0))
    assert "Every ratio lies inside its band (4 of 4)" in text


def test_aiding_summary_has_the_end_of_any_run():
    t2 = np.array([300.0, 3600.0, 7200.0])

    def row(arch, h):
        out = {"track": "loop", "architecture": arch, "montecarlo_histories": 0}
        out.update({f"horizontal_3sigma_{s}_m": math.nan for s in ("5min", "1h", "3h", "6h")})
        for t, v in zip(t2, h):
            if t in (300.0, 3600.0):
                out[f"horizontal_3sigma_{'5min' if t == 300.0 else '1h'}_m"] = v
        out.update(
            horizontal_3sigma_final_m=h[-1],
            horizontal_3sigma_peak_m=max(h),
            fix_fraction=1.0,
            time_to_converge_h=0.1,
        )
        return out

    df = pd.DataFrame([row("imu", [1.0, 50.0, 400.0]), row("imu+all", [0.5, 0.7, 0.9])])
    text = aiding_tables.aiding_markdown(df)
    header = text.splitlines()[0]
    assert "3σ 5 min [m]" in header and "3σ 1 h [m]" in header and "3σ end of run [m]" in header
    assert "3 h" not in header and "6 h" not in header
    assert "| loop | imu | 1.000 | 50.000 | 400.000 |" in text
    # a 6-h run: the end is the 6-h column, not repeated
    df6 = df.assign(horizontal_3sigma_6h_m=df["horizontal_3sigma_final_m"])
    assert "end of run" not in aiding_tables.aiding_markdown(df6).splitlines()[0]


@pytest.mark.slow
def test_user_study_end_to_end(tmp_path):
    """The tiny user study run by Snakemake: its REPORT, logs and figure say nothing of the paper."""
    work = make_workdir(tmp_path, USER)
    proc = snakemake(work, "--cores", "2", "results/mine/REPORT.md", "results/figures/mine/loop.png")
    assert "lunarnav warning: scenario mine, track loop: top speed 13.1 m/s" in proc.stderr
    text = (work / "results/mine/REPORT.md").read_text()
    lines_about_paper = [ln for ln in text.splitlines() if PAPER_WORDS.search(ln)]
    assert lines_about_paper == []
    assert "at 1 h and 2 h (the checkpoints of this run)" in text and "13.1 m/s" in text
    assert "WARNING" in (work / "results/logs/tracks/mine/loop.log").read_text()
    # the figure job's params: no paper figure to cite, no bounds to draw
    sys.path.insert(0, str(work / "workflow" / "scripts"))
    import _helpers  # noqa: PLC0415 - the workflow's own helper, importable only from its folder

    job = _helpers.mock_snakemake("figures", root=work, scenario="mine", track="loop")
    assert job.params.figure is None and job.params.bounds is None

"""End to end: the Snakemake workflow on a tiny study in a temporary directory.

Two scenarios: ``tiny`` (2 histories, 10 minutes, both tracks, one history per job) and
``other`` (1 history, 2 minutes, circle) -- so that changing one scenario can be shown to
rerun nothing of the other (TINY and the ``study`` fixture are in conftest.py, shared with
test_lincov_workflow.py). About 30 s on two cores.
"""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import yaml

# the tiny study, its `study` fixture (one run per session) and the helpers live in conftest.py
from conftest import ROOT, TINY, make_workdir, planned_outputs, snakemake  # noqa: E402

from lunarnav.core import paper
from lunarnav.io import netcdf
from lunarnav.study.check import check_study


def test_all_outputs_and_logs_exist(study):
    r = study / "results"
    for track in ("circle", "straight"):
        for path in (
            f"tracks/tiny/{track}.nc",
            f"noise/tiny/{track}.nc",
            f"cubes/tiny/{track}.nc",
            f"figures/tiny/{track}.png",
            f"figures/tiny/{track}.pdf",
            f"runs/tiny/{track}/batch0-1.nc",
            f"runs/tiny/{track}/batch1-2.nc",
            f"logs/propagate/tiny/{track}/batch0-1.log",
            f"logs/cube/tiny/{track}.log",
        ):
            assert (r / path).is_file() and (r / path).stat().st_size > 0, path
    for path in (
        "tables/tiny/summary.csv",
        "tables/tiny/summary.md",
        "tiny/REPORT.md",
        "cubes/other/circle.nc",
        "other/REPORT.md",
    ):
        assert (r / path).is_file(), path
    assert "propagating histories 1..1" in (r / "logs/propagate/tiny/straight/batch1-2.log").read_text()
    assert not list(r.rglob("*.tmp")), "temporary files left behind"


def test_cube_dims_units_attributes(study):
    cube = netcdf.open_product(study / "results/cubes/tiny/circle.nc", decode_times=False)
    assert cube["position_error"].dims == ("history", "enu", "time")
    assert cube.sizes["history"] == 2 and cube.sizes["time"] == 601
    assert list(cube["enu"].values) == ["east", "north", "up"]
    assert cube["time"].attrs["units"] == "seconds since 2006-05-01T00:00:00Z"
    assert cube["time"].values[-1] == 600.0
    assert (
        cube["position_error"].attrs["units"],
        cube["velocity_error"].attrs["units"],
        cube["attitude_error"].attrs["units"],
    ) == ("m", "m s-1", "rad")
    assert cube["latitude"].attrs["units"] == "degrees_north" and cube["height"].attrs["units"] == "m"
    a = cube.attrs
    assert a["Conventions"] == "CF-1.11, ACDD-1.3"
    assert a["snakemake_version"].startswith("9.")
    assert a["lunarnav_version"]
    resolved = json.loads(a["lunarnav_scenario"])
    assert (
        resolved["name"] == "tiny" and resolved["histories"] == 2 and list(resolved["tracks"]) == ["circle"]
    )
    # errors are physical: zero at the start; at 10 min the east/north errors of the two
    # histories are draws of the LinCov's 1-sigma (about 100 m: the Schuler response
    # b / w_s^2 (1 - cos w_s t) to the 0.06-mg bias): all within 5 sigma, not all below 0.01
    pe = netcdf.errors_array(cube)
    assert np.all(pe[:, 0] == 0.0)
    lc = netcdf.open_product(study / "results/lincov/tiny/circle.nc", decode_times=False)
    sigma = lc["position_sigma"].sel(enu=["east", "north"]).isel(time=-1).values
    assert 50.0 < sigma.min() and sigma.max() < 200.0
    z = np.abs(pe[:, -1, :2]) / sigma
    assert z.max() < 5.0 and z.max() > 0.01


@pytest.mark.filterwarnings("ignore:The ioos_sos checker is deprecated:DeprecationWarning")
def test_cubes_pass_cf_1_11(study, tmp_path):
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    CheckSuite.load_all_available_checkers()
    for path in sorted((study / "results/cubes").rglob("*.nc")):
        out = tmp_path / (path.stem + ".json")
        passed, errors = ComplianceChecker.run_checker(
            str(path), ["cf:1.11"], 0, "normal", output_filename=str(out), output_format="json"
        )
        report = json.loads(out.read_text())["cf:1.11"]
        assert passed and not errors and report["high_count"] == 0 and report["medium_count"] == 0, (
            path,
            report,
        )


def test_summary_table_equals_recomputation_from_the_cubes(study):
    df = pd.read_csv(study / "results/tables/tiny/summary.csv")
    assert len(df) == 2 * 4
    for track in ("circle", "straight"):
        cube = netcdf.open_product(study / f"results/cubes/tiny/{track}.nc")
        err = netcdf.errors_array(cube)
        for j, axis in enumerate(("east", "north", "up")):
            row = df[(df.track == track) & (df.axis == axis)].iloc[0]
            assert row["max_abs_km"] == pytest.approx(np.abs(err[..., j]).max() / 1000.0, rel=1e-8)
            assert row["rms_end_km"] == pytest.approx(np.sqrt(np.mean(err[:, -1, j] ** 2)) / 1000.0, rel=1e-8)
            # the paper's maxima are for 6-h runs: a 10-min run is not held against them
            assert np.isnan(row["paper_bound_km"]) and paper.paper_bounds(track, 600.0) is None
        hor = np.hypot(err[..., 0], err[..., 1])
        row = df[(df.track == track) & (df.axis == "horizontal")].iloc[0]
        for q in (50, 95, 99):  # the 10-minute run has only its end as a checkpoint
            assert row[f"p{q}_10min_km"] == pytest.approx(np.percentile(hor[:, -1], q) / 1000.0, rel=1e-8)
    report = (study / "results/tiny/REPORT.md").read_text()
    assert "Not comparable on the horizontal axes" in report and "lasts 0.166667 h" in report
    assert "cannot produce" in report


def test_second_run_has_nothing_to_do(study):
    outputs, proc = planned_outputs(study)
    assert outputs == [], proc.stdout
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_changing_one_scenario_reruns_only_what_depends_on_it(study, tmp_path):
    config = json.loads(json.dumps(TINY))
    config["scenarios"]["other"]["vertical"] = "free"
    changed = tmp_path / "changed.yaml"
    changed.write_text(yaml.safe_dump(config))
    outputs, _ = planned_outputs(study, "--configfile", str(changed))
    # ... and the study-level sites comparison, which holds every site scenario (lunarnav.report.sites)
    assert outputs and all(
        "/other/" in p or p.startswith(("results/other/", "results/sites/")) for p in outputs
    ), outputs
    assert not any(p.startswith("results/tracks/") or p.startswith("results/noise/") for p in outputs), (
        outputs
    )
    # more histories: only the new batches propagate
    config = json.loads(json.dumps(TINY))
    config["scenarios"]["tiny"]["histories"] = 3
    more = tmp_path / "more.yaml"
    more.write_text(yaml.safe_dump(config))
    outputs, _ = planned_outputs(study, "--configfile", str(more))
    runs = sorted(p for p in outputs if p.startswith("results/runs/"))
    assert runs == ["results/runs/tiny/circle/batch2-3.nc", "results/runs/tiny/straight/batch2-3.nc"]
    assert not any("/other/" in p for p in outputs)


def test_html_report(study):
    snakemake(study, "--report", "results/report.html")
    html = (study / "results/report.html").read_text(errors="replace")
    assert "REPORT.md" in html and "summary.csv" in html and "circle.png" in html


@pytest.mark.slow
def test_bad_config_fails_fast_with_one_line(tmp_path):
    config = json.loads(json.dumps(TINY))
    config["scenarios"]["tiny"]["histories"] = 0
    work = make_workdir(tmp_path, config)
    proc = snakemake(work, "--cores", "2", check=False)
    assert proc.returncode != 0
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]
    assert lines == [
        "config.scenarios.tiny.histories: must be an integer in [1, 1000000], got 0"
    ]  # one line, no traceback
    assert not (work / "results").exists()  # stopped before any job
    # a misspelt track: the same path through common.smk (check_study's one line), in process
    config["scenarios"]["tiny"]["histories"] = 2
    config["scenarios"]["tiny"]["tracks"] = ["circle", "strait"]
    with pytest.raises(ValueError) as err:
        check_study(config)
    assert "\n" not in str(err.value)
    assert str(err.value).startswith("config.scenarios.tiny.tracks[1]: unknown track 'strait'")


@pytest.mark.slow
def test_lint_and_snakefmt():
    proc = snakemake(ROOT, "--lint", "--dry-run")
    assert "Congratulations, your workflow is in a good condition!" in proc.stdout + proc.stderr
    fmt = subprocess.run(
        [sys.executable, "-m", "snakefmt", "--check", "Snakefile", "workflow/"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert fmt.returncode == 0, fmt.stdout + fmt.stderr


def test_ci_runs_the_readme_commands():
    readme = (ROOT / "README.md").read_text()
    test_cmd = (
        "python3.11 -m venv .venv && .venv/bin/pip install '.[test]' && .venv/bin/python -m pytest -q -n auto"
    )
    run_cmd = "python3.11 -m venv .venv && .venv/bin/pip install . && .venv/bin/snakemake --cores 2"
    assert test_cmd in readme and run_cmd in readme
    ci = (ROOT / ".ci" / "run").read_text()
    assert ci.startswith("#!/usr/bin/env bash") and "set -euo pipefail" in ci
    commands = [
        ln.replace('"$PYTHON"', "python3.11").replace(" </dev/null", "")
        for ln in ci.splitlines()
        if ln.strip() and not ln.startswith("#")
    ]
    assert test_cmd in commands  # then ruff and lint-imports (test_lint_and_snakefmt: the rest)
    assert any(c.startswith(".venv/bin/ruff check") for c in commands[commands.index(test_cmd) :])

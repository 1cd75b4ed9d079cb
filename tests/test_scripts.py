"""Workflow scripts run outside Snakemake, and the jobs run the checkout's code.

A script run directly builds its ``snakemake`` object from the workflow itself
(``workflow/scripts/_helpers.py``: ``mock_snakemake``), so its params are the rule's:
the file it writes equals the one Snakemake wrote, except that it records no Snakemake
version. The last test is the checkout-code experiment: a different ``lunarnav``
first on the path must not be what the jobs run.
"""

import copy
import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import ROOT, TINY, make_workdir, planned_outputs, snakemake

from lunarnav.io import netcdf

SCRIPTS = ROOT / "workflow" / "scripts"


def _copy_study(study, dest):
    """A copy of the finished study (results with their times; no .snakemake)."""
    shutil.copytree(study, dest, ignore=shutil.ignore_patterns(".snakemake", "__pycache__"), symlinks=True)
    return dest


def _run_script(workdir, script, *args, cwd=None):
    proc = subprocess.run(
        [sys.executable, str(workdir / "workflow" / "scripts" / script), *args],
        cwd=cwd or workdir,
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    return proc


def _helpers_module(workdir):
    spec = importlib.util.spec_from_file_location(
        "_helpers_under_test", workdir / "workflow/scripts/_helpers.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _same_data(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def test_direct_track_job_equals_the_snakemake_job(study, tmp_path):
    """make_track.py run from another folder writes what rule tracks wrote (same params)."""
    work = _copy_study(study, tmp_path / "copy")
    target = work / "results/tracks/tiny/circle.nc"
    target.unlink()
    _run_script(work, "make_track.py", "scenario=tiny", "track=circle", cwd=tmp_path)
    ours, theirs = netcdf.open_product(target), netcdf.open_product(study / "results/tracks/tiny/circle.nc")
    _same_data(ours, theirs)
    assert json.loads(ours.attrs["lunarnav_scenario"]) == json.loads(theirs.attrs["lunarnav_scenario"])
    assert "snakemake_version" in theirs.attrs and "snakemake_version" not in ours.attrs
    assert (work / "results/logs/tracks/tiny/circle.log").read_text().count("wrote") == 1


def test_direct_lincov_and_table_jobs_equal_the_snakemake_jobs(study, tmp_path):
    work = _copy_study(study, tmp_path / "copy")
    for path in ("results/lincov/other/circle.nc", "results/tables/tiny/summary.csv"):
        (work / path).unlink()
    _run_script(work, "lincov.py", "scenario=other", "track=circle")
    _run_script(work, "summary_table.py", "scenario=tiny")
    a, b = (netcdf.open_product(d / "results/lincov/other/circle.nc") for d in (work, study))
    _same_data(a, b)
    assert a.attrs["lunarnav_scenario"] == b.attrs["lunarnav_scenario"]
    pd.testing.assert_frame_equal(
        pd.read_csv(work / "results/tables/tiny/summary.csv"),
        pd.read_csv(study / "results/tables/tiny/summary.csv"),
    )


def test_mock_snakemake_takes_the_rules_params_from_the_config(study, tmp_path):
    """maxima's histories come from config maxima_histories (once hard-coded 1000 outside Snakemake)."""
    work = _copy_study(study, tmp_path / "copy")
    extra = tmp_path / "extra.yaml"
    extra.write_text(yaml.safe_dump({"maxima_histories": 60}))
    helpers = _helpers_module(work)
    job = helpers.mock_snakemake("maxima", configfiles=[str(extra)], root=work, scenario="tiny")
    assert (
        job.params.run["histories"] == 60
        and job.params.run["set_size"] == TINY["scenarios"]["tiny"]["histories"]
    )
    assert job.threads == 2 and job.rule == "maxima" and not helpers.under_snakemake(job)
    assert job.output[0] == str(work / "results/tables/tiny/maxima.csv")
    assert job.input.table == str(work / "results/tables/tiny/summary.csv")
    job = helpers.mock_snakemake("maxima", root=work, scenario="tiny")
    assert job.params.run["histories"] == 1000  # config/config.yaml of the copy: the schema default
    with pytest.raises(SystemExit, match="missing track"):
        helpers.mock_snakemake("tracks", root=work, scenario="tiny")


def test_direct_maxima_job_equals_the_snakemake_job(study, tmp_path):
    work = _copy_study(study, tmp_path / "copy")
    (work / "results/tables/other/maxima.csv").unlink()
    _run_script(work, "maxima.py", "scenario=other")
    pd.testing.assert_frame_equal(
        pd.read_csv(work / "results/tables/other/maxima.csv"),
        pd.read_csv(study / "results/tables/other/maxima.csv"),
    )


# ------------------------------------------------------------- checkout-code experiment
IMPOSTOR_VERSION = "0.0.0+impostor"


@pytest.mark.slow
def test_jobs_run_the_checkouts_package_not_another_one_on_the_path(tmp_path):
    """A working ``lunarnav`` first on PYTHONPATH; the checkout's copy broken -> the job fails.

    Snakemake's script preamble appends its own sys.path (with the checkout's ``src``)
    after everything else; without moving ``src`` to the front the impostor would be
    imported and ``--forcerun tracks`` would exit 0.
    """
    config = {k: v for k, v in TINY.items() if k != "scenarios"}
    config["scenarios"] = {
        "t": {"tracks": ["circle"], "histories": 1, "duration_h": 1 / 60, "histories_per_job": 1}
    }
    (tmp_path / "repo").mkdir()
    work = make_workdir(tmp_path / "repo", config)
    shutil.copytree(ROOT / "src", work / "src", ignore=shutil.ignore_patterns("__pycache__"))
    site = tmp_path / "site"
    shutil.copytree(
        ROOT / "src" / "lunarnav", site / "lunarnav", ignore=shutil.ignore_patterns("__pycache__")
    )
    init = site / "lunarnav" / "__init__.py"
    init.write_text(init.read_text().replace('__version__ = "', f'__version__ = "{IMPOSTOR_VERSION}"  # "'))
    env = {
        "PYTHONPATH": str(site),
        "PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin",
        "HOME": str(tmp_path),
    }

    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "snakemake", "--cores", "1", *args],
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
            stdin=subprocess.DEVNULL,
        )

    target = "results/tracks/t/circle.nc"
    proc = run(target)
    assert proc.returncode == 0, proc.stderr[-4000:]
    used = netcdf.open_product(work / target).attrs["lunarnav_version"]
    assert used != IMPOSTOR_VERSION
    checkout = (work / "src/lunarnav/__init__.py").read_text()
    assert f'__version__ = "{used}"' in checkout

    products = work / "src" / "lunarnav" / "io" / "products" / "track.py"
    future = "from __future__ import annotations\n"
    products.write_text(
        products.read_text().replace(future, future + 'raise RuntimeError("broken checkout")\n', 1)
    )
    proc = run("--forcerun", "tracks", target)
    assert proc.returncode != 0, "the job ran another lunarnav than the checkout's"
    # the checkout's broken module is what fails: at the workflow's load (common.smk imports
    # the library for the job sizes) or in the job, never the working copy first on the path
    out = proc.stdout + proc.stderr
    assert "broken checkout" in out and str(work / "src" / "lunarnav") in out, out[-3000:]


#: The rules that config ``track_jobs: scenario`` runs as one job per scenario (common.smk).
TRACK_STAGES = ("tracks", "noise", "lincov", "cube", "figures")


def _planned_rules(text):
    return re.findall(r"^(?:local)?rule (\w+):$", text, flags=re.MULTILINE)


@pytest.mark.slow
def test_one_job_per_scenario_writes_the_files_of_one_job_per_track(tmp_path):
    """config ``track_jobs: scenario`` (config/config.yaml's choice): the tiny scenario's two
    tracks in one job per stage write the files its per-track jobs (the schema's default) write;
    and an edit of the Monte Carlo keys still reruns no truth and no LinCov."""
    tracks = TINY["scenarios"]["tiny"]["tracks"]
    targets = [f"results/figures/tiny/{t}.{ext}" for t in tracks for ext in ("png", "pdf")]
    per_track = tmp_path / "track"
    per_track.mkdir()
    make_workdir(per_track, TINY)
    snakemake(per_track, "--cores", "2", *targets)

    config = copy.deepcopy(TINY)
    config["track_jobs"] = "scenario"
    work = tmp_path / "scenario"
    work.mkdir()
    make_workdir(work, config)
    _, proc = planned_outputs(work, *targets)
    planned = _planned_rules(proc.stdout + proc.stderr)
    for stage in TRACK_STAGES:
        assert planned.count(f"{stage}_of_tiny") == 1 and stage not in planned, planned
    snakemake(work, "--cores", "2", *targets)
    for folder in ("tracks", "noise", "lincov", "cubes"):
        for t in tracks:
            path = f"results/{folder}/tiny/{t}.nc"
            ours, theirs = (netcdf.open_product(w / path) for w in (work, per_track))
            # a cube indexes its batch files by their digests, and a batch file records its
            # creation time (provenance): the batches' own numbers are the propagate jobs'
            digests = {"batch_sha256"} & set(ours.data_vars)
            _same_data(ours.drop_vars(digests), theirs.drop_vars(digests))
    for path in targets:  # the PDF's /CreationDate aside (provenance)
        ours, theirs = (
            re.sub(rb"/CreationDate \([^)]*\)", b"", (w / path).read_bytes()) for w in (work, per_track)
        )
        assert ours == theirs, path
    for stage in TRACK_STAGES:
        assert (work / f"results/logs/{stage}/tiny.log").read_text().count("wrote") == len(tracks), stage
        assert (work / f"results/benchmarks/{stage}/tiny.tsv").is_file()  # benchmarks/rule_table.py
    assert planned_outputs(work, *targets)[0] == []  # nothing left to do

    # one more history: the noise, the propagation and what reads them, not the truth or the LinCov
    config["scenarios"]["tiny"]["histories"] += 1
    (work / "config" / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    _, proc = planned_outputs(work, *targets)
    planned = set(_planned_rules(proc.stdout + proc.stderr))
    assert {"noise_of_tiny", "propagate", "cube_of_tiny", "figures_of_tiny"} <= planned, planned
    assert not planned & {"tracks_of_tiny", "lincov_of_tiny"}, planned


#: A sky scenario of two tracks (the Earth, a DSN station and a relay constellation above them).
SKY_TWO_TRACKS = {
    "seed": 1,
    "epoch": "2026-01-28T10:00:00Z",
    "scenarios": {
        "fs": {
            "tracks": ["static-far-side", "circle"],
            "histories": 1,
            "duration_h": 1 / 6,
            "histories_per_job": 1,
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


@pytest.mark.slow
def test_one_sky_job_per_scenario_writes_the_files_of_one_job_per_track(tmp_path):
    """config ``track_jobs: scenario``: the two tracks' sky files and visibility figures of one
    ``sky_of_fs`` job are the per-track ``sky`` jobs' (the schema's default), variable for variable
    and byte for byte; its log holds both tracks."""
    tracks = SKY_TWO_TRACKS["scenarios"]["fs"]["tracks"]
    targets = [f"results/sky/fs/{t}.{ext}" for t in tracks for ext in ("nc", "png")]
    per_track = tmp_path / "track"
    per_track.mkdir()
    make_workdir(per_track, SKY_TWO_TRACKS)
    _, proc = planned_outputs(per_track, *targets)
    assert _planned_rules(proc.stdout + proc.stderr).count("sky") == len(tracks)
    snakemake(per_track, "--cores", "2", *targets)

    config = copy.deepcopy(SKY_TWO_TRACKS)
    config["track_jobs"] = "scenario"
    work = tmp_path / "scenario"
    work.mkdir()
    make_workdir(work, config)
    _, proc = planned_outputs(work, *targets)
    planned = _planned_rules(proc.stdout + proc.stderr)
    assert planned.count("sky_of_fs") == 1 and "sky" not in planned, planned
    snakemake(work, "--cores", "2", *targets)
    for t in tracks:
        path = f"results/sky/fs/{t}.nc"
        ours, theirs = (netcdf.open_product(w / path) for w in (work, per_track))
        _same_data(ours, theirs)
        assert ours.attrs.keys() == theirs.attrs.keys(), path
        png = f"results/sky/fs/{t}.png"
        assert (work / png).read_bytes() == (per_track / png).read_bytes(), png
    assert (work / "results/logs/sky/fs.log").read_text().count("wrote") == len(tracks)
    assert (work / "results/benchmarks/sky/fs.tsv").is_file()  # benchmarks/rule_table.py
    assert planned_outputs(work, *targets)[0] == []  # nothing left to do


def test_every_rule_logs_and_benchmarks_under_its_own_name():
    """Each job's log and Snakemake benchmark file sit at results/{logs,benchmarks}/<rule>/..., the
    same path but for the folder and suffix (benchmarks/pipeline.py reads them per rule)."""
    rules = {}
    for smk in sorted((ROOT / "workflow" / "rules").glob("*.smk")):
        for block in re.split(r"\n(?=rule )", smk.read_text()):
            m = re.match(r"rule (\w+):", block)
            if m and m.group(1) != "all":
                log = re.search(r"\n    log:\n        \"([^\"]+)\"", block)
                bench = re.search(r"\n    benchmark:\n        \"([^\"]+)\"", block)
                rules[m.group(1)] = (log and log.group(1), bench and bench.group(1))
    assert len(rules) >= 19
    for rule, (log, bench) in rules.items():
        assert log and log.startswith(f"results/logs/{rule}/") and log.endswith(".log"), rule
        assert bench == "results/benchmarks/" + log[len("results/logs/") : -len(".log")] + ".tsv", rule

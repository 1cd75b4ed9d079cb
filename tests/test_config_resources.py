"""The resource estimate (lunarnav.study.resources) against the files' layout, a tiny run and a dry run."""

import math
import re

import pytest
from conftest import TINY, make_workdir, snakemake

from lunarnav.report import sites as sites_mod
from lunarnav.study import check as lstudy
from lunarnav.study import resources, scenario

F8 = 8  # bytes per float64


def _scenario(**keys):
    cfg = {"scenarios": {"s": {"tracks": ["circle"], **keys}}}
    return scenario.resolve_scenario(cfg, "s")


def test_cube_of_1000_histories_at_100_hz_is_156_gb():
    # 1000 histories x (6 h at 100 Hz + 1) samples x 9 float64 = 155.5 GB per track
    # when stored losslessly at the full rate, written once (the batches; the cube indexes them)
    full = {"dtype": "float64", "store_every_s": 0.01}
    sc = _scenario(histories=1000, rate_hz=100, archive=full)
    est = resources.estimate_scenario(sc)
    cube = 1000 * 9 * (6 * 3600 * 100 + 1) * F8
    assert cube == pytest.approx(155.5e9, rel=1e-3)
    assert cube < est.disk_bytes < 1.1 * cube
    # no job holds the cube: the largest holds a chunk at the full rate and its batch
    assert est.memory_bytes < 0.1 * cube
    # the default storage (float32 every 10 s: 2161 samples of 4 bytes) is below 1 % of it;
    # the full-rate truth and LinCov files are what remain
    small = resources.estimate_scenario(_scenario(histories=1000, rate_hz=100))
    assert 1000 * 9 * 2161 * 4 < small.disk_bytes < 0.01 * cube


def test_job_count_follows_the_rules():
    sc = _scenario(histories=1_000_000)
    est = resources.estimate_scenario(sc)
    # per track: tracks, noise, lincov, cube, figures and 100,000 batches of 10; per scenario 6
    # (budget, tables, maxima, summary_report, allan, archive)
    assert est.jobs == 5 + 100_000 + 6
    grid = {p: list(range(30)) for p in "abcd"}
    assert resources.sweep_job_count(grid) == 30**4 + 1


def test_one_job_per_sweep_counts_two_jobs_and_keeps_the_files_and_the_peak():
    # sweep_jobs: sweep -- one job writes every point (one after the other), the summary is
    # the second; the same files on disk, the same largest point in memory at once
    points = [_scenario(duration_h=h) for h in (1, 2, 3)]
    each = resources.estimate_sweep("w", "lincov", points)
    one = resources.estimate_sweep("w", "lincov", points, one_job=True)
    assert (each.jobs, one.jobs) == (3 + 1, 1 + 1)
    assert (one.disk_bytes, one.memory_bytes) == (each.disk_bytes, each.memory_bytes)
    # two job start-ups fewer, the same propagation
    assert each.cpu_seconds - one.cpu_seconds == pytest.approx(2 * resources.JOB_START_S)


def test_one_job_per_scenario_counts_the_per_track_rules_once_and_keeps_the_files_and_the_peak():
    # track_jobs: scenario -- tracks, noise, lincov, cube and figures one job per scenario
    # (its tracks one after the other); the propagation batches and the scenario's 6 unchanged
    sc = _scenario(tracks=["circle", "straight", "static"], histories=4, histories_per_job=2)
    each = resources.estimate_scenario(sc)
    one = resources.estimate_scenario(sc, one_job=True)
    assert (each.jobs, one.jobs) == (3 * 5 + 3 * 2 + 6, 5 + 3 * 2 + 6)
    assert (one.disk_bytes, one.memory_bytes) == (each.disk_bytes, each.memory_bytes)
    # ten job start-ups fewer (5 rules x 2 tracks), the same computation
    assert each.cpu_seconds - one.cpu_seconds == pytest.approx(10 * resources.JOB_START_S)


def test_memory_grows_with_the_batch_not_the_study():
    small = resources.estimate_scenario(_scenario(histories=100, histories_per_job=10))
    big = resources.estimate_scenario(_scenario(histories=100, histories_per_job=100))
    assert "propagate" in big.biggest_job or "cube" in big.biggest_job
    assert big.memory_bytes >= small.memory_bytes


def test_limits_refuse_each_quantity_with_its_key():
    full = {"dtype": "float64", "store_every_s": 0.01}
    est = resources.estimate_scenario(_scenario(histories=1000, rate_hz=100, archive=full))
    limits = {"disk_gb": 50, "memory_gb_per_job": 2, "jobs": 20000, "enforce": True}
    with pytest.raises(
        ValueError,
        match=r"^config\.scenarios\.s\.histories: .* 15\d GB on disk, over "
        r"config\.limits\.disk_gb = 50 GB",
    ):
        resources.check_limits([est], limits)
    with pytest.raises(ValueError, match=r"in one job .* over config\.limits\.memory_gb_per_job = 2 GB"):
        resources.check_limits([est], {**limits, "disk_gb": 1e4})
    resources.check_limits([est], {**limits, "enforce": False})


@pytest.mark.slow
def test_dry_run_has_the_estimated_job_count(tmp_path):
    cfg = {**TINY, "maxima_histories": 10}
    work = make_workdir(tmp_path, cfg)
    proc = snakemake(work, "-n")
    total = int(re.search(r"^total\s+(\d+)", proc.stdout + proc.stderr, re.MULTILINE).group(1))
    study = lstudy.check_study(cfg)
    est = study.estimates
    # + rule all and the study-level sky figure (earth_month), besides the scenarios' jobs,
    # and the sites table and report when a scenario is a site (the paper's IMU on its tracks)
    sites = any(sites_mod.is_site_scenario(scenario.resolved_config(sc)) for sc in study.scenarios.values())
    assert sites  # the tiny study runs the paper's IMU on its two tracks
    assert total == sum(e.jobs for e in est) + 2 + 2 * sites


@pytest.mark.slow
def test_estimate_bounds_the_real_files_of_a_tiny_run(study):
    # `study` (conftest): the TINY study run with snakemake --cores 2; the estimate is an upper
    # bound (uncompressed arrays, a per-file allowance) within a factor 2 of the real files
    estimates = {e.name: e for e in lstudy.check_study(TINY).estimates}
    for name, est in estimates.items():
        # each file once: results/archive/<scenario>/ holds hard links (no second copy)
        files = {
            (p.stat().st_dev, p.stat().st_ino): p.stat().st_size
            for p in (study / "results").rglob("*")
            if p.is_file() and "logs" not in p.parts and name in p.parts
        }
        real = sum(files.values())
        assert real > 0
        assert real <= est.disk_bytes <= 2 * real, (name, real, est.disk_bytes)
        assert math.isfinite(est.memory_bytes)

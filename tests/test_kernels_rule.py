"""Rule ``compile_kernels`` (workflow/rules/kernels.smk, lunarnav.study.kernels): the numba kernels
compiled once per family before the jobs that run them, keyed by the package's source digest.

The jobs of a cold cache otherwise compile the same kernel in parallel (two propagation batches
at once), and a two-thread aiding job compiled its extended filter on one thread while it held
both cores (README, the default run). What is checked here is the ordering and the key, not a
time: speed figures live in benchmarks/ (docs/workflow.md).
"""

import re

from conftest import make_workdir, snakemake

from lunarnav.core import jit
from lunarnav.core.source_digest import source_digest
from lunarnav.study import kernels, resources

TINY = {
    "seed": 1,
    "maxima_histories": 0,
    "scenarios": {
        "r": {"tracks": ["circle"], "histories": 3, "histories_per_job": 2, "duration_h": 0.5, "rate_hz": 10}
    },
}


def _jobs(text):
    """``(rule, input line, params line)`` of every job of a dry run's ``-p`` listing."""
    out = []
    for block in re.split(r"\n(?:local)?rule ", text)[1:]:
        name = block.split(":", 1)[0].strip()
        inp = re.search(r"\n\s+input: (.*)", block)
        out.append((name, inp.group(1) if inp else ""))
    return out


def test_the_propagation_waits_for_one_compile_of_the_core_kernels(tmp_path):
    work = make_workdir(tmp_path, TINY)
    proc = snakemake(work, "-n", "--cores", "2", "results/cubes/r/circle.nc")
    jobs = _jobs(proc.stdout + proc.stderr)
    compiles = [j for j in jobs if j[0] == "compile_kernels"]
    propagate = [j for j in jobs if j[0] == "propagate"]
    assert len(compiles) == 1  # one compile for the two batches, not one per job
    assert len(propagate) == 2  # batches 0-2 and 2-3
    for _, inp in propagate:
        assert "results/kernels/core.txt" in inp


def test_the_marker_is_keyed_by_the_digest_that_names_the_cache():
    # the digest the workflow passes as the rule's param (its own numba-free module) is the one
    # that names the folder the jobs' kernels are cached in
    digest = source_digest()
    if jit.CACHE_DIR is not None:
        assert jit.CACHE_DIR.name == "numba-" + digest[:16]
    assert jit.source_digest is source_digest


def test_the_compile_runs_on_a_short_stretch_of_the_jobs_own_inputs():
    p = {"duration_h": 6.0, "track": {"kind": "circle"}}
    short = kernels.shortened(p)
    assert short["duration_h"] == kernels.STRETCH_H and p["duration_h"] == 6.0  # a copy
    assert kernels.shortened({"duration_h": 0.01})["duration_h"] == 0.01  # never longer
    for family in kernels.FAMILIES:
        size = resources.kernels_size(family)
        assert size["cpus_per_task"] == 1  # one core: the other runs jobs that compile nothing
        assert size["mem_mb"] >= resources.KERNELS_PEAK_MIB[family]

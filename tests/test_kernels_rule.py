"""Rule ``compile_kernels`` (workflow/rules/kernels.smk, lunarnav.study.kernels): the numba kernels
compiled once per family before the jobs that run them, and the reruns it causes.

On a cold cache the jobs otherwise compile the same kernel in parallel (two propagation batches
at once), and a two-thread aiding job compiled its extended filter on one thread while it held
both cores (README, the default run). What is checked here is the ordering and when the
compile reruns, not a time: speed figures live in benchmarks/ (docs/workflow.md).

The marker is an ordinary input of its jobs, so a rerun compile reruns them (Snakemake plans a
job downstream of a rerunning job from that job alone: with an ``ancient()`` marker the jobs
after an edited kernel were not planned at all). Hence the rule this file checks on dry runs: a
compile is planned only when every job that takes its marker is planned, and an edit that
reruns none of them (a plot) plans no compile.

The dry runs use a study whose outputs are empty files with Snakemake's metadata
(``--touch --forceall``): the metadata, params and code digests of a finished run, made in
seconds; nothing is computed.
"""

import re
import shutil
from pathlib import Path

import pytest
from conftest import ROOT, make_workdir, snakemake

from lunarnav.study import codedeps, kernels, resources

SCRIPTS = ROOT / "workflow" / "scripts"

#: A study with every family: a Monte Carlo scenario, an aiding case with an aided Monte Carlo
#: and a sensitivity table, a LinCov sweep and an aided sweep.
STUDY = {
    "seed": 3,
    "epoch": "2006-05-01T00:00:00Z",
    "maxima_histories": 0,
    "scenarios": {"s": {"tracks": ["circle"], "duration_h": 0.25, "histories": 2, "histories_per_job": 1}},
    "aiding": {
        "cases": {
            "c": {
                "scenario": "s",
                "montecarlo": {"histories": 4, "architectures": ["imu+all"], "tracks": ["circle"]},
                "sensitivity": {
                    "architecture": "imu+all",
                    "at_s": 600,
                    "variants": {"known start": {"initial_position_sigma_m": 0}},
                },
            }
        }
    },
    "sweeps": {
        "lc": {"base": "s", "method": "lincov", "tracks": ["circle"], "grid": {"duration_h": [0.1, 0.2]}},
        "ac": {
            "base": "s",
            "method": "aiding",
            "tracks": ["circle"],
            "aiding": {"case": "c", "architecture": "imu+all"},
            "grid": {"aiding.initial_position_sigma_m": [0, 10]},
        },
    },
}

#: The rules whose jobs take each family's marker in STUDY.
DEPENDENTS = {
    "strapdown": {"propagate"},
    "lincov": {"lincov", "sweep_point:lc"},
    "aiding": {"aiding", "observables", "aiding_sensitivity", "sweep_point:ac"},
}


def _planned(text):
    """``{rule or rule:sweep: set of first outputs}`` of the jobs of a dry run's listing."""
    out = {}
    for block in re.split(r"\n(?=(?:local)?rule \w+:\n)", text)[1:]:
        rule = re.match(r"(?:local)?rule (\w+):", block).group(1)
        m = re.search(r"\n\s+output: ([^,\n]+)", block)
        first = m.group(1).strip() if m else ""
        if rule == "sweep_point":
            rule += ":" + first.split("/")[2]  # results/sweeps/{sweep}/points/...
        out.setdefault(rule, set()).add(first)
    out.pop("all", None)
    return out


def _families(planned):
    return {Path(p).stem for p in planned.get("compile_kernels", ())}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """STUDY as after a finished run: every output present (empty) with its metadata."""
    work = make_workdir(tmp_path_factory.mktemp("kernels"), STUDY)
    shutil.copytree(ROOT / "src", work / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    proc = snakemake(work, "-n", "--cores", "1")
    for line in re.findall(r"^\s+output: (.*)$", proc.stdout + proc.stderr, flags=re.MULTILINE):
        for path in line.split(","):
            (work / path.strip()).parent.mkdir(parents=True, exist_ok=True)
            (work / path.strip()).touch()
    snakemake(work, "--touch", "--forceall", "--cores", "1")
    return work


@pytest.fixture
def copy(finished, tmp_path):
    work = tmp_path / "copy"
    shutil.copytree(finished, work, symlinks=True)
    return work


def _dry_run_after_edit(work, module):
    path = work / "src" / "lunarnav" / module
    path.write_text(path.read_text() + "\n# an edit\n")
    proc = snakemake(work, "-n")
    return _planned(proc.stdout + proc.stderr), proc.stdout + proc.stderr


def _check_every_planned_compile_reruns_only_what_reruns_anyway(planned):
    for family in _families(planned):
        assert DEPENDENTS[family] <= set(planned), (family, sorted(planned))


@pytest.mark.slow
def test_a_finished_run_plans_nothing(finished):
    proc = snakemake(finished, "-n")
    assert "Nothing to be done" in proc.stdout + proc.stderr, (proc.stdout + proc.stderr)[-3000:]


@pytest.mark.slow
def test_an_aiding_kernel_edit_plans_its_compile_and_every_aiding_job(copy):
    planned, text = _dry_run_after_edit(copy, "aiding/montecarlo/_extended_filter.py")
    assert _families(planned) == {"aiding"}, text[-3000:]
    assert DEPENDENTS["aiding"] <= set(planned), sorted(planned)
    # the inertial chain runs no aided filter: nothing of it reruns, nor its compiles (the
    # LinCov sweep points do, by their own code: one script runs every method)
    assert not set(planned) & {"tracks", "noise", "propagate", "lincov", "cube"}


@pytest.mark.slow
def test_a_strapdown_kernel_edit_plans_its_compile_and_the_propagation(copy):
    planned, text = _dry_run_after_edit(copy, "core/_strapdown_kernel.py")
    # the aided filter propagates with the strapdown kernel too: its family reruns as well
    assert _families(planned) == {"strapdown", "aiding"}, text[-3000:]
    assert {"propagate", "cube"} <= set(planned)
    assert not set(planned) & {"tracks", "noise", "lincov"}
    _check_every_planned_compile_reruns_only_what_reruns_anyway(planned)


@pytest.mark.slow
def test_a_plotting_edit_plans_no_compile(copy):
    planned, text = _dry_run_after_edit(copy, "report/plots/style.py")
    assert "figures" in planned, text[-3000:]
    assert not _families(planned)
    assert not set(planned) & {"propagate", "lincov", "aiding", "observables", "sweep_point:lc"}


@pytest.mark.slow
def test_a_sky_edit_plans_the_aiding_compile_only_with_all_the_aiding_jobs(copy):
    # every aiding script runs the sky geometry (the relay and Earth visibility): all of them
    # rerun, on a fresh cache folder (lunarnav.core.jit), so their compile reruns first; the
    # inertial chain and its compiles do not
    planned, text = _dry_run_after_edit(copy, "sky/geometry.py")
    assert "aiding" in planned, text[-3000:]
    assert _families(planned) <= {"aiding"}
    assert not set(planned) & {"propagate", "lincov"}
    _check_every_planned_compile_reruns_only_what_reruns_anyway(planned)


def test_a_family_key_changes_only_with_the_code_of_every_one_of_its_scripts():
    for family, scripts in kernels.FAMILIES.items():
        shared = set.intersection(*(set(codedeps.script_modules(SCRIPTS / s)[0]) for s in scripts))
        # the family's kernels are in the code all its jobs run
        assert {"strapdown": "lunarnav.core._strapdown_kernel", "lincov": "lunarnav.core.lincov"}.get(
            family, "lunarnav.aiding.montecarlo._extended_filter"
        ) in shared
        # and the warm-up's own module is in none of them: editing it reruns nothing
        assert "lunarnav.study.kernels" not in shared
        assert kernels.family_key(family, SCRIPTS).startswith("sha256:")
    for family in kernels.SWEEP_FAMILY.values():
        assert "sweep_point.py" in kernels.FAMILIES[family]


def test_every_rule_taking_a_marker_is_in_its_family():
    """The markers the rules take (workflow/rules) and the family table (lunarnav.study.kernels) agree."""
    takers = set()
    for smk in sorted((ROOT / "workflow" / "rules").glob("*.smk")):
        for block in re.split(r"\n(?=rule )", smk.read_text()):
            if not block.startswith("rule ") or "kernel_marker(" not in block:
                continue
            script = re.search(r'\n    script:\n        "\.\./scripts/(\w+\.py)"', block).group(1)
            named = re.findall(r'kernel_marker\("(\w+)"\)', block)
            # a marker chosen per job: the sweep point's method (kernels.SWEEP_FAMILY)
            for family in named or set(kernels.SWEEP_FAMILY.values()):
                assert script in kernels.FAMILIES[family], (smk.name, script, family)
                takers.add((family, script))
    assert takers == {(f, s) for f, scripts in kernels.FAMILIES.items() for s in scripts}


def test_the_compile_runs_on_a_short_stretch_of_the_jobs_own_inputs():
    p = {"duration_h": 6.0, "track": {"kind": "circle"}}
    short = kernels.shortened(p)
    assert short["duration_h"] == kernels.STRETCH_H and p["duration_h"] == 6.0  # a copy
    assert kernels.shortened({"duration_h": 0.01})["duration_h"] == 0.01  # never longer
    for family in kernels.FAMILIES:
        size = resources.kernels_size(family)
        assert size["cpus_per_task"] == 1  # one core: the other runs jobs that compile nothing
        assert size["mem_mb"] >= resources.KERNELS_PEAK_MIB[family]


def test_the_tiny_study_orders_each_propagation_after_one_compile(tmp_path):
    work = make_workdir(tmp_path, {"seed": 1, "maxima_histories": 0, "scenarios": {
        "r": {"tracks": ["circle"], "histories": 3, "histories_per_job": 2, "duration_h": 0.5, "rate_hz": 10}
    }})  # fmt: skip
    proc = snakemake(work, "-n", "-p", "results/cubes/r/circle.nc")
    text = proc.stdout + proc.stderr
    planned = _planned(text)
    assert planned["compile_kernels"] == {"results/kernels/strapdown.txt"}  # one for both batches
    assert len(planned["propagate"]) == 2  # batches 0-2 and 2-3
    for block in re.split(r"\n(?=rule propagate:\n)", text)[1:]:
        assert "results/kernels/strapdown.txt" in re.search(r"\n\s+input: (.*)", block).group(1)

"""A job reruns when the code it runs changes, and only then: dry runs of the tiny study.

The tiny study (conftest ``study``, run once per session) is copied with its results and
Snakemake's metadata, with a copy of the library at ``src/lunarnav`` (which the workflow
imports first, workflow/rules/common.smk); one module of that copy is edited and
``snakemake -n`` says what would run. The rules are grouped by what their jobs do.
"""

import re
import shutil

import pytest
from conftest import ROOT, snakemake

#: The inertial chain: truth, noise, propagation, cube and what reads the cube's numbers.
INERTIAL = {"tracks", "noise", "propagate", "cube", "lincov", "maxima", "tables", "sites_table"}


@pytest.fixture(scope="module")
def touched(study, tmp_path_factory):
    """The study with a copy of the library, its code recorded as the code of its results."""
    work = tmp_path_factory.mktemp("reruns") / "touched"
    shutil.copytree(study, work, symlinks=True, ignore=shutil.ignore_patterns("__pycache__", "log"))
    shutil.copytree(ROOT / "src", work / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    # the study ran with the package on the path when the session started; record the copy's
    # code as the code of its results (Snakemake's --touch stores the params, runs no job)
    snakemake(work, "--touch", "--cores", "1")
    return work


@pytest.fixture
def copy(touched, tmp_path):
    """A copy of :func:`touched` for one test (each edits its library): files, modification
    times and Snakemake's metadata as they are, so one ``--touch`` serves every test."""
    work = tmp_path / "copy"
    shutil.copytree(touched, work, symlinks=True, ignore=shutil.ignore_patterns("__pycache__", "log"))
    return work


def _dry_run(work):
    """(rules of the planned jobs, the dry run's text)."""
    proc = snakemake(work, "-n")
    text = proc.stdout + proc.stderr
    rules = set(re.findall(r"^(?:local)?rule (\w+):$", text, flags=re.MULTILINE)) - {"all"}
    return rules, text


def _edit(work, module):
    path = work / "src" / "lunarnav" / module
    path.write_text(path.read_text() + "\n# an edit\n")


def _check_reasons(text):
    """Short reasons, no library file named: the code is one digest param."""
    assert "src/lunarnav" not in text
    jobs = re.split(r"\n(?=(?:local)?rule \w+:\n)", text)
    for job in jobs:
        # the aggregate `all` lists the study's own outputs it gathers (not the library's)
        if job.startswith(("rule ", "localrule ")) and not job.startswith(("rule all:", "localrule all:")):
            for line in job.splitlines():
                if line.strip().startswith("reason:"):
                    assert len(line) <= 300, line[:400]
                    if "Params have changed" in line:
                        assert len(line) < 200, line  # two short digests


def test_a_second_dry_run_plans_nothing(copy):
    """The digest is the same in every Snakemake process (no path, no time, no order in it)."""
    rules, text = _dry_run(copy)
    assert rules == set() and "Nothing to be done" in text, text[-3000:]


def test_editing_a_plotting_module_plans_only_figure_and_report_jobs(copy):
    _edit(copy, "report/plots/style.py")  # what every figure shares
    rules, text = _dry_run(copy)
    assert {"figures", "allan", "budget", "earth_month"} <= rules, text[-3000:]
    # what draws, and what holds the drawn files (the REPORTs link them, the archive copies them)
    assert rules <= {"figures", "allan", "budget", "earth_month", "summary_report", "archive", "sites_report"}
    assert "Params have changed since last execution" in text
    _check_reasons(text)


def test_editing_the_strapdown_kernel_plans_propagation_and_everything_downstream(copy):
    _edit(copy, "core/_strapdown_kernel.py")
    rules, text = _dry_run(copy)
    downstream = {"propagate", "maxima", "cube", "figures", "tables", "summary_report", "archive"}
    assert downstream <= rules, text[-3000:]
    # the truth, the noise and the LinCov run no mechanization: nothing upstream reruns (the
    # aiding tables, which import the aided filter, live apart in lunarnav.report.aiding_tables)
    assert not rules & {"tracks", "noise", "lincov", "allan", "earth_month"}, rules
    _check_reasons(text)


def test_editing_the_sky_plans_only_sky_jobs(copy):
    """The tiny study has no aiding case; its one sky job is the Earth-elevation month."""
    _edit(copy, "sky/geometry.py")
    rules, text = _dry_run(copy)
    assert "earth_month" in rules, text[-3000:]
    # sky jobs, and the REPORT text that summarises the aiding cases (none here)
    assert rules <= {"earth_month", "sky_geometry", "summary_report"}, rules
    assert not rules & (INERTIAL | {"figures", "budget", "allan", "archive"})
    _check_reasons(text)


def test_a_job_lists_no_library_file_as_input():
    for smk in sorted((ROOT / "workflow" / "rules").glob("*.smk")):
        text = smk.read_text()
        assert "LIBRARY_CODE" not in text and "rglob" not in text, smk.name
        for block in re.split(r"\n(?=rule )", text):
            script = re.search(r'\n    script:\n        "\.\./scripts/(\w+\.py)"', block)
            if script:
                # each rule's code param is the digest of its own script
                assert f'code=code_digest("{script.group(1)}")' in block, (smk.name, block[:60])

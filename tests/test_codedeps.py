"""A job depends on the code it runs, and only on that (lunarnav.study.codedeps).

Each rule's ``code`` param is one digest of the library modules its script imports. These
tests edit one module of a temporary copy of the package and see which scripts' digests
change: the scripts whose job runs that code (by what the job does: the strapdown kernel
runs in every propagation, the sky geometry in the sky and aiding jobs), and no others.
The dry runs of the real workflow are in tests/test_reruns.py.
"""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "workflow" / "scripts"


def _digests(src):
    """{script name: code digest} of every workflow script, with the package at ``src``."""
    code = (
        "import json, pathlib; from lunarnav.study.codedeps import code_digest;"
        f"scripts = sorted(pathlib.Path({str(SCRIPTS)!r}).glob('*.py'));"
        "print(json.dumps({p.name: code_digest(p) for p in scripts}))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        env={"PYTHONPATH": str(src), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    return json.loads(proc.stdout)


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    src = tmp_path_factory.mktemp("codedeps") / "src"
    shutil.copytree(ROOT / "src" / "lunarnav", src / "lunarnav", ignore=shutil.ignore_patterns("__pycache__"))
    return src, _digests(src)


def _changed(tree, module):
    src, before = tree
    path = src / "lunarnav" / module
    text = path.read_text()
    path.write_text(text + "\n# an edit\n")
    try:
        after = _digests(src)
    finally:
        path.write_text(text)
    assert set(after) == set(before)
    return {s.removesuffix(".py") for s in before if after[s] != before[s]}


def test_the_digest_does_not_depend_on_where_the_checkout_is(tree):
    src, before = tree
    assert before == _digests(ROOT / "src")
    assert all(re.fullmatch(r"sha256:[0-9a-f]{24}", d) for d in before.values())


def test_editing_the_plots_changes_only_the_figure_jobs(tree):
    changed = _changed(tree, "report/plots/style.py")  # what every figure shares
    # the jobs that draw a figure: the error figures, Allan deviations, the error budget,
    # the Earth-elevation month, the sky geometry and sky plots, the aiding summary, the sweep summary
    assert {"plot_errors", "allan", "budget", "earth_month", "sky_geometry"} <= changed
    assert changed <= {
        "plot_errors",
        "allan",
        "budget",
        "earth_month",
        "sky_geometry",
        "sky_plots",
        "aiding_summary",
        "sweep_summary",
    }


def test_editing_one_figure_family_changes_only_the_jobs_that_draw_it(tree):
    """A figure family's module is in the digest of the scripts that draw its figures, no other."""
    # the sky's visibility timeline, its sky plot and sources in view, the Earth's month
    assert _changed(tree, "report/plots/sky.py") == {"sky_geometry", "sky_plots", "earth_month"}
    # the paper's figures 3 and 4 (rule figures)
    assert _changed(tree, "report/plots/errors.py") == {"plot_errors"}
    assert _changed(tree, "report/plots/sweeps.py") == {"sweep_summary"}


def test_editing_the_strapdown_kernel_changes_every_propagation_and_nothing_upstream(tree):
    changed = _changed(tree, "core/_strapdown_kernel.py")
    # the strapdown Monte Carlo runs in propagate, the maxima, the sweep points and the
    # aided filter's closed-loop Monte Carlo
    assert {"propagate", "maxima", "sweep_point"} <= changed
    # the truth, the noise and the analytic LinCov run no strapdown mechanization
    assert not changed & {"make_track", "sample_noise", "lincov", "plot_errors", "allan", "earth_month"}


def test_editing_the_sky_changes_only_sky_and_aiding_jobs(tree):
    changed = _changed(tree, "sky/geometry.py")
    assert {"sky_geometry", "earth_month", "aiding"} <= changed
    # neither the inertial chain (truth, noise, propagation, cube, LinCov, tables, figures)
    # nor the archive runs sky geometry
    inertial = {
        "make_track",
        "sample_noise",
        "propagate",
        "build_cube",
        "lincov",
        "budget",
        "maxima",
        "summary_table",
        "plot_errors",
        "allan",
        "build_archive",
        "sites_table",
        "sites_report",
    }
    assert not changed & inertial, changed & inertial


def test_a_scripts_code_includes_the_helpers_it_imports_and_their_modules():
    """``_helpers.py`` runs in every job (Snakemake tracks a rule's script, not what it imports)."""
    helpers = SCRIPTS / "_helpers.py"
    from lunarnav.study import codedeps

    modules, scripts = codedeps.script_modules(SCRIPTS / "propagate.py")
    assert helpers in scripts and SCRIPTS / "propagate.py" in scripts
    assert "lunarnav.core.guard" in modules  # imported by _helpers.run
    assert "lunarnav.core._strapdown_kernel" in modules
    assert not [m for m in modules if m.startswith("lunarnav.report")]  # no table, text or figure

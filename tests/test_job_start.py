"""A job imports only what it runs: the report and file modules start without the heavy libraries
and library modules they do not use (``docs/architecture.md``; ``benchmarks/job_start.py``
measures what each workflow script's imports cost)."""

import subprocess
import sys

import pytest
from conftest import ROOT

#: Module -> what importing it must not load (a fresh interpreter each).
LIGHT = {
    # the sites tables and reports, the figures and the file layer: no numba, no scipy
    "lunarnav.core.navigation_errors": ("numba", "scipy"),
    "lunarnav.io.storage": ("numba", "scipy"),
    "lunarnav.report.sites": ("numba", "scipy"),
    "lunarnav.report.plots.errors": ("numba", "scipy"),
    # the aiding summaries and reports: not the Monte Carlo runner, the sky or scipy.stats; the
    # tables, the scorecard and the sky figures not numba (the summary numbers, the DOP)
    "lunarnav.report.aiding_tables": (
        "lunarnav.aiding.montecarlo",
        "lunarnav.sky.geometry",
        "skyfield",
        "numba",
    ),
    "lunarnav.report.markdown": (
        "lunarnav.aiding.montecarlo",
        "lunarnav.sky.geometry",
        "skyfield",
        "scipy.stats",
    ),
    "lunarnav.report.plots.scorecard": ("lunarnav.sky.geometry", "skyfield", "numba"),
    "lunarnav.report.plots.sky": ("numba", "scipy", "lunarnav.aiding.models.rover", "lunarnav.sky"),
    "lunarnav.study.case_labels": ("numba", "scipy", "lunarnav.aiding"),
    "lunarnav.study.rover_anchors": ("numba", "scipy", "lunarnav.aiding", "lunarnav.sky"),
    "lunarnav.aiding.filter.consistency": ("numba", "scipy.stats", "lunarnav.aiding.montecarlo"),
    # the summary numbers and the DOP: numpy only, not the filter, the rover sensors or the LinCov
    # a sweep summary's point paths and statistics: not the engines, the aiding case or the sky
    "lunarnav.study.sweeps_paths": ("lunarnav.study.sweeps", "lunarnav.aiding", "lunarnav.sky", "skyfield"),
    "lunarnav.study.sweeps_summary": (
        "lunarnav.study.run",
        "lunarnav.study.aiding_config",
        "lunarnav.aiding",
        "lunarnav.sky",
        "skyfield",
    ),
    "lunarnav.aiding.trades.summary": ("numba", "scipy", "lunarnav.aiding.filter", "lunarnav.aiding.models"),
    "lunarnav.aiding.models.dilution": (
        "numba",
        "scipy",
        "lunarnav.aiding.models.rover",
        "lunarnav.core.lincov",
    ),
}


@pytest.mark.parametrize("module", sorted(LIGHT))
def test_a_light_module_loads_none_of_the_heavy_ones(module):
    code = (
        f"import sys; sys.path.insert(0, {str(ROOT / 'src')!r}); import {module}; "
        f"print(' '.join(m for m in {LIGHT[module]!r} if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == [], f"{module} loads {out.strip()}"

"""Shared fixtures of the workflow tests (test_workflow.py, test_lincov_workflow.py).

``study``: the workflow run once per test session on the tiny configuration :data:`TINY`
in a temporary copy of the workflow (``make_workdir``); ``snakemake`` and
``planned_outputs`` run Snakemake in such a directory. Every test that uses ``study`` is
marked ``slow`` (:func:`pytest_collection_modifyitems`): the inner loop
``pytest -m "not slow"`` runs no workflow.

``mechanisation_floor``: the rounding tolerance for comparing two compiled (fast-math)
navigations of the same increments (``docs/testing.md``).
"""

import contextlib
import math
import os
import shutil
import subprocess
import sys
import types
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml

from lunarnav.core.constants import GM_MOON, OMEGA_MOON, R_MOON

ROOT = Path(__file__).resolve().parents[1]

TINY = {
    "seed": 7,
    "epoch": "2006-05-01T00:00:00Z",
    "scenarios": {
        "tiny": {
            "tracks": ["circle", "straight"],
            "histories": 2,
            "imu": "paper-best-case",
            "duration_h": 1 / 6,
            "rate_hz": 1,
            "vertical": "surface",
            "histories_per_job": 1,
            # lossless storage at the full rate: the tests compare archived errors bit for bit
            "archive": {"dtype": "float64", "store_every_s": 1},
        },
        "other": {"tracks": ["circle"], "histories": 1, "duration_h": 1 / 30, "histories_per_job": 1},
    },
}


def pytest_configure(config):
    """Under ``pytest -n N`` (pytest-xdist) distribute with ``loadgroup``, not ``load``.

    A module- or session-scoped fixture is built once per *worker* that runs one of its tests;
    with ``load`` the tests of a module land on both workers and both build its workflow run
    (``study``, ``edge_study``, ...). :func:`pytest_collection_modifyitems` puts the users of
    such a fixture in one ``xdist_group``, which ``loadgroup`` sends to a single worker
    (docs/testing.md, "Where the slow tests run"). Set here rather than as ``--dist`` in
    ``addopts``, so ``-p no:xdist`` and ``-n 0`` keep working and the README's command stays
    ``pytest -q -n auto``. The scopes go out in collection order (no re-sorting by size), which
    :func:`pytest_collection_modifyitems` arranges longest first.
    """
    explicit = any(a.startswith("--dist") for a in config.invocation_params.args)
    if getattr(config.option, "dist", "no") == "load" and not explicit:
        config.option.dist = "loadgroup"  # the controller: -n N without a --dist of the caller's
        config.option.loadscopereorder = False
    if hasattr(config, "workerinput"):
        config.option.loadgroup = True  # a worker: report each test's group to the controller


#: The in-process entry of the Monte Carlo filters (their compiled kernels).
_MC_RUNNER = "lunarnav.aiding.montecarlo.runner"


def _calls_the_monte_carlo_filters(module):
    """Whether a test module imports the Monte Carlo runner (the module or a name from it)."""
    for value in vars(module).values():
        name = value.__name__ if isinstance(value, types.ModuleType) else getattr(value, "__module__", None)
        if name == _MC_RUNNER:
            return True
    return False


def _shared_fixture_group(item):
    """The ``xdist_group`` of a test sharing something expensive, else None.

    - ``study`` (this file, session scope): one group for all its users.
    - ``montecarlo``: every test of a module that runs the Monte Carlo filters in process.
      On a cold cache (CI's fresh venv) the first call of the extended or the gain filter
      compiles it for a minute or more; a second worker calling it meanwhile compiles it again
      (the on-disk cache is written only at the end). Measured (2026-12-25, cold cache):
      test_aiding's Monte Carlo test and test_gate_recovery's idle-recovery test [own] took
      145 s and 103 s on two workers, each compiling the extended filter; one after the other
      in one process 61 s and 0.3 s. One worker: each kernel compiles once per suite.
    - a module-scoped fixture of the test's own module: one group per module.
    """
    names = getattr(item, "fixturenames", ())
    if "study" in names:
        return "study"
    if getattr(item, "module", None) is not None and _calls_the_monte_carlo_filters(item.module):
        return "montecarlo"
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return None
    for name in names:
        defs = info.name2fixturedefs.get(name) or ()
        if any(d.scope == "module" and d.func.__module__ == item.module.__name__ for d in defs):
            return item.nodeid.split("::", 1)[0]
    return None


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Mark the tests that need the workflow run (the ``study`` fixture) as slow; group the
    users of a shared fixture for one worker; run the slow tests first.

    Ordering (:func:`_start_rank`): with two workers a long test started last leaves the other
    worker idle, so the largest groups go first, then the other groups and the ``slow`` tests,
    and the many short ones after them fill both workers to the end. The order within each part is
    the files' (a stable sort); no test depends on another's having run.
    """
    for item in items:
        if "study" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.slow)
        group = _shared_fixture_group(item)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
    items.sort(key=_start_rank)


def _start_rank(item):
    """0: the two largest groups (``montecarlo``, ``study``); 1: the other groups and the
    ``slow`` tests; 2: the rest."""
    group = _shared_fixture_group(item)
    if group in ("montecarlo", "study"):
        return 0
    return 1 if group or item.get_closest_marker("slow") else 2


def snakemake(workdir, *args, check=True):
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", *args],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=600,
        stdin=subprocess.DEVNULL,
    )
    if check and proc.returncode != 0:
        raise AssertionError(
            f"snakemake {' '.join(args)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-5000:]}"
        )
    return proc


def planned_outputs(workdir, *args):
    """Output files of the jobs a dry run would execute."""
    proc = snakemake(workdir, "-n", *args)
    out = []
    for line in (proc.stdout + proc.stderr).splitlines():
        line = line.strip()
        if line.startswith("output:"):
            out += [p.strip() for p in line[len("output:") :].split(",")]
    return out, proc


def make_workdir(path, config):
    shutil.copy(ROOT / "Snakefile", path / "Snakefile")
    shutil.copytree(ROOT / "workflow", path / "workflow", ignore=shutil.ignore_patterns("__pycache__"))
    (path / "docs").mkdir()
    shutil.copy(ROOT / "docs" / "dataset.md", path / "docs" / "dataset.md")  # shipped in every archive
    (path / "config").mkdir()
    (path / "config" / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    return path


@pytest.fixture(scope="session")
def study(tmp_path_factory):
    """The tiny study run once: ``snakemake --cores 2`` in a temporary copy of the workflow."""
    work = make_workdir(tmp_path_factory.mktemp("study"), TINY)
    snakemake(work, "--cores", "2")
    return work


@contextlib.contextmanager
def tmpfs(path, size):
    """A size-limited tmpfs mounted at ``path`` (a real full disk); skips the test without root.

    ``resize(size)`` of the yielded function remounts it larger ("space freed").
    """
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0:
        pytest.skip("a size-limited tmpfs needs root (mount -t tmpfs)")
    proc = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True
    )
    if proc.returncode != 0:
        pytest.skip(f"mount -t tmpfs not permitted here: {proc.stderr.decode().strip()}")

    def resize(new):
        subprocess.run(["mount", "-o", f"remount,size={new}", str(path)], check=True)

    try:
        yield resize
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def _mechanisation_floor(n_steps, dt, radius=R_MOON, speed=OMEGA_MOON * R_MOON + 5.0, g=GM_MOON / R_MOON**2):
    """How far two compilations of the same strapdown navigation may drift apart by rounding.

    The IMU-only kernel and both closed-loop filters are compiled with ``fastmath``
    (:mod:`lunarnav.core._strapdown_kernel`, :mod:`lunarnav.aiding.montecarlo._history`, one
    specialisation per filter): LLVM may fuse multiply-adds and reorder sums
    differently in two kernels, two branches of one kernel or for two CPUs, so their
    navigations are equal to rounding, not bit for bit. Model: per step each navigated
    quantity takes ``c = 4`` roundings of relative size ``u = eps / 2`` that may differ, of
    random sign, so after ``n`` steps the difference is ``lambda sqrt(n) c u`` of its size with
    ``lambda = 10`` (Higham & Mary, "A new approach to probabilistic rounding error
    analysis", SIAM J. Sci. Comput. 41, 2019: exceeded with probability < 2 exp(-lambda^2 / 2)
    = 4e-22). The attitude (unit DCM) so drifts ``a = lambda sqrt(n) c u`` rad; the
    velocity by that of its size (``speed``: inertial, Omega R plus a 5 m/s rover) plus the
    specific force ``g`` misrotated by ``a`` over the run; the position by that of its size
    (the Moon's ``radius``: the navigated position is inertial, ``|r| = R``, and rounds to
    ``u R = 1.9e-10 m``) plus the velocity's drift over the run. Returns a namespace
    ``attitude`` [rad], ``velocity`` [m/s], ``position`` [m]: for 600 steps of 1 s
    1.1e-13 rad, 1.1e-10 m/s, 2.5e-7 m; a tolerance below the position's ``u R`` is a
    bit-for-bit test in disguise.
    """
    lam, c, u = 10.0, 4.0, 0.5 * sys.float_info.epsilon
    t = n_steps * dt
    att = lam * math.sqrt(n_steps) * c * u
    vel = att * speed + g * att * t
    pos = att * radius + vel * t
    return SimpleNamespace(attitude=att, velocity=vel, position=pos)


@pytest.fixture(scope="session")
def mechanisation_floor():
    """:func:`_mechanisation_floor` (n_steps, dt, ...) -> attitude, velocity, position floors."""
    return _mechanisation_floor

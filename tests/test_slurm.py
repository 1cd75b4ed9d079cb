"""The workflow on a real single-node SLURM cluster (slurmctld + slurmd + munged on this host).

Run by ``.ci/run`` after the README's test command, in the suite's venv with the ``[slurm]``
extra (``snakemake-executor-plugin-slurm``) added only then,
when it is root and apt-get could install the Debian packages ``slurm-wlm`` and ``munge``::

    LUNARNAV_SLURM_TEST=1 <venv>/bin/python -m pytest -q tests/test_slurm.py

Elsewhere (the README's test command itself, the venv without the plugin) every test here
skips with the reason. The cluster is built from nothing in a temporary directory
(``tests/slurm_cluster.py``) and its daemons are stopped by PID at the end.

What is shown:

- the cube of a tiny scenario run with ``--profile profiles/slurm`` (``--executor slurm``)
  is bit-identical to the one of a local ``--cores 2`` run;
- a sweep's points and the propagation batches are separate SLURM jobs (distinct job ids
  per rule, from the plugin's per-job logs and the controller's log);
- a job that fails on the cluster fails the run, and the message names the job's log;
- after one running job is cancelled (``scancel``), the run names it in one line, and
  rerunning the same command completes the study and gives the same cube;
- the preflight (``lunarnav slurm-check``, run by the workflow when it starts on SLURM): this
  cluster has no slurmdbd, so without ``--slurm-status-command squeue`` it says in one line
  what to add (and the run stops with that line instead of waiting), and with it, it passes.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from lunarnav.io import netcdf
from lunarnav.study import slurm_check

sys.path.insert(0, str(Path(__file__).resolve().parent))
import slurm_cluster  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

#: Set by .ci/run in the venv that has the plugin: the cluster tests are wanted there.
ENV_FLAG = "LUNARNAV_SLURM_TEST"


def _skip_reason():
    if os.environ.get(ENV_FLAG) != "1":
        return (
            f"{ENV_FLAG}=1 not set: the SLURM cluster test runs from .ci/run (after the suite) with "
            "the [slurm] extra (as root, with slurm-wlm and munge installed)"
        )
    if importlib.util.find_spec("snakemake_executor_plugin_slurm") is None:
        return "snakemake-executor-plugin-slurm not installed (pip install '.[slurm]')"
    if os.geteuid() != 0:
        return "not root: slurmd must run as root to launch jobs"
    missing = slurm_cluster.missing_tools()
    if missing:
        return f"SLURM/munge not installed ({', '.join(missing)} missing; apt-get install slurm-wlm munge)"
    if slurm_cluster.system_config_in_the_way():
        return f"{slurm_cluster.SYSTEM_CONF} exists: this machine has a SLURM configuration; not replacing it"
    return None


pytestmark = pytest.mark.skipif(_skip_reason() is not None, reason=_skip_reason() or "")

#: Tiny study: one scenario, 4 histories in batches of 2 (two propagate jobs per track),
#: ten minutes at 1 Hz; a two-point LinCov sweep (two sweep_point jobs).
CONFIG = {
    "seed": 13,
    "maxima_histories": 0,
    "epoch": "2006-05-01T00:00:00Z",
    "scenarios": {
        "tiny": {
            "tracks": ["circle"],
            "histories": 4,
            "imu": "paper-best-case",
            "duration_h": 1 / 6,
            "rate_hz": 1,
            "vertical": "surface",
            "histories_per_job": 2,
        },
    },
    "sweeps": {
        "gyro": {"base": "tiny", "method": "lincov", "grid": {"imu.gyro_bias_deg_per_h": [0.01, 0.1]}},
    },
}
CUBE = "results/cubes/tiny/circle.nc"
SWEEP = "results/sweeps/gyro/summary.csv"
TARGETS = (CUBE, SWEEP)

#: Options on top of profiles/slurm for this controller: no slurmdbd (so squeue, not sacct,
#: reports job states), no accounts, short status intervals (the jobs take seconds). The
#: plugin (2.8) checks first after the initial interval and then adds 10 s per check that
#: finds nothing finished; a job here takes 8-15 s on a quiet 2-core machine (two nested
#: Snakemake starts), so 3 s gives checks at 3, 16, 39 s: most jobs are seen at 16 s
#: (1 s: at 12 s or 33 s). ``--jobs 8``: every job that is ready is submitted at once (at most
#: 4 are), and slurmctld starts the next one on the node's two CPUs the moment one ends; with
#: 4, a propagate job waited in Snakemake for a sweep point's end to be polled (16 s).
CLUSTER_ARGS = (
    "--profile",
    "profiles/slurm",
    "--slurm-status-command",
    "squeue",
    "--slurm-no-account",
    "--seconds-between-status-checks",
    "3",
    "--slurm-init-seconds-before-status-checks",
    "3",
    "--max-status-checks-per-second",
    "10",
    "--latency-wait",
    "5",
    "--retries",
    "0",
    "--slurm-keep-successful-logs",
    "--jobs",
    "8",
)
#: Bound on one Snakemake run [s]; it may ignore SIGTERM, so it gets SIGINT (timeout -s INT).
RUN_TIMEOUT_S = 600


#: The folder of the numba caches this module's runs compiled (:func:`keep_compiled`) while
#: it runs (:func:`compiled`); None: nothing kept.
_COMPILED = {"dir": None}


@pytest.fixture(scope="module", autouse=True)
def compiled(tmp_path_factory):
    """The folder of :func:`keep_compiled` for this module's runs."""
    _COMPILED["dir"] = tmp_path_factory.mktemp("numba-cache")
    yield _COMPILED["dir"]
    _COMPILED["dir"] = None


def _numba_subfolder(module_dir):
    """numba's cache folder name for the kernels of ``module_dir`` (numba 0.59-0.68,
    ``_CacheLocator.get_suitable_cache_subpath``): its name and the SHA-1 of its absolute path."""
    path = os.path.abspath(module_dir)
    return f"{os.path.basename(path)}_{hashlib.sha1(path.encode()).hexdigest()}"


def _package_dirs(src):
    """The package's folders under ``src`` (``lunarnav`` and its subpackages)."""
    dirs = [src / "lunarnav", *(src / "lunarnav").rglob("*")]
    return [d for d in dirs if d.is_dir() and "__pycache__" not in d.parts]


def _package_name(src, folder):
    """``lunarnav.core`` for ``src/lunarnav/core``."""
    return ".".join(folder.relative_to(src).parts)


def keep_compiled(workdir):
    """Keep the kernels numba compiled in ``workdir/src`` for the next working directory.

    Each working directory has its own copy of ``src``, so without this every run here
    compiled the propagation and LinCov kernels again (the two propagate jobs of a run at
    once). The cache (``lunarnav.core.jit``: ``src/lunarnav/__pycache__/numba-<digest of the
    sources>/``) holds one folder per module folder, named by the SHA-1 of its absolute path;
    an entry is keyed by the source file's SHA-256, the function's bytecode and the CPU. So
    the entries are kept by the module folder's package name
    (:func:`make_workdir` files them under the new path's name): the same code, loaded
    instead of compiled. The jobs' results do not depend on it (the cube compared with the
    local run's is bit for bit either way).
    """
    src, kept = Path(workdir) / "src", _COMPILED["dir"]
    if kept is None:
        return
    where = {_numba_subfolder(d): _package_name(src, d) for d in _package_dirs(src)}
    for cache in (src / "lunarnav" / "__pycache__").glob("numba-*"):
        for sub in cache.iterdir():
            if sub.name in where:
                shutil.copytree(sub, kept / cache.name / where[sub.name], dirs_exist_ok=True)


def make_workdir(path, config=CONFIG):
    """A copy of the checkout (Snakefile, workflow, profiles, src, docs) with ``config``, its
    ``src`` with the numba caches compiled so far (:func:`keep_compiled`)."""
    path = Path(path)
    shutil.copy(ROOT / "Snakefile", path / "Snakefile")
    for d in ("workflow", "profiles", "src", "docs"):
        shutil.copytree(ROOT / d, path / d, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    kept = _COMPILED["dir"]
    for cache in kept.glob("numba-*") if kept is not None else ():
        for d in _package_dirs(path / "src"):
            if (cache / _package_name(path / "src", d)).is_dir():
                dest = path / "src" / "lunarnav" / "__pycache__" / cache.name / _numba_subfolder(d)
                shutil.copytree(cache / _package_name(path / "src", d), dest)
    (path / "config").mkdir()
    (path / "config" / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    return path


def run(workdir, *args, env=None, check=True, background=False):
    cmd = ["timeout", "-s", "INT", "-k", "20", str(RUN_TIMEOUT_S), sys.executable, "-m", "snakemake", *args]
    kw = dict(
        cwd=workdir,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        stdin=subprocess.DEVNULL,
    )
    if background:
        return subprocess.Popen(cmd, **kw)
    proc = subprocess.run(cmd, **kw)
    keep_compiled(workdir)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} exited {proc.returncode}:\n{proc.stdout[-6000:]}")
    return proc


def _file_bytes(path, skip_variables=()):
    """Every variable's values (bytes) and attributes of one file, without the run-time
    provenance (creation times, versions, the checksums that cover them)."""
    import netCDF4

    volatile = {
        "date_created",
        "date_modified",
        "date_issued",
        "history",
        "time_coverage_resolution_note",
        "snakemake_version",
        "lunarnav_elapsed_s",
        "elapsed_s",
        "lunarnav_content_sha256",
    }
    out = {}
    with netCDF4.Dataset(path) as nc:
        nc.set_auto_mask(False)
        out["attrs"] = {k: str(nc.getncattr(k)) for k in nc.ncattrs() if k not in volatile}
        for name, var in nc.variables.items():
            if name in skip_variables:
                continue
            out[name] = (np.asarray(var[...]).tobytes(), {k: str(var.getncattr(k)) for k in var.ncattrs()})
    return out


def cube_bytes(path):
    """The cube index and every batch file it lists, bit for bit in their data.

    The index records each batch file's SHA-256, which covers the file's creation time, so
    it differs between any two runs: it is left out here, and the batch files' own data are
    compared instead.
    """
    import netCDF4

    out = {"index": _file_bytes(path, skip_variables=("batch_sha256",))}
    with netCDF4.Dataset(path) as nc:
        batches = [str(b) for b in nc["batch_file"][:]]
    root = netcdf.cube_root(path)  # the folder the listed batch paths are relative to
    for rel in batches:
        out[rel] = _file_bytes(root / rel)
    return out


def slurm_job_ids(workdir):
    """SLURM job ids per rule, from the plugin's per-job logs .snakemake/slurm_logs/rule_<r>/.../<id>.log."""
    ids = {}
    for log in (Path(workdir) / ".snakemake" / "slurm_logs").rglob("*.log"):
        rule = next(p for p in log.relative_to(Path(workdir) / ".snakemake" / "slurm_logs").parts)
        ids.setdefault(rule.removeprefix("rule_"), set()).add(log.stem)
    return ids


@pytest.fixture(scope="module")
def cluster():
    root = Path(tempfile.mkdtemp(prefix="lunarnav-slurm-"))
    c = slurm_cluster.Cluster(root)
    t0 = time.monotonic()
    try:
        c.start()
        c.startup_s = time.monotonic() - t0
        yield c
    finally:
        c.stop()
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    """The local run's working directory (only the cube: the sweep is not run here)."""
    work = make_workdir(tmp_path_factory.mktemp("local"))
    run(work, "--cores", "2", CUBE)
    return work


@pytest.fixture(scope="module")
def local_cube(local_run):
    """The cube of the local run, the reference of the cluster's."""
    return cube_bytes(local_run / CUBE)


#: The track's truth and noise files, which the failure and the resume tests build locally
#: (they are not what those tests show): copied from the local run instead of built again.
LOCAL_INPUTS = ("results/tracks/tiny/circle.nc", "results/noise/tiny/circle.nc")


def make_workdir_with_inputs(path, local):
    """:func:`make_workdir` holding the local run's :data:`LOCAL_INPUTS` and its Snakemake
    records (``.snakemake/metadata``: the same rules, params and code), so that Snakemake
    plans only the propagate jobs and the cube after them, as after a local run of the two
    files there (the same config: the same files). One local Snakemake run of two jobs less
    in each test."""
    work = make_workdir(path)
    for rel in LOCAL_INPUTS:
        (work / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(local / rel, work / rel)  # with its modification time
    shutil.copytree(local / ".snakemake" / "metadata", work / ".snakemake" / "metadata")
    return work


@pytest.fixture(scope="module")
def cluster_run(cluster, local_cube, tmp_path_factory):
    # after the local run: its compiled kernels are loaded, not compiled again (keep_compiled)
    work = make_workdir(tmp_path_factory.mktemp("cluster"))
    t0 = time.monotonic()
    proc = run(work, *CLUSTER_ARGS, *TARGETS, env=cluster.env)
    return work, proc, time.monotonic() - t0


def test_cluster_cube_is_bit_identical_to_local(cluster_run, local_cube, cluster):
    work, proc, elapsed = cluster_run
    print(f"cluster up in {cluster.startup_s:.1f} s; cluster run {elapsed:.1f} s")
    assert cube_bytes(work / CUBE) == local_cube


def test_sweep_points_and_batches_are_separate_cluster_jobs(cluster_run, cluster):
    work, proc, _ = cluster_run
    ids = slurm_job_ids(work)
    print({r: sorted(v) for r, v in ids.items()})
    assert len(ids.get("propagate", ())) == 2  # 4 histories, 2 per job
    assert len(ids.get("sweep_point", ())) == 2  # two grid points
    every = set().union(*ids.values())
    assert sum(len(v) for v in ids.values()) == len(every)  # no job id shared by two jobs
    assert every <= cluster.submitted_ids()  # and slurmctld accepted each of them


def test_failed_cluster_job_fails_the_run_naming_its_log(cluster, local_run, tmp_path):
    # A damaged input, not an injected fault: the truth file of the track is built locally,
    # then its latitude is shifted by 0.01 deg (300 m) in place. Snakemake does not rebuild it
    # (it is newer than its inputs), so each propagate job's check that the truth file holds
    # the track it rebuilds from its params (products.check_truth_file) fails on the node.
    import netCDF4

    # the truth and the noise (it does not read the truth file) of the local run: on the
    # cluster only the propagate jobs
    work = make_workdir_with_inputs(tmp_path, local_run)
    truth = "results/tracks/tiny/circle.nc"
    with netCDF4.Dataset(work / truth, "a") as nc:
        nc["latitude"][:] = nc["latitude"][:] + 0.01
    proc = run(work, *CLUSTER_ARGS, CUBE, env=cluster.env, check=False)
    assert proc.returncode != 0
    out = proc.stdout
    assert set(slurm_job_ids(work)) == {"propagate"}, out[-3000:]  # the damaged truth not rebuilt
    job_logs = sorted((work / ".snakemake" / "slurm_logs" / "rule_propagate").rglob("*.log"))
    assert job_logs, out[-3000:]
    # the message names the failed job's SLURM log and the rule's own log
    assert any(str(p.relative_to(work)) in out or str(p) in out for p in job_logs), out[-4000:]
    assert "results/logs/propagate/tiny/circle/batch" in out
    rule_log = next((work / "results" / "logs" / "propagate" / "tiny" / "circle").glob("*.log")).read_text()
    # the damage is caught on the node: by the file's content checksum (netcdf.DamagedFileError,
    # one line naming the file and how to rebuild it) before the track-parameter check
    assert "results/tracks/tiny/circle.nc" in rule_log and (
        "damaged file" in rule_log or "truth file does not match the track parameters" in rule_log
    ), rule_log[-3000:]
    assert not (work / CUBE).exists()


def test_resume_after_cancelled_cluster_job(cluster, local_run, local_cube, tmp_path):
    # truth and noise of the local run (they are not what is tested here): the cluster run is
    # then the two propagate jobs and the cube
    work = make_workdir_with_inputs(tmp_path, local_run)
    proc = run(work, *CLUSTER_ARGS, CUBE, env=cluster.env, background=True)
    cancelled = None
    t_end = time.monotonic() + 120
    try:
        while cancelled is None and time.monotonic() < t_end and proc.poll() is None:
            for job_id, name, state in cluster.jobs():
                if "propagate" in name and state == "RUNNING":
                    subprocess.run(["scancel", job_id], env=cluster.env, check=True)
                    cancelled = job_id
                    break
            time.sleep(0.1)
        out, _ = proc.communicate(timeout=RUN_TIMEOUT_S + 30)
    finally:
        if proc.poll() is None:
            proc.send_signal(2)
            proc.wait(timeout=60)
    assert cancelled is not None, out[-3000:]
    assert proc.returncode != 0, out[-3000:]
    # the cancelled job is reported in one line naming its SLURM job id and that it failed
    said = [
        ln for ln in out.splitlines() if cancelled in ln and ("CANCELLED" in ln or "failed" in ln.lower())
    ]
    print("\n".join(said))
    assert said, out[-4000:]
    assert not (work / CUBE).exists()
    again = run(work, *CLUSTER_ARGS, CUBE, env=cluster.env)
    assert "Nothing to be done" not in again.stdout
    assert cube_bytes(work / CUBE) == local_cube
    assert set(slurm_job_ids(work)) == {"propagate", "cube"}  # the truth and noise not rebuilt


def test_preflight_without_accounting_says_what_to_add_and_the_run_stops_with_it(cluster, tmp_path):
    shipped = ROOT / "profiles" / "slurm"
    sacct = subprocess.run(
        ["sacct", "--noheader", "--allocations", "--format=JobID"],
        env=cluster.env,
        capture_output=True,
        text=True,
    )
    print(f"sacct exit {sacct.returncode}: {(sacct.stderr or sacct.stdout).strip()[:200]}")
    result = slurm_check.check(profile=shipped, env=cluster.env)
    print(result.line)
    assert slurm_check.check("squeue", profile=shipped, env=cluster.env).ok
    if sacct.returncode == 0:  # this SLURM answers sacct from slurmctld: the default works
        assert result.ok
        return
    assert not result.ok and "add `slurm-status-command: squeue`" in result.line
    # the run without the flag: stopped at its start with the line (onstart in common.smk)
    args = list(CLUSTER_ARGS)
    i = args.index("--slurm-status-command")
    del args[i : i + 2]
    work = make_workdir(tmp_path)
    proc = run(work, *args, CUBE, env=cluster.env, check=False)
    assert proc.returncode != 0
    assert any(ln.startswith("slurm-check: no job accounting") for ln in proc.stdout.splitlines()), (
        proc.stdout[-3000:]
    )

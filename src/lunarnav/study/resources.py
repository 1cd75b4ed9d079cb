"""Resource estimate of a study before any job: disk, peak memory per job, job count.

A pure size model of what the workflow writes and holds, from the layout of its files:

* the Monte Carlo batches (``results/runs``) hold the stored errors once (the cube is an
  index of them, :mod:`lunarnav.io.archive`): 3 values (east/north/up) per stored variable,
  history and stored sample, at the scenario's ``archive:`` dtype and step
  (:mod:`lunarnav.io.storage`); the index :data:`INDEX_VALUES_PER_HISTORY` per history;
* the truth file of a track (``results/tracks``) holds :data:`TRUTH_VALUES` = 14 values
  per sample (latitude, longitude, height, speed, heading, velocity, specific force and
  angular rate, three each for the last three);
* a LinCov file holds 9 sigmas per sample and two full covariances (inertial and ENU,
  ``n_state**2`` each) every ``decimate_s``;
* a sweep point holds, per track, the LinCov sigmas (``lincov``) or the position errors
  of every history (``montecarlo``).

Sizes are uncompressed (the files are zlib-compressed: the estimate is an upper bound,
about 1.3x the real size for the noisy error arrays) plus a measured allowance per file
for attributes and metadata (:data:`NETCDF_FILE_BYTES`) and figures. Memory per job is
:data:`BASE_MEMORY` (Python, numpy, numba, netCDF4 loaded) plus
:data:`PROPAGATE_BYTES` per history and sample of the chunk being propagated
(:data:`lunarnav.io.storage.FULL_RATE_CHUNK` at most) and the batch's stored errors, three
copies of the index for the cube job, the band samples of a figure. The job count follows
the workflow's rules: per track ``tracks, noise, lincov,
cube, figures`` and one ``propagate`` per batch; per scenario ``budget, tables, maxima,
summary_report, allan``; per sweep one job per point and one summary.

All sizes in bytes; :func:`check_limits` compares with the configuration's ``limits``
(GB = 1e9 bytes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from lunarnav.core.frames import ENU
from lunarnav.core.lincov import COVARIANCE_SPACING_S, NAV_NAMES, PARAM_NAMES
from lunarnav.core.navigation_errors import ERROR_VARIABLES
from lunarnav.io.storage import BAND_TIMES, FULL_RATE_CHUNK, store_stride

__all__ = [
    "BASE_MEMORY",
    "ERROR_VALUES",
    "FIGURE_BYTES",
    "MAXIMA_BLOCK",
    "NETCDF_FILE_BYTES",
    "NOISE_BYTES_PER_HISTORY",
    "PROPAGATE_BYTES",
    "SCENARIO_FILE_BYTES",
    "TRUTH_VALUES",
    "TRACK_VALUES",
    "cube_memory",
    "figure_memory",
    "light_memory",
    "report_memory",
    "lincov_memory",
    "maxima_memory",
    "noise_memory",
    "propagate_memory",
    "truth_memory",
    "Estimate",
    "check_limits",
    "estimate_scenario",
    "estimate_sweep",
    "format_estimate",
    "cpu_seconds",
    "duration_line",
    "sweep_job_count",
]

_F8 = 8  # bytes of a float64
#: float64 error values per history and time sample (3 error variables x east/north/up).
ERROR_VALUES = len(ERROR_VARIABLES) * len(ENU)
#: Bytes of a stored value per archive dtype (lunarnav.io.storage.DTYPES).
STORED_BYTES = {"float64": 8, "float32": 4}
#: float64 values per history in a cube index and a batch's statistics: 3 variables x 3
#: axes x (max, time of max, 4 checkpoints), the horizontal max and its time, 30 sampled
#: constants.
INDEX_VALUES_PER_HISTORY = 3 * 3 * 6 + 2 + 30
#: float64 truth values per time sample of a track file.
TRUTH_VALUES = 14
#: float64 values per time sample of a truth track in memory (lunarnav.core.tracks.Track:
#: positions, velocities, accelerations in two frames, latitude, longitude, height, speed,
#: heading, two DCMs, angular rate, specific force and the increments).
TRACK_VALUES = 53
#: Memory of a job before it allocates its arrays [bytes]: the interpreter with numpy,
#: numba, xarray and netCDF4 (or matplotlib) loaded. Measured with Snakemake's benchmark
#: files (max_rss) on the tiny study: 161 MiB (sites_report) to 291 MiB (budget: thirteen
#: LinCov runs and the aided filter's kernels loaded); 320e6 B = 305 MiB lies within
#: [291, 2 x 161] MiB, so every job's request is between its need and twice it.
BASE_MEMORY = 320e6
#: Resident memory of a job whose code imports no numba (the sites and latitude reports:
#: pandas, xarray, matplotlib only; ``lunarnav.study.codedeps`` lists their modules). Measured
#: on the tiny study: 145 MiB (sites_report); 200e6 B = 191 MiB lies within [145, 2 x 145] MiB.
REPORT_BASE_MEMORY = 200e6
#: Memory of the strapdown propagation per history and time sample [bytes] (measured:
#: ~160 B, the state, noise and error arrays; 200 B with margin).
PROPAGATE_BYTES = 200.0
#: Bytes of a NetCDF file besides its arrays (CF/ACDD attributes, provenance, the resolved
#: configuration, HDF5 metadata; measured: 60-70 kB).
NETCDF_FILE_BYTES = 80e3
#: Bytes of one figure as PNG and PDF (measured: ~190 kB).
FIGURE_BYTES = 200e3
#: Bytes of a scenario's budget figure and CSV, tables, Allan figure and report
#: (measured: ~100 kB without the Allan figure).
SCENARIO_FILE_BYTES = 250e3
#: Bytes per history of a noise file (30 sampled constants, 5 x 2 spawn-key integers).
NOISE_BYTES_PER_HISTORY = _F8 * 40
#: Histories the ``maxima`` rule propagates at once (workflow/scripts/maxima.py).
MAXIMA_BLOCK = 100
#: Largest LinCov state (navigation, random constants, both Gauss-Markov triads).
_N_STATE = len(NAV_NAMES) + len(PARAM_NAMES) + 6
#: Speed of the strapdown propagation on one thread [history-steps/s] (README,
#: ``benchmarks/propagate.py``, the project's 2-core machine).
PROPAGATE_STEPS_PER_S = 9.2e6
#: CPU time of one LinCov step of one track [s] (README, ``benchmarks/lincov.py``).
LINCOV_STEP_S = 1.4e-5
#: LinCov runs per track and scenario: the lincov job and the budget's full run plus one per
#: error source (at most twelve).
LINCOV_RUNS_PER_TRACK = 14
#: CPU time of a job besides its arithmetic [s]: interpreter, imports, numba cache, Snakemake's
#: wrapper (the default run measured on an idle 2-core machine: 144 jobs, 6 min 13 s user +
#: 55 s system CPU, most of it the start-up of each job: about 3 s per job).
JOB_START_S = 3.0
#: Jobs per track (tracks, noise, lincov, cube, figures) and per scenario (budget,
#: tables, maxima, summary_report, allan, archive), besides the propagation batches.
_JOBS_PER_TRACK = 5
_JOBS_PER_SCENARIO = 6


@dataclass(frozen=True)
class Estimate:
    """What a scenario or sweep will take.

    Attributes
    ----------
    kind : str
        ``"scenario"`` or ``"sweep"``.
    name : str
    disk_bytes : float [bytes]
        All files written under results/ (upper bound).
    memory_bytes : float [bytes]
        Peak memory of its biggest job.
    jobs : int
        Number of Snakemake jobs.
    biggest_job : str
        Which job needs ``memory_bytes``.
    keys : tuple of (str, str, str)
        The configuration keys that set the disk, the memory and the job count, for the
        messages.
    cpu_seconds : float [s]
        Expected CPU time of all its jobs on this project's machine (:func:`cpu_seconds`).
    """

    kind: str
    name: str
    disk_bytes: float
    memory_bytes: float
    jobs: int
    biggest_job: str
    keys: tuple
    cpu_seconds: float = 0.0


def _lincov_bytes(n_time, duration_s, decimate_s):
    n_cov = int(duration_s // decimate_s) + 1
    return _F8 * (ERROR_VALUES * n_time + 2 * _N_STATE**2 * n_cov)


def _stored_samples(scenario):
    return (scenario.n_time - 1) // store_stride(scenario.storage, scenario.rate_hz) + 1


def propagate_memory(scenario, histories):
    """Peak memory of one ``propagate`` job of ``histories`` histories [bytes].

    :data:`PROPAGATE_BYTES` per history and sample of the chunk propagated at once
    (:data:`lunarnav.io.storage.FULL_RATE_CHUNK` histories at most) and the batch's stored
    errors twice (the array and the copy netCDF4 encodes), on top of :data:`BASE_MEMORY`.
    """
    n, store = scenario.n_time, scenario.storage
    chunk = min(histories, FULL_RATE_CHUNK)
    stored = 2 * _F8 * len(store.variables) * len(ENU) * histories * _stored_samples(scenario)
    return BASE_MEMORY + PROPAGATE_BYTES * chunk * n + stored


def maxima_memory(scenario, histories):
    """Peak memory of the ``maxima`` job: :data:`MAXIMA_BLOCK` histories at the full rate at once."""
    return BASE_MEMORY + PROPAGATE_BYTES * min(MAXIMA_BLOCK, max(histories, 1)) * scenario.n_time


def cube_memory(scenario):
    """Peak memory of a ``cube`` job: three copies of the index and the truth."""
    index = _F8 * INDEX_VALUES_PER_HISTORY * scenario.histories
    return BASE_MEMORY + 3 * (index + _F8 * TRUTH_VALUES * scenario.n_time)


def figure_memory(scenario):
    """Peak memory of a ``figures`` job: the percentile-band samples of every history, twice."""
    bands = min(_stored_samples(scenario), BAND_TIMES)
    return BASE_MEMORY + 2 * _F8 * len(ENU) * scenario.histories * bands


def truth_memory(scenario):
    """Peak memory of a ``tracks`` job: one truth track in memory and its file's arrays twice."""
    return BASE_MEMORY + _F8 * (TRACK_VALUES + 2 * TRUTH_VALUES) * scenario.n_time


def noise_memory(scenario):
    """Peak memory of a ``noise`` job: the sampled constants of every history, twice."""
    return BASE_MEMORY + 2 * NOISE_BYTES_PER_HISTORY * scenario.histories


def lincov_memory(scenario, decimate_s=COVARIANCE_SPACING_S):
    """Peak memory of a ``lincov`` job (and of each track of a ``budget`` job): truth and result."""
    n = scenario.n_time
    return BASE_MEMORY + _F8 * TRACK_VALUES * n + 2 * _lincov_bytes(n, scenario.duration_s, decimate_s)


def light_memory(scenario):
    """Peak memory of a table, report or archive job: the cube index and the truth."""
    return cube_memory(scenario)


def report_memory(scenario):
    """Peak memory of a report job that loads no numba (``sites_table``, ``sites_report``,
    ``latitude_report``): :data:`REPORT_BASE_MEMORY` (tables of a few rows per scenario)."""
    return REPORT_BASE_MEMORY


def estimate_scenario(scenario, maxima_histories=0, decimate_s=COVARIANCE_SPACING_S):
    """Disk, peak memory per job and job count of one scenario.

    Parameters
    ----------
    scenario : lunarnav.study.scenario.Scenario
    maxima_histories : int
        Config ``maxima_histories`` (histories of rule ``maxima``, per track).
    decimate_s : float [s]
        Spacing of the LinCov's stored covariance (the lincov rule's ``DECIMATE_S``).

    Returns
    -------
    Estimate
    """
    n = scenario.n_time
    n_tracks = len(scenario.tracks)
    h, k = scenario.histories, scenario.histories_per_job
    batches = math.ceil(h / k)
    store = scenario.storage
    n_stored = (n - 1) // store_stride(store, scenario.rate_hz) + 1
    # one track's archived errors, once (the batch files; the cube is an index of them):
    # uncompressed size, an upper bound of what the codec writes
    stored = STORED_BYTES[store.dtype] * len(store.variables) * len(ENU) * h * n_stored
    index = _F8 * INDEX_VALUES_PER_HISTORY * h
    truth = _F8 * TRUTH_VALUES * n
    per_track = (
        stored
        + index
        + truth
        + _F8 * TRUTH_VALUES * n_stored
        + _lincov_bytes(n, scenario.duration_s, decimate_s)
        + NOISE_BYTES_PER_HISTORY * h
        + NETCDF_FILE_BYTES * (4 + batches)
        + FIGURE_BYTES
    )
    disk = n_tracks * per_track + SCENARIO_FILE_BYTES
    where = f"config.scenarios.{scenario.name}"
    per_job = min(k, h)
    jobs = {  # job -> (peak memory, the key that sets it): the per-job model the cluster
        # requests read too (lunarnav.study.jobsize)
        f"cube index of {h} histories": (cube_memory(scenario), f"{where}.histories"),
        f"figure bands of {h} histories x {min(n_stored, BAND_TIMES)} times": (
            figure_memory(scenario),
            f"{where}.histories",
        ),
        f"propagate of {per_job} histories x {n} samples": (
            propagate_memory(scenario, per_job),
            f"{where}.histories_per_job",
        ),
        f"truth track of {n} samples": (truth_memory(scenario), f"{where}.rate_hz or duration_h"),
        f"LinCov of {n} samples": (lincov_memory(scenario, decimate_s), f"{where}.rate_hz or duration_h"),
    }
    if maxima_histories:
        m = min(MAXIMA_BLOCK, maxima_histories)
        jobs[f"maxima, {m} histories x {n} samples at once"] = (
            maxima_memory(scenario, maxima_histories),
            f"{where}.rate_hz or duration_h",
        )
    biggest = max(jobs, key=lambda j: jobs[j][0])
    n_jobs = n_tracks * (_JOBS_PER_TRACK + batches) + _JOBS_PER_SCENARIO
    return Estimate(
        kind="scenario",
        name=scenario.name,
        disk_bytes=float(disk),
        memory_bytes=float(jobs[biggest][0]),
        jobs=n_jobs,
        biggest_job=biggest,
        keys=(f"{where}.histories", jobs[biggest][1], f"{where}.histories_per_job"),
        cpu_seconds=cpu_seconds(
            n_jobs, n_tracks * (h + maxima_histories) * (n - 1), n_tracks * LINCOV_RUNS_PER_TRACK * (n - 1)
        ),
    )


def sweep_job_count(grid):
    """Jobs of a sweep from its raw grid ``{PARAM: [values]}``: one per point, one summary.

    Cheap (no point is resolved), so a huge grid is refused before it is expanded.
    """
    points = 1
    for values in grid.values():
        points *= max(1, len(values)) if isinstance(values, (list, tuple)) else 1
    return points + 1


def estimate_sweep(name, method, point_scenarios, decimate_s=COVARIANCE_SPACING_S):
    """Disk, peak memory per job and job count of one sweep.

    Parameters
    ----------
    name : str
    method : str
        ``"lincov"`` or ``"montecarlo"``.
    point_scenarios : sequence of lunarnav.study.scenario.Scenario
        The resolved scenario of every point (its tracks are the point's).
    decimate_s : float [s]

    Returns
    -------
    Estimate
    """
    disk = 0.0
    memory = 0.0
    biggest = ""
    history_steps = lincov_steps = 0
    for sc in point_scenarios:
        n, t = sc.n_time, len(sc.tracks)
        if method == "montecarlo":
            size = _F8 * t * (3 * sc.histories * n + TRUTH_VALUES * n)
            mem = BASE_MEMORY + PROPAGATE_BYTES * sc.histories * n * t
            what = f"point of {t} tracks x {sc.histories} histories x {n} samples"
            history_steps += t * sc.histories * (n - 1)
        else:
            size = _F8 * t * (ERROR_VALUES * n + TRUTH_VALUES * n)
            mem = BASE_MEMORY + t * (PROPAGATE_BYTES * n + _lincov_bytes(n, sc.duration_s, decimate_s))
            what = f"point of {t} tracks x {n} samples"
            lincov_steps += t * (n - 1)
        disk += size + NETCDF_FILE_BYTES
        if mem > memory:
            memory, biggest = mem, what
    return Estimate(
        kind="sweep",
        name=name,
        disk_bytes=disk,
        memory_bytes=memory,
        jobs=len(point_scenarios) + 1,
        biggest_job=biggest or "summary",
        keys=(f"config.sweeps.{name}.grid",) * 3,
        cpu_seconds=cpu_seconds(len(point_scenarios) + 1, history_steps, lincov_steps),
    )


def cpu_seconds(jobs, history_steps, lincov_steps):
    """Expected CPU time [s] of ``jobs`` jobs doing that much propagation and LinCov.

    ``jobs * JOB_START_S + history_steps / PROPAGATE_STEPS_PER_S + lincov_steps * LINCOV_STEP_S``
    (figures, tables and reports are start-up dominated). Measured rates of this project's
    machine: on another the time scales with its speed.
    """
    return jobs * JOB_START_S + history_steps / PROPAGATE_STEPS_PER_S + lincov_steps * LINCOV_STEP_S


def _duration(seconds):
    """``"45 s"``, ``"4.1 min"``, ``"2.3 h"``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def duration_line(estimates, cores):
    """One line: the expected duration of the whole study from scratch on ``cores`` cores.

    Parameters
    ----------
    estimates : sequence of Estimate
    cores : int
        Cores Snakemake may use (``--cores``).

    Returns
    -------
    str
        ``lunarnav expected duration: the whole study (N jobs) takes about 4.1 min on 2 cores from
        scratch ...``: the summed :attr:`Estimate.cpu_seconds` over the cores (jobs run side by
        side; the aided filter's jobs are not counted).
    """
    cores = max(1, int(cores or 1))
    total = sum(e.cpu_seconds for e in estimates)
    jobs = sum(e.jobs for e in estimates)
    return (
        f"lunarnav expected duration: the whole study ({jobs} jobs) takes about "
        f"{_duration(total / cores)} on {cores} core{'s' if cores > 1 else ''} from scratch "
        f"({_duration(total)} of CPU; the aided filter's jobs not counted; an idle machine of this "
        "project's speed)"
    )


def _size(x):
    """Bytes as MB, GB or TB (1e6, 1e9, 1e12)."""
    for unit, f in (("TB", 1e12), ("GB", 1e9)):
        if x >= f:
            return f"{x / f:.3g} {unit}"
    return f"{x / 1e6:.3g} MB"


def format_estimate(est):
    """One line: ``lunarnav estimate: scenario paper: 152 MB on disk, 832 MB peak per job (...), 18 jobs``."""
    return (
        f"lunarnav estimate: {est.kind} {est.name}: {_size(est.disk_bytes)} on disk, "
        f"{_size(est.memory_bytes)} peak per job ({est.biggest_job}), {est.jobs} jobs"
    )


def check_limits(estimates, limits):
    """Refuse a study that does not fit ``limits`` (one line with the numbers and the key).

    Parameters
    ----------
    estimates : sequence of Estimate
    limits : Mapping
        ``disk_gb`` [GB], ``memory_gb_per_job`` [GB], ``jobs``, ``enforce`` (config ``limits``
        with its defaults filled in).

    Raises
    ------
    ValueError
        When ``enforce`` is true and a limit is exceeded (first the disk, then the memory
        of any one job, then the job count; each scenario or sweep, then the whole study).
    """
    if not limits.get("enforce", True):
        return

    def refuse(key, what, limit, value):
        raise ValueError(
            f"{key}: {what}, over config.limits.{limit} = {value} (change {key.rsplit('.', 1)[-1]}, "
            f"or raise config.limits.{limit}, or set config.limits.enforce: false)"
        )

    disk, memory, jobs = limits["disk_gb"] * 1e9, limits["memory_gb_per_job"] * 1e9, limits["jobs"]
    for est in estimates:
        label = f"{est.kind} {est.name!r}"
        if est.disk_bytes > disk:
            refuse(
                est.keys[0],
                f"the {label} needs {_size(est.disk_bytes)} on disk",
                "disk_gb",
                f"{disk / 1e9:g} GB",
            )
        if est.memory_bytes > memory:
            refuse(
                est.keys[1],
                f"the {label} needs {_size(est.memory_bytes)} in one job ({est.biggest_job})",
                "memory_gb_per_job",
                f"{memory / 1e9:g} GB",
            )
        if est.jobs > jobs:
            refuse(est.keys[2], f"the {label} has {est.jobs} jobs", "jobs", jobs)
    total_disk = sum(e.disk_bytes for e in estimates)
    total_jobs = sum(e.jobs for e in estimates)
    if total_disk > disk:
        refuse(
            "config.limits.disk_gb",
            f"the whole study needs {_size(total_disk)} on disk",
            "disk_gb",
            f"{disk / 1e9:g} GB",
        )
    if total_jobs > jobs:
        refuse("config.limits.jobs", f"the whole study has {total_jobs} jobs", "jobs", jobs)

"""The resource model of a study: its estimate before any job (disk, peak memory per job, job
count) and each job's cluster request (runtime, memory, CPUs), from one size model.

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
:data:`BASE_MEMORY` (Python, numpy, numba, netCDF4 loaded) plus, for a propagation or
maxima job, the truth track at the full rate and the batch's stored errors (the one-pass
kernel, :mod:`lunarnav.core._strapdown_kernel`, holds no full-rate error arrays), three
copies of the index for the cube job, the band samples of a figure. The job count follows
the workflow's rules: per track ``tracks, noise, lincov,
cube, figures`` and one ``propagate`` per batch; per scenario ``budget, tables, maxima,
summary_report, allan``; per sweep one job per point and one summary.

All sizes in bytes; :func:`check_limits` compares with the configuration's ``limits``
(GB = 1e9 bytes).

Cluster job sizes (:func:`job_size`): runtime, memory and CPUs of each workflow job, from what it
computes, on the same size model. An edge module (no I/O): the rules of ``workflow/rules``
pass these numbers to Snakemake as ``resources:`` (``runtime`` [min], ``mem_mb`` [MB],
``cpus_per_task``), which a cluster executor (``--executor slurm``, ``profiles/slurm``) turns
into the job's ``--time``, ``--mem`` and ``--cpus-per-task``. Local runs ignore them unless
``--resources`` caps them.

The size model is linear in the work of a job, with a fixed start-up cost and a safety
factor for slower or busier cluster nodes. Work is counted in history-steps (one Monte
Carlo history advanced by one IMU interval) and LinCov steps (one covariance update of one
track); the rates are this project's measurements (README, ``benchmarks/propagate.py``:
9.2e6 history-steps/s on one thread, 1.4e-5 s per LinCov step) divided by
:data:`SAFETY`. Memory is the arrays a job holds at its peak (its output, plus the copy
xarray/netCDF4 make while encoding) on top of the interpreter with numpy, numba and
xarray loaded.

Memory comes from the one per-job memory model above (:func:`propagate_memory`,
``truth_memory``, ``cube_memory``, ...), which the study estimate (disk, peak memory, job
count, checked against ``limits:``) reads too: the peak per job the estimate prints is the
largest request. Its byte counts and
:data:`BASE_MEMORY` are measured with Snakemake's benchmark files
(``tests/test_jobsize.py`` checks that every job of the tiny study requests between its
measured peak and twice it).

Why one module (about 820 lines)
--------------------------------
It is one concept: one size model of what the workflow writes and holds. The estimate
printed before any job and every job's request (memory, runtime, CPUs) are computed from
the same per-file and per-step sizes above; split apart, the estimate and the requests
would drift from each other, which is what the measured peaks
(``benchmarks/job_memory.py``) are there to catch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from lunarnav.core.frames import ENU
from lunarnav.core.lincov import COVARIANCE_SPACING_S, NAV_NAMES, PARAM_NAMES
from lunarnav.core.navigation_errors import ERROR_VARIABLES
from lunarnav.io.storage import BAND_TIMES, store_stride

__all__ = [
    "BASE_MEMORY",
    "ERROR_VALUES",
    "FIGURE_BYTES",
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
    "SAFETY",
    "STARTUP_S",
    "BASE_MEM_MB",
    "MC_STEPS_PER_S",
    "JOB_LINCOV_STEP_S",
    "BUDGET_RUNS",
    "job_size",
    "propagate_size",
    "cube_size",
    "maxima_size",
    "lincov_size",
    "budget_size",
    "sweep_point_size",
    "light_size",
    "report_size",
    "measured_floor",
    "MEASURED_PEAK_MIB",
    "aiding_memory",
    "REPORT_RULES",
    "tracks_size",
    "noise_size",
    "figures_size",
    "sky_size",
    "aiding_size",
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
#: float64 values per time sample of a truth track in memory (lunarnav.core.tracks.Track: time,
#: positions, velocities, accelerations in two frames, latitude, longitude, height, speed,
#: heading, two DCMs, angular rate, specific force and the increments).
TRACK_VALUES = 54
#: Memory of a job before it allocates its arrays [bytes]: the interpreter with numpy,
#: numba, xarray and netCDF4 (or matplotlib) loaded. Measured on the tiny study as each job's
#: exact peak (``VmHWM``, logged by the workflow scripts as they exit; 2026-12-24): 187 MiB
#: (cube) to 308 MiB (budget: thirteen LinCov runs and the aided filter's kernels loaded);
#: Snakemake's sampled max_rss gave 307 MiB for the budget on a fresh clone (numba compiling in
#: the job, no cache yet). 355e6 B = 339 MiB lies within [308, 2 x 187] MiB with some 10 % on
#: either side, so every job's request is between its need and twice it.
BASE_MEMORY = 355e6
#: Resident memory of a job whose code imports no numba and no scipy (the sites and latitude
#: reports: pandas, xarray, matplotlib only; ``lunarnav.study.codedeps`` lists their modules).
#: Measured on the tiny study as each job's exact peak (``VmHWM``, logged by the workflow
#: scripts as they exit), 2026-12-25, after the report modules stopped loading numba and scipy
#: (``tests/test_job_start.py``): 86.5 MiB (sites_report; the latitude report imports the same
#: modules, 82 MiB after its imports) to 132.6 MiB (sites_table, whose default-run peak is
#: :data:`MEASURED_PEAK_MIB`'s floor); 155e6 B = 148 MiB lies within [132.6, 2 x 86.5] MiB.
REPORT_BASE_MEMORY = 155e6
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
#: Memory of a full-rate propagation (:func:`lunarnav.core.strapdown.propagate`, a Monte
#: Carlo sweep point) per history and time sample [bytes] (measured: ~160 B, the navigated
#: states and the error arrays; 200 B with margin).
PROPAGATE_BYTES = 200.0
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

    The truth track at the full rate (:data:`TRACK_VALUES` per sample) and the batch's
    stored errors twice (the array the kernel writes and the copy netCDF4 encodes), on top
    of :data:`BASE_MEMORY`: the one-pass kernel keeps each history's state in registers and
    writes only the stored samples, so no full-rate error array exists, whatever the number
    of histories.
    """
    n, store = scenario.n_time, scenario.storage
    stored = 2 * _F8 * len(store.variables) * len(ENU) * histories * _stored_samples(scenario)
    return BASE_MEMORY + _F8 * TRACK_VALUES * n + stored


def maxima_memory(scenario, histories):
    """Peak memory of the ``maxima`` job: the truth track at the full rate (each history's
    maximum is folded in by the kernel; nothing per sample is kept)."""
    return BASE_MEMORY + _F8 * TRACK_VALUES * scenario.n_time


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


def estimate_scenario(scenario, maxima_histories=0, decimate_s=COVARIANCE_SPACING_S, one_job=False):
    """Disk, peak memory per job and job count of one scenario.

    Parameters
    ----------
    scenario : lunarnav.study.scenario.Scenario
    maxima_histories : int
        Config ``maxima_histories`` (histories of rule ``maxima``, per track).
    decimate_s : float [s]
        Spacing of the LinCov's stored covariance (the lincov rule's ``DECIMATE_S``).
    one_job : bool
        One job per scenario for each per-track rule (config ``track_jobs: scenario``)
        rather than one per track: the same files and the same largest job in memory (one
        track at a time), fewer job start-ups.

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
        # requests read too (lunarnav.study.resources)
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
        jobs[f"maxima of {maxima_histories} histories x {n} samples"] = (
            maxima_memory(scenario, maxima_histories),
            f"{where}.rate_hz or duration_h",
        )
    biggest = max(jobs, key=lambda j: jobs[j][0])
    n_jobs = (1 if one_job else n_tracks) * _JOBS_PER_TRACK + n_tracks * batches + _JOBS_PER_SCENARIO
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


def estimate_sweep(name, method, point_scenarios, decimate_s=COVARIANCE_SPACING_S, one_job=False):
    """Disk, peak memory per job and job count of one sweep.

    Parameters
    ----------
    name : str
    method : str
        ``"lincov"`` or ``"montecarlo"``.
    point_scenarios : sequence of lunarnav.study.scenario.Scenario
        The resolved scenario of every point (its tracks are the point's).
    decimate_s : float [s]
    one_job : bool
        All the points in one job (config ``sweep_jobs: sweep``) rather than one job each; the
        summary is one more job either way. The peak memory is one point's: the job writes
        each point before it computes the next.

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
    jobs = (1 if one_job else len(point_scenarios)) + 1
    return Estimate(
        kind="sweep",
        name=name,
        disk_bytes=disk,
        memory_bytes=memory,
        jobs=jobs,
        biggest_job=biggest or "summary",
        keys=(f"config.sweeps.{name}.grid",) * 3,
        cpu_seconds=cpu_seconds(jobs, history_steps, lincov_steps),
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


#: Factor between the measured speed on this project's machine and the one assumed.
SAFETY = 4.0
#: Start-up of a job [s]: interpreter, numpy/numba/xarray imports, numba cache load, and the
#: Snakemake job wrapper on the node.
STARTUP_S = 60.0
#: Resident memory of a job before its arrays [MB] (Python, numpy, numba, xarray, netCDF4).
BASE_MEM_MB = int(math.ceil(BASE_MEMORY / 2**20))
#: Monte Carlo speed [history-steps/s per thread]: the study estimate's measured speed
#: (:data:`PROPAGATE_STEPS_PER_S`, the one home of it) divided by SAFETY.
MC_STEPS_PER_S = PROPAGATE_STEPS_PER_S / SAFETY
#: LinCov time per step of one track [s]: the study estimate's
#: (:data:`LINCOV_STEP_S`) times SAFETY.
JOB_LINCOV_STEP_S = LINCOV_STEP_S * SAFETY
#: LinCov runs of an error budget per track: the full one plus one per error source
#: (at most twelve sources in lunarnav.core.lincov).
BUDGET_RUNS = 13
#: Bytes per history-step of a propagated batch: position, velocity and attitude errors,
#: three components each, float64.
_MC_BYTES = ERROR_VALUES * 8
#: Bytes per step of a LinCov result held in memory: 1-sigma position/velocity/attitude
#: (9 float64) and the sensitivities of the largest state vector (about 40 float64).
_LINCOV_BYTES = (9 + 40) * 8
#: Peak/held factor while a dataset is encoded and written (one full copy).
_WRITE_COPY = 2.0
#: Shortest runtime requested [min]: below this, schedulers gain nothing.
MIN_RUNTIME_MIN = 5


def _runtime_min(seconds):
    return max(MIN_RUNTIME_MIN, int(math.ceil((STARTUP_S + seconds) / 60.0)))


def _mem_mb(memory_bytes):
    return int(math.ceil(memory_bytes / 2**20))


def _request(seconds, memory_bytes, cpus=1):
    """``runtime`` [min], ``mem_mb`` [MiB] of a job's peak memory [bytes], ``cpus_per_task``."""
    return {"runtime": _runtime_min(seconds), "mem_mb": _mem_mb(memory_bytes), "cpus_per_task": int(cpus)}


def _held(array_bytes):
    """Peak memory of a job holding ``array_bytes`` while it encodes them (one full copy)."""
    return BASE_MEMORY + _WRITE_COPY * array_bytes


def _steps(scenario):
    return scenario.n_time - 1


def propagate_size(scenario, histories, threads=1):
    """One ``propagate`` job: ``histories`` histories of one track.

    Parameters
    ----------
    scenario : lunarnav.study.scenario.Scenario
    histories : int
        Histories of the batch (``stop - first``).
    threads : int

    Returns
    -------
    dict
        ``runtime`` [min], ``mem_mb`` [MB], ``cpus_per_task``.
    """
    work = histories * _steps(scenario)
    return _request(work / (MC_STEPS_PER_S * threads), propagate_memory(scenario, histories), threads)


def cube_size(scenario):
    """One ``cube`` job: every history of one track read, stacked and written."""
    held = scenario.histories * scenario.n_time * _MC_BYTES
    # reading and compressing the batches ~1 GB/min on a loaded node; an index in memory
    return _request(2 * held / (1e9 / 60.0), cube_memory(scenario))


def maxima_size(scenario, histories, threads=2, block=100):
    """One ``maxima`` job: ``histories`` histories on every track, ``block`` in memory at once."""
    work = histories * _steps(scenario) * len(scenario.tracks)
    return _request(work / (MC_STEPS_PER_S * threads), maxima_memory(scenario, histories), threads)


def lincov_size(scenario, tracks=1, runs=1):
    """LinCov of ``tracks`` tracks, ``runs`` covariance propagations each (one ``lincov`` job: 1, 1)."""
    return _request(tracks * runs * _steps(scenario) * JOB_LINCOV_STEP_S, lincov_memory(scenario))


def budget_size(scenario):
    """One ``budget`` job: :data:`BUDGET_RUNS` LinCov runs on every track of the scenario, each
    run's result held until the budget is written (measured: 421 MiB for two 6-h tracks, where
    one LinCov job peaks at 346 MiB)."""
    n = len(scenario.tracks)
    runs = _lincov_bytes(scenario.n_time, scenario.duration_s, COVARIANCE_SPACING_S)
    return _request(
        n * BUDGET_RUNS * _steps(scenario) * JOB_LINCOV_STEP_S,
        lincov_memory(scenario) + n * BUDGET_RUNS * runs,
    )


def sweep_point_size(scenario, method, threads=1):
    """One ``sweep_point`` job: LinCov or Monte Carlo of one grid point on every track.

    The tracks run one after the other and every track's result is held until the point's
    file is written.
    """
    n = len(scenario.tracks)
    if method == "lincov":
        return _request(n * _steps(scenario) * JOB_LINCOV_STEP_S, _held(n * scenario.n_time * _LINCOV_BYTES))
    work = n * scenario.histories * _steps(scenario)
    held = n * scenario.histories * scenario.n_time * _MC_BYTES
    return _request(work / (MC_STEPS_PER_S * threads), _held(held), threads)


def light_size(scenario, histories=None):
    """The small jobs (tables, report, archive, figures' reading): the cube index at most."""
    held = (scenario.histories if histories is None else histories) * scenario.n_time * _MC_BYTES
    return _request(held / (1e9 / 60.0), light_memory(scenario))


#: Exact peak memory [MiB] (VmHWM, each job's log) of the largest job of the rules whose
#: memory is their imports and small tables rather than a modelled array, in the default run
#: of 2026-12-24 on a fresh clone: a sweep point (the navigation-grade IMU's, with its
#: Gauss-Markov states), the terrain anchors (the DEM stack and the Sun over a year), a navi.613
#: constellation, the sites table (two site scenarios' cubes; 171.3 MiB in the default run of
#: 2026-12-25, once its imports no longer loaded numba and scipy: 230.9 MiB before).
#: :func:`measured_floor` keeps their requests at least :data:`FLOOR_HEADROOM` above it.
MEASURED_PEAK_MIB = {"sweep_point": 395.3, "terrain_anchors": 362.9, "navi613": 341.6, "sites_table": 171.3}
#: A measured floor's headroom over the peak (run-to-run and machine-to-machine spread of the
#: imports: 5-10 %).
FLOOR_HEADROOM = 1.15


def measured_floor(rule, size):
    """``size`` (a job's resources) with ``mem_mb`` raised to :data:`FLOOR_HEADROOM` times the
    rule's :data:`MEASURED_PEAK_MIB` where the model asks for less; other rules unchanged."""
    peak = MEASURED_PEAK_MIB.get(rule)
    if peak is None:
        return size
    return {**size, "mem_mb": max(size["mem_mb"], int(math.ceil(FLOOR_HEADROOM * peak)))}


#: The report rules whose code loads no numba (:func:`report_size`).
REPORT_RULES = ("sites_table", "sites_report", "latitude_report")


def report_size(scenario):
    """The report jobs that load no numba (sites table and report, latitude report)."""
    return _request(1.0, report_memory(scenario))


def tracks_size(scenario):
    """One ``tracks`` job: one truth track built and written."""
    return _request(scenario.n_time * 2e-5 * SAFETY, truth_memory(scenario))


def noise_size(scenario):
    """One ``noise`` job: the sampled constants of every history."""
    return _request(scenario.histories * 1e-4 * SAFETY, noise_memory(scenario))


def figures_size(scenario):
    """One ``figures`` job: the percentile bands of every history."""
    held = scenario.histories * scenario.n_time * _MC_BYTES
    return _request(held / (1e9 / 60.0), figure_memory(scenario))


#: Sky geometry time per track-hour [s] (measured 0.08-0.39 s for 18 sources, times SAFETY).
SKY_TRACK_HOUR_S = 0.4 * SAFETY
#: Float64 values per sample and source of a sky file (positions, velocities in two frames,
#: angles, range, range-rate, visibility) and the sources allowed for (shipped: 18).
_SKY_VALUES, _SKY_SOURCES = 16, 32
#: Aiding time per architecture and step of one track [s] (measured 0.5-0.7 s per 6-h track
#: at 1 Hz) and per Monte Carlo history and step (60 s for 100 histories), times SAFETY.
AIDING_STEP_S = 3.2e-5 * SAFETY
AIDING_MC_STEP_S = 2.8e-5 * SAFETY


#: Resident memory a job gains from the shipped south-pole DEM stack of a terrain sky (LDEM_4 +
#: the 200-m grid, lunarnav.terrain.bundled) and its masks: measured 94-136 MiB (the sky job of
#: the 2-h ridge-summit case: 378.4-420.5 MiB with terrain, 284.4 MiB on the smooth sphere,
#: VmHWM; the aiding job 387.9 MiB against 336.3 MiB).
TERRAIN_MEMORY = 160e6
#: Time a job gains from a terrain sky per hour of track [s] (measured 2.8 s more for 2 h at
#: 1 Hz with a mask every 100 m on a 152-m circle: the stack's load and ~10 masks), times SAFETY.
TERRAIN_HOUR_S = 1.5 * SAFETY


def sky_size(scenario, terrain=False):
    """One ``sky`` job: every source along one track (``earth_month``: the same order);
    ``terrain``: the scenario's sky has terrain (:data:`TERRAIN_MEMORY`)."""
    hours = scenario.duration_s / 3600.0
    held = _held(scenario.n_time * _SKY_VALUES * _SKY_SOURCES * 8) + (TERRAIN_MEMORY if terrain else 0.0)
    return _request(hours * (SKY_TRACK_HOUR_S + (TERRAIN_HOUR_S if terrain else 0.0)), held)


#: Resident bytes an aiding job gains per covariance analysis and time step: its schedule,
#: stored gains and outputs at the full rate. Fitted to each job's exact peak (VmHWM, the
#: job's log) in the default run of 2026-12-24 (13 aiding jobs, 1-8 analyses of 3,601 to 21,601
#: steps, 291-530 MiB without a Monte Carlo): 895 B for the radio architectures, up to ~2.3 kB
#: for the rover ones with visual-odometry clones; 2,500 B covers both.
AIDING_ARCH_STEP_BYTES = 2500.0
#: Resident bytes per Monte Carlo history and time step of an aiding (or observables) job: the
#: replayed increments and the simulated measurements of every history (measured 222 B: the
#: paper's imu+all Monte Carlo of 100 histories on the 6-h circle peaked at 1,170 MiB, 458 MiB
#: above its covariance analyses; the observables job of the same 100 histories 654 MiB).
AIDING_MC_HISTORY_STEP_BYTES = 300.0
#: Resident bytes the RTS smoother (``aiding.smoother: true``) adds per covariance analysis and
#: time step: its forward checkpoints and smoothed outputs. Measured (VmHWM, 2026-12-25) on the
#: viper-like case, 7 analyses of 21,601 steps: 581.8 MiB without, 799.0 MiB with the smoother,
#: 1,506 B per analysis and step; the three-day viper-multiday case (3 analyses of 194,401
#: steps) peaked at about 3.0 GB with it, which the model without this term put at 1.8 GB.
AIDING_SMOOTHER_STEP_BYTES = 2500.0


def aiding_memory(scenario, architectures, mc_histories=0, terrain=False, smoother=False):
    """Peak memory of an aiding job [bytes]: :data:`BASE_MEMORY`, the analyses
    (:data:`AIDING_ARCH_STEP_BYTES`, and :data:`AIDING_SMOOTHER_STEP_BYTES` more each with
    ``smoother``), the Monte Carlo (:data:`AIDING_MC_HISTORY_STEP_BYTES`) and the terrain
    (:data:`TERRAIN_MEMORY`). Against the exact peaks of the default run of
    2026-12-24 every aiding, observables and sensitivity job's request is 1.2-1.9x its peak
    (it was 0.32x for the 100-history Monte Carlo, 0.52x for its observables)."""
    n = scenario.n_time
    return (
        BASE_MEMORY
        + architectures * n * (AIDING_ARCH_STEP_BYTES + (AIDING_SMOOTHER_STEP_BYTES if smoother else 0.0))
        + mc_histories * n * AIDING_MC_HISTORY_STEP_BYTES
        + (TERRAIN_MEMORY if terrain else 0.0)
    )


def aiding_size(scenario, architectures, mc_histories=0, threads=1, terrain=False, smoother=False):
    """One ``aiding`` job: ``architectures`` covariance analyses of one track and the
    Monte Carlo of ``mc_histories`` replayed histories (runs: histories x architectures);
    ``terrain``: its sky geometry has terrain (:data:`TERRAIN_MEMORY`); ``smoother``: the RTS
    smoother runs beside each analysis (about twice its cost again, config/extras.yaml: 3x the time in
    all; :data:`AIDING_SMOOTHER_STEP_BYTES`). Also the
    ``observables`` job (the same histories' measurements) and ``aiding_sensitivity`` (one
    analysis per variant)."""
    steps = _steps(scenario)
    analyses = architectures * (3.0 if smoother else 1.0)
    seconds = analyses * steps * AIDING_STEP_S + mc_histories * steps * AIDING_MC_STEP_S / threads
    if terrain:
        seconds += 2.0 * TERRAIN_HOUR_S * scenario.duration_s / 3600.0  # the sources' and the Sun's masks
    return _request(seconds, aiding_memory(scenario, architectures, mc_histories, terrain, smoother), threads)


#: Rule name -> size function of (scenario, **kwargs).
_BY_RULE = {
    "propagate": propagate_size,
    "cube": cube_size,
    "maxima": maxima_size,
    "lincov": lincov_size,
    "budget": budget_size,
    "sweep_point": sweep_point_size,
    "sky": sky_size,
    "tracks": tracks_size,
    "noise": noise_size,
    "figures": figures_size,
    **{rule: report_size for rule in REPORT_RULES},
}


def job_size(rule, scenario, **kwargs):
    """Resources of one job of ``rule`` (any rule; unknown ones get :func:`light_size`).

    Returns
    -------
    dict
        ``runtime`` [min], ``mem_mb`` [MB], ``cpus_per_task``.
    """
    return _BY_RULE.get(rule, light_size)(scenario, **kwargs)

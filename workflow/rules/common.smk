# Configuration checks, resolved scenarios and the helper functions of the rules.
import re
import sys
from pathlib import Path

# The library of this checkout is first on sys.path (yaml_guard.smk, included by the Snakefile
# before its configfile).
from lunarnav.study import resources as lres
from lunarnav.study import scenario as lscen
from lunarnav.io import layout as llayout
from lunarnav.study import recovery as lrecovery
from lunarnav.study import slurm_check as lslurm
from lunarnav.study import check as lstudy
from lunarnav.study import plausibility as lplaus
from lunarnav.report import paper_scope as lpscope
from lunarnav.study import codedeps as lcodedeps
from snakemake.iocontainers import Wildcards

SCRIPTS = Path(workflow.basedir) / "workflow" / "scripts"


def code_digest(script):
    """The `code` param of a rule: one digest of the library modules its script imports.

    Snakemake tracks a rule's script itself, not the modules it imports; this digest
    (lunarnav.study.codedeps.code_digest: the transitive closure of the script's imports in
    the package's import graph) changes exactly when one of those modules changes, so a job
    reruns when the code it runs changes and only then ("Params have changed").
    """
    return lcodedeps.code_digest(SCRIPTS / script)


SCHEMA = Path(workflow.basedir) / "workflow" / "schemas" / "config.schema.yaml"

# A bad config stops the run before any job with exactly one line naming the key and what
# is allowed, e.g. "config.scenarios.paper.histories: must be an integer in [1, 1000000],
# got 0", and exit status 1 (no traceback, no Snakemake error banner): the structure
# (string keys, finite numbers, no alias bomb), the schema, the names that become paths,
# the scenarios and sweeps, the resource estimate against config `limits`, the sky, aiding
# and published blocks (lunarnav.study.check.check_study: every rule a job would trip on).
# The rule files read its resolved objects (STUDY.sky, STUDY.aiding, STUDY.published). The schema's defaults are filled into `config`.
try:
    STUDY = lstudy.check_study(config, SCHEMA)
except ValueError as err:
    sys.stderr.write(f"{err}\n")
    sys.exit(1)
config.update(STUDY.config)
SCENARIOS = STUDY.scenarios
# One estimate line per scenario and sweep, once per run (not again in each job's process).
if workflow.is_main_process:
    sys.stderr.write("".join(f"{line}\n" for line in STUDY.estimate_lines()))
    # an old spelling accepted (e.g. montecarlo.gains -> montecarlo.filter): said, not refused
    for _note in STUDY.notices:
        sys.stderr.write(f"lunarnav warning: {_note}\n")
    # the expected duration on the run's --cores (none given, e.g. --report: no line)
    _cores = workflow.resource_settings.cores
    if _cores:
        sys.stderr.write(lres.duration_line(STUDY.estimates, _cores) + "\n")
    # A track faster than a rover (lunarnav.study.plausibility): said, not refused.
    for _sc in SCENARIOS.values():
        for _w in lplaus.speed_warnings(_sc, config["implausible_speed_m_per_s"]):
            sys.stderr.write(f"lunarnav warning: {_w}\n")

# Recovery after a SIGKILL (lunarnav.study.recovery): with no other Snakemake running in this
# directory, its lock is stale and hidden *.tmp files under results/ are orphans of killed
# jobs; both go, and profiles/default (rerun-incomplete: true) reruns the interrupted jobs.
# So recovery is the ordinary `snakemake --cores 2`.
if workflow.is_main_process:
    for _stale in lrecovery.clear_stale_state(Path.cwd()):
        sys.stderr.write(
            f"lunarnav: removed stale {_stale} (no other Snakemake runs here)\n"
        )


# SLURM preflight (lunarnav.study.slurm_check): with the slurm executor, a cluster without job
# accounting and a status command that relies on it (sacct, the plugin's default) would wait
# for job states forever without a word; the run stops at its start with one line saying what
# to add (`slurm-status-command: squeue` in the profile).
onstart:
    _plugin = getattr(workflow, "executor_plugin", None)
    if _plugin is not None and getattr(_plugin, "name", None) == "slurm":
        _check = lslurm.check(
            getattr(workflow.executor_settings, "status_command", None)
        )
        sys.stderr.write(f"{_check.line}\n")
        if not _check.ok:
            sys.exit(1)


TRACK_NAMES = sorted({t for sc in SCENARIOS.values() for t in sc.track_names})


wildcard_constraints:
    scenario="|".join(re.escape(s) for s in SCENARIOS),
    track="|".join(re.escape(t) for t in TRACK_NAMES),
    first=r"\d+",
    stop=r"\d+",


def scenario(wildcards):
    """The resolved lunarnav.study.scenario.Scenario of a job."""
    return SCENARIOS[wildcards.scenario]


def track_params(wildcards):
    return lscen.track_params(scenario(wildcards), wildcards.track)


def noise_params(wildcards):
    return lscen.noise_params(scenario(wildcards))


def propagate_params(wildcards):
    return lscen.propagate_params(scenario(wildcards), wildcards.track)


def allan_params(wildcards):
    """Params of the allan figure: the noise model, seed and rate (not the history count)."""
    sc = scenario(wildcards)
    p = {k: v for k, v in lscen.noise_params(sc).items() if k != "histories"}
    return {**p, "rate_hz": sc.rate_hz}


def cube_params(wildcards):
    return lscen.resolved_config(scenario(wildcards), tracks=[wildcards.track])


def scenario_params(wildcards):
    return lscen.resolved_config(scenario(wildcards))


def batch_files(wildcards):
    """Propagation batches of one scenario and track (histories_per_job each)."""
    return [
        f"results/runs/{wildcards.scenario}/{wildcards.track}/batch{first}-{stop}.nc"
        for first, stop in lscen.job_batches(scenario(wildcards))
    ]


def maxima_params(wildcards):
    return lscen.maxima_params(scenario(wildcards), config["maxima_histories"])


def scenario_cubes(wildcards):
    return [
        f"results/cubes/{wildcards.scenario}/{t}.nc"
        for t in scenario(wildcards).track_names
    ]


def paper_bounds(wildcards):
    """The paper's quoted maxima [km] per axis for a figure: only for the paper's tracks,
    unchanged, and runs of the paper's full 6 h (lunarnav.report.paper_scope.track_bounds).
    """
    return lpscope.track_bounds(
        lscen.resolved_config(scenario(wildcards)), wildcards.track
    )


def paper_figure(wildcards):
    """The paper's figure (3, 4) a track's figure redraws: only in the paper's own scenario
    (lunarnav.report.paper_scope.paper_relation "reproduction"), else None."""
    return lpscope.paper_figure(
        lscen.resolved_config(scenario(wildcards)), wildcards.track
    )


def lincov_params(wildcards):
    """What the LinCov of one track depends on: its resolved scenario without the Monte
    Carlo keys (lunarnav.study.scenario.LINCOV_FREE_KEYS)."""
    return lscen.lincov_params(scenario(wildcards), tracks=[wildcards.track])


def budget_params(wildcards):
    """What the error budget of a scenario depends on (all its tracks)."""
    return lscen.lincov_params(scenario(wildcards))


def scenario_batches(wildcards):
    """Propagation batches of every track of a scenario."""
    return [
        f"results/runs/{wildcards.scenario}/{t}/batch{first}-{stop}.nc"
        for t in scenario(wildcards).track_names
        for first, stop in lscen.job_batches(scenario(wildcards))
    ]


def scenario_lincov(wildcards):
    return [
        f"results/lincov/{wildcards.scenario}/{t}.nc"
        for t in scenario(wildcards).track_names
    ]


def lincov_envelope(wildcards):
    """The LinCov +/-3-sigma envelope of a figure (position_sigma (enu, time) [m]);
    plot_errors.py draws it."""
    return [f"results/lincov/{wildcards.scenario}/{wildcards.track}.nc"]


def all_outputs():
    """Final outputs of every scenario with imu_study: true (lunarnav.io.layout.scenario_outputs)."""
    out = []
    for name, sc in SCENARIOS.items():
        if not sc.imu_study:
            continue  # sky files and aiding cases only (their rules ask for what they read)
        out += list(llayout.scenario_outputs(name, sc.track_names).values())
    return out


# Cluster resources of every job (runtime [min], mem_mb, cpus_per_task), from the job's
# size: lunarnav.study.resources. Used by the rules' `resources:` (profiles/slurm turns them
# into sbatch --time/--mem/--cpus-per-task; local runs ignore them).


def _job_size(name, wildcards, threads):
    if name == "propagate":
        n = int(wildcards.stop) - int(wildcards.first)
        return lres.propagate_size(scenario(wildcards), n, threads)
    if name == "maxima":
        n = config["maxima_histories"]
        return lres.maxima_size(scenario(wildcards), n, threads)
    if name == "sweep_point":
        sweep = SWEEPS[wildcards.sweep]
        point = lsweeps.point_scenario(config, sweep, sweep.point(wildcards.point))
        return lres.sweep_point_size(point, sweep.method, threads)
    if name == "sweep_summary":
        return lres.light_size(SCENARIOS[SWEEPS[wildcards.sweep].base], histories=0)
    if name == "aiding":
        case = AIDING_CASES[wildcards.case]
        mc = case["montecarlo"]
        runs = (
            len(mc["architectures"]) * mc["histories"]
            if wildcards.track in mc["tracks"]
            else 0
        )
        return lres.aiding_size(
            lacfg.case_scenario(case),
            len(case["architectures"]),
            runs,
            threads,
            terrain="terrain" in case,
            smoother=bool(case["smoother"]),
        )
    if name == "sky":
        return lres.sky_size(
            scenario(wildcards),
            terrain="terrain" in STUDY.scenario_sky[wildcards.scenario],
        )
    if (
        name == "observables"
    ):  # the Monte Carlo architectures' analyses and measurements
        case = AIDING_CASES[wildcards.case]
        mc = case["montecarlo"]
        n = len(mc["architectures"])
        return lres.aiding_size(
            lacfg.case_scenario(case),
            n,
            n * mc["histories"],
            threads,
            terrain="terrain" in case,
            smoother=bool(case["smoother"]),
        )
    if name == "aiding_sensitivity":  # one covariance analysis per variant and the base
        case = AIDING_CASES[wildcards.case]
        return lres.aiding_size(
            lacfg.case_scenario(case),
            len(STUDY.sensitivity[wildcards.case]) + 1,
            0,
            threads,
            terrain="terrain" in case,
            smoother=bool(case["smoother"]),
        )
    if name in lres.REPORT_RULES:  # report jobs that load no numba
        return lres.job_size(name, next(iter(SCENARIOS.values())))
    if (
        "scenario" not in wildcards.keys()
    ):  # study-level jobs: earth_month, aiding summaries
        return lres.light_size(next(iter(SCENARIOS.values())), histories=0)
    return lres.job_size(name, scenario(wildcards))


def _job_resource(name, key, wildcards, threads):
    return lres.measured_floor(name, _job_size(name, wildcards, threads))[key]


def job_resource(name, key):
    """The `resources:` callable of `key` (runtime, mem_mb, cpus_per_task) of rule `name`."""
    return lambda wildcards, threads: _job_resource(name, key, wildcards, threads)


def _rule_names(prefix, names):
    """Rule names ``<prefix>_<name>`` by name, with '-' and '.' (not allowed in a rule's
    name) as '_', and a number if two names collide."""
    rules = {}
    for i, name in enumerate(names):
        rule_name = f"{prefix}_{re.sub(r'[^A-Za-z0-9_]', '_', name)}"
        if rule_name in rules.values():
            rule_name = f"{rule_name}_{i}"
        rules[name] = rule_name
    return rules


# The one job of a sweep (config sweep_jobs: sweep; sweeps.smk).
def sweep_rule_names(sweeps):
    """The names of the one-job-per-sweep rules, by sweep: ``sweep_points_<sweep>``."""
    return _rule_names("sweep_points", sweeps)


# The one job of a scenario and stage (config track_jobs: scenario; tracks.smk, noise.smk,
# lincov.smk, cube.smk, figures.smk, sky.smk): the files of the per-track rule of every track of the
# scenario, one track after the other; its params hold each track's input, output and params
# (workflow/scripts/_helpers.py: track_jobs), so the script runs each track as the per-track
# job would.
TRACK_JOBS = config["track_jobs"]


def scenario_rule_names(stage, names=None):
    """The names of the one-job-per-scenario rules of ``stage``, by scenario (``names``, default
    every scenario): ``<stage>_of_<scenario>``."""
    return _rule_names(f"{stage}_of", SCENARIOS if names is None else names)


def track_wildcards(name, track):
    """The wildcards of the per-track job of scenario ``name`` and ``track``."""
    return Wildcards(fromdict={"scenario": name, "track": track})


def _resolve(value, wildcards):
    if callable(value):
        return value(wildcards)
    if isinstance(value, str):
        return value.format(**dict(wildcards.items()))
    return value


def track_jobs(name, output, input=None, params=None):
    """Each track's ``{"scenario", "track", "input", "output", "params"}`` of scenario ``name``'s one job:
    the per-track rule's ``output`` and ``input`` (patterns in {scenario}, {track} or input
    functions) and ``params`` (functions of the wildcards), resolved for that track."""
    jobs = []
    for track in SCENARIOS[name].track_names:
        w = track_wildcards(name, track)
        jobs.append(
            {
                "scenario": name,
                "track": track,
                "input": {k: _resolve(v, w) for k, v in (input or {}).items()},
                "output": {k: _resolve(v, w) for k, v in output.items()},
                "params": {k: _resolve(v, w) for k, v in (params or {}).items()},
            }
        )
    return jobs


def job_files(jobs, kind):
    """The flat list of the ``kind`` (input or output) files of :func:`track_jobs`'s entries."""
    files = []
    for job in jobs:
        for value in job[kind].values():
            files += [value] if isinstance(value, str) else list(value)
    return files


def scenario_job_resource(stage, key, name):
    """The `resources:` callable of `key` of scenario ``name``'s one job of ``stage``: its
    tracks one after the other (runtimes summed), one track in memory at a time."""
    combine = sum if key == "runtime" else max

    def resource(wildcards, threads):
        return combine(
            _job_resource(stage, key, track_wildcards(name, t), threads)
            for t in SCENARIOS[name].track_names
        )

    return resource


def sweep_job_resources(sweep, threads=1):
    """Resources of the one job of a sweep: its points one after the other (the runtimes
    summed), one point's arrays in memory at a time (the largest point's memory)."""
    sizes = [
        lres.measured_floor(
            "sweep_point",
            lres.sweep_point_size(
                lsweeps.point_scenario(config, sweep, sweep.point(path)),
                sweep.method,
                threads,
            ),
        )
        for path in sweep.paths
    ]
    return {
        "runtime": sum(s["runtime"] for s in sizes),
        "mem_mb": max(s["mem_mb"] for s in sizes),
        "cpus_per_task": max(s["cpus_per_task"] for s in sizes),
    }


# Snakemake's report() flag by another name: a line opening with report( reads as its directive.
report_file = report


def figure_reports(name, jobs):
    """The png and pdf of every track of scenario ``name``'s one figures job, in the report as
    rule figures' own files."""
    files = []
    for job in jobs:
        for fmt in ("png", "pdf"):
            labels = {"scenario": name, "track": job["track"], "format": fmt}
            files.append(
                report_file(
                    job["output"][fmt],
                    caption="../report/figure.rst",
                    category="Figures",
                    subcategory=name,
                    labels=labels,
                )
            )
    return files


def sky_reports(name, jobs):
    """The sky file and the visibility png of every track of scenario ``name``'s one sky job,
    the png in the report as rule sky's own file."""
    files = []
    for job in jobs:
        files.append(job["output"]["nc"])
        labels = {"scenario": name, "track": job["track"], "figure": "visibility"}
        files.append(
            report_file(
                job["output"]["png"],
                caption="../report/sky_visibility.rst",
                category="Sky",
                subcategory=name,
                labels=labels,
            )
        )
    return files


# ---- sky geometry: the sky block, the scenarios with sky: true (checked in check_study) ----
SKY = STUDY.sky
SKY_SCENARIOS = list(STUDY.sky_scenarios)
from lunarnav.study import sky_config as lsky
from lunarnav.report import sky_availability as lavail

# each sky scenario with terrain beside its smooth twin (rule sky_availability, the REPORT)
TERRAIN_PAIRS = lsky.terrain_twins(STUDY.config)


def sky_outputs():
    out = [
        "results/sky/earth-elevation-month.png",
        "results/sky/earth-elevation-month.csv",
    ]
    for name in SKY_SCENARIOS:
        for t in SCENARIOS[name].track_names:
            out += [f"results/sky/{name}/{t}.nc", f"results/sky/{name}/{t}.png"]
        out += [f"results/sky/{name}/skyplot.png", f"results/sky/{name}/in-view.png"]
    if SKY_SCENARIOS:
        out += [
            "results/sky/availability.csv",
            "results/sky/terrain-pairs.csv",
            "results/sky/terrain-pairs.md",
        ]
    return out


def sky_block(wildcards):
    """The sky block a sky job reads, with the scenario's own terrain key (else the global block's)."""
    return STUDY.scenario_sky[wildcards.scenario]


def scenario_sky(wildcards):
    """The sky files of every track of a scenario (rule sky_plots)."""
    return [
        f"results/sky/{wildcards.scenario}/{t}.nc"
        for t in scenario(wildcards).track_names
    ]


# ---- the sites comparison (sites.smk, lunarnav.report.sites) ----
from lunarnav.study import site_selection as lsites

SITE_SCENARIOS = [
    name
    for name, sc in SCENARIOS.items()
    if sc.imu_study and lsites.is_site_scenario(lscen.resolved_config(sc))
]
LATITUDE_SWEEPS = [
    name
    for name, sw in STUDY.sweeps.items()
    if lsites.is_latitude_sweep(sw.definition()) and sw.base in SITE_SCENARIOS
]
SITES_OUTPUTS = (
    [llayout.SITES_TABLE, llayout.SITES_TABLE_MD, llayout.SITES_REPORT]
    if SITE_SCENARIOS
    else []
) + [llayout.sweep_report(s) for s in LATITUDE_SWEEPS]


def site_files(kind, names=None):
    """The cubes or the LinCov files (kind: cubes or lincov) of the site scenarios (or of `names`)."""
    return [
        f"results/{kind}/{name}/{t}.nc"
        for name in (SITE_SCENARIOS if names is None else names)
        for t in SCENARIOS[name].track_names
    ]


def reference_files(wildcards, kind):
    """The paper site's files beside which a site scenario's report puts its own (none
    for the paper scenario itself, for other scenarios, or without a paper site)."""
    ref = lsites.REFERENCE_SCENARIO
    if wildcards.scenario not in SITE_SCENARIOS or wildcards.scenario == ref:
        return []
    return site_files(kind, [ref]) if ref in SITE_SCENARIOS else []

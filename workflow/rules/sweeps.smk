# Parameter sweeps (config.sweeps, lunarnav.study.sweeps): the points of a grid, then a table
# and a figure per sweep. A point's path is readable and stable, e.g.
# results/sweeps/imu-grades/points/gyro_bias_deg_per_h~0.01/accel_bias_mg~0.06.nc. With
# config sweep_jobs: point (the schema's default) each point is one job (rule sweep_point)
# whose params are the resolved scenario of that point only: adding a grid value adds only
# the new points' jobs (and the summary); changing the base scenario reruns all. With
# sweep_jobs: sweep (config/config.yaml) one job per sweep writes all its point files (rule
# sweep_points_<sweep>, preferred to sweep_point): the same files, one job start-up per sweep.
from lunarnav.study import sweeps as lsweeps

# Checked and resolved with the whole study in common.smk (lunarnav.study.check.check_study).
SWEEPS = STUDY.sweeps

SWEEP_REGEX = "|".join(re.escape(s) for s in SWEEPS) or "(?!x)x"
# The targets of rule all: results/sweeps/{sweep}/summary.{nc,csv,png} of every sweep.
SWEEP_OUTPUTS = lsweeps.output_files(SWEEPS)


# One grid point on every track of the sweep: LinCov sigmas or the Monte Carlo errors.
# Single-threaded, so --cores 2 runs two points at once.
rule sweep_point:
    output:
        "results/sweeps/{sweep}/points/{point}.nc",
    log:
        "results/logs/sweep_point/{sweep}/{point}.log",
    benchmark:
        "results/benchmarks/sweep_point/{sweep}/{point}.tsv"
    wildcard_constraints:
        sweep=SWEEP_REGEX,
        point=lsweeps.POINT_REGEX,
    conda:
        "../envs/lunarnav.yaml"
    threads: 1
    resources:
        runtime=job_resource("sweep_point", "runtime"),
        mem_mb=job_resource("sweep_point", "mem_mb"),
        cpus_per_task=job_resource("sweep_point", "cpus_per_task"),
    params:
        code=code_digest("sweep_point.py"),
        point=lambda w: lsweeps.point_params(
            config, SWEEPS[w.sweep], SWEEPS[w.sweep].point(w.point)
        ),
    script:
        "../scripts/sweep_point.py"


# One row per point and track (peak and final 1- and 3-sigma horizontal and up error,
# max |error| for Monte Carlo) as NetCDF and CSV, and the summary figure.
rule sweep_summary:
    input:
        points=lambda w: lsweeps.point_files(SWEEPS[w.sweep]),
    output:
        nc="results/sweeps/{sweep}/summary.nc",
        csv=report(
            "results/sweeps/{sweep}/summary.csv",
            caption="../report/sweep_summary.rst",
            category="Sweeps",
            subcategory="{sweep}",
            labels={"sweep": "{sweep}", "content": "table", "format": "csv"},
        ),
        png=report(
            "results/sweeps/{sweep}/summary.png",
            caption="../report/sweep_summary.rst",
            category="Sweeps",
            subcategory="{sweep}",
            labels={"sweep": "{sweep}", "content": "figure", "format": "png"},
        ),
    log:
        "results/logs/sweep_summary/{sweep}.log",
    benchmark:
        "results/benchmarks/sweep_summary/{sweep}.tsv"
    wildcard_constraints:
        sweep=SWEEP_REGEX,
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("sweep_summary", "runtime"),
        mem_mb=job_resource("sweep_summary", "mem_mb"),
        cpus_per_task=job_resource("sweep_summary", "cpus_per_task"),
    params:
        code=code_digest("sweep_summary.py"),
        sweep=lambda w: SWEEPS[w.sweep].definition(),
    script:
        "../scripts/sweep_summary.py"


# All the points of one sweep in one job (config sweep_jobs: sweep), in grid order; its
# params are every point's resolved scenario (so changing one point reruns the sweep's job).
# Single-threaded like sweep_point: --cores 2 runs two sweeps at once.
if config["sweep_jobs"] == "sweep":
    for _sweep_name, _rule_name in sweep_rule_names(SWEEPS).items():
        _sweep = SWEEPS[_sweep_name]
        _res = sweep_job_resources(_sweep)

        rule:
            name:
                _rule_name
            output:
                lsweeps.point_files(_sweep),
            log:
                f"results/logs/sweep_points/{_sweep_name}.log",
            benchmark:
                f"results/benchmarks/sweep_points/{_sweep_name}.tsv"
            conda:
                "../envs/lunarnav.yaml"
            threads: 1
            resources:
                runtime=_res["runtime"],
                mem_mb=_res["mem_mb"],
                cpus_per_task=_res["cpus_per_task"],
            params:
                code=code_digest("sweep_point.py"),
                points=[
                    lsweeps.point_params(config, _sweep, _sweep.point(path))
                    for path in _sweep.paths
                ],
            script:
                "../scripts/sweep_point.py"

        # the sweep's job, not one job per point, makes its point files
        workflow.ruleorder(_rule_name, "sweep_point")

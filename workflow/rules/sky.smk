# 10. The sky above each track of the scenarios with `sky: true` (lunarnav.sky.geometry): the Earth,
#     the Sun, the DSN stations, relay satellites and a beacon along the track at the
#     scenario's epoch; and the Earth's elevation over a month at the sky sites.
rule sky:
    output:
        nc="results/sky/{scenario}/{track}.nc",
        png=report(
            "results/sky/{scenario}/{track}.png",
            caption="../report/sky_visibility.rst",
            category="Sky",
            subcategory="{scenario}",
            labels={
                "scenario": "{scenario}",
                "track": "{track}",
                "figure": "visibility",
            },
        ),
    log:
        "results/logs/sky/{scenario}/{track}.log",
    benchmark:
        "results/benchmarks/sky/{scenario}/{track}.tsv"
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("sky", "runtime"),
        mem_mb=job_resource("sky", "mem_mb"),
        cpus_per_task=job_resource("sky", "cpus_per_task"),
    params:
        code=code_digest("sky_geometry.py"),
        track=track_params,
        sky=sky_block,
    script:
        "../scripts/sky_geometry.py"


# One job per scenario (config track_jobs: scenario; common.smk: track_jobs): the files of
# rule sky of every track of a sky scenario, one track after the other.
if TRACK_JOBS == "scenario":
    for _name, _rule_name in scenario_rule_names("sky", SKY_SCENARIOS).items():
        _jobs = track_jobs(
            _name,
            {"nc": rules.sky.output.nc, "png": rules.sky.output.png},
            params={"track": track_params, "sky": sky_block},
        )

        rule:
            name:
                _rule_name
            output:
                sky_reports(_name, _jobs),
            log:
                f"results/logs/sky/{_name}.log",
            benchmark:
                f"results/benchmarks/sky/{_name}.tsv"
            conda:
                "../envs/lunarnav.yaml"
            resources:
                runtime=scenario_job_resource("sky", "runtime", _name),
                mem_mb=scenario_job_resource("sky", "mem_mb", _name),
                cpus_per_task=scenario_job_resource("sky", "cpus_per_task", _name),
            params:
                code=code_digest("sky_geometry.py"),
                tracks=_jobs,
            script:
                "../scripts/sky_geometry.py"

        workflow.ruleorder(_rule_name, "sky")


# The analyst's pictures of a site's sky (lunarnav.report.plots.sky): the sky plot (azimuth/elevation
# tracks of every source, one polar panel per track) and the sources in view (and the DOP, where
# the sky files hold it) against time.
rule sky_plots:
    input:
        sky=scenario_sky,
    output:
        skyplot=report(
            "results/sky/{scenario}/skyplot.png",
            caption="../report/sky_plot.rst",
            category="Sky",
            subcategory="{scenario}",
            labels={"scenario": "{scenario}", "track": "all", "figure": "sky plot"},
        ),
        in_view=report(
            "results/sky/{scenario}/in-view.png",
            caption="../report/sky_in_view.rst",
            category="Sky",
            subcategory="{scenario}",
            labels={
                "scenario": "{scenario}",
                "track": "all",
                "figure": "sources in view",
            },
        ),
    log:
        "results/logs/sky_plots/{scenario}.log",
    benchmark:
        "results/benchmarks/sky_plots/{scenario}.tsv"
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("sky_plots", "runtime"),
        mem_mb=job_resource("sky_plots", "mem_mb"),
        cpus_per_task=job_resource("sky_plots", "cpus_per_task"),
    params:
        code=code_digest("sky_plots.py"),
        epoch=lambda w: scenario(w).epoch,
    script:
        "../scripts/sky_plots.py"


rule earth_month:
    output:
        png=report(
            "results/sky/earth-elevation-month.png",
            caption="../report/earth_month.rst",
            category="Sky",
            labels={"figure": "Earth elevation over a month"},
        ),
        csv="results/sky/earth-elevation-month.csv",
    log:
        "results/logs/earth_month/earth-elevation-month.log",
    benchmark:
        "results/benchmarks/earth_month/earth-elevation-month.tsv"
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("earth_month", "runtime"),
        mem_mb=job_resource("earth_month", "mem_mb"),
        cpus_per_task=job_resource("earth_month", "cpus_per_task"),
    params:
        code=code_digest("earth_month.py"),
        sky={k: SKY[k] for k in ("month_start", "month_sites")},
    script:
        "../scripts/earth_month.py"


# Sources in view from every sky file (lunarnav.report.sky_availability): the share of epochs
# each source (or kind) is usable, and each terrain scenario beside its smooth twin (the
# same scenario with terrain: none; lunarnav.study.sky_config.terrain_twins).
rule sky_availability:
    input:
        sky=[
            f"results/sky/{name}/{t}.nc"
            for name in SKY_SCENARIOS
            for t in SCENARIOS[name].track_names
        ],
    output:
        csv=report(
            "results/sky/availability.csv",
            caption="../report/sky_availability.rst",
            category="Sky",
            labels={"table": "sources in view (csv)"},
        ),
        pairs="results/sky/terrain-pairs.csv",
        md="results/sky/terrain-pairs.md",
    log:
        "results/logs/sky_availability/sky_availability.log",
    benchmark:
        "results/benchmarks/sky_availability/sky_availability.tsv"
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("sky_availability", "runtime"),
        mem_mb=job_resource("sky_availability", "mem_mb"),
        cpus_per_task=job_resource("sky_availability", "cpus_per_task"),
    params:
        code=code_digest("sky_availability.py"),
        terrain={
            name: lavail.terrain_label(
                lsky.filled_terrain(lsky.scenario_terrain(STUDY.config, name)[0])
            )
            for name in SKY_SCENARIOS
        },
        epochs={name: SCENARIOS[name].epoch for name in SKY_SCENARIOS},
        pairs=TERRAIN_PAIRS,
    script:
        "../scripts/sky_availability.py"

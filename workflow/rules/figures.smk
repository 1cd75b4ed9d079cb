# 5. East/north/up position error against time, one line per history: the paper's
#    figures 3 (circle) and 4 (straight) for scenario paper.
rule figures:
    input:
        cube="results/cubes/{scenario}/{track}.nc",
        envelope=lincov_envelope,
    output:
        png=report(
            "results/figures/{scenario}/{track}.png",
            caption="../report/figure.rst",
            category="Figures",
            subcategory="{scenario}",
            labels={"scenario": "{scenario}", "track": "{track}", "format": "png"},
        ),
        pdf=report(
            "results/figures/{scenario}/{track}.pdf",
            caption="../report/figure.rst",
            category="Figures",
            subcategory="{scenario}",
            labels={"scenario": "{scenario}", "track": "{track}", "format": "pdf"},
        ),
    log:
        "results/logs/figures/{scenario}/{track}.log",
    benchmark:
        "results/benchmarks/figures/{scenario}/{track}.tsv"
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("figures", "runtime"),
        mem_mb=job_resource("figures", "mem_mb"),
        cpus_per_task=job_resource("figures", "cpus_per_task"),
    params:
        code=code_digest("plot_errors.py"),
        bounds=paper_bounds,
        figure=paper_figure,
    script:
        "../scripts/plot_errors.py"


# One job per scenario (config track_jobs: scenario; common.smk: track_jobs): the files of
# rule figures of every track of the scenario, one track after the other.
if TRACK_JOBS == "scenario":
    for _name, _rule_name in scenario_rule_names("figures").items():
        _jobs = track_jobs(
            _name,
            {"png": rules.figures.output.png, "pdf": rules.figures.output.pdf},
            input={"cube": rules.figures.input.cube, "envelope": lincov_envelope},
            params={"bounds": paper_bounds, "figure": paper_figure},
        )

        rule:
            name:
                _rule_name
            input:
                job_files(_jobs, "input"),
            output:
                figure_reports(_name, _jobs),
            log:
                f"results/logs/figures/{_name}.log",
            benchmark:
                f"results/benchmarks/figures/{_name}.tsv"
            conda:
                "../envs/lunarnav.yaml"
            resources:
                runtime=scenario_job_resource("figures", "runtime", _name),
                mem_mb=scenario_job_resource("figures", "mem_mb", _name),
                cpus_per_task=scenario_job_resource("figures", "cpus_per_task", _name),
            params:
                code=code_digest("plot_errors.py"),
                tracks=_jobs,
            script:
                "../scripts/plot_errors.py"

        workflow.ruleorder(_rule_name, "figures")

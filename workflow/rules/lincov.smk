# 8. Linear covariance analysis (LinCov) of each track: the 1-sigma ENU errors at every
#    IMU sample and the full error-state covariance once a minute. Its params leave out
#    the Monte Carlo keys (seed, histories), so adding histories reruns no LinCov.
rule lincov:
    input:
        track="results/tracks/{scenario}/{track}.nc",
    output:
        "results/lincov/{scenario}/{track}.nc",
    log:
        "results/logs/lincov/{scenario}/{track}.log",
    benchmark:
        "results/benchmarks/lincov/{scenario}/{track}.tsv"
    conda:
        "../envs/lunarnav.yaml"
    threads: 1
    resources:
        runtime=job_resource("lincov", "runtime"),
        mem_mb=job_resource("lincov", "mem_mb"),
        cpus_per_task=job_resource("lincov", "cpus_per_task"),
    params:
        code=code_digest("lincov.py"),
        scenario=lincov_params,
    script:
        "../scripts/lincov.py"


# One job per scenario (config track_jobs: scenario; common.smk: track_jobs): the files of
# rule lincov of every track of the scenario, one track after the other.
if TRACK_JOBS == "scenario":
    for _name, _rule_name in scenario_rule_names("lincov").items():
        _jobs = track_jobs(
            _name,
            {"lincov": rules.lincov.output[0]},
            input={"track": rules.lincov.input.track},
            params={"scenario": lincov_params},
        )

        rule:
            name:
                _rule_name
            input:
                job_files(_jobs, "input"),
            output:
                job_files(_jobs, "output"),
            log:
                f"results/logs/lincov/{_name}.log",
            benchmark:
                f"results/benchmarks/lincov/{_name}.tsv"
            conda:
                "../envs/lunarnav.yaml"
            threads: 1
            resources:
                runtime=scenario_job_resource("lincov", "runtime", _name),
                mem_mb=scenario_job_resource("lincov", "mem_mb", _name),
                cpus_per_task=scenario_job_resource("lincov", "cpus_per_task", _name),
            params:
                code=code_digest("lincov.py"),
                tracks=_jobs,
            script:
                "../scripts/lincov.py"

        workflow.ruleorder(_rule_name, "lincov")

# 2. Sampled per-history IMU error parameters and the seed material of each history.
rule noise:
    output:
        "results/noise/{scenario}/{track}.nc",
    log:
        "results/logs/noise/{scenario}/{track}.log",
    benchmark:
        "results/benchmarks/noise/{scenario}/{track}.tsv"
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("noise", "runtime"),
        mem_mb=job_resource("noise", "mem_mb"),
        cpus_per_task=job_resource("noise", "cpus_per_task"),
    params:
        code=code_digest("sample_noise.py"),
        noise=noise_params,
        epoch=lambda w: scenario(w).epoch,
    script:
        "../scripts/sample_noise.py"


# One job per scenario (config track_jobs: scenario; common.smk: track_jobs): the files of
# rule noise of every track of the scenario, one track after the other.
if TRACK_JOBS == "scenario":
    for _name, _rule_name in scenario_rule_names("noise").items():
        _jobs = track_jobs(
            _name,
            {"noise": rules.noise.output[0]},
            input=None,
            params={"noise": noise_params, "epoch": lambda w: scenario(w).epoch},
        )

        rule:
            name:
                _rule_name
            output:
                job_files(_jobs, "output"),
            log:
                f"results/logs/noise/{_name}.log",
            benchmark:
                f"results/benchmarks/noise/{_name}.tsv"
            conda:
                "../envs/lunarnav.yaml"
            resources:
                runtime=scenario_job_resource("noise", "runtime", _name),
                mem_mb=scenario_job_resource("noise", "mem_mb", _name),
                cpus_per_task=scenario_job_resource("noise", "cpus_per_task", _name),
            params:
                code=code_digest("sample_noise.py"),
                tracks=_jobs,
            script:
                "../scripts/sample_noise.py"

        workflow.ruleorder(_rule_name, "noise")

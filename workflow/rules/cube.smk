# 4. The archive: dims (history, enu, time), truth, parameters, seed material, CF/ACDD.
rule cube:
    input:
        track="results/tracks/{scenario}/{track}.nc",
        noise="results/noise/{scenario}/{track}.nc",
        batches=batch_files,
    output:
        "results/cubes/{scenario}/{track}.nc",
    log:
        "results/logs/cube/{scenario}/{track}.log",
    benchmark:
        "results/benchmarks/cube/{scenario}/{track}.tsv"
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("cube", "runtime"),
        mem_mb=job_resource("cube", "mem_mb"),
        cpus_per_task=job_resource("cube", "cpus_per_task"),
    params:
        code=code_digest("build_cube.py"),
        scenario=cube_params,
    script:
        "../scripts/build_cube.py"


# One job per scenario (config track_jobs: scenario; common.smk: track_jobs): the files of
# rule cube of every track of the scenario, one track after the other.
if TRACK_JOBS == "scenario":
    for _name, _rule_name in scenario_rule_names("cube").items():
        _jobs = track_jobs(
            _name,
            {"cube": rules.cube.output[0]},
            input={
                "track": rules.cube.input.track,
                "noise": rules.cube.input.noise,
                "batches": batch_files,
            },
            params={"scenario": cube_params},
        )

        rule:
            name:
                _rule_name
            input:
                job_files(_jobs, "input"),
            output:
                job_files(_jobs, "output"),
            log:
                f"results/logs/cube/{_name}.log",
            benchmark:
                f"results/benchmarks/cube/{_name}.tsv"
            conda:
                "../envs/lunarnav.yaml"
            resources:
                runtime=scenario_job_resource("cube", "runtime", _name),
                mem_mb=scenario_job_resource("cube", "mem_mb", _name),
                cpus_per_task=scenario_job_resource("cube", "cpus_per_task", _name),
            params:
                code=code_digest("build_cube.py"),
                tracks=_jobs,
            script:
                "../scripts/build_cube.py"

        workflow.ruleorder(_rule_name, "cube")

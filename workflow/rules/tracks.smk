# 1. The analytic truth of each track on its scenario's time grid. Per scenario, because
#    scenarios may differ in duration, rate and track parameters.
rule tracks:
    output:
        "results/tracks/{scenario}/{track}.nc",
    log:
        "results/logs/tracks/{scenario}/{track}.log",
    benchmark:
        "results/benchmarks/tracks/{scenario}/{track}.tsv"
    conda:
        "../envs/lunarnav.yaml"
    resources:
        runtime=job_resource("tracks", "runtime"),
        mem_mb=job_resource("tracks", "mem_mb"),
        cpus_per_task=job_resource("tracks", "cpus_per_task"),
    params:
        code=code_digest("make_track.py"),
        track=track_params,
    script:
        "../scripts/make_track.py"


# One job per scenario (config track_jobs: scenario; common.smk: track_jobs): the files of
# rule tracks of every track of the scenario, one track after the other.
if TRACK_JOBS == "scenario":
    for _name, _rule_name in scenario_rule_names("tracks").items():
        _jobs = track_jobs(
            _name,
            {"truth": rules.tracks.output[0]},
            input=None,
            params={"track": track_params},
        )

        rule:
            name:
                _rule_name
            output:
                job_files(_jobs, "output"),
            log:
                f"results/logs/tracks/{_name}.log",
            benchmark:
                f"results/benchmarks/tracks/{_name}.tsv"
            conda:
                "../envs/lunarnav.yaml"
            resources:
                runtime=scenario_job_resource("tracks", "runtime", _name),
                mem_mb=scenario_job_resource("tracks", "mem_mb", _name),
                cpus_per_task=scenario_job_resource("tracks", "cpus_per_task", _name),
            params:
                code=code_digest("make_track.py"),
                tracks=_jobs,
            script:
                "../scripts/make_track.py"

        workflow.ruleorder(_rule_name, "tracks")

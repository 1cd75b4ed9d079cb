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

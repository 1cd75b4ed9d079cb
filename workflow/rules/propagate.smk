# 3. Strapdown Monte Carlo, one job per batch of histories_per_job histories, one thread
#    each (--cores 2 runs two at once). The batch files are the archive (the cube is a
#    small index of them), so adding histories, or changing the cube/figure code, reruns
#    no propagation.
rule propagate:
    input:
        track="results/tracks/{scenario}/{track}.nc",
    output:
        "results/runs/{scenario}/{track}/batch{first}-{stop}.nc",
    log:
        "results/logs/propagate/{scenario}/{track}/batch{first}-{stop}.log",
    benchmark:
        "results/benchmarks/propagate/{scenario}/{track}/batch{first}-{stop}.tsv"
    conda:
        "../envs/lunarnav.yaml"
    threads: 1
    resources:
        runtime=job_resource("propagate", "runtime"),
        mem_mb=job_resource("propagate", "mem_mb"),
        cpus_per_task=job_resource("propagate", "cpus_per_task"),
    params:
        code=code_digest("propagate.py"),
        run=propagate_params,
    script:
        "../scripts/propagate.py"

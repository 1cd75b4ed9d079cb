# 0. The numba kernels compiled once per family (lunarnav.study.kernels: strapdown, LinCov,
#    aiding), on one core, before the jobs that run them: on a cold cache no two jobs compile
#    the same kernel and no two-thread job compiles on one thread while it holds both cores.
#    The marker is an ordinary input of those jobs. Its key (param `code`) is the digest of
#    the library code that every script of the family runs: the compile reruns exactly when
#    all its jobs rerun anyway (then it reruns them, they would have), never for an edit that
#    reruns only some or none of them (a plot, the sky).
rule compile_kernels:
    output:
        "results/kernels/{family}.txt",
    log:
        "results/logs/compile_kernels/{family}.log",
    benchmark:
        "results/benchmarks/compile_kernels/{family}.tsv"
    wildcard_constraints:
        family="|".join(lkernels.FAMILIES),
    # first of the runnable jobs: a greedy scheduler otherwise started the aiding family late
    # and the jobs that need it waited
    priority: 10
    conda:
        "../envs/lunarnav.yaml"
    threads: 1
    resources:
        runtime=job_resource("compile_kernels", "runtime"),
        mem_mb=job_resource("compile_kernels", "mem_mb"),
        cpus_per_task=job_resource("compile_kernels", "cpus_per_task"),
    params:
        code=kernel_key,
    script:
        "../scripts/compile_kernels.py"

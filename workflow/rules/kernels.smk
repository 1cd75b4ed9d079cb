# 0. The numba kernels compiled once per family (lunarnav.study.kernels: core = strapdown and
#    LinCov, aiding = the covariance analyses and the aided Monte Carlo), on one core, before
#    the jobs that run them: on a cold cache no two jobs compile the same kernel and no
#    two-thread job compiles on one thread while it holds both cores. The marker names the
#    cache's digest (the package's source, lunarnav.core.jit): a changed source rebuilds it.
#    The jobs take it as an ancient() input, an order and never a reason to rerun.
rule compile_kernels:
    output:
        "results/kernels/{family}.txt",
    log:
        "results/logs/compile_kernels/{family}.log",
    benchmark:
        "results/benchmarks/compile_kernels/{family}.tsv"
    wildcard_constraints:
        family="|".join(lkernels.FAMILIES),
    # first of the runnable jobs: the measured run started the aiding family 9 min in (the
    # greedy scheduler's choice) and the covariance-only aiding jobs waited for it
    priority: 10
    conda:
        "../envs/lunarnav.yaml"
    threads: 1
    resources:
        runtime=job_resource("compile_kernels", "runtime"),
        mem_mb=job_resource("compile_kernels", "mem_mb"),
        cpus_per_task=job_resource("compile_kernels", "cpus_per_task"),
    params:
        code=code_digest("compile_kernels.py"),
        source=lsource.source_digest(),
    script:
        "../scripts/compile_kernels.py"

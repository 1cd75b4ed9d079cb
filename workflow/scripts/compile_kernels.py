"""Rule ``compile_kernels``: one kernel family compiled into the package's numba cache -> a marker.

Runs the jobs' own code on a short stretch of their inputs (:mod:`lunarnav.study.kernels`), so
that the kernels they call are compiled once, on one core, before they start; the marker
``results/kernels/{family}.txt`` names the family's key (when it reruns,
:func:`lunarnav.study.kernels.family_key`) and the cache folder (:data:`lunarnav.core.jit.CACHE_DIR`).

Whose inputs it runs on (a scenario and track, an aiding case) is chosen here from the config
(:func:`lunarnav.study.kernels.strapdown_inputs`, :func:`~lunarnav.study.kernels.aiding_inputs`),
not passed as a param: no edit of the config reruns a compile.

Outside Snakemake, with the rule's own params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/compile_kernels.py family=aiding
"""

import _helpers

snakemake = _helpers.prepare(globals(), "compile_kernels")

import time  # noqa: E402

from lunarnav.core import jit  # noqa: E402
from lunarnav.io.netcdf import atomic_path  # noqa: E402
from lunarnav.study import kernels  # noqa: E402
from lunarnav.study import scenario as lscen  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    family = job.wildcards.family
    t0 = time.perf_counter()
    if family == "aiding":
        case = kernels.aiding_inputs(job.config)
        if case is not None:
            log.info("aiding kernels on case %s", case["name"])
            kernels.warm_aiding(case)
    else:
        sc, track = kernels.strapdown_inputs(job.config)
        log.info("%s kernels on %s/%s", family, sc.name, track)
        if family == "strapdown":
            kernels.warm_strapdown(lscen.propagate_params(sc, track))
        else:
            kernels.warm_lincov(sc, track)
    log.info(
        "kernels %s compiled or loaded in %.1f s into %s", family, time.perf_counter() - t0, jit.CACHE_DIR
    )
    with atomic_path(job.output[0]) as tmp:
        with open(tmp, "w") as f:
            f.write(f"family: {family}\nkey: {job.params.code}\ncache: {jit.CACHE_DIR}\n")
    log.info("wrote %s", job.output[0])


if __name__ == "__main__":
    _helpers.run(main, snakemake)

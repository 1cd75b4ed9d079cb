"""Rule ``lincov``: linear covariance analysis of one track -> results/lincov/{scenario}/{track}.nc.

With config ``track_jobs: scenario`` rule ``lincov_of_<scenario>`` writes every track of a scenario
in one job, each as this rule's job would (:func:`_helpers.track_jobs`).

The 1-sigma east/north/up position, velocity and attitude errors at every IMU sample and
the full error-state covariance once a minute (:func:`lunarnav.io.products.lincov_dataset`).
Single-threaded (``threads: 1``).

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/lincov.py scenario=paper track=circle
"""

import _helpers

snakemake = _helpers.prepare(globals(), "lincov")

import time  # noqa: E402

from lunarnav.core import (
    imu,
    lincov,  # noqa: E402
)
from lunarnav.core.constants import HOUR  # noqa: E402
from lunarnav.io import netcdf, products
from lunarnav.study import scenario as lscen  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    for one in _helpers.track_jobs(job):  # one track, or each of a scenario's one job
        write_track(one, log)


def write_track(job, log):
    p = job.params.scenario
    name = job.wildcards.track
    track = lscen.lincov_truth(p, name)
    t = track.t
    products.check_truth_file(job.input.track, track)
    model = imu.resolve_imu(p["imu"])
    log.info(
        "LinCov of %s/%s: %d steps, IMU %s, vertical %s",
        p["name"],
        name,
        t.size - 1,
        p["imu_label"],
        p["vertical"],
    )
    t0 = time.perf_counter()
    lc = lincov.covariance(
        track,
        model,
        vertical=p["vertical"],
        decimate_s=lincov.COVARIANCE_SPACING_S,
        initial=lscen.initial_from_params(p),
    )
    elapsed = time.perf_counter() - t0
    log.info("done in %.3f s (sources: %s)", elapsed, ", ".join(lc.sources) or "none")
    ds = products.lincov_dataset(
        lc,
        track,
        p,
        lincov.enu_covariance(lc),
        track_name=name,
        scenario=job.wildcards.scenario,
        decimate_s=lincov.COVARIANCE_SPACING_S,
        elapsed_s=elapsed,
        snakemake_job=_helpers.under_snakemake(job),
    )
    netcdf.write_netcdf(ds, job.output[0])
    k = t.size - 1
    log.info(
        "1-sigma position at %.2f h: east %.3f m, north %.3f m, up %.3g m", t[k] / HOUR, *lc.position_sigma[k]
    )
    log.info("wrote %s", job.output[0])


if __name__ == "__main__":
    _helpers.run(main, snakemake)

"""Rules ``sweep_point`` and ``sweep_points_<sweep>``: points of a parameter sweep on every track -> NetCDF.

Rule ``sweep_point`` runs one point (params ``point``, one output); the one job of a sweep
(config ``sweep_jobs: sweep``) runs all its points one after the other (params ``points``, the
outputs in the same order), each written as ``sweep_point`` writes it.

LinCov sweeps store ``position_sigma``, ``velocity_sigma``, ``attitude_sigma`` (track,
enu, time); Monte Carlo sweeps ``position_error`` (track, history, enu, time). The point's
params (:func:`lunarnav.study.sweeps.point_params`) are stored as JSON in the global attribute
``lunarnav_sweep_params``. Single-threaded (``threads: 1``).

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/sweep_point.py sweep=speed-profiles point=speed_profile~trapezoid
"""

import _helpers

snakemake = _helpers.prepare(globals(), "sweep_point")

import time  # noqa: E402

from lunarnav.io import netcdf, products
from lunarnav.study import progress, sweep_points  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    points = job.params.points if "points" in job.params.keys() else [job.params.point]
    if len(points) != len(job.output):
        raise SystemExit(f"{len(points)} sweep points but {len(job.output)} output files")
    for params, path in zip(points, job.output):
        write_point(job, log, params, path)


def write_point(job, log, params, path):
    """One point on every track of its sweep, written to ``path``."""
    log.info("sweep %s, point %s (%s)", params["sweep"], params["point"], params["method"])
    t0 = time.perf_counter()
    n_tracks = len(sweep_points.point_scenario(params).tracks)
    results = sweep_points.compute_point(
        params, n_threads=int(job.threads), progress=progress.Progress(log, n_tracks, "tracks")
    )
    log.info("computed %d track(s) in %.2f s", len(results), time.perf_counter() - t0)
    ds = products.sweep_point_dataset(params, results, snakemake_job=_helpers.under_snakemake(job))
    netcdf.write_netcdf(ds, path, chunk_history=10)
    log.info("wrote %s", path)


if __name__ == "__main__":
    _helpers.run(main, snakemake)

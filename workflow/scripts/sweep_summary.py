"""Rule ``sweep_summary``: one row per point and track of a sweep -> NetCDF, CSV and PNG.

Reads every point file, reduces each track to its peak and final 1- and 3-sigma
horizontal and up error (and max |error| for the Monte Carlo) with
:func:`lunarnav.study.sweeps_summary.sweep_point_stats`, and writes ``summary.nc`` (dims point,
track), ``summary.csv`` and ``summary.png`` (:func:`lunarnav.report.plots.sweeps.sweep_summary_figure`).

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/sweep_summary.py sweep=imu-grades
"""

import _helpers

snakemake = _helpers.prepare(globals(), "sweep_summary")


import pandas as pd  # noqa: E402

from lunarnav.io import netcdf, products
from lunarnav.report import table_writer
from lunarnav.report.plots.style import save_figure
from lunarnav.report.plots.sweeps import sweep_summary_figure
from lunarnav.study import sweeps_summary  # noqa: E402

_METHOD = {"lincov": "LinCov", "montecarlo": "Monte Carlo", "aiding": "aided filter"}


def main(job):
    log = _helpers.configure_logging(job)
    sweep = job.params.sweep
    paths = list(sweep["paths"])
    rows = sweeps_summary.summary_from_points(sweep, job.input.points)
    grid_params = [p for p, _ in sweep["grid"]]
    table_writer.write_table(pd.DataFrame(rows), job.output.csv, float_format=None)
    ds = products.sweep_summary_dataset(rows, sweep, grid_params, snakemake_job=_helpers.under_snakemake(job))
    netcdf.write_netcdf(ds, job.output.nc)
    duration = rows[0]["duration_h"]
    title = (
        f"Sweep {sweep['name']}: {_METHOD[sweep['method']]}, base scenario {sweep['base']}, "
        f"{len(paths)} points, {duration:g} h"
    )
    fig = sweep_summary_figure(rows, grid_params, sweep["method"], title=title)
    save_figure(fig, job.output.png)
    log.info(
        "%d points x %d tracks -> %s, %s, %s",
        len(paths),
        len(rows) // max(len(paths), 1),
        job.output.nc,
        job.output.csv,
        job.output.png,
    )


if __name__ == "__main__":
    main(snakemake)

"""Rule ``figures``: stacked east/north/up position errors of one cube -> PNG and PDF.

With config ``track_jobs: scenario`` rule ``figures_of_<scenario>`` writes every track of a scenario
in one job, each as this rule's job would (:func:`_helpers.track_jobs`).

For scenario ``paper`` these are the paper's figures 3 (circle) and 4 (straight). An
optional input ``envelope`` (a LinCov file with ``position_sigma`` (enu, time)) adds the
+/-3-sigma envelope.

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/plot_errors.py scenario=paper track=circle
"""

import _helpers

snakemake = _helpers.prepare(globals(), "figures")

from lunarnav.io import netcdf
from lunarnav.report.plots.errors import figure_title, position_error_figure  # noqa: E402
from lunarnav.report.plots.style import save_figure  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    for one in _helpers.track_jobs(job):  # one track, or each of a scenario's one job
        write_track(one, log)


def write_track(job, log):
    cube = netcdf.open_cube(job.input.cube)  # lazy: the first 20 histories and the band slices are read
    envelope_files = list(getattr(job.input, "envelope", []) or [])
    if isinstance(envelope_files, str):
        envelope_files = [envelope_files]
    envelope = netcdf.open_product(envelope_files[0]) if envelope_files else None
    title = figure_title(
        job.wildcards.track,
        cube.attrs["imu_label"],
        cube.attrs["vertical_mode"],
        cube.sizes["history"],
        job.params.figure,
    )
    fig = position_error_figure(cube, title=title, bounds_km=job.params.bounds, envelope=envelope)
    save_figure(fig, job.output.png, job.output.pdf)
    log.info(
        "wrote %s and %s%s", job.output.png, job.output.pdf, " (with LinCov envelope)" if envelope else ""
    )


if __name__ == "__main__":
    main(snakemake)

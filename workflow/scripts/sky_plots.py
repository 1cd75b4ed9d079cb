"""Rule ``sky_plots``: the sky files of a scenario -> its sky plot and sources-in-view figure.

The sky plot (:func:`lunarnav.report.plots.sky.sky_plot_figure`): azimuth/elevation tracks of every
source over the run, one polar panel per track. The sources in view
(:func:`lunarnav.report.plots.sky.in_view_figure`): usable relays and radio sources against time per
track, and the DOP where the sky files hold it.

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/sky_plots.py scenario=south-pole-earth-up
"""

import _helpers

snakemake = _helpers.prepare(globals(), "sky_plots")

from lunarnav.io import netcdf  # noqa: E402
from lunarnav.report.plots.sky import in_view_figure, sky_plot_figure  # noqa: E402
from lunarnav.report.plots.style import save_figure  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    skies = [netcdf.open_product(f) for f in job.input.sky]
    name, epoch = job.wildcards.scenario, job.params.epoch
    fig = sky_plot_figure(skies, title=f"Sky plot, scenario {name}, from {epoch}")
    save_figure(fig, job.output.skyplot)
    fig = in_view_figure(skies, title=f"Radio sources in view, scenario {name}, from {epoch}")
    save_figure(fig, job.output.in_view)
    log.info("wrote %s and %s (%d tracks)", job.output.skyplot, job.output.in_view, len(skies))


if __name__ == "__main__":
    _helpers.run(main, snakemake)

"""Rule ``earth_month``: the Earth's elevation over one month at the sky sites -> PNG and CSV.

Sites: ``sky.month_sites`` (keys of :data:`lunarnav.core.tracks.SITES`), from
``sky.month_start``, hourly (:func:`lunarnav.sky.geometry.earth_elevation`,
:func:`lunarnav.report.plots.sky.earth_elevation_figure`).

Outside Snakemake, with the rule's own output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/earth_month.py
"""

import _helpers

snakemake = _helpers.prepare(globals(), "earth_month")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from lunarnav.core import tracks  # noqa: E402
from lunarnav.core.constants import DEG  # noqa: E402
from lunarnav.report import table_writer
from lunarnav.report.plots.sky import earth_elevation_figure
from lunarnav.report.plots.style import save_figure
from lunarnav.sky import geometry as sky

#: Sampling of the month [s] and its length [days].
STEP_S = 3600.0
DAYS = 30


def main(job):
    log = _helpers.configure_logging(job)
    cfg = job.params.sky
    start = cfg["month_start"]
    t = np.arange(0.0, DAYS * 86400.0 + STEP_S / 2, STEP_S)
    el = {}
    for site in cfg["month_sites"]:
        lat, lon, _ = tracks.SITES[site]
        el[f"{site} ({lat:g} N, {lon:g} E)"] = np.degrees(sky.earth_elevation(lat * DEG, lon * DEG, start, t))
        log.info("%s: Earth elevation %.2f .. %.2f deg", site, el[list(el)[-1]].min(), el[list(el)[-1]].max())
    fig = earth_elevation_figure(t, el, start)
    save_figure(fig, job.output.png)
    df = pd.DataFrame({"time_s": t, **{f"earth_elevation_deg {k}": v for k, v in el.items()}})
    table_writer.write_table(df, job.output.csv, float_format="%.4f")
    log.info("wrote %s and %s", job.output.png, job.output.csv)


if __name__ == "__main__":
    main(snakemake)

"""Rule ``latitude_report``: a LinCov sweep over site latitude -> results/sweeps/{sweep}/REPORT.md.

Outside Snakemake, with the rule's own input and output (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/latitude_report.py sweep=latitude
"""

import _helpers

snakemake = _helpers.prepare(globals(), "latitude_report")

import pandas as pd  # noqa: E402

from lunarnav.io.atomic import atomic_path  # noqa: E402
from lunarnav.report import sites  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    rows = sites.latitude_rows(pd.read_csv(job.input.summary))
    base = sites.sites_table(job.input.cubes, job.input.lincov)  # the base scenario's heading error
    text = sites.latitude_markdown(
        rows, base, title=f"Sweep `{job.wildcards.sweep}`: LinCov against site latitude"
    )
    with atomic_path(job.output[0]) as tmp:
        tmp.write_text(text)
    log.info("wrote %s", job.output[0])


if __name__ == "__main__":
    main(snakemake)

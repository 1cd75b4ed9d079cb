"""Rule ``sites_report``: the sites table, the latitude sweeps and the physics -> results/sites/REPORT.md.

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/sites_report.py
"""

import _helpers

snakemake = _helpers.prepare(globals(), "sites_report")

import pandas as pd  # noqa: E402

from lunarnav.io import layout
from lunarnav.io.atomic import atomic_path  # noqa: E402
from lunarnav.report import sites  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    table = pd.read_csv(job.input.table)
    sweeps = zip(job.params.sweeps, job.input.latitude)
    latitude = {name: sites.latitude_rows(pd.read_csv(path)) for name, path in sweeps}
    files = {"sites table": layout.SITES_TABLE, "sites table (Markdown)": layout.SITES_TABLE_MD}
    files.update({f"latitude sweep {name}": layout.sweep_report(name) for name in job.params.sweeps})
    text = sites.sites_report(table, latitude=latitude, files=files)
    with atomic_path(job.output[0]) as tmp:
        tmp.write_text(text)
    log.info("wrote %s (%d sweeps)", job.output[0], len(latitude))


if __name__ == "__main__":
    main(snakemake)

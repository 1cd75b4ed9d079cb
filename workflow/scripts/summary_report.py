"""Rule ``summary_report``: the plain-language report of a scenario -> results/{scenario}/REPORT.md.

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/summary_report.py scenario=paper

The summary table, the cubes, LinCov files, budget and maxima CSVs of the scenario (and,
for a site scenario, the paper site's cubes and LinCov files) go in;
:func:`lunarnav.report.markdown.report_from_files` writes the text.
"""

import _helpers

snakemake = _helpers.prepare(globals(), "summary_report")

from lunarnav.io.atomic import atomic_path  # noqa: E402
from lunarnav.report import markdown as report  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    text = report.report_from_files(
        job.params.scenario,
        job.input.table,
        cubes=job.input.cubes,
        lincov=job.input.lincov,
        budget=job.input.budget,
        maxima=job.input.maxima,
        site=job.params.site,
        reference_cubes=job.input.reference_cubes,
        reference_lincov=job.input.reference_lincov,
        speed_limit_m_per_s=job.params.speed_limit_m_per_s,
    )
    with atomic_path(job.output[0]) as tmp:
        tmp.write_text(text)
    log.info("wrote %s", job.output[0])


if __name__ == "__main__":
    main(snakemake)

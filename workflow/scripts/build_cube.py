"""Rule ``cube``: the cube index of one scenario and track (lunarnav.io.archive.write_cube).

With config ``track_jobs: scenario`` rule ``cube_of_<scenario>`` writes every track of a scenario
in one job, each as this rule's job would (:func:`_helpers.track_jobs`).

Reads only the small part of each batch file (statistics, parameters), checks that the
batches cover exactly the noise file's histories with the same sampled error parameters
(the seeding contract), records each batch's SHA-256 and writes CF-1.11 / ACDD-1.3 NetCDF.
The stored errors stay in the batch files (one copy on disk).

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/build_cube.py scenario=paper track=circle
"""

import _helpers

snakemake = _helpers.prepare(globals(), "cube")

from pathlib import Path  # noqa: E402

from lunarnav.study import progress
from lunarnav.study.run import cube as run_cube


def main(job):
    log = _helpers.configure_logging(job)
    for one in _helpers.track_jobs(job):  # one track, or each of a scenario's one job
        write_track(one, log)


def write_track(job, log):
    resolved = job.params.scenario
    track = job.wildcards.track
    batches = list(job.input.batches)
    log.info("indexing %d batch files of %s/%s", len(batches), resolved["name"], track)
    root = Path(job.output[0]).resolve().parents[2]
    cube = run_cube.write_cube(
        batches,
        root,
        job.input.track,
        job.input.noise,
        resolved,
        track,
        job.output[0],
        snakemake_job=_helpers.under_snakemake(job),
        progress=progress.Progress(log, len(batches), "batches"),
    )
    log.info("wrote %s (%d histories)", job.output[0], cube.sizes["history"])


if __name__ == "__main__":
    main(snakemake)

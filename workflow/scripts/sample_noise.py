"""Rule ``noise``: per-history IMU error parameters and seed material of a scenario -> NetCDF.

With config ``track_jobs: scenario`` rule ``noise_of_<scenario>`` writes every track of a scenario
in one job, each as this rule's job would (:func:`_helpers.track_jobs`).

History ``k`` draws from ``SeedSequence(seed, spawn_key=(k, stream))``, so the file holds
the same numbers whatever the batch split; the cube rule checks that the propagated
batches used exactly these.

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/sample_noise.py scenario=paper track=circle
"""

import _helpers

snakemake = _helpers.prepare(globals(), "noise")

from lunarnav.study.run import inputs  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    for one in _helpers.track_jobs(job):  # one track, or each of a scenario's one job
        write_track(one, log)


def write_track(job, log):
    p = job.params.noise
    log.info("sampling %d histories, master seed %d, IMU %s", int(p["histories"]), p["seed"], p["imu_label"])
    inputs.write_noise(
        p,
        job.params.epoch,
        job.output[0],
        name=f"{job.wildcards.scenario}.{job.wildcards.track}",
        snakemake_job=_helpers.under_snakemake(job),
    )
    log.info("wrote %s", job.output[0])


if __name__ == "__main__":
    main(snakemake)

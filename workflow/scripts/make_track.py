"""Rule ``tracks``: the analytic truth of one track on the scenario's time grid -> NetCDF.

With config ``track_jobs: scenario`` rule ``tracks_of_<scenario>`` writes every track of a scenario
in one job, each as this rule's job would (:func:`_helpers.track_jobs`).

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/make_track.py scenario=paper track=circle
"""

import _helpers

snakemake = _helpers.prepare(globals(), "tracks")

from lunarnav.study import plausibility  # noqa: E402
from lunarnav.study import scenario as lscen
from lunarnav.study.run import inputs


def main(job):
    log = _helpers.configure_logging(job)
    for one in _helpers.track_jobs(job):  # one track, or each of a scenario's one job
        write_track(one, log)


def write_track(job, log):
    params = job.params.track
    spec, t = lscen.spec_from_params(params)
    log.info(
        "track %s (%s, %s): %d samples over %g s", spec.name, spec.kind, spec.speed_profile, t.size, t[-1]
    )
    track = inputs.write_truth(
        params, job.output[0], scenario=job.wildcards.scenario, snakemake_job=_helpers.under_snakemake(job)
    )
    limit = job.config.get("implausible_speed_m_per_s")  # a warning only: not a param of the job
    if limit is not None and float(track.speed.max()) > limit:
        v = float(track.speed.max())
        log.warning("%s", plausibility.SpeedWarning(job.wildcards.scenario, spec.name, v, float(limit)))
    log.info("wrote %s", job.output[0])


if __name__ == "__main__":
    main(snakemake)

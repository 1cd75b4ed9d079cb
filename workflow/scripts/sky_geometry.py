"""Rule ``sky``: the sky above one track -> results/sky/{scenario}/{track}.nc and its visibility timeline.

Azimuth, elevation, range, range rate and visibility of every source of the ``sky:``
config block along the track (:func:`lunarnav.sky.geometry.sky_geometry`,
:func:`lunarnav.io.products.sky_dataset`), and one row per source of visibility
(:func:`lunarnav.report.plots.sky.visibility_figure`).

With config ``track_jobs: scenario`` rule ``sky_of_<scenario>`` writes every track of a sky
scenario in one job, each as this rule's job would (:func:`_helpers.track_jobs`).

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/sky_geometry.py scenario=south-pole-earth-up track=circle-south-pole
"""

import _helpers

snakemake = _helpers.prepare(globals(), "sky")

import time  # noqa: E402

from lunarnav.io import (
    netcdf,  # noqa: E402
    products,  # noqa: E402
)
from lunarnav.report.plots.sky import visibility_figure  # noqa: E402
from lunarnav.report.plots.style import save_figure  # noqa: E402
from lunarnav.sky import geometry as sky  # noqa: E402
from lunarnav.study import scenario as lscen  # noqa: E402
from lunarnav.study import sky_config as sky_scenario  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    for one in _helpers.track_jobs(job):  # one track, or each of a scenario's one job
        write_sky(one, log)


def write_sky(job, log):
    p = job.params.track
    track = lscen.track_from_params(p)
    sources = sky_scenario.sky_sources(job.params.sky)
    terrain = sky_scenario.sky_terrain(job.params.sky)
    t0 = time.perf_counter()
    geo = sky.sky_geometry(track, p["epoch"], sources, terrain=terrain)
    log.info(
        "sky of %s/%s from %s: %d sources, %d samples in %.2f s",
        job.wildcards.scenario,
        track.spec.name,
        p["epoch"],
        len(geo),
        track.t.size,
        time.perf_counter() - t0,
    )
    resolved = {"name": job.wildcards.scenario, "epoch": p["epoch"], "track": p, "sky": job.params.sky}
    ds = products.sky_dataset(
        geo, track, resolved, scenario=job.wildcards.scenario, snakemake_job=_helpers.under_snakemake(job)
    )
    netcdf.write_netcdf(ds, job.output.nc)
    if "sunlit_fraction" in ds:
        f = ds["sunlit_fraction"]
        log.info(
            "sunlit fraction above the terrain's skyline: %s",
            ", ".join(f"{d} {float(v):.4f}" for d, v in zip(f["sun_disc"].values, f.values)),
        )
    title = f"Visibility along {track.spec.name}, scenario {job.wildcards.scenario}, from {p['epoch']}"
    save_figure(visibility_figure(ds, title=title), job.output.png)
    log.info("wrote %s and %s", job.output.nc, job.output.png)


if __name__ == "__main__":
    main(snakemake)

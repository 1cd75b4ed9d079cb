"""Rule ``allan``: Allan deviation of one 6-h history of the scenario's IMU noise -> PNG.

The noise of history 0 (:func:`lunarnav.core.allan.noise_allan`: angle/velocity random walk and
Gauss-Markov biases, as :func:`lunarnav.core.imu.sample_noise` draws them) at the scenario's
rate, with the closed forms: the check that the sampled noise is the configured one.

Outside Snakemake, with the rule's own params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/allan.py scenario=paper
"""

import _helpers

snakemake = _helpers.prepare(globals(), "allan")

from lunarnav.core import allan, imu
from lunarnav.report.plots.allan import allan_figure  # noqa: E402
from lunarnav.report.plots.style import save_figure  # noqa: E402


def main(job):
    log = _helpers.configure_logging(job)
    p = job.params.noise
    model = imu.resolve_imu(p["imu"])
    log.info(
        "Allan deviation of %.3g h of noise at %g Hz, IMU %s",
        allan.RECORD_S / 3600,
        p["rate_hz"],
        p["imu_label"],
    )
    res = allan.noise_allan(model, int(p["seed"]), float(p["rate_hz"]))
    fig = allan_figure(
        res,
        title=f"Allan deviation of the sampled IMU noise: {p['imu_label']}, {p['rate_hz']:g} Hz, history 0",
    )
    save_figure(fig, job.output[0])
    log.info("wrote %s", job.output[0])


if __name__ == "__main__":
    main(snakemake)

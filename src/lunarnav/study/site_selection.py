"""Which scenarios and sweeps make the sites comparison (``results/sites/``).

The workflow reads these while it plans (``workflow/rules/common.smk``), before any job,
so they live in the study layer with no I/O or table code; :mod:`lunarnav.report.sites`
builds the comparison itself.
"""

from __future__ import annotations

from lunarnav.core.paper import PAPER_IMU_PRESET

__all__ = ["REFERENCE_SCENARIO", "SITE_TRACK_KINDS", "is_latitude_sweep", "is_site_scenario"]

#: Track shapes of the paper (a 15-km circle, a straight out-and-back): a site scenario runs
#: only these.
SITE_TRACK_KINDS = ("circle", "straight")
#: The scenario of the paper's own site (0 N, 0 E) that the others are compared with.
REFERENCE_SCENARIO = "paper"


def is_site_scenario(resolved):
    """Whether a scenario belongs in the sites comparison.

    Parameters
    ----------
    resolved : Mapping
        :func:`lunarnav.study.scenario.resolved_config`.

    Returns
    -------
    bool
        The paper's IMU preset (``imu_label``) and every track a ``circle`` or
        ``straight`` (any centre, speed profile or duration).
    """
    return resolved["imu_label"] == PAPER_IMU_PRESET and all(
        t["kind"] in SITE_TRACK_KINDS for t in resolved["tracks"].values()
    )


def is_latitude_sweep(definition):
    """Whether a sweep (:meth:`lunarnav.study.sweeps.Sweep.definition`) is a LinCov sweep over
    ``center_lat_deg`` alone (the latitude section's input)."""
    return definition["method"] == "lincov" and [p for p, _ in definition["grid"]] == ["center_lat_deg"]

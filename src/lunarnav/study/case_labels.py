"""The words of an aiding case in its tables and reports: its start and its sensitivity variant.

Apart from :mod:`lunarnav.study.aiding_config` (which checks and runs the cases, and so loads
the aided filter, the sky and the terrain) so that the report jobs that only label stored
results import none of that (``docs/architecture.md``: a job's start-up is its imports). The
initial-knowledge keys of a case live here, beside the label that reads them.
"""

from lunarnav.core.constants import DEG

__all__ = ["INITIAL_KEYS", "changes_label", "start_label"]

#: Initial-knowledge keys of a case -> (keyword of the aided filter, factor to SI).
INITIAL_KEYS = {
    "initial_position_sigma_m": ("initial_position_sigma", 1.0),
    "initial_velocity_sigma_m_s": ("initial_velocity_sigma", 1.0),
    "initial_attitude_sigma_deg": ("initial_attitude_sigma", DEG),
    "initial_heading_sigma_deg": ("initial_heading_sigma", DEG),
}


def start_label(params, architecture=None):
    """Which start a case's product used for ``architecture``, in words: the honest start's line
    (stored in the product params' ``start``, by architecture), ``known (exact: the paper's
    start)``, or the configured sigmas."""
    if params.get("start"):
        return params["start"].get(architecture, "")
    vals = {k: float(params.get(k, 0.0)) for k in INITIAL_KEYS}
    if not any(vals.values()):
        return "known (exact: the paper's start)"
    return "configured: " + ", ".join(f"{k.removeprefix('initial_')} {v:g}" for k, v in vals.items() if v)


def changes_label(overrides):
    """The changed keys of a variant as one string, ``key=value`` joined by ``; `` in key order
    (``""`` for the case as configured), e.g. ``beacon.north_km=0; links.relay.bias_m=10``."""
    return "; ".join(
        f"{k}={overrides[k]:g}" if not isinstance(overrides[k], str) else f"{k}={overrides[k]}"
        for k in sorted(overrides)
    )

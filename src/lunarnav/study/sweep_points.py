"""Sweep points computed: one point on each of its tracks.

The sweeps, their points and each point's scenario and params are defined in
:mod:`lunarnav.study.sweeps`; this module runs a point (:func:`compute_point`: LinCov, the
strapdown Monte Carlo or the aided filter's covariance analysis on each track). The summary
quantities of a track (:func:`lincov_stats`, :func:`montecarlo_stats`), the rows per point and
track (:func:`summary_rows`) and the point files read back (:func:`sweep_point_stats`,
:func:`summary_from_points`) are those of :mod:`lunarnav.study.sweeps_summary`, re-exported here.
"""

from __future__ import annotations

from lunarnav.core.errors import fail
from lunarnav.study import aiding_config as _acfg
from lunarnav.study.run.method import run_method
from lunarnav.study.scenario import scenario_track
from lunarnav.study.sweeps import METHODS, scenario_from_point_params
from lunarnav.study.sweeps_summary import (
    lincov_stats,
    montecarlo_stats,
    point_stats,
    summary_from_points,
    summary_rows,
    sweep_point_params,
    sweep_point_stats,
)

__all__ = [
    "compute_point",
    "point_scenario",
    "lincov_stats",
    "montecarlo_stats",
    "point_stats",
    "summary_rows",
    "sweep_point_params",
    "sweep_point_stats",
    "summary_from_points",
]


# ----------------------------------------------------------------------------- compute
def point_scenario(params):
    """The scenario a sweep point runs (:class:`lunarnav.study.scenario.Scenario`), from its params."""
    method = params["method"]
    if method not in METHODS:
        fail("params.method", f"must be one of {', '.join(METHODS)}, got {method!r}")
    return _acfg.case_scenario(params["aiding"]) if method == "aiding" else scenario_from_point_params(params)


def compute_point(params, n_threads=1, progress=None):
    """Run one sweep point on each of its tracks.

    Parameters
    ----------
    params : Mapping
        :func:`point_params` output.
    n_threads : int
        Threads of the Monte Carlo engine (LinCov is single-threaded).
    progress : object with an ``add(n)`` method, or None
        Told ``add(1)`` after each track (e.g. :class:`lunarnav.study.progress.Progress` of
        ``len(point_scenario(params).tracks)`` tracks).

    Returns
    -------
    dict
        ``track name -> (Track, result)`` in track order; ``result`` is a
        :class:`lunarnav.core.lincov.LinCov` (method ``lincov``, default ``decimate_s``) or a
        :class:`lunarnav.core.strapdown.Propagation` of histories ``0 .. histories-1``
        (method ``montecarlo``).
    """
    method = params["method"]
    sc = point_scenario(params)
    t = sc.time_grid()
    out = {}
    for spec in sc.tracks:
        track = scenario_track(sc, spec.name, t)
        res = run_method(
            method,
            sc,
            track,
            n_threads=n_threads,
            aiding=params.get("aiding"),
            architecture=params.get("architecture"),
        )
        out[spec.name] = (track, res)
        if progress is not None:
            progress.add(1)
    return out

"""The study's compiled kernels built once, before the jobs that run them (rule ``compile_kernels``).

On a cold cache every workflow job that first calls a numba kernel compiles it, and two jobs
running at once compile the same kernel twice; an aiding job (two threads) compiled its
extended filter on one thread for about a minute while it held both cores (the default run,
``README.md``). Rule ``compile_kernels`` instead runs, once per kernel family and on one
core, the jobs' own code on a short stretch of their own inputs: every kernel they call is
compiled for the argument types they pass (the types do not depend on the length of the
track or the number of histories) into the cache of :mod:`lunarnav.core.jit`, whose folder
is named by the digest of the package's source; the jobs then load the kernels from there.
Nothing computed here is kept: the stretch's results are thrown away.

Families (:data:`FAMILIES`):

``core``
    the strapdown Monte Carlo of rule ``propagate`` (:func:`lunarnav.study.run.batch.write_batch`,
    one history) and the LinCov of rule ``lincov`` (:func:`lunarnav.core.lincov.covariance`).
``aiding``
    an aiding case's covariance analyses (rules ``aiding``, ``aiding_sensitivity``,
    ``sweep_point``) and, where the case has one, its aided Monte Carlo (rules ``aiding``,
    ``observables``; :func:`lunarnav.aiding.montecarlo.montecarlo`, two histories).

A kernel the stretch does not reach is compiled by its job as before: the marker orders the
jobs, it never stands in for a kernel (a missing or deleted cache only costs time).
"""

from __future__ import annotations

import copy
import tempfile
from pathlib import Path

import numpy as np

from lunarnav.aiding import montecarlo as _montecarlo
from lunarnav.core import imu as _imu
from lunarnav.core import lincov as _lincov
from lunarnav.study import aiding_config as _acfg
from lunarnav.study import replay as _replay
from lunarnav.study import scenario as _scenario
from lunarnav.study.run import batch as _batch

__all__ = [
    "FAMILIES",
    "STRETCH_H",
    "MC_HISTORIES",
    "core_inputs",
    "aiding_inputs",
    "shortened",
    "warm_core",
    "warm_aiding",
]

#: The kernel families, each one job of rule ``compile_kernels``.
FAMILIES = ("core", "aiding")

#: Length of the stretch the jobs' code runs on [h] (3 min: a few measurement epochs of each kind).
STRETCH_H = 0.05

#: Histories of the aided Monte Carlo run on the stretch (two: the batched code path).
MC_HISTORIES = 2


def core_inputs(config):
    """``(scenario, track name)`` the core family runs on: the first scenario of ``config`` with
    an IMU study (else the first), its first track. Any would do: the kernels' argument types
    do not depend on the scenario's values."""
    names = list(config["scenarios"])
    scenarios = [_scenario.resolve_scenario(config, n) for n in names]
    sc = next((s for s in scenarios if s.imu_study), scenarios[0])
    return sc, sc.track_names[0]


def aiding_inputs(config):
    """The resolved aiding case the aiding family runs on: the first with a Monte Carlo (its
    extended filter is the longest compile), else the first."""
    cases = list(_acfg.resolve_cases(config).values())
    with_mc = [c for c in cases if c["montecarlo"]["architectures"]]
    return (with_mc or cases)[0]


def shortened(params, key="duration_h"):
    """A deep copy of ``params`` (a scenario's or case's) with its duration cut to :data:`STRETCH_H`."""
    out = copy.deepcopy(dict(params))
    out[key] = min(float(out[key]), STRETCH_H)
    return out


def warm_core(propagate, lincov):
    """Compile the kernels of rules ``propagate`` and ``lincov``.

    Parameters
    ----------
    propagate : dict
        A job's ``propagate_params`` (:func:`lunarnav.study.scenario.propagate_params`).
    lincov : dict
        A job's LinCov params (the resolved scenario, :func:`lunarnav.study.scenario.resolved_config`)
        and the name of one of its tracks, ``(params, track_name)``.
    """
    with tempfile.TemporaryDirectory() as tmp:
        _batch.write_batch(shortened(propagate), 0, 1, Path(tmp) / "batch.nc", n_threads=1)
    p, name = lincov
    p = shortened(p)
    _lincov.covariance(
        _scenario.lincov_truth(p, name),
        _imu.resolve_imu(p["imu"]),
        vertical=p["vertical"],
        decimate_s=_lincov.COVARIANCE_SPACING_S,
        initial=_scenario.initial_from_params(p),
    )


def warm_aiding(case, n_threads=1):
    """Compile the kernels of an aiding case's jobs: as rule ``aiding`` runs it
    (``workflow/scripts/aiding.py``), on its first Monte Carlo track (else its first track).

    Parameters
    ----------
    case : dict
        The resolved case (:func:`lunarnav.study.aiding_config.resolve_cases`).
    n_threads : int
    """
    p = copy.deepcopy(dict(case))
    p["scenario"] = shortened(p["scenario"])
    mc = p["montecarlo"]
    mc["histories"] = min(int(mc["histories"]), MC_HISTORIES)
    name = (mc["tracks"] or p["tracks"])[0]
    mc_archs = mc["architectures"] if name in mc["tracks"] else []
    sc = _acfg.case_scenario(p)
    track = _scenario.scenario_track(sc, name)
    links, clock = _acfg.case_objects(p)
    res, _starts = _acfg.run_architectures(
        p,
        track,
        sc.imu,
        _acfg.case_sources(p, track),
        links,
        clock,
        p["architectures"],
        _acfg.case_rover(p, track),
        vertical=sc.vertical,
        output_interval_s=p["output_interval_s"],
        store_gains=mc_archs,
        smooth=p["smoother"],
    )
    gains = _acfg.FILTERS[mc["filter"]]
    for a in mc_archs:
        _montecarlo.montecarlo(
            res[a].covariance,
            track,
            sc.imu,
            res[a].sources,
            p["seed"],
            np.arange(mc["histories"]),
            clock=clock,
            vertical=sc.vertical,
            initial_position_sigma=p["initial_position_sigma_m"],
            increments=_replay.scenario_increments(sc, track),
            n_threads=n_threads,
            rover=_acfg.architecture_rover(p, a, track),
            gains=gains,
            smooth=bool(p["smoother"]) and gains == "covariance",
            iterations=mc["iterations"],
            faults=_acfg.case_faults(p, res[a].sources),
            gate=_acfg.case_gate(p),
            recover_after=_acfg.case_recovery(p),
        )

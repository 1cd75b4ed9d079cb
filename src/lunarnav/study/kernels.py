"""The study's compiled kernels built once, before the jobs that run them (rule ``compile_kernels``).

On a cold cache every workflow job that first calls a numba kernel compiles it, and two jobs
running at once compile the same kernel twice; an aiding job (two threads) compiled its
extended filter on one thread for about a minute while it held both cores (the default run,
``README.md``). Rule ``compile_kernels`` instead runs, once per kernel family and on one
core, the jobs' own code on a short stretch of their own inputs: every kernel they call is
compiled for the argument types they pass (the types do not depend on the length of the
track or the number of histories) into the cache of :mod:`lunarnav.core.jit`; the jobs then
load the kernels from there. Nothing computed here is kept.

Families (:data:`FAMILIES`, each the workflow scripts whose jobs take its marker
``results/kernels/{family}.txt`` as an input):

``strapdown``
    the strapdown Monte Carlo of rule ``propagate`` (:func:`lunarnav.study.run.batch.write_batch`)
    and of the Monte Carlo sweep points.
``lincov``
    the LinCov of rule ``lincov`` and of the LinCov sweep points
    (:func:`lunarnav.core.lincov.covariance`).
``aiding``
    an aiding case's covariance analyses (rules ``aiding``, ``aiding_sensitivity``, the aided
    sweep points) and its aided Monte Carlo (rules ``aiding``, ``observables``).

When a compile reruns (:func:`family_key`). The marker is an ordinary input of its jobs
(not ``ancient()``): a rerun compile reruns them. So its key is the digest of the library
code that *every* one of its family's scripts runs
(:func:`lunarnav.study.codedeps.shared_digest`): an edit that changes it changes the code of
every job of the family, which reruns anyway, and on the cache's fresh folder (keyed by the
whole package's source) would each compile its kernels again; an edit elsewhere (a plot, the
sky, a module only some of them import) reruns no compile, and the jobs that do rerun compile
what they need themselves, as without this rule. This module's own code is in no job's key:
editing it reruns nothing (the warm-up only fills a cache; a cache it misses costs time).
"""

from __future__ import annotations

import copy
import tempfile
from pathlib import Path

import numpy as np

from lunarnav.aiding import montecarlo as _montecarlo
from lunarnav.aiding.montecarlo import fault_tolerance as _fault_tolerance
from lunarnav.core import imu as _imu
from lunarnav.core import lincov as _lincov
from lunarnav.study import aiding_config as _acfg
from lunarnav.study import codedeps as _codedeps
from lunarnav.study import replay as _replay
from lunarnav.study import scenario as _scenario
from lunarnav.study.run import batch as _batch
from lunarnav.study.run import method as _method

__all__ = [
    "FAMILIES",
    "STRETCH_H",
    "MC_HISTORIES",
    "family_key",
    "strapdown_inputs",
    "aiding_inputs",
    "shortened",
    "warm_strapdown",
    "warm_lincov",
    "warm_aiding",
]

#: The kernel families, each one job of rule ``compile_kernels``: the scripts of
#: ``workflow/scripts`` whose jobs take its marker (every rule that can; whether a study has
#: such jobs does not change the key).
FAMILIES = {
    "strapdown": ("propagate.py", "sweep_point.py"),
    "lincov": ("lincov.py", "sweep_point.py"),
    "aiding": ("aiding.py", "observables.py", "aiding_sensitivity.py", "sweep_point.py"),
}

#: The kernel family a sweep point of each method runs (:func:`lunarnav.study.run.method.run_method`).
SWEEP_FAMILY = {"lincov": "lincov", "montecarlo": "strapdown", "aiding": "aiding"}

#: Length of the stretch the jobs' code runs on [h] (3 min: a few measurement epochs of each kind).
STRETCH_H = 0.05

#: Histories of the Monte Carlo runs on the stretch (two: the batched code path).
MC_HISTORIES = 2


def family_key(family, scripts_dir):
    """The rerun key of a family's compile: the digest of the code all its scripts run.

    Parameters
    ----------
    family : str
        A key of :data:`FAMILIES`.
    scripts_dir : path
        The workflow's ``workflow/scripts``.

    Returns
    -------
    str
        :func:`lunarnav.study.codedeps.shared_digest` of the family's scripts.
    """
    return _codedeps.shared_digest([Path(scripts_dir) / s for s in FAMILIES[family]])


def strapdown_inputs(config):
    """``(scenario, track name)`` a strapdown or LinCov compile runs on: the first scenario of
    the resolved ``config`` with an IMU study (else the first), its first track. Any would do:
    the kernels' argument types do not depend on the scenario's values."""
    scenarios = [_scenario.resolve_scenario(config, n) for n in config["scenarios"]]
    sc = next((s for s in scenarios if s.imu_study), scenarios[0])
    return sc, sc.track_names[0]


def aiding_inputs(config):
    """The resolved aiding case an aiding compile runs on: the first with a Monte Carlo (its
    extended filter is the longest compile), else the first; None without aiding cases."""
    cases = list(_acfg.resolve_cases(config).values())
    with_mc = [c for c in cases if c["montecarlo"]["architectures"]]
    return (with_mc or cases or [None])[0]


def shortened(params, key="duration_h"):
    """A deep copy of ``params`` (a scenario's or case's) with its duration cut to :data:`STRETCH_H`."""
    out = copy.deepcopy(dict(params))
    out[key] = min(float(out[key]), STRETCH_H)
    return out


def warm_strapdown(propagate):
    """Compile the kernels of rule ``propagate``: a batch of one history on the stretch.

    Parameters
    ----------
    propagate : dict
        A job's ``propagate_params`` (:func:`lunarnav.study.scenario.propagate_params`).
    """
    with tempfile.TemporaryDirectory() as tmp:
        _batch.write_batch(shortened(propagate), 0, 1, Path(tmp) / "batch.nc", n_threads=1)


def warm_lincov(sc, name):
    """Compile the kernels of rule ``lincov`` and of a LinCov sweep point on the stretch.

    Parameters
    ----------
    sc : lunarnav.study.scenario.Scenario
    name : str
        One of its tracks.
    """
    p = shortened(_scenario.lincov_params(sc, tracks=[name]))
    track = _scenario.lincov_truth(p, name)
    _lincov.covariance(
        track,
        _imu.resolve_imu(p["imu"]),
        vertical=p["vertical"],
        decimate_s=_lincov.COVARIANCE_SPACING_S,
        initial=_scenario.initial_from_params(p),
    )
    _method.run_method("lincov", sc, track)  # a sweep point's call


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
    p_false = _acfg.case_gate(p)
    histories = np.arange(mc["histories"])
    for a in mc_archs:
        faults = _acfg.case_faults(p, res[a].sources)
        common = dict(
            clock=clock,
            vertical=sc.vertical,
            increments=_replay.scenario_increments(sc, track),
            n_threads=n_threads,
            rover=_acfg.architecture_rover(p, a, track),
            gains=gains,
            iterations=mc["iterations"],
            range_update=mc["range_update"],
            recover_after=_acfg.case_recovery(p),
        )
        _montecarlo.montecarlo(
            res[a].covariance,
            track,
            sc.imu,
            res[a].sources,
            p["seed"],
            histories,
            initial_position_sigma=p["initial_position_sigma_m"],
            smooth=bool(p["smoother"]) and gains == "covariance",
            faults=faults,
            gate=p_false,
            **common,
        )
        if faults:
            _fault_tolerance.fault_tolerance(
                res[a].covariance, track, sc.imu, res[a].sources, p["seed"], histories, faults,
                p_false, **common,
            )  # fmt: skip

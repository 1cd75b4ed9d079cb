"""The observables product of an aided case: the aided Monte Carlo's measurements
(:class:`lunarnav.aiding.montecarlo.Observables`, one per architecture and history) to the
file schema (:func:`lunarnav.io.products.observables.observables_dataset`) and back.

:func:`observables_product` writes what the filter got; :func:`read_observables` rebuilds
the ``Observables`` of one architecture and history from the file, in schedule order, so
``lunarnav.aiding.montecarlo.filter_history`` on the exported IMU increments and these
observables reproduces the archived aided solution bit for bit (``tests/test_observables_roundtrip.py``).
"""

from __future__ import annotations

import numpy as np

from lunarnav.aiding import montecarlo as _montecarlo
from lunarnav.aiding.models import rover as _rover
from lunarnav.aiding.models import sensors as _sensors
from lunarnav.aiding.models.measurements import TYPE_CODES
from lunarnav.aiding.montecarlo import Observables
from lunarnav.io.products.observables import INITIAL_STATE, OBSERVABLE_PARTS, observables_dataset
from lunarnav.study import aiding_config as _acfg
from lunarnav.study import scenario as _scenario

__all__ = ["TYPE_UNITS", "case_covariances", "case_observables", "observables_product", "read_observables"]

#: Units of each measurement type (lunarnav.aiding.models.measurements.TYPE_CODES): ranges and
#: pseudoranges in metres, their rates in metres per second, then each rover sensor's types in
#: the units its module declares (lunarnav.aiding.models.sensors.KINDS). Rover rows name their
#: sensor as the source (lunarnav.aiding.models.rover.SENSOR_OF_CODE).
TYPE_UNITS = {
    "range": "m",
    "pseudorange": "m",
    "range_rate": "m s-1",
    "pseudorange_rate": "m s-1",
    **{name: kind.unit for name, kind in _sensors.KINDS.items()},
}


def _type_names():
    return {code: name for name, code in TYPE_CODES.items()}


def case_covariances(params, track_name):
    """The covariance analyses of a case's Monte Carlo architectures on one track.

    The same call as the ``aiding`` rule makes (``workflow/scripts/aiding.py``), restricted
    to the Monte Carlo architectures: each architecture's covariance analysis (its schedule and
    prior) does not depend on the others, so the rows and sources are those the aided Monte
    Carlo of that rule ran on.

    Parameters
    ----------
    params : dict
        The resolved case (:func:`lunarnav.study.aiding_config.resolve_cases`).
    track_name : str
        One of the case's Monte Carlo tracks.

    Returns
    -------
    scenario : lunarnav.study.scenario.Scenario
        The case's IMU scenario (``.imu``, ``.vertical``).
    track : lunarnav.core.tracks.Track
    results : dict architecture -> lunarnav.aiding.trades.trades result (``.covariance``, ``.sources``)
    clock : the case's rover clock model
    """
    archs = list(params["montecarlo"]["architectures"])
    if track_name not in params["montecarlo"]["tracks"] or not archs:
        raise ValueError(
            f"config.aiding.cases.{params['name']}.montecarlo: no Monte Carlo on track {track_name!r} "
            f"(tracks: {', '.join(params['montecarlo']['tracks']) or 'none'})"
        )
    sc = _acfg.case_scenario(params)
    track = _scenario.scenario_track(sc, track_name)
    links, clock = _acfg.case_objects(params)
    rover = _acfg.case_rover(params, track)
    res, _starts = _acfg.run_architectures(
        params,
        track,
        sc.imu,
        _acfg.case_sources(params, track),
        links,
        clock,
        archs,
        rover,
        vertical=sc.vertical,
        output_interval_s=params["output_interval_s"],
        store_gains=archs,
        smooth=params["smoother"],
    )
    return sc, track, res, clock


def case_observables(params, track_name, snakemake_job=False):
    """The observables dataset of a case's aided Monte Carlo on one track (rule ``observables``).

    Every Monte Carlo architecture and history ``0 .. montecarlo.histories - 1``, drawn by
    :func:`lunarnav.aiding.montecarlo.observables` from the case seed on the same streams the
    Monte Carlo of the ``aiding`` rule uses (so they are the measurements its filter got).

    Parameters
    ----------
    params : dict
        The resolved case.
    track_name : str
    snakemake_job : bool

    Returns
    -------
    xarray.Dataset
        :func:`observables_product` of the case and track.
    """
    sc, track, res, clock = case_covariances(params, track_name)
    hs = range(int(params["montecarlo"]["histories"]))
    obs = {
        a: [
            _montecarlo.observables(
                res[a].covariance,
                track,
                sc.imu,
                res[a].sources,
                params["seed"],
                h,
                clock=clock,
                vertical=sc.vertical,
                rover=_acfg.architecture_rover(params, a, track),
                faults=_acfg.case_faults(params, res[a].sources),
            )
            for h in hs
        ]
        for a in params["montecarlo"]["architectures"]
    }
    return observables_product(obs, track, params, snakemake_job=snakemake_job)


def observables_product(observables, track, params, snakemake_job=False):
    """The observables dataset of one case and track.

    Parameters
    ----------
    observables : dict architecture -> sequence of lunarnav.aiding.montecarlo.Observables
        One per history, the same histories in the same order for every architecture.
    track : lunarnav.core.tracks.Track
    params : dict
        The case params.
    snakemake_job : bool

    Returns
    -------
    xarray.Dataset
    """
    names = _type_names()
    archs = list(observables)
    history = np.array([o.history for o in observables[archs[0]]], dtype=np.int64)
    rows = {k: [] for k in ("time", "architecture", "source", "type", "row", "sigma", "usable")}
    parts = {k: [] for k in OBSERVABLE_PARTS}
    initial = {k: {} for k in INITIAL_STATE}
    for a in archs:
        obs = list(observables[a])
        if [o.history for o in obs] != history.tolist():
            raise ValueError(f"observables: architecture {a} has other histories than {archs[0]}")
        first = obs[0]
        m = first.step.size
        rows["time"].append(np.asarray(first.t, float))
        rows["architecture"].append(np.full(m, a))
        rows["source"].append(_row_sources(first) if m else np.array([], str))
        rows["type"].append(np.array([names[int(c)] for c in first.mtype]) if m else np.array([], str))
        rows["row"].append(np.arange(m))
        rows["sigma"].append(np.asarray(first.sigma, float))
        rows["usable"].append(np.asarray(first.usable, bool))
        for k in OBSERVABLE_PARTS:
            parts[k].append(np.stack([np.asarray(getattr(o, k), float) for o in obs]))
        for k in INITIAL_STATE:
            initial[k][a] = np.stack([np.asarray(getattr(o, k), float) for o in obs])
    rows = {k: np.concatenate(v) for k, v in rows.items()}
    parts = {k: np.concatenate(v, axis=1) for k, v in parts.items()}
    return observables_dataset(
        rows, parts, history, track, params, TYPE_UNITS, initial=initial, snakemake_job=snakemake_job
    )


def _row_sources(obs):
    """The source name of each row: the radio source, or the rover sensor (source -1)."""
    sensor = _rover.SENSOR_OF_CODE
    names = [obs.source_names[j] if j >= 0 else sensor[int(c)] for j, c in zip(obs.source, obs.mtype)]
    return np.array(names, str)


def read_observables(ds, architecture, history, dt):
    """The :class:`lunarnav.aiding.montecarlo.Observables` of one architecture and history from the file.

    Parameters
    ----------
    ds : xarray.Dataset
        An observables file (``decode_times=False``).
    architecture : str
    history : int
    dt : float [s]
        The IMU interval (``step = round(t / dt)``).
    """
    k = int(np.flatnonzero(ds["history"].values == int(history))[0])
    cols = {name: [] for name in ("row", "t", "source", "mtype", "sigma", "usable", *OBSERVABLE_PARTS)}
    for ty in (t for t in TYPE_UNITS if f"{t}_value" in ds):
        sel = np.flatnonzero(ds[f"{ty}_architecture"].values.astype(str) == architecture)
        cols["row"].append(ds[f"{ty}_row"].values[sel])
        cols["t"].append(ds[f"{ty}_time"].values[sel])
        cols["source"].append(ds[f"{ty}_source"].values.astype(str)[sel])
        cols["mtype"].append(np.full(sel.size, TYPE_CODES[ty], np.int64))
        cols["sigma"].append(ds[f"{ty}_sigma"].values[sel])
        cols["usable"].append(ds[f"{ty}_usable"].values[sel].astype(bool))
        for part in OBSERVABLE_PARTS:
            cols[part].append(ds[f"{ty}_{part}"].values[k, sel])
    cols = {name: np.concatenate(v) for name, v in cols.items()}
    order = np.argsort(cols["row"], kind="stable")
    if not np.array_equal(cols["row"][order], np.arange(order.size)):
        raise ValueError(f"observables: the rows of architecture {architecture} are not one schedule")
    cols = {name: v[order] for name, v in cols.items()}
    rover = np.isin(cols["mtype"], list(_rover.TYPE_CODES.values()))
    source_names = tuple(dict.fromkeys(cols["source"][~rover]))
    a = list(ds["architecture"].values.astype(str)).index(architecture)
    return Observables(
        history=int(history),
        step=np.rint(cols["t"] / dt).astype(np.int64),
        t=cols["t"],
        source=np.array(
            [-1 if r else source_names.index(s) for s, r in zip(cols["source"], rover)], dtype=np.int64
        ),
        source_names=source_names,
        mtype=cols["mtype"],
        value=cols["value"],
        noise=cols["noise"],
        source_error=cols["source_error"],
        clock_error=cols["clock_error"],
        sigma=cols["sigma"],
        usable=cols["usable"],
        **{name: np.asarray(ds[name].values[a, k], float) for name in INITIAL_STATE},
    )

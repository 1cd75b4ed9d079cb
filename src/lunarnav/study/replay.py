"""Rebuild the IMU data of archived Monte Carlo histories bit for bit from a cube alone.

:func:`replay` regenerates the truth track, the sampled IMU errors and noise, and the
corrupted angle/velocity increments of any history from the cube's resolved
configuration and master seed; it drives the same engine code (:mod:`lunarnav.core.imu`,
:mod:`lunarnav.core.tracks`) that made the cube, so ``strapdown.propagate`` on it reproduces
the archived errors. Typical use: feed ``dtheta``/``dv`` of archived histories to an
aided filter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lunarnav.core import imu as _imu
from lunarnav.io.netcdf import scenario_of
from lunarnav.study import scenario as _scenario

__all__ = ["Replay", "increments", "replay"]


@dataclass(frozen=True)
class Replay:
    """The IMU data of archived histories, rebuilt from a cube's configuration and seed.

    Attributes
    ----------
    track : lunarnav.core.tracks.Track
        The truth on the cube's time grid.
    model : lunarnav.core.imu.ImuModel
    seed : int
        Master seed.
    vertical : str
    errors : lunarnav.core.imu.ImuErrors
        Sampled constant errors of the histories (equal to the cube's error parameters).
    noise : lunarnav.core.imu.ImuNoise
        Their random-walk / Gauss-Markov noise.
    dtheta, dv : arrays (n_hist, n_time - 1, 3) [rad, m/s]
        The corrupted angle and velocity increments the IMU delivered (body axes).
    """

    track: object
    model: object
    seed: int
    vertical: str
    errors: object
    noise: object
    dtheta: np.ndarray
    dv: np.ndarray


def replay(cube, histories):
    """Rebuild the IMU data of archived histories bit for bit from a cube alone.

    Everything is regenerated from the cube's resolved configuration (global attribute
    ``lunarnav_scenario``) with the package's seeding (history ``k`` draws from
    ``SeedSequence(seed, spawn_key=(k, stream))``): ``strapdown.propagate(replay.track,
    replay.model, replay.seed, histories, vertical=replay.vertical)`` reproduces the
    cube's errors bit for bit, propagating ``replay.errors``/``replay.noise`` with
    :func:`lunarnav.core.strapdown.propagate_errors` reproduces them to rounding, and
    ``dtheta``/``dv`` are the measurements an aided (e.g. radiometric) filter would have
    processed.

    Parameters
    ----------
    cube : xarray.Dataset
        A cube (``results/cubes/{scenario}/{track}.nc``, :func:`lunarnav.io.netcdf.open_product`).
    histories : int array-like
        History indices (any, also beyond those stored in the cube).

    Returns
    -------
    Replay
    """
    sc, track = _source(cube)
    return _replay(sc, track, histories)


def _source(cube):
    sc = _scenario.scenario_from_resolved(scenario_of(cube))
    return sc, _scenario.scenario_track(sc, cube.attrs["lunarnav_track"])


def _replay(sc, track, histories):
    histories = np.atleast_1d(np.asarray(histories, dtype=np.int64))
    errors = _imu.sample_errors(sc.imu, sc.seed, histories)
    noise = _imu.sample_noise(sc.imu, sc.seed, histories, track.t.size - 1, track.dt)
    dtheta, dv = _imu.corrupt(track.dtheta_b, track.dv_b, errors, noise, track.dt)
    return Replay(track, sc.imu, sc.seed, sc.vertical, errors, noise, dtheta, dv)


def increments(cube):
    """A source of archived histories' IMU data for a streaming consumer (e.g. the aided Monte Carlo).

    The cube's configuration and truth track are resolved once; each call then rebuilds
    only the asked histories, bit for bit as :func:`replay` does.

    Parameters
    ----------
    cube : xarray.Dataset
        As for :func:`replay`.

    Returns
    -------
    callable
        ``increments(histories) -> (errors, dtheta, dv)``: the ``ImuErrors`` and the corrupted
        increments (n_hist, n_time - 1, 3) [rad, m/s] of :class:`Replay`; the form
        ``lunarnav.aiding.montecarlo.montecarlo(..., increments=...)`` takes.
    """
    sc, track = _source(cube)

    def draw(histories):
        r = _replay(sc, track, histories)
        return r.errors, r.dtheta, r.dv

    return draw

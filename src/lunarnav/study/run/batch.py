"""Rule ``propagate``: one batch of Monte Carlo histories propagated and archived.

:func:`propagate_batch` propagates a batch of histories ``chunk`` at a time with
:func:`lunarnav.core.strapdown.propagate_stored` (every history is bit-identical whatever the
chunking): the compiled kernel writes only the errors at the stored time step and folds every
full-rate sample into each history's statistics (those of
:func:`lunarnav.core.error_statistics.history_statistics`, bit for bit), so no full-rate array
is ever made. Memory: the batch at the stored step.
:func:`write_batch` archives it (:func:`lunarnav.io.archive.write_batch`).
"""

from __future__ import annotations

import numpy as np

from lunarnav.core import imu as _imu
from lunarnav.core import strapdown as _strapdown
from lunarnav.core.errors import fail
from lunarnav.core.navigation_errors import checkpoint_times, error_frame
from lunarnav.io import archive as _archive
from lunarnav.io import products as _products
from lunarnav.io import storage as _storage
from lunarnav.io.storage import ERROR_VARIABLE_NAMES, FULL_RATE_CHUNK
from lunarnav.study import scenario as _scen

__all__ = ["batch_storage", "propagate_batch", "write_batch"]


def batch_storage(params):
    """The storage settings of a batch (:class:`lunarnav.io.storage.Storage`) from its params."""
    spec, t = _scen.spec_from_params(params)
    duration = float(t[-1] - t[0])
    return _storage.resolve_storage(params["archive"], "params.archive", float(params["rate_hz"]), duration)


def write_batch(
    params,
    first,
    stop,
    path,
    truth_path=None,
    store=None,
    n_threads=1,
    chunk=_storage.FULL_RATE_CHUNK,
    progress=None,
    track=None,
):
    """Rule ``propagate``: histories ``first .. stop-1`` propagated and archived to ``path``.

    Parameters
    ----------
    params : Mapping
        :func:`lunarnav.study.scenario.propagate_params`.
    first, stop : int
        The half-open range of global history indices (``0 <= first < stop``).
    path : str or Path
    truth_path : str or Path or None
        The track's truth file, checked against the truth rebuilt here (None: not checked).
    store : lunarnav.io.storage.Storage or None
        Storage settings (None: the params' ``archive``).
    n_threads : int
    chunk : int
        Histories propagated at once at the full rate (the memory bound; no result changes).
    progress : lunarnav.study.progress.Progress or None
    track : lunarnav.core.tracks.Track or None
        The truth, if already built from the same params.

    Returns
    -------
    dict
        The worst archived error per stored variable (:func:`lunarnav.io.archive.write_batch`).
    """
    first, stop = int(first), int(stop)
    if not 0 <= first < stop:
        fail("batch", f"must have 0 <= first < stop, got {first}-{stop}")
    if track is None:
        track = _scen.track_from_params(params)
    if truth_path is not None:
        _products.check_truth_file(truth_path, track)
    store = batch_storage(params) if store is None else store
    result = propagate_batch(
        track,
        _imu.resolve_imu(params["imu"]),
        int(params["seed"]),
        np.arange(first, stop, dtype=np.int64),
        params["vertical"],
        _storage.store_stride(store, float(params["rate_hz"])),
        checkpoint_times(track.t),
        store.variables,
        chunk=chunk,
        n_threads=int(n_threads),
        progress=progress,
        initial=_scen.initial_from_params(params),
    )
    return _archive.write_batch(result, path, store, params["epoch"], frame=error_frame(track))


def _concat(parts):
    return {k: np.concatenate([p[k] for p in parts], axis=0) for k in parts[0]}


def propagate_batch(
    track,
    model,
    master_seed,
    histories,
    vertical,
    stride,
    checkpoints,
    variables,
    chunk=FULL_RATE_CHUNK,
    n_threads=1,
    progress=None,
    dtype="float64",
    initial=None,
):
    """Propagate a batch of histories in chunks; keep the stored errors and full-rate statistics.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    model : lunarnav.core.imu.ImuModel
    master_seed : int
    histories : int array-like (n_hist,)
    vertical : {"surface", "free"}
    stride : int
        IMU samples per stored sample (:func:`lunarnav.io.storage.store_stride`); the grid
        must hold a whole number of strides (the last sample is stored).
    checkpoints : sequence of float [s]
        Times of the per-history checkpoint values (:func:`lunarnav.core.navigation_errors.checkpoint_times`).
    variables : sequence of str
        Stored error variables (statistics are computed for all of
        :data:`lunarnav.io.storage.ERROR_VARIABLE_NAMES`).
    chunk : int
        Histories propagated at once (between two progress calls; no full-rate memory is
        held, whatever the chunk).
    n_threads : int
    progress : callable or None
        ``progress(done)`` after every chunk (e.g. a :class:`lunarnav.study.progress.Progress`;
        :func:`lunarnav.study.progress.chunk_histories` sizes ``chunk`` for it).
    dtype : {"float64", "float32"}
        dtype the kernel writes the stored errors in (a cast that rounds to nearest, as
        numpy's ``astype``).
    initial : lunarnav.core.initial_knowledge.InitialKnowledge or None
        The scenario's initial navigation knowledge (:func:`lunarnav.core.strapdown.propagate`).

    Returns
    -------
    lunarnav.core.strapdown.StoredPropagation
    """
    histories = np.atleast_1d(np.asarray(histories, dtype=np.int64))
    n_time = track.t.size
    stride = int(stride)
    if stride < 1 or (n_time - 1) % stride:
        raise ValueError(
            f"stored step: {stride} IMU samples do not divide the {n_time - 1} intervals of the run"
        )
    stored = np.arange(0, n_time, stride)
    stats, sampled = {v: [] for v in ERROR_VARIABLE_NAMES}, []
    kept = {v: np.empty((histories.size, stored.size, 3), dtype=dtype) for v in variables}
    chunk = max(1, int(chunk))
    for a in range(0, histories.size, chunk):
        sl = slice(a, min(a + chunk, histories.size))
        prop = _strapdown.propagate_stored(
            track,
            model,
            master_seed,
            histories[sl],
            vertical=vertical,
            stride=stride,
            checkpoints=checkpoints,
            variables=tuple(variables),
            dtype=dtype,
            n_threads=n_threads,
            out={v: kept[v][sl] for v in variables},
            initial=initial,
        )
        for v in ERROR_VARIABLE_NAMES:
            stats[v].append(prop.stats[v])
        sampled.append(prop.errors_sampled)
        del prop
        if progress is not None:
            progress(sl.stop)
    errors = (
        sampled[0]
        if len(sampled) == 1
        else type(sampled[0])(
            **{
                f: np.concatenate([getattr(s, f) for s in sampled], axis=0)
                for f in sampled[0].__dataclass_fields__
            }
        )
    )
    return _strapdown.StoredPropagation(
        history=histories,
        t=np.asarray(track.t, dtype=float),
        stored_index=stored,
        errors=kept,
        stats={v: _concat(s) for v, s in stats.items()},
        checkpoints=[float(c) for c in checkpoints],
        errors_sampled=errors,
        vertical=vertical,
    )

"""Batched strapdown inertial navigation on the rotating Moon (Monte Carlo engine).

The mechanization integrates corrupted angle and velocity increments in the
Moon-centred inertial frame ``i``, starting from the true initial state (with the
sampled initial attitude error, and the scenario's initial navigation error where one is
configured: :mod:`lunarnav.core.initial_knowledge`). For every step ``k -> k+1`` of uniform length ``dt``::

    C[k+1] = C[k] @ exp([dtheta~[k] x])                        (exact rotation-vector update)
    dv_i   = C[k] @ dv~[k]                                     (increment resolved in i)
    r_p    = r[k] + dt v[k] + dt/2 (dv_i + dt g(r[k]))         (predictor for gravity)
    v[k+1] = v[k] + dv_i + dt/2 (g(r[k]) + g(r_p))             (trapezoidal gravity)
    r[k+1] = r[k] + dt/2 (v[k] + v[k+1])

with point-mass gravity ``g`` at the *navigated* position. The increments are the
track's exact ones (:mod:`lunarnav.core.tracks`) corrupted by :func:`lunarnav.core.imu.corrupt`,
so a perfect IMU reproduces the truth to the truncation error of the trapezoidal
gravity/position terms: 0.23 mm after 6 h on the paper's tracks (the test bounds it at
1 mm; docs/physics.md#perfect-imu).

Vertical channel
----------------
``"surface"`` (default, as the paper suggests: the rover is known to be on the
surface): after every step the navigated position is projected radially onto the
sphere of the track's radius ``R + h`` and the radial component of the
Moon-relative velocity ``v - w_im x r`` (along the navigated up) is removed. The
remaining horizontal channels are Schuler-tuned (period ``2 pi sqrt(R/g)`` =
108.3 min on the Moon).

On a track draped on terrain (a :class:`lunarnav.core.tracks.Relief`) the rover is on the
ground, not on a sphere: after every step the navigated position is held to the ground under
the truth, linearised there (:func:`lunarnav.core._mechanization.ground`). With ``p`` the true
position at the step's end, ``u = p / |p|``, ``n`` the ground's unit normal there
(:func:`lunarnav.core.tracks.ground_normal`) and ``G = u - n / (n . u)`` the ground's gradient
(horizontal, metres of height per metre), the hold surface is ``|r| - G . r = |p|``: the sphere
through ``p`` tilted by the slope, a height above ``|p|`` of ``G`` times the horizontal offset,
which is the DEM's height ``h(x + dx) = h(x) + grad h . dx`` to first order (heights are radial
on a DEM, so the sphere's own curvature is kept: on flat ground, ``n = u``, this is the sphere
hold of radius ``|p|``). The position is scaled radially onto it, ``r <- s r`` with
``s = |p| / (|r| - G . r)`` (``s = 1`` exactly at ``r = p``, so a perfect IMU stays on the
truth), and the Moon-relative velocity loses its component along the surface's normal at the
new ``r``, ``r / |r| - G`` (the truth's velocity is tangent to the ground). What it leaves out
is the relief's curvature: under a horizontal error ``d`` the DEM departs from the hold
surface by ``d^T K d / 2``, ``K`` the Hessian of the smoothed height (along the path
``h'' / k^2``, ``k`` metres of path per radian; the smoothing over the finest cell, >= 40 m,
bounds it). On the traverse at Connecting Ridge (docs/physics.md, the traverse preset; 40-m
smoothing) ``max |h''/k^2| = 1.0e-3 /m`` (rms 4.0e-4 /m) and the cross slope's rate along the
path up to 1.2e-3 /m, so 0.05 m at 10 m of horizontal error and 5 m at 100 m; at the paper
IMU's kilometres the held height is the ground's tangent extrapolated, not the DEM under the
navigated point (docs/physics.md#surface-mode-terrain). The core layer knows no DEM: the
truth and its ground normal are all it reads.

``"free"``: pure free inertial. The vertical channel is unstable: a height error
``dh`` feeds back through the gravity gradient ``2 g / R`` so errors grow like
``cosh(sqrt(2 g / R) t)``, time constant ``sqrt(R / 2g)`` = 731 s (about 12 min)
on the Moon. Over 6 h that is a factor of ``e^29.5`` (numerically meaningless:
float64 rounding alone grows past kilometres), so free mode is for short runs.

Engines
-------
``"numba"`` compiles the loop over time of one history (``cache=True``, ``nogil``) and
runs the histories on a pool of threads; it corrupts the increments on the fly and draws
the white noise (ARW, VRW) of each history inside the loop from the history's own
streams (numba's port of numpy's ziggurat gives exactly the numbers of
:func:`lunarnav.core.imu.sample_noise`; the propagated errors agree with those of the noise
arrays to rounding, tested), so no noise array is held in memory. The kernel keeps each
history's state in registers and emits, in one pass, only what is kept: every
``stride``-th sample's errors (in the archive's dtype) and the full-rate statistics
(:func:`propagate_stored`; a propagation job holds no full-rate array). :func:`propagate`
is the same kernel with ``stride = 1``. Histories stay the outer dimension (one per kernel
call): interleaving several per step, the layout that SIMD lanes across histories would
need, did not raise the rate (within 5 %, or lower; ``benchmarks/lanes.py``).
``"numpy"`` is the pure-numpy reference, vectorised over histories and looping over
time in Python. They agree to rounding (tested). numba is a hard dependency, so
``"numba"`` is the default; there is no fallback.
"""

import dataclasses
import math
import mmap
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from lunarnav.core import guard as _guard
from lunarnav.core import imu as _imu
from lunarnav.core._strapdown_kernel import strapdown_history
from lunarnav.core.constants import GM_MOON, OMEGA_MOON, VERTICAL_MODES
from lunarnav.core.frames import rotvec_to_dcm
from lunarnav.core.gravity import gravity_i
from lunarnav.core.initial_knowledge import sample_initial_errors
from lunarnav.core.navigation_errors import ERROR_VARIABLES, C_ni_along, checkpoint_index, enu_errors
from lunarnav.core.tracks import ground_normal

__all__ = [
    "Propagation",
    "StoredPropagation",
    "propagate",
    "propagate_stored",
    "propagate_errors",
    "output_buffers",
    "history_maxima",
    "initial_attitude",
    "VERTICAL_MODES",
    "ENGINES",
    "ERROR_VARIABLES",
    "STORED_DTYPES",
]

ENGINES = ("numba", "numpy")
#: dtypes the kernel writes stored samples in (the cast rounds to nearest, as numpy's astype).
STORED_DTYPES = ("float64", "float32")


@dataclass(frozen=True)
class Propagation:
    """Errors of a batch of Monte Carlo histories along one track.

    Attributes
    ----------
    history : int array (n_hist,)
        Global history indices (the seeding key).
    t : array (n_time,) [s]
    position_error : array (n_hist, n_time, 3) [m], ENU at the true position.
    velocity_error : array (n_hist, n_time, 3) [m/s], of the Moon-relative velocity.
    attitude_error : array (n_hist, n_time, 3) [rad], ENU components.
    errors : lunarnav.core.imu.ImuErrors
        The sampled constant error parameters of these histories.
    vertical : str
    """

    history: np.ndarray
    t: np.ndarray
    position_error: np.ndarray
    velocity_error: np.ndarray
    attitude_error: np.ndarray
    errors: object
    vertical: str


@dataclass(frozen=True)
class StoredPropagation:
    """Stored samples and full-rate statistics of a batch of histories (:func:`propagate_stored`,
    :func:`lunarnav.study.run.batch.propagate_batch`).

    Attributes
    ----------
    history : int array (n_hist,)
    t : array (n_time,) [s]
        Full-rate time grid.
    stored_index : int array (n_stored,)
        Indices into ``t`` of the stored samples, ``0, stride, 2 stride, ...``.
    errors : dict name -> array (n_hist, n_stored, 3)
        The stored variables at ``t[stored_index]`` (SI, error frame), in the requested dtype.
    stats : dict name -> dict
        For every one of :data:`ERROR_VARIABLES`, the full-rate statistics of
        :func:`lunarnav.core.navigation_errors.history_statistics`, bit for bit.
    checkpoints : list of float [s]
        Times of the per-history checkpoint values in ``stats``.
    errors_sampled : lunarnav.core.imu.ImuErrors
    vertical : str
    """

    history: np.ndarray
    t: np.ndarray
    stored_index: np.ndarray
    errors: dict
    stats: dict
    checkpoints: list
    errors_sampled: object
    vertical: str


class _Sinks:
    """What the kernel emits for ``n_hist`` histories (see ``_strapdown_kernel.strapdown_history``).

    ``out``: three arrays (n_hist, n_stored, 3) (no rows for a variable not stored);
    ``stat_i`` (n_hist, 3, 4) int64 and ``stat_f`` (n_hist, 3, 6): running first maxima;
    ``at_check`` (n_hist, 3, n_checks, 3); ``last`` (n_hist, 3, 3): the final errors.
    """

    def __init__(self, n_hist, n_time, stride, check_idx, out):
        self.stride = int(stride)
        self.n_stored = len(range(0, n_time, self.stride))
        self.check_idx = np.ascontiguousarray(check_idx, dtype=np.int64)
        self.out = list(out)
        self.stat_i = np.zeros((n_hist, 3, 4), dtype=np.int64)
        self.stat_f = np.zeros((n_hist, 3, 6))
        self.at_check = np.zeros((n_hist, 3, self.check_idx.size, 3))
        self.last = np.zeros((n_hist, 3, 3))

    def part(self, sl):
        p = object.__new__(_Sinks)
        p.stride, p.n_stored, p.check_idx = self.stride, self.n_stored, self.check_idx
        p.out = [o[sl] for o in self.out]
        p.stat_i, p.stat_f, p.at_check, p.last = (
            self.stat_i[sl],
            self.stat_f[sl],
            self.at_check[sl],
            self.last[sl],
        )
        return p

    def args(self, i):
        """The kernel's trailing arguments for history ``i``."""
        o = self.out
        return (
            self.stride,
            self.check_idx,
            o[0][i],
            o[1][i],
            o[2][i],
            self.stat_i[i],
            self.stat_f[i],
            self.at_check[i],
            self.last[i],
        )

    def statistics(self, t):
        """name -> the dict of :func:`lunarnav.core.navigation_errors.history_statistics`."""
        t = np.asarray(t, dtype=float)
        return {
            name: {
                "max_abs": self.stat_f[:, v, :3].copy(),
                "time_of_max": t[self.stat_i[:, v, :3]],
                "horizontal_max": self.stat_f[:, v, 3].copy(),
                "horizontal_time_of_max": t[self.stat_i[:, v, 3]],
                "at_checkpoint": self.at_check[:, v].copy(),
            }
            for v, name in enumerate(ERROR_VARIABLES)
        }


def _check(vertical, engine):
    if vertical not in VERTICAL_MODES:
        raise ValueError(f"vertical: must be one of {', '.join(VERTICAL_MODES)}, got {vertical!r}")
    if engine not in ENGINES:
        raise ValueError(f"engine: must be one of {', '.join(ENGINES)}, got {engine!r}")


def initial_attitude(track, errors):
    """Navigated initial body-to-inertial DCMs, (n_hist, 3, 3).

    ``C_nav = exp(-[psi_i x]) C_true`` with ``psi_i = C_ib[0] psi_b``, ``psi_b`` the
    sampled initial attitude error (body axes, rad).
    """
    psi_i = np.einsum("ij,hj->hi", track.C_ib[0], errors.initial_attitude)
    return rotvec_to_dcm(-psi_i) @ track.C_ib[0]


def propagate(
    track,
    model,
    master_seed,
    histories,
    vertical="surface",
    engine="numba",
    n_threads=None,
    block=32,
    out=None,
    initial=None,
):
    """Propagate Monte Carlo histories of IMU errors along a track.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
        Truth on a uniform grid of ``n_time`` samples (``n_time - 1`` IMU intervals).
    model : lunarnav.core.imu.ImuModel or str or mapping
        IMU error model (1-sigma values), or anything :func:`lunarnav.core.imu.resolve_imu` takes.
    master_seed : int
        Master seed of the study.
    histories : int array-like (n_hist,)
        Global history indices; history ``k`` is bit-identical in any batch.
    vertical : {"surface", "free"}
    engine : {"numba", "numpy"}
    n_threads : int or None
        Threads for noise generation and the numba kernel (None: all cores).
    block : int
        Histories whose Gauss-Markov noise (if enabled) is drawn and propagated at once
        (numba engine); it bounds that memory (block x n_time x 3 x 8 bytes per stream)
        and changes no result.
    out : sequence of three float64 arrays (n_hist, n_time, 3), or None
        C-contiguous buffers filled with the position, velocity and attitude
        errors (the returned :class:`Propagation` holds them), so that a caller propagating
        chunk after chunk reuses memory instead of faulting in fresh pages each time
        (:func:`output_buffers`). None: fresh arrays.
    initial : lunarnav.core.initial_knowledge.InitialKnowledge or mapping or None
        1-sigma initial navigation errors (the scenario's ``initial:`` block, SI); each
        history's error is drawn from its own stream and added to the navigated start
        (:func:`lunarnav.core.initial_knowledge.sample_initial_errors`). None or all zero:
        the true start, bit for bit as without it.

    Returns
    -------
    Propagation

    Raises
    ------
    lunarnav.core.guard.NonFiniteError
        If a history's state turns NaN or Inf (one line: track, history, time).
    """
    _check(vertical, engine)
    _guard.warn_free_vertical(float(track.t[-1] - track.t[0]), vertical)
    model = _imu.resolve_imu(model)
    histories = np.atleast_1d(np.asarray(histories, dtype=np.int64))
    n_steps = track.t.size - 1
    dt = float(track.dt)
    errors = _imu.sample_errors(model, master_seed, histories)
    start = sample_initial_errors(track, initial, master_seed, histories, vertical)
    if out is not None:
        out = list(out)
        shape = (histories.size, track.t.size, 3)
        if len(out) != 3 or any(
            o.shape != shape or o.dtype != np.float64 or not o.flags.c_contiguous for o in out
        ):
            raise ValueError(f"out: three C-contiguous float64 arrays of shape {shape} are needed")
    if engine == "numpy":
        noise = _imu.sample_noise(model, master_seed, histories, n_steps, dt, n_threads=n_threads)
        res = propagate_errors(track, errors, noise, vertical, engine, n_threads, start)  # guarded there
        if out is None:
            return res
        for o, x in zip(out, (res.position_error, res.velocity_error, res.attitude_error)):
            o[...] = x
        return dataclasses.replace(res, position_error=out[0], velocity_error=out[1], attitude_error=out[2])
    out = output_buffers(histories.size, track.t.size) if out is None else out
    sinks = _Sinks(histories.size, track.t.size, 1, np.zeros(0, dtype=np.int64), out)
    _drive(track, model, master_seed, histories, errors, vertical, n_threads, block, sinks, start)
    _guard.check_histories(out, track.t, histories, track.spec.name)
    return Propagation(histories, track.t, *out, errors=errors, vertical=vertical)


def propagate_stored(
    track,
    model,
    master_seed,
    histories,
    vertical="surface",
    stride=1,
    checkpoints=(),
    variables=ERROR_VARIABLES,
    dtype="float64",
    n_threads=None,
    block=32,
    out=None,
    initial=None,
):
    """Propagate histories keeping only stored samples and full-rate statistics (one pass).

    The compiled kernel keeps each history's state in registers and writes only every
    ``stride``-th sample's errors (in ``dtype``), while it folds every sample into the
    full-rate statistics: no full-rate array exists. The stored samples are those of
    :func:`propagate` at ``t[::stride]`` bit for bit (cast to ``dtype`` as numpy's ``astype``
    would), and the statistics those of
    :func:`lunarnav.core.navigation_errors.history_statistics` of the full-rate errors, bit for
    bit (tested). Memory: the stored samples, 9 numbers per stored sample and history.

    Parameters
    ----------
    track, model, master_seed, histories, vertical, n_threads, block, initial : see
        :func:`propagate`.
    stride : int
        IMU samples per stored sample (>= 1; 1 stores the full rate). Samples
        ``0, stride, 2 stride, ...`` up to the last one are stored (the last sample of the
        run only if ``stride`` divides the number of intervals).
    checkpoints : sequence of float [s]
        Times of the checkpoint values (nearest sample,
        :func:`lunarnav.core.navigation_errors.checkpoint_index`).
    variables : sequence of str
        Stored variables, of :data:`ERROR_VARIABLES` (statistics are made for all).
    dtype : {"float64", "float32"}
        dtype of the stored samples.
    out : dict name -> array (n_hist, n_stored, 3) of ``dtype``, or None
        C-contiguous buffers for the stored variables (None: fresh arrays).

    Returns
    -------
    StoredPropagation

    Raises
    ------
    ValueError
        For a stride below 1, an unknown variable or dtype, or ``out`` of the wrong shape.
    lunarnav.core.guard.NonFiniteError
        If a history's state turns NaN or Inf (one line: track, history, time).
    """
    _check(vertical, "numba")
    stride = int(stride)
    if stride < 1:
        raise ValueError(f"stride: must be an integer >= 1 IMU samples, got {stride}")
    bad = [v for v in variables if v not in ERROR_VARIABLES]
    if bad:
        raise ValueError(f"variables: must be of {', '.join(ERROR_VARIABLES)}, got {', '.join(bad)}")
    if str(np.dtype(dtype)) not in STORED_DTYPES:
        raise ValueError(f"dtype: must be one of {', '.join(STORED_DTYPES)}, got {dtype!r}")
    dtype = np.dtype(dtype)
    _guard.warn_free_vertical(float(track.t[-1] - track.t[0]), vertical)
    model = _imu.resolve_imu(model)
    histories = np.atleast_1d(np.asarray(histories, dtype=np.int64))
    n_time = track.t.size
    stored = np.arange(0, n_time, stride)
    shape = (histories.size, stored.size, 3)
    out = {} if out is None else dict(out)
    for v in variables:
        o = out.get(v)
        if o is None:
            out[v] = _empty(shape, dtype)
        elif o.shape != shape or o.dtype != dtype or not o.flags.c_contiguous:
            raise ValueError(f"out: {v} must be a C-contiguous {dtype} array of shape {shape}")
    arrays = [out[v] if v in variables else np.zeros((histories.size, 0, 3), dtype) for v in ERROR_VARIABLES]
    errors = _imu.sample_errors(model, master_seed, histories)
    start = sample_initial_errors(track, initial, master_seed, histories, vertical)
    sinks = _Sinks(histories.size, n_time, stride, checkpoint_index(track.t, checkpoints), arrays)
    _drive(track, model, master_seed, histories, errors, vertical, n_threads, block, sinks, start)
    if not np.isfinite(sinks.last).all():
        bad = np.flatnonzero(~np.isfinite(sinks.last).reshape(histories.size, -1).all(axis=1))
        _locate_fault(
            track,
            model,
            master_seed,
            histories[bad],
            _take(errors, bad),
            float(track.dt),
            vertical,
            _take_start(start, bad),
        )
    return StoredPropagation(
        history=histories,
        t=track.t,
        stored_index=stored,
        errors={v: out[v] for v in variables},
        stats=sinks.statistics(track.t),
        checkpoints=[float(c) for c in checkpoints],
        errors_sampled=errors,
        vertical=vertical,
    )


def _drive(track, model, master_seed, histories, errors, vertical, n_threads, block, sinks, start=None):
    """Run the compiled kernel over all histories into ``sinks`` (numba engine of both entries).

    The white noise (ARW, VRW) of each history is drawn inside the kernel from the history's
    own streams (the numbers of imu.sample_noise), so it never sits in memory. Gauss-Markov
    noise, where enabled, comes from imu.sample_noise in blocks of ``block`` histories.
    ``start``: the histories' initial navigation errors (``sample_initial_errors``) or None.
    """
    n_steps = track.t.size - 1
    dt = float(track.dt)
    truth = _truth(track)
    gm_model = dataclasses.replace(model, gyro_arw=0.0, accel_vrw=0.0)
    has_gm = model.gyro_bias_instability > 0 or model.accel_bias_instability > 0
    step = block if has_gm else max(histories.size, 1)
    for a in range(0, histories.size, step):
        sl = slice(a, min(a + step, histories.size))
        part = _take(errors, sl)
        noise = (
            _imu.sample_noise(
                gm_model, master_seed, histories[sl], n_steps, dt, n_threads=n_threads, errors=part
            )
            if has_gm
            else None
        )
        try:
            _propagate_numba(
                track,
                part,
                noise,
                dt,
                vertical,
                n_threads,
                sinks.part(sl),
                truth,
                draw=(model, int(master_seed)),
                start=_take_start(start, sl),
            )
        except ZeroDivisionError:
            # The compiled kernel stops at a division by zero (an overflowed state); the numpy
            # reference of the same histories says which history and from when.
            _locate_fault(
                track, model, master_seed, histories[sl], part, dt, vertical, _take_start(start, sl)
            )


def _locate_fault(track, model, master_seed, histories, errors, dt, vertical, start=None):
    """Raise the guard's NonFiniteError for a block whose compiled propagation failed."""
    noise = _imu.sample_noise(model, master_seed, histories, track.t.size - 1, dt, n_threads=1, errors=errors)
    with np.errstate(all="ignore"):
        out = _propagate_numpy(track, errors, noise, dt, vertical, start)
    _guard.check_histories(out, track.t, histories, track.spec.name)
    raise _guard.NonFiniteError(
        f"track {track.spec.name}, histories {int(histories[0])}..{int(histories[-1])}: the compiled "
        "strapdown kernel divided by zero or ended non-finite (a state overflowed); nothing written"
    )


def output_buffers(n_hist, n_time):
    """Three uninitialised ``(n_hist, n_time, 3)`` float64 arrays for :func:`propagate`'s ``out``."""
    return [_empty((int(n_hist), int(n_time), 3)) for _ in range(3)]


def _empty(shape, dtype=np.float64):
    """An uninitialised array (float64 unless told); large ones on plain anonymous memory.

    numpy advises transparent huge pages for large arrays; where the kernel then compacts
    memory on the first touch (THP defrag "madvise", as on this project's machines),
    touching 1.5 GB of fresh output took 4.4 s instead of 0.6 s. Plain ``mmap`` memory
    (4-KiB pages, zero-filled on first touch) avoids that stall; the mapping lives as long
    as the array.
    """
    dtype = np.dtype(dtype)
    n = int(np.prod(shape))
    if n * dtype.itemsize < (64 << 20):
        return np.empty(shape, dtype)
    buf = mmap.mmap(-1, max(n * dtype.itemsize, 1))
    return np.frombuffer(buf, dtype=dtype, count=n).reshape(shape)


def _take_start(start, sl):
    """The initial navigation errors of a slice of histories (None stays None)."""
    return None if start is None else tuple(x[sl] for x in start)


def _initial_state(track, errors, start):
    """Navigated initial position, velocity (n, 3) and C_ib (n, 3, 3) of the histories.

    The truth's (and :func:`initial_attitude`) when ``start`` is None; else
    ``r_true + dr_i``, ``v_true + dv_i`` and ``exp(-[psi_i x]) C_nav`` with ``start =
    (dr_i, dv_i, psi_i)`` (:func:`lunarnav.core.initial_knowledge.sample_initial_errors`).
    """
    n = errors.history.size
    r0 = np.repeat(track.r_i[:1], n, axis=0)
    v0 = np.repeat(track.v_i[:1], n, axis=0)
    C0 = initial_attitude(track, errors)
    if start is not None:
        dr, dv, psi = start
        r0, v0, C0 = r0 + dr, v0 + dv, rotvec_to_dcm(-psi) @ C0
    return np.ascontiguousarray(r0), np.ascontiguousarray(v0), np.ascontiguousarray(C0)


def _take(errors, sl):
    """The ImuErrors of a slice of histories."""
    return dataclasses.replace(
        errors, **{f.name: getattr(errors, f.name)[sl] for f in dataclasses.fields(errors)}
    )


def propagate_errors(track, errors, noise, vertical="surface", engine="numba", n_threads=None, start=None):
    """Propagate given (not sampled) IMU errors along a track.

    The lower-level entry of :func:`propagate`, for closed-form tests and for
    users who bring their own error realisations.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    errors : lunarnav.core.imu.ImuErrors
        Constant error parameters of ``n_hist`` histories (SI).
    noise : lunarnav.core.imu.ImuNoise
        Time-varying noise (arrays (n_hist, n_time - 1, 3) or None).
    vertical, engine, n_threads : see :func:`propagate`.
    start : tuple of three arrays (n_hist, 3) or None
        Initial navigation errors ``(dr_i, dv_i, psi_i)`` [m, m/s, rad] added to the true
        start (:func:`lunarnav.core.initial_knowledge.sample_initial_errors`); None: none.

    Returns
    -------
    Propagation
    """
    _check(vertical, engine)
    dt = float(track.dt)
    if engine == "numba":
        try:
            n = errors.history.size
            sinks = _Sinks(n, track.t.size, 1, np.zeros(0, dtype=np.int64), output_buffers(n, track.t.size))
            out = _propagate_numba(track, errors, noise, dt, vertical, n_threads, sinks, start=start)
        except ZeroDivisionError:
            with np.errstate(all="ignore"):
                out = _propagate_numpy(track, errors, noise, dt, vertical, start)
    else:
        out = _propagate_numpy(track, errors, noise, dt, vertical, start)
    _guard.check_histories(out, track.t, np.asarray(errors.history), track.spec.name)
    return Propagation(np.asarray(errors.history), track.t, *out, errors=errors, vertical=vertical)


def _hold_radius(track):
    return float(np.linalg.norm(track.r_i[0]))


def _hold_normal(track, vertical):
    """The ground normal (n_time, 3) a surface-held draped track is held to; None: the sphere."""
    normal = ground_normal(track) if vertical == "surface" else None
    return None if normal is None else np.ascontiguousarray(normal)


def _ground(r, v, p, n):
    """Ground hold (module docstring) of (n_hist, 3) navigated ``r, v`` in place; truth ``p``,
    unit normal ``n`` (3,). The numpy twin of :func:`lunarnav.core._mechanization.ground`."""
    w = np.array([0.0, 0.0, OMEGA_MOON])
    rho = np.linalg.norm(p)
    u = p / rho
    G = u - n / (n @ u)
    nr = np.linalg.norm(r, axis=-1, keepdims=True)
    m = r / nr - G
    r *= rho / (nr - r @ G[:, None])
    v_rel = v - np.cross(w, r)
    v_rel -= np.sum(v_rel * m, axis=-1, keepdims=True) / np.sum(m * m, axis=-1, keepdims=True) * m
    v[...] = v_rel + np.cross(w, r)


def _surface(r, v, radius):
    """Surface constraint on (n, 3) navigated inertial position and velocity (in place)."""
    w = np.array([0.0, 0.0, OMEGA_MOON])
    nr = np.linalg.norm(r, axis=-1, keepdims=True)
    u = r / nr
    r *= radius / nr
    v_rel = v - np.cross(w, r)
    v_rel -= np.sum(v_rel * u, axis=-1, keepdims=True) * u
    v[...] = v_rel + np.cross(w, r)


def _propagate_numpy(track, errors, noise, dt, vertical, start=None):
    """Pure-numpy reference: vectorised over histories, Python loop over time."""
    n_hist = errors.history.size
    n_time = track.t.size
    dth, dvm = _imu.corrupt(track.dtheta_b, track.dv_b, errors, noise, dt)
    radius = _hold_radius(track)
    normal = _hold_normal(track, vertical)
    r, v, C = _initial_state(track, errors, start)
    r, v = r.copy(), v.copy()
    R_hist = np.empty((n_hist, n_time, 3))
    V_hist = np.empty((n_hist, n_time, 3))
    C_hist = np.empty((n_hist, n_time, 3, 3))
    R_hist[:, 0], V_hist[:, 0], C_hist[:, 0] = r, v, C
    g = gravity_i(r)
    for k in range(n_time - 1):
        dv_i = np.einsum("hij,hj->hi", C, dvm[:, k])
        C = C @ rotvec_to_dcm(dth[:, k])
        r_p = r + dt * v + 0.5 * dt * (dv_i + dt * g)
        g_p = gravity_i(r_p)
        v_new = v + dv_i + 0.5 * dt * (g + g_p)
        r = r + 0.5 * dt * (v + v_new)
        v = v_new
        if normal is not None:
            _ground(r, v, track.r_i[k + 1], normal[k + 1])
        elif vertical == "surface":
            _surface(r, v, radius)
        g = gravity_i(r)
        R_hist[:, k + 1], V_hist[:, k + 1], C_hist[:, k + 1] = r, v, C
    return enu_errors(track, R_hist, V_hist, C_hist)


# --------------------------------------------------------------------------- numba
def _truth(track):
    """Contiguous truth arrays the kernel reads (computed once per propagation)."""
    c = np.ascontiguousarray
    return (c(track.dtheta_b), c(track.dv_b), c(track.r_i), c(track.v_i), c(track.C_ib), c(C_ni_along(track)))


def _propagate_numba(track, errors, noise, dt, vertical, n_threads, sinks, truth=None, draw=None, start=None):
    """Run the compiled kernel for every history into ``sinks``, on ``n_threads`` threads.

    ``noise`` (ImuNoise or None) supplies arrays; white noise absent from it is drawn in
    the kernel when ``draw = (model, master_seed)`` is given; ``start``: initial navigation
    errors (or None, the true start). Returns ``sinks.out``.
    """
    kernel = strapdown_history
    n_hist = errors.history.size
    T_g = np.ascontiguousarray(_imu.gyro_error_matrix(errors))
    T_a = np.ascontiguousarray(_imu.accel_error_matrix(errors))
    d_g = np.ascontiguousarray(errors.gyro_bias, dtype=np.float64)
    b_a = np.ascontiguousarray(errors.accel_bias, dtype=np.float64)
    r0, v0, C0 = _initial_state(track, errors, start)
    truth = _truth(track) if truth is None else truth
    empty = np.zeros((0, 3))

    def arr(name, i):
        x = None if noise is None else getattr(noise, name)
        return empty if x is None else np.ascontiguousarray(x[i], dtype=np.float64)

    radius = _hold_radius(track)
    normal = _hold_normal(track, vertical)
    ground = () if normal is None else (normal,)  # omitted: the sphere's compiled kernel
    model, seed = draw if draw is not None else (None, None)
    s_g = model.gyro_arw * math.sqrt(dt) if model is not None else 0.0  # as imu.sample_noise scales
    s_a = model.accel_vrw * math.sqrt(dt) if model is not None else 0.0

    def gen(i, stream, scale):
        if scale > 0.0:
            return _imu.generator(seed, int(errors.history[i]), stream)
        return _UNUSED_GENERATOR

    def one(i):
        kernel(
            *truth,
            T_g[i],
            d_g[i],
            T_a[i],
            b_a[i],
            arr("gyro_white", i),
            arr("accel_white", i),
            gen(i, _imu.STREAM_GYRO_WHITE, s_g),
            gen(i, _imu.STREAM_ACCEL_WHITE, s_a),
            s_g,
            s_a,
            arr("gyro_gm", i),
            arr("accel_gm", i),
            C0[i],
            r0[i],
            v0[i],
            dt,
            GM_MOON,
            OMEGA_MOON,
            radius,
            vertical == "surface",
            *sinks.args(i),
            *ground,
        )

    workers = min(n_threads or os.cpu_count() or 1, max(n_hist, 1))
    if workers <= 1:
        for i in range(n_hist):
            one(i)
    else:
        with ThreadPoolExecutor(max_workers=workers) as ex:
            list(ex.map(one, range(n_hist)))
    return sinks.out


#: Placeholder generator for streams that are not drawn (a zero sigma); never used.
_UNUSED_GENERATOR = np.random.Generator(np.random.PCG64(0))


def history_maxima(
    track, model, master_seed, histories, vertical="surface", block=100, n_threads=None, initial=None
):
    """Maximum |position error| over the run of each history, per ENU axis.

    Propagates ``histories`` in blocks of ``block`` keeping only each history's
    full-rate statistics (:func:`propagate_stored`, no stored samples), so any number of
    histories fits in little memory. History ``k``
    is the same history as in :func:`propagate` (same seed streams).

    Parameters
    ----------
    track, model, master_seed, vertical, n_threads, initial : see :func:`propagate`.
    histories : int array-like (n_hist,)
    block : int
        Histories held in memory at once.

    Returns
    -------
    array (n_hist, 3) [m]
        ``max_t |position_error|`` east, north, up.
    """
    histories = np.atleast_1d(np.asarray(histories, dtype=np.int64))
    out = np.empty((histories.size, 3))
    for a in range(0, histories.size, block):
        res = propagate_stored(
            track,
            model,
            master_seed,
            histories[a : a + block],
            vertical=vertical,
            variables=(),
            n_threads=n_threads,
            initial=initial,
        )
        out[a : a + block] = res.stats["position_error"]["max_abs"]
    return out

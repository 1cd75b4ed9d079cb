"""Compiled per-history extrema of error series (numba): one pass over time per history.

The fast twin of the numpy formulas in :func:`lunarnav.core.navigation_errors.history_statistics`
(``argmax`` of ``|err|`` per axis and of the horizontal error along time, the first
maximum winning a tie, as :func:`numpy.argmax`; the horizontal maximum is located on
``e^2 + n^2``, which orders samples as ``hypot(e, n)`` does except where two differ in the
last bit, and its value is ``hypot`` at that sample). A numpy ``argmax`` along the time axis of a
``(n_hist, n_time, 3)`` array walks memory with a stride and costs about as much as the
propagation itself; this walks each history once, in memory order.

:func:`fold_extrema` is the one pass, on running maxima: :func:`error_extrema` folds each
history's whole series through it, and the strapdown kernel
(:mod:`lunarnav.core._strapdown_kernel`) folds its errors through it a cache-resident block of
samples at a time. It is compiled without fast-math, so ``e*e + n*n`` and the comparisons are
exact wherever it is called from. The running maxima live in locals (registers) within a
block and the updates are selects, not branches: folding them into memory sample by sample
inside the mechanization loop made the kernel 25-30 % slower (measured in
``docs/architecture.md``, "The engine's loop").
"""

import math

import numpy as np

from lunarnav.core.jit import njit


@njit(cache=True, nogil=True, fastmath=False)
def fold_extrema(err, m, col, k0, stat_f, stat_i):  # pragma: no cover - compiled
    """Fold samples ``err[:m, col:col + 3]`` (sample indices ``k0 ..``) into running first maxima.

    Parameters
    ----------
    err : float64 array (>= m, >= col + 3)
        Errors (e, n, u) of consecutive samples in columns ``col .. col + 2`` (any unit).
    m, col, k0 : int
        Samples to fold, first column, index of the first sample in the whole series.
    stat_f : float64 array (6,), updated
        ``|e|, |n|, |u|`` maxima, ``e^2 + n^2`` maximum, and ``e, n`` at that maximum
        (start from -1, below any magnitude: the first sample wins).
    stat_i : int64 array (4,), updated
        Sample indices of those four maxima (a later sample wins only if strictly greater).
    """
    m0, m1, m2, mh, eh, nh = stat_f[0], stat_f[1], stat_f[2], stat_f[3], stat_f[4], stat_f[5]
    i0, i1, i2, ih = stat_i[0], stat_i[1], stat_i[2], stat_i[3]
    for j in range(m):
        k = k0 + j
        e = err[j, col]
        n = err[j, col + 1]
        a = abs(e)
        t = a > m0
        i0 = k if t else i0
        m0 = a if t else m0
        a = abs(n)
        t = a > m1
        i1 = k if t else i1
        m1 = a if t else m1
        a = abs(err[j, col + 2])
        t = a > m2
        i2 = k if t else i2
        m2 = a if t else m2
        # the horizontal maximum is found on e^2 + n^2 (monotonic in hypot, no square root
        # per sample); hypot is taken once, at the maximum (:func:`horizontal_value`)
        r = e * e + n * n
        t = r > mh
        ih = k if t else ih
        eh = e if t else eh
        nh = n if t else nh
        mh = r if t else mh
    stat_f[0], stat_f[1], stat_f[2], stat_f[3], stat_f[4], stat_f[5] = m0, m1, m2, mh, eh, nh
    stat_i[0], stat_i[1], stat_i[2], stat_i[3] = i0, i1, i2, ih


@njit(cache=True, nogil=True, fastmath=False)
def horizontal_value(stat_f):  # pragma: no cover - compiled
    """``hypot(e, n)`` at the horizontal maximum of a :func:`fold_extrema` state (exact)."""
    return math.hypot(stat_f[4], stat_f[5])


@njit(cache=True, nogil=True)
def error_extrema(err):  # pragma: no cover - compiled; tested against numpy.argmax
    """Indices of the first maxima along time of |error| per axis and of the horizontal error.

    Parameters
    ----------
    err : float64 array (n_hist, n_time, 3)
        ENU (or grid ENU) errors, any unit; finite.

    Returns
    -------
    i_axis : int64 array (n_hist, 3)
        First index along time of ``max |err[h, :, j]|``.
    i_horizontal : int64 array (n_hist,)
        First index along time of ``max hypot(err[h, :, 0], err[h, :, 1])``.
    horizontal_max : float64 array (n_hist,)
        ``hypot`` at that index.
    """
    n_hist, n_time = err.shape[0], err.shape[1]
    i_axis = np.zeros((n_hist, 3), dtype=np.int64)
    i_h = np.zeros(n_hist, dtype=np.int64)
    h_max = np.empty(n_hist)
    stat_f = np.empty(6)
    stat_i = np.empty(4, dtype=np.int64)
    # the first column and sample typed int64, as the strapdown kernel's (from a literal 0
    # numba compiled fold_extrema a second time, for Literal[int](0))
    zero = np.int64(0)
    for h in range(n_hist):
        stat_f[:] = -1.0
        stat_i[:] = 0
        fold_extrema(err[h], n_time, zero, zero, stat_f, stat_i)
        i_axis[h, 0], i_axis[h, 1], i_axis[h, 2] = stat_i[0], stat_i[1], stat_i[2]
        i_h[h], h_max[h] = stat_i[3], horizontal_value(stat_f)
    return i_axis, i_h, h_max

"""The linearised filter's row of the closed-loop history, on the covariance analysis' gains (numba, inlined).

The ``gains="covariance"`` mode of :func:`lunarnav.aiding.montecarlo.montecarlo`: the
linearised Kalman filter about the reference (true) trajectory. Each history mechanises
its own IMU increments with the strapdown engine's step
(:func:`lunarnav.core._mechanization.advance`), simulates its own measurements and forms
its own innovations at its navigated state (the same observation kernels,
:mod:`lunarnav.aiding.models._observation_kernels`, as the extended Kalman filter of
:mod:`lunarnav.aiding.montecarlo._extended_filter`), and feeds the estimate back -- but the
gain ``K`` of each scalar row is the covariance analysis' (stored with
``store_gains=True``), and the innovation's partial prediction ``h x`` of the sequential
scalar updates uses the covariance analysis' Jacobian ``h`` (at the true state), so ``K``,
``h`` and ``P`` are shared by every history and no covariance is propagated per history.

The extended filter evaluates ``h`` (and so ``K`` and ``P``) at its navigated state, which
differs from the true one by the navigation error ``e``: for a range of length ``rho``
the line of sight turns by ``|e_perp| / rho``, so the two filters' gains differ by a
relative ``O(|e| / rho)`` and their corrections -- the gain times an innovation of size
``O(sigma)`` -- by ``O(sigma |e| / rho)``: second order in the navigation error
(``docs/physics.md#aided-monte-carlo``).

The epoch loop that calls :func:`shared_row` is
:data:`lunarnav.aiding.montecarlo._history.shared_history`, one source with the extended filter's.
Unlike the extended filter's row, :func:`shared_row` is small and inlined into the loop (about
5 s of compile more than calling it; the products are the same either way).
"""

from collections import namedtuple

from lunarnav.aiding.filter import gate as _gate
from lunarnav.aiding.models import _observation_kernels as _obs
from lunarnav.aiding.models.measurements import TYPE_CODES
from lunarnav.aiding.montecarlo import _closed_loop as _loop
from lunarnav.core.jit import njit

__all__ = ["Shared", "shared_row"]

_ZARU = TYPE_CODES["zaru"]

#: The covariance analysis' shared gains: ``gains`` (m, n_state) the gain of every scalar row,
#: ``S`` (m,) its innovation variance (the gate's, :mod:`lunarnav.aiding.filter.gate`), and the
#: output ``res`` (m,) [m or m/s]: the sequential residual of every row (0 for unusable or
#: rejected rows); the epoch's correction is ``sum_rows gains[row] * res[row]`` (what the
#: smoother needs).
Shared = namedtuple("Shared", "gains S res")


@njit(cache=True, inline="always")
def shared_row(
    mi, k, kc, thr, g, z, dth, rows, sensor, dyn, recover, rbook, r, v, C, pr, pC, est, x, no_h, shared
):  # fmt: skip
    """The linearised filter's update on row ``mi`` of sample ``k`` (``kc`` the clone's sample,
    ``thr`` the row's gate threshold and ``g`` its group,
    :func:`lunarnav.aiding.montecarlo._closed_loop.row_admission`): its innovation at the
    navigated state ``r, v, C`` (and cloned pose ``pr, pC``) less the schedule's ``h x``
    (``rows.h_nav``, at the true state), the gate on the analysis' ``S``, ``x += K res`` with the
    shared gain; a re-admitted row is updated with its shared gain (the shared covariance cannot
    be inflated). Returns the row's gate status.

    A ZARU row's innovation is measured minus predicted
    (:func:`lunarnav.aiding.montecarlo._closed_loop.zaru_innovation`), the sign of its row."""
    gains, S, res = shared.gains, shared.S, shared.res
    ty, idx, val, h_nav = rows.mtype[mi], rows.idx[mi], rows.val[mi], rows.h_nav[mi]
    if ty == _ZARU:
        # measured minus predicted: the compensated gyro output less the Moon's rate
        res[mi] = _loop.zaru_residual(
            z[mi], dth, est, sensor.Mg, sensor.gm_off, r, v, C, rows.r_src[mi], rows.v_src[mi], dyn.dt, no_h,
            h_nav, x, idx, val,
        )  # fmt: skip
        # ---- the innovation gate (lunarnav.aiding.filter.gate): a rejected row is skipped
        out = res[mi] * res[mi] > thr * S[mi]
        if thr > 0.0 and _gate.after_test(g, out, rbook, recover, recover - 1) == 1:
            res[mi] = 0.0
            return _gate.REJECTED
        for i in range(x.shape[0]):
            x[i] += gains[mi, i] * res[mi]
        return _gate.ACCEPTED
    y = _loop.predict(ty, r, v, C, rows.r_src[mi], rows.v_src[mi], pr, pC, (k - kc) * dyn.dt, no_h, val, no_h)
    y = _loop.augmented_prediction(y, idx, val, est) - z[mi]
    hx = _loop.partial_prediction(h_nav, 9, x, idx, val)
    rr = _obs.wrap(ty, y - hx)  # angles: to (-pi, pi]
    # ---- the innovation gate (lunarnav.aiding.filter.gate): a rejected row is skipped
    if thr > 0.0 and _gate.after_test(g, rr * rr > thr * S[mi], rbook, recover, recover - 1) == 1:
        res[mi] = 0.0
        return _gate.REJECTED
    res[mi] = rr
    for i in range(x.shape[0]):
        x[i] += gains[mi, i] * rr
    return _gate.ACCEPTED

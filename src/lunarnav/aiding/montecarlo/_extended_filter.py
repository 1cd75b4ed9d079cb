"""The extended Kalman filter's row of the closed-loop history (numba).

The ``gains="own"`` mode of :func:`lunarnav.aiding.montecarlo.montecarlo` (its module docstring
has the equations): each history propagates its own covariance with the covariance analysis'
matrices (:mod:`lunarnav.aiding.filter._kalman`), and at each measurement evaluates the row's
function and Jacobian at its navigated state (:mod:`lunarnav.aiding.models._observation_kernels`),
updates (Joseph form; the state-dependent rows iterated,
:func:`lunarnav.aiding.montecarlo._closed_loop.iterated_update`) and feeds the estimate back.
With ``Constants.second_order`` (``range_update="second-order"``,
:data:`lunarnav.aiding.montecarlo.runner.RANGE_UPDATES`) its range rows are the modified truncated
second-order filter's (Gelb 1974, *Applied Optimal Estimation*, sec. 6.1): ``tr(H_xx P) / 2``
added to the predicted range and ``tr(H_xx P H_xx P) / 2`` to the innovation variance of the
gate and the update (:func:`lunarnav.aiding.models._observation_kernels.range_second_order`), the
range and its Jacobian taken at the epoch's current estimate ``r - x`` (Gelb's expansion point:
the rows before it in the epoch may have moved the estimate by the prior's size).

The epoch loop that calls :func:`extended_row` is
:data:`lunarnav.aiding.montecarlo._history.extended_history`, one source with the linearised
filter on the covariance analysis' gains (:mod:`lunarnav.aiding.montecarlo._gain_filter`); what
both do to the navigation state is :mod:`lunarnav.aiding.montecarlo._closed_loop`.
:func:`extended_row` is a compiled function of its own, called by the loop (with the loop's
flags, ``fastmath``), not inlined into it: :mod:`lunarnav.aiding.montecarlo._history` says why.
"""

from collections import namedtuple

import numpy as np

from lunarnav.aiding.filter import _kalman
from lunarnav.aiding.filter import gate as _gate
from lunarnav.aiding.models import _observation_kernels as _obs
from lunarnav.aiding.models.measurements import TYPE_CODES
from lunarnav.aiding.montecarlo import _closed_loop as _loop
from lunarnav.core.jit import njit

__all__ = ["Extended", "Work", "extended_row", "workspace"]

_ZARU = TYPE_CODES["zaru"]

#: The extended filter's own covariance: the prior ``P0`` (n_state, n_state) and the output
#: ``out_P`` (n_dec, 3, 3) [m^2] of the position covariance at the output samples.
Extended = namedtuple("Extended", "P0 out_P")

#: The history's covariance ``P`` and the work arrays of its propagation (``Y, Pn``) and updates
#: (``PhT, K, Mh``; ``hn`` the row's Jacobian on ``[dr, dv, psi]``, ``vrow`` its entries at the
#: state, ``iw`` the iterated update's, ``no_h`` of size 0: no Jacobian), ``live`` the states
#: :func:`lunarnav.aiding.filter._kalman.live_states` keeps.
Work = namedtuple("Work", "P Y Pn PhT K Mh live hn vrow iw no_h")


@njit(cache=True, inline="always")
def workspace(P0, dyn, rs, n_val):
    """The history's :data:`Work` (``P`` a copy of the prior ``P0``; ``n_val`` the rows' entry
    count)."""
    d = P0.shape[0]
    live = _kalman.live_states(P0, dyn.q, dyn.couplings, np.concatenate((rs.reset_state, rs.copy_dst)))
    # work arrays of the iterated update: x0, x_i, estimates at x_i, h, entries, r_i, v_i, C_i
    iw = (np.zeros(d), np.zeros(d), np.zeros(d), np.empty(9), np.empty(n_val))
    iw = (*iw, np.empty(3), np.empty(3), np.empty((3, 3)))
    return Work(
        P0.copy(), np.zeros((9, d)), np.empty((9, 9)), np.zeros(d), np.zeros(d), np.zeros(d), live,
        np.empty(9), np.empty(n_val), iw, np.empty(0),
    )  # fmt: skip


@njit(cache=True, nogil=True, fastmath=True)
def extended_row(
    mi, k, kc, thr, g, z, dth, rows, sensor, book, dyn, const, recover, rbook, r, v, C, pr, pC, est, x, w
):  # fmt: skip
    """The extended filter's update on row ``mi`` of sample ``k`` (``kc`` the clone's sample,
    ``thr`` the row's gate threshold and ``g`` its group,
    :func:`lunarnav.aiding.montecarlo._closed_loop.row_admission`) with the :func:`workspace`
    ``w``: its innovation and Jacobian at the navigated state ``r, v, C`` (and cloned pose
    ``pr, pC``), the gate on the history's own ``S``, the Joseph update and ``x += K res``.
    Returns the row's gate status."""
    P, PhT, K, Mh, live, hn, vrow, iw = w.P, w.PhT, w.K, w.Mh, w.live, w.hn, w.vrow, w.iw
    ty, idx, vr, Rm = rows.mtype[mi], rows.idx[mi], rows.val[mi], rows.R[mi]
    rsrc, vsrc = rows.r_src[mi], rows.v_src[mi]
    nominal = const.nominal
    if ty == _ZARU or (const.iterations > 0 and _obs.state_dependent_entries(ty)):
        if ty == _ZARU:
            st = _loop.zaru_update(
                z[mi], dth, est, sensor.Mg, sensor.gm_off, r, v, C, rsrc, vsrc, dyn.dt, hn, x, idx, vr, Rm, P,
                PhT, K, Mh, live, thr,
            )  # fmt: skip
        else:
            st = _loop.iterated_update(
                ty, z[mi], r, v, C, rsrc, vsrc, idx, vr, Rm, est, book.fb_sign, x, P, PhT, K, Mh, live,
                const.iterations, nominal, iw, thr,
            )  # fmt: skip
        if thr > 0.0:  # a re-admission's window starts with the group's next row
            _gate.after_test(g, st == _gate.REJECTED, rbook, recover, 0)
        return st
    if const.second_order and _obs.is_range(ty):
        # the modified truncated second-order filter's range row (Gelb 1974, sec. 6.1),
        # expanded about the epoch's current estimate r - x: its range and Jacobian
        # there, tr(H_xx P) / 2 on the prediction and tr(H_xx P H_xx P) / 2 on S
        rx = iw[5]
        for a in range(3):
            rx[a] = r[a] - x[a]
        y = _loop.evaluate_row(ty, rx, v, C, rsrc, vsrc, hn)
        y = _loop.augmented_prediction(y, idx, vr, est) - z[mi]
        hx = _loop.partial_prediction(hn, _kalman.nav_width(hn), x, idx, vr)
        hx -= hn[0] * x[0] + hn[1] * x[1] + hn[2] * x[2]  # the position: in y already
        b2, c2 = _obs.range_second_order(rx, rsrc, P)
        res = y - hx + b2
        Rm += c2
    else:
        # innovation at the navigated state: y = h(nav) + (augmented estimates) - z
        y = _loop.predict_called(ty, r, v, C, rsrc, vsrc, pr, pC, (k - kc) * dyn.dt, hn, vr, w.no_h)
        if _obs.state_dependent_entries(ty):
            for e in range(vrow.shape[0]):
                vrow[e] = vr[e]
            _obs.augmented_entries(ty, y, idx, vrow, est, hn, nominal)
            vr = vrow
        y = _loop.augmented_prediction(y, idx, vr, est) - z[mi]
        hx = _loop.partial_prediction(hn, _kalman.nav_width(hn), x, idx, vr)
        res = _obs.wrap(ty, y - hx)  # angles: to (-pi, pi]
    # ---- the innovation gate (lunarnav.aiding.filter.gate): a rejected row is skipped
    if thr > 0.0:
        rej = _loop.rejects_row(res, thr, P, hn, idx, vr, Rm, PhT, live)
        act = _gate.after_test(g, rej, rbook, recover, 0)
        if act == 1:
            return _gate.REJECTED
        if act >= 2:  # re-admitted: the covariance inflated to the row's NIS
            _loop.inflate_row(P, res, hn, idx, vr, Rm, PhT, live, act == 3)
    _loop.joseph_row(P, hn, idx, vr, Rm, PhT, K, Mh, live)
    for i in range(x.shape[0]):
        x[i] += K[i] * res
    return _gate.ACCEPTED

"""Compiled closed-loop history of the aided filter with the covariance analysis' gains (numba).

The ``gains="covariance"`` mode of :func:`lunarnav.aiding.montecarlo.montecarlo`: the
linearised Kalman filter about the reference (true) trajectory. Each history mechanises
its own IMU increments with the strapdown engine's step
(:func:`lunarnav.core._mechanization.advance`), simulates its own measurements and forms
its own innovations at its navigated state (the same observation kernels,
:mod:`lunarnav.aiding.models._observation_kernels`, as the extended Kalman filter of
:func:`lunarnav.aiding.montecarlo._extended_filter.extended_history`), and feeds the estimate back -- but the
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
"""

import numpy as np

from lunarnav.aiding.filter import _kalman
from lunarnav.aiding.filter import gate as _gate
from lunarnav.aiding.models import _observation_kernels as _obs
from lunarnav.aiding.models.measurements import TYPE_CODES
from lunarnav.aiding.montecarlo import _closed_loop as _loop
from lunarnav.core import _mechanization as _mech
from lunarnav.core.jit import njit

__all__ = ["gain_history"]

_ZARU = TYPE_CODES["zaru"]


@njit(cache=True, nogil=True, fastmath=True)
def gain_history(
    dth, dvm, truth, rows, gains, z, sensor, book, dyn, const, r0, v0, C0, out_r, out_v, out_a, res,
    out_g, gate, S, group, recover, rbook, status,
):  # fmt: skip
    """One closed-loop history with shared gains.

    Parameters
    ----------
    dth, dvm : (n_steps, 3) [rad, m/s]
        Measured IMU increments, body frame.
    truth, rows, sensor, book, dyn, const
        The bundles of :mod:`lunarnav.aiding.montecarlo.runner` (``Truth``, ``Sensor``,
        ``Bookkeeping``, ``Constants``) and :mod:`lunarnav.aiding.filter._kalman` (``Rows``:
        its ``h_nav`` the schedule's Jacobian rows on ``[dr_i, dv_i, psi_i]`` at the true state,
        which the shared gains go with; ``Dynamics``).
    gains : (m, n_state)
        The covariance analysis' gain of every scalar row.
    z : (m,) [m or m/s]
        The history's measurements.
    r0, v0 : (3,) [m, m/s]; C0 : (3, 3)
        Initial navigated position, velocity (frame ``i``) and attitude ``C_ib``.
    out_r, out_v : (n_dec, 3) [m, m/s]
        Outputs: position and Moon-relative velocity error (error frame) at the output samples.
    out_a : (n_dec, 3) [rad]
        Output: attitude error ``psi`` (``C_nav = (I - [psi x]) C_true``) in the error frame,
        as the extended filter's.
    res : (m,) [m or m/s]
        Output: the sequential residual of every row (0 for unusable rows); the epoch's
        correction is ``sum_rows gains[row] * res[row]`` (what the smoother needs).
    out_g : (n_dec, 3) [rad/s]
        Output: the gyro bias estimate at the output samples.
    gate, S : (m,)
        Each row's chi-square threshold on ``nu^2 / S`` (0: not gated) and the covariance
        analysis' innovation variance ``S`` (:mod:`lunarnav.aiding.filter.gate`).
    group : (m,) int64; recover : int; rbook : (5, n_groups) int64
        Each row's gate group, the gate's ``recover_after`` (0: no lock-out recovery) and its
        :func:`lunarnav.aiding.filter.gate.recovery_book`; a re-admitted row is updated with
        its shared gain (the shared covariance cannot be inflated).
    status : (m,) int8
        Output: each row's :data:`lunarnav.aiding.filter.gate.ACCEPTED` or ``REJECTED`` (0: not
        processed); a rejected row's residual ``res`` is 0 (no correction).

    A ZARU row's innovation is measured minus predicted
    (:func:`lunarnav.aiding.montecarlo._closed_loop.zaru_innovation`), the sign of its row.
    """
    dec = truth.dec
    m_step, m_type, m_idx, m_val, m_ok = rows.step, rows.mtype, rows.idx, rows.val, rows.usable
    h_nav, r_src, v_src = rows.h_nav, rows.r_src, rows.v_src
    Mg, gm_off = sensor.Mg, sensor.gm_off
    fb_sign, clone_steps, c0, rs = book.fb_sign, book.clone_steps, book.clone0, book.resets
    dt, gm, omega = dyn.dt, const.gm, const.omega
    n_steps = dth.shape[0]
    d = gains.shape[1]
    no_h = np.empty(0)  # the kernels skip the Jacobian
    no_P = np.empty((0, 0))  # no covariance per history: resets redraw the estimates only
    r = r0.copy()
    v = v0.copy()
    C = C0.copy()
    est = np.zeros(d)  # sensor and augmented estimates (state-indexed; nav entries unused)
    x = np.zeros(d)
    eg = np.zeros(3)
    ea = np.zeros(3)
    n_m = m_step.shape[0]
    mi = 0
    di = 0
    ri = 0
    pr = r0.copy()  # the visual odometry's cloned pose (position, C_ib) and its sample
    pC = C0.copy()
    kc = 0
    qi = 0
    gx, gy, gz = _mech.gravity(r[0], r[1], r[2], gm)
    for k in range(n_steps + 1):
        ri = _kalman.reset_states(no_P, k, rs.reset_step, rs.reset_state, rs.reset_sigma, ri, est)
        if mi < n_m and m_step[mi] == k:
            for i in range(d):
                x[i] = 0.0
            while mi < n_m and m_step[mi] == k:
                if not m_ok[mi]:
                    res[mi] = 0.0
                    mi += 1
                    continue
                # ---- the gate's lock-out recovery (lunarnav.aiding.filter.gate): how the row is met
                g = group[mi]
                mode, thr = _loop.row_admission(gate[mi], g, rbook)
                if mode == 0:  # its source excluded
                    status[mi] = _gate.REJECTED
                    res[mi] = 0.0
                    mi += 1
                    continue
                if m_type[mi] == _ZARU:
                    # measured minus predicted: the compensated gyro output less the Moon's rate
                    res[mi] = _loop.zaru_residual(
                        z[mi], dth, est, Mg, gm_off, r, v, C, r_src[mi], v_src[mi], dt, no_h, h_nav[mi], x,
                        m_idx[mi], m_val[mi],
                    )  # fmt: skip
                    # ---- the innovation gate (lunarnav.aiding.filter.gate): a rejected row is skipped
                    out = res[mi] * res[mi] > thr * S[mi]
                    if thr > 0.0 and _gate.after_test(g, out, rbook, recover, recover - 1) == 1:
                        status[mi] = _gate.REJECTED
                        res[mi] = 0.0
                        mi += 1
                        continue
                    status[mi] = _gate.ACCEPTED
                    for i in range(d):
                        x[i] += gains[mi, i] * res[mi]
                    mi += 1
                    continue
                y = _loop.predict(
                    m_type[mi], r, v, C, r_src[mi], v_src[mi], pr, pC, (k - kc) * dt, no_h, m_val[mi], no_h
                )  # fmt: skip
                y = _loop.augmented_prediction(y, m_idx[mi], m_val[mi], est) - z[mi]
                hx = _loop.partial_prediction(h_nav[mi], 9, x, m_idx[mi], m_val[mi])
                rr = _obs.wrap(m_type[mi], y - hx)  # angles: to (-pi, pi]
                # ---- the innovation gate (lunarnav.aiding.filter.gate): a rejected row is skipped
                if thr > 0.0 and _gate.after_test(g, rr * rr > thr * S[mi], rbook, recover, recover - 1) == 1:
                    status[mi] = _gate.REJECTED
                    res[mi] = 0.0
                    mi += 1
                    continue
                status[mi] = _gate.ACCEPTED
                res[mi] = rr
                for i in range(d):
                    x[i] += gains[mi, i] * rr
                mi += 1
            gx, gy, gz = _loop.end_epoch(x, r, v, C, est, fb_sign, const, c0, pr, pC)
        if di < dec.shape[0] and dec[di] == k:
            _loop.history_out(r, v, C, est, truth, k, omega, out_r[di], out_v[di], out_a[di], out_g[di])
            di += 1
        if k == n_steps:
            break
        # ---- the cloned pose, the compensated IMU step, the slow states' estimates (as the extended filter)
        qi, kc, gx, gy, gz = _loop.end_sample(
            k, clone_steps, qi, kc, dth[k], dvm[k], est, sensor, dyn, const, eg, ea, r, v, C, gx, gy, gz,
            pr, pC,
        )  # fmt: skip
    return 0

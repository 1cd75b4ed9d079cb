"""Compiled closed-loop history of the aided filter as an extended Kalman filter (numba).

The ``gains="own"`` mode of :func:`lunarnav.aiding.montecarlo.montecarlo` (its module docstring
has the equations): each history mechanises its own IMU increments with the strapdown engine's
step (:func:`lunarnav.core._mechanization.advance`), propagates its own covariance with the
covariance analysis' matrices (:mod:`lunarnav.aiding.filter._kalman`), and at each measurement
evaluates the row's function and Jacobian at its navigated state
(:mod:`lunarnav.aiding.models._observation_kernels`), updates (Joseph form; the state-dependent rows
iterated, :func:`lunarnav.aiding.montecarlo._closed_loop.iterated_update`) and feeds the estimate back.
With ``Constants.second_order`` (``range_update="second-order"``,
:data:`lunarnav.aiding.montecarlo.runner.RANGE_UPDATES`) its range rows are the modified truncated
second-order filter's (Gelb 1974, *Applied Optimal Estimation*, sec. 6.1): ``tr(H_xx P) / 2``
added to the predicted range and ``tr(H_xx P H_xx P) / 2`` to the innovation variance of the
gate and the update (:func:`lunarnav.aiding.models._observation_kernels.range_second_order`), the
range and its Jacobian taken at the epoch's current estimate ``r - x`` (Gelb's expansion point:
the rows before it in the epoch may have moved the estimate by the prior's size).
Its twin with the covariance analysis' shared gains is :mod:`lunarnav.aiding.montecarlo._gain_filter`;
what both do to the navigation state is :mod:`lunarnav.aiding.montecarlo._closed_loop`.
"""

import numpy as np

from lunarnav.aiding.filter import _kalman
from lunarnav.aiding.filter import gate as _gate
from lunarnav.aiding.models import _observation_kernels as _obs
from lunarnav.aiding.models.measurements import TYPE_CODES
from lunarnav.aiding.montecarlo import _closed_loop as _loop
from lunarnav.core import _mechanization as _mech
from lunarnav.core.jit import njit

__all__ = ["extended_history"]

_ZARU = TYPE_CODES["zaru"]


@njit(cache=True, nogil=True, fastmath=True)
def extended_history(
    dth, dvm, truth, rows, z, sensor, book, dyn, const, r0, v0, C0, P0, out_r, out_v, out_P, out_a, out_g,
    gate, group, recover, rbook, status,
):  # fmt: skip
    """One closed-loop history on IMU increments ``dth, dvm`` (n_steps, 3) [rad, m/s] and
    measurements ``z`` (m,); outputs the errors ``out_r, out_v`` (n_dec, 3), the position
    covariance ``out_P`` (n_dec, 3, 3), the attitude error ``out_a`` (n_dec, 3) and the gyro
    bias estimate ``out_g`` (n_dec, 3) [rad/s] at the output samples. ``gate`` (m,): each row's
    chi-square threshold on ``nu^2 / S`` (0: not gated; :mod:`lunarnav.aiding.filter.gate`);
    ``group`` (m,) each row's gate group, ``recover`` the gate's ``recover_after`` (0: no
    lock-out recovery) and ``rbook`` its :func:`lunarnav.aiding.filter.gate.recovery_book`;
    ``status`` (m,) int8 output, each row's :data:`lunarnav.aiding.filter.gate.ACCEPTED` or
    ``REJECTED`` (0: not processed)."""
    dec = truth.dec
    m_step, m_type, m_idx, m_val, m_R, m_ok = rows.step, rows.mtype, rows.idx, rows.val, rows.R, rows.usable
    r_src, v_src = rows.r_src, rows.v_src
    Mg, gm_off = sensor.Mg, sensor.gm_off
    fb_sign, clone_steps, c0, rs = book.fb_sign, book.clone_steps, book.clone0, book.resets
    A, G, B, qin, phi, q, cpl, qx, dt = (
        dyn.A,
        dyn.G,
        dyn.B,
        dyn.qin,
        dyn.phi,
        dyn.q,
        dyn.couplings,
        dyn.q_cross,
        dyn.dt,
    )
    gm, omega, n_iter, nominal = const.gm, const.omega, const.iterations, const.nominal
    second = const.second_order
    n_steps = dth.shape[0]
    d = P0.shape[0]
    P = P0.copy()
    Y = np.zeros((9, d))
    Pn = np.empty((9, 9))
    PhT = np.zeros(d)
    K = np.zeros(d)
    Mh = np.zeros(d)
    live = _kalman.live_states(P0, q, cpl, np.concatenate((rs.reset_state, rs.copy_dst)))
    hn = np.empty(9)
    vrow = np.empty(m_val.shape[1])
    pr = r0.copy()  # the visual odometry's cloned pose (position, C_ib) and its sample
    pC = C0.copy()
    no_h = np.empty(0)
    kc = 0
    ci = 0
    qi = 0
    # work arrays of the iterated update: x0, x_i, estimates at x_i, h, entries, r_i, v_i, C_i
    iw = (np.zeros(d), np.zeros(d), np.zeros(d), np.empty(9), np.empty(m_val.shape[1]))
    iw = (*iw, np.empty(3), np.empty(3), np.empty((3, 3)))
    r = r0.copy()
    v = v0.copy()
    C = C0.copy()
    est = np.zeros(d)  # sensor and augmented estimates (state-indexed; nav entries unused)
    x = np.zeros(d)
    eg = np.empty(3)
    ea = np.empty(3)
    n_m = m_step.shape[0]
    mi = 0
    di = 0
    ri = 0
    gx, gy, gz = _mech.gravity(r[0], r[1], r[2], gm)
    for k in range(n_steps + 1):
        ri = _kalman.reset_states(P, k, rs.reset_step, rs.reset_state, rs.reset_sigma, ri, est)
        if mi < n_m and m_step[mi] == k:
            for i in range(d):
                x[i] = 0.0
            while mi < n_m and m_step[mi] == k:
                if not m_ok[mi]:
                    mi += 1
                    continue
                # ---- the gate's lock-out recovery (lunarnav.aiding.filter.gate): how the row is met
                g = group[mi]
                mode, thr = _loop.row_admission(gate[mi], g, rbook)
                if mode == 0:  # its source excluded
                    status[mi] = _gate.REJECTED
                    mi += 1
                    continue
                if m_type[mi] == _ZARU or (n_iter > 0 and _obs.state_dependent_entries(m_type[mi])):
                    if m_type[mi] == _ZARU:
                        st = _loop.zaru_update(
                            z[mi], dth, est, Mg, gm_off, r, v, C, r_src[mi], v_src[mi], dt, hn, x,
                            m_idx[mi], m_val[mi], m_R[mi], P, PhT, K, Mh, live, thr,
                        )  # fmt: skip
                    else:
                        st = _loop.iterated_update(
                            m_type[mi], z[mi], r, v, C, r_src[mi], v_src[mi], m_idx[mi], m_val[mi],
                            m_R[mi], est, fb_sign, x, P, PhT, K, Mh, live, n_iter, nominal, iw, thr,
                        )  # fmt: skip
                    if thr > 0.0:  # a re-admission's window starts with the group's next row
                        _gate.after_test(g, st == _gate.REJECTED, rbook, recover, 0)
                    status[mi] = st
                    mi += 1
                    continue
                vr = m_val[mi]
                Rm = m_R[mi]
                if second and _obs.is_range(m_type[mi]):
                    # the modified truncated second-order filter's range row (Gelb 1974, sec. 6.1),
                    # expanded about the epoch's current estimate r - x: its range and Jacobian
                    # there, tr(H_xx P) / 2 on the prediction and tr(H_xx P H_xx P) / 2 on S
                    rx = iw[5]
                    for a in range(3):
                        rx[a] = r[a] - x[a]
                    y = _obs.evaluate(m_type[mi], rx, v, C, r_src[mi], v_src[mi], hn)
                    y = _loop.augmented_prediction(y, m_idx[mi], vr, est) - z[mi]
                    hx = _loop.partial_prediction(hn, _kalman.nav_width(hn), x, m_idx[mi], vr)
                    hx -= hn[0] * x[0] + hn[1] * x[1] + hn[2] * x[2]  # the position: in y already
                    b2, c2 = _obs.range_second_order(rx, r_src[mi], P)
                    res = y - hx + b2
                    Rm += c2
                else:
                    # innovation at the navigated state: y = h(nav) + (augmented estimates) - z
                    y = _loop.predict(
                        m_type[mi], r, v, C, r_src[mi], v_src[mi], pr, pC, (k - kc) * dt, hn, vr, no_h
                    )
                    if _obs.state_dependent_entries(m_type[mi]):
                        for e in range(vrow.shape[0]):
                            vrow[e] = vr[e]
                        _obs.augmented_entries(m_type[mi], y, m_idx[mi], vrow, est, hn, nominal)
                        vr = vrow
                    y = _loop.augmented_prediction(y, m_idx[mi], vr, est) - z[mi]
                    hx = _loop.partial_prediction(hn, _kalman.nav_width(hn), x, m_idx[mi], vr)
                    res = _obs.wrap(m_type[mi], y - hx)  # angles: to (-pi, pi]
                # ---- the innovation gate (lunarnav.aiding.filter.gate): a rejected row is skipped
                if thr > 0.0:
                    rej = _gate.rejects(res, thr, P, hn, m_idx[mi], vr, Rm, PhT, live)
                    act = _gate.after_test(g, rej, rbook, recover, 0)
                    if act == 1:
                        status[mi] = _gate.REJECTED
                        mi += 1
                        continue
                    if act >= 2:  # re-admitted: the covariance inflated to the row's NIS
                        _gate.inflate(P, res, hn, m_idx[mi], vr, Rm, PhT, live, act == 3)
                status[mi] = _gate.ACCEPTED
                _kalman.joseph_update(P, hn, m_idx[mi], vr, Rm, PhT, K, Mh, live)
                for i in range(d):
                    x[i] += K[i] * res
                mi += 1
            gx, gy, gz = _loop.end_epoch(x, r, v, C, est, fb_sign, const, c0, pr, pC)
        if di < dec.shape[0] and dec[di] == k:
            _loop.history_out(r, v, C, est, truth, k, omega, out_r[di], out_v[di], out_a[di], out_g[di])
            for a in range(3):
                for b in range(3):
                    out_P[di, a, b] = P[a, b]
            di += 1
        if k == n_steps:
            break
        # ---- the clone copies at the end of the sample (covariance and cloned pose)
        ci = _kalman.copy_states(P, k, rs.copy_step, rs.copy_dst, rs.copy_src, ci)
        # ---- the cloned pose, the compensated IMU step, the slow states' estimates
        qi, kc, gx, gy, gz = _loop.end_sample(
            k, clone_steps, qi, kc, dth[k], dvm[k], est, sensor, dyn, const, eg, ea, r, v, C, gx, gy, gz,
            pr, pC,
        )  # fmt: skip
        _kalman.propagate(P, A[k], G[k], B[k], qin, phi, q, cpl, qx, dt, Y, Pn, live)
    return 0

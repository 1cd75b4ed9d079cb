"""Fixed-interval Rauch-Tung-Striebel smoother of the aided filter's covariance analysis.

The RTS smoother (Rauch, Tung & Striebel, AIAA J. 3(8), 1965; e.g. Brown & Hwang,
"Introduction to Random Signals and Applied Kalman Filtering", 4th ed., Wiley 2012,
sec. 6.2) runs backwards over the filter's stored quantities::

    C_k   = P_k|k F_k^T P_k+1|k^+
    x_k|N = x_k|k + C_k (x_k+1|N - x_k+1|k)
    P_k|N = P_k|k + C_k (P_k+1|N - P_k+1|k) C_k^T,        P_N|N = P_N|N (filter's last)

with ``F_k`` the transition from sample ``k`` to ``k+1`` and ``^+`` the (pseudo-)inverse
(:func:`_pinv_sym`: directions the filter never excites -- the surface-projected vertical,
a sensor term of zero sigma -- have zero variance in both covariances and are left out).
So the smoothed covariance is ``<=`` the filtered one everywhere (``P_k|k - P_k|N`` is
positive semi-definite) and equal at the last sample, where both use the same data.

:func:`rts` is the textbook recursion over stored arrays (any state size; used by the tests
against a closed form and a batch least-squares solution). :func:`smoothed_covariance`
is the same recursion for the aided covariance analysis
(:func:`lunarnav.aiding.filter.covariance.covariance`), where storing ``P_k|k`` and ``P_k+1|k`` at
every IMU sample would take hundreds of MB: it keeps the filter's covariance at the
decimated epochs only (checkpoints) and, going backwards segment by segment, reruns the
forward filter from the segment's checkpoint (same compiled steps,
:mod:`lunarnav.aiding.filter._kalman`, so bit-identical to the forward pass) with every sample of
that one segment in memory. Cost: twice the forward filter plus one ``d x d`` symmetric
eigen-decomposition and a few ``d x d`` products per sample.

The transition of one sample (the partitioned ``F`` of :mod:`lunarnav.aiding.filter._kalman`) is
built densely from the same :class:`lunarnav.aiding.filter._kalman.Dynamics`; a state reset at
``k+1`` (redrawn from its prior) zeroes its row of ``F`` (the new value is independent of
the past), and ``P_k+1|k`` is the covariance after propagation and resets, before the
updates at ``k+1``.

**Closed-loop histories (feedback form).** A Monte Carlo history's filter feeds every
estimate back into its navigated state, so its error estimate after each epoch is zero
and the predicted one too; what it keeps is the correction ``c_k = sum_rows K_row res_row``
applied at each epoch. Writing ``delta_k`` for the smoothed estimate of the error of the
navigated (post-feedback) state at sample ``k``, the RTS recursion above becomes
(:func:`feedback_rts`)::

    delta_N = 0,     delta_k = A_k (delta_k+1 + c_k+1),     A_k = P_k|k F_k^T P_k+1|k^+

and the smoothed solution is the navigated state minus ``delta_k``. In the Monte Carlo's
linearised (shared-gain) mode ``A_k`` and ``K`` are the covariance analysis', the same for
every history: :func:`feedback_gains` composes them once, per output interval, into
``M_j`` and one vector ``W_row`` per scheduled row, so each history's backward pass
(:func:`feedback_smooth`) costs ``d`` per row plus ``d^2`` per output sample.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from lunarnav.aiding.filter import _kalman
from lunarnav.core import lincov as _lincov
from lunarnav.core.constants import OMEGA_MOON
from lunarnav.core.jit import njit

__all__ = ["FeedbackGains", "feedback_gains", "feedback_rts", "feedback_smooth", "rts", "smoothed_covariance"]

#: The shared smoother gains of a closed-loop history in the linearised (shared-gain) filter
#: (:func:`feedback_gains`): ``dec`` (n_dec,) int64 output samples, ``M`` (n_dec, d, d) the
#: product ``A_dec[j] ... A_dec[j+1]-1`` of the RTS gains over output interval ``j`` (to the
#: last sample for the last), ``W`` (m, d) per scheduled row ``A_dec[j] ... A_step-1 K_row``
#: (zero for rows at or before the first output sample), ``step`` (m,) int64, ``omega``
#: [rad/s] the Moon's rate (velocity output map).
FeedbackGains = namedtuple("FeedbackGains", "dec M W step omega")

#: Relative eigenvalue cutoff of the pseudo-inverse of the (correlation-scaled) predicted
#: covariance: directions below it carry no information.
_PINV_RCOND = 1e-12


def rts(x_f, P_f, x_p, P_p, F):
    """Rauch-Tung-Striebel smoother over stored filter arrays.

    Parameters
    ----------
    x_f : (n, d)
        Filtered states ``x_k|k``.
    P_f : (n, d, d)
        Filtered covariances ``P_k|k``.
    x_p : (n, d)
        Predicted states ``x_k|k-1`` (row 0 unused).
    P_p : (n, d, d)
        Predicted covariances ``P_k|k-1`` (row 0 unused).
    F : (n - 1, d, d)
        Transitions ``x_k+1 = F_k x_k + w_k``.

    Returns
    -------
    x_s : (n, d)
    P_s : (n, d, d)
        Smoothed ``x_k|N``, ``P_k|N``; the last sample equals the filter's.
    """
    x_f = np.asarray(x_f, float)
    P_f = np.asarray(P_f, float)
    x_p = np.asarray(x_p, float)
    P_p = np.asarray(P_p, float)
    F = np.asarray(F, float)
    n = x_f.shape[0]
    x_s = x_f.copy()
    P_s = P_f.copy()
    for k in range(n - 2, -1, -1):
        C = P_f[k] @ F[k].T @ _pinv_sym(P_p[k + 1])
        x_s[k] = x_f[k] + C @ (x_s[k + 1] - x_p[k + 1])
        Pk = P_f[k] + C @ (P_s[k + 1] - P_p[k + 1]) @ C.T
        P_s[k] = 0.5 * (Pk + Pk.T)
    return x_s, P_s


@njit(cache=True)
def _pinv_sym(P):
    """Pseudo-inverse of a symmetric PSD matrix, scaled to unit diagonal first.

    States of very different units (m^2 beside ppm^2) share one matrix, so the cutoff
    (:data:`_PINV_RCOND`) is applied to the eigenvalues of the correlation matrix
    ``D^-1 P D^-1``; states with zero variance are left out (their rows and columns of the
    result are zero).
    """
    d = P.shape[0]
    s = np.zeros(d)
    for i in range(d):
        if P[i, i] > 0.0:
            s[i] = 1.0 / np.sqrt(P[i, i])
    R = np.empty((d, d))
    for i in range(d):
        for j in range(d):
            R[i, j] = s[i] * P[i, j] * s[j]
    w, V = np.linalg.eigh(R)
    top = max(w.max(), 0.0)
    inv_w = np.zeros(d)
    for i in range(d):
        if w[i] > _PINV_RCOND * top:
            inv_w[i] = 1.0 / w[i]
    Ri = (V * inv_w) @ V.T
    out = np.empty((d, d))
    for i in range(d):
        for j in range(d):
            out[i, j] = s[i] * Ri[i, j] * s[j]
    return out


@njit(cache=True)
def _transition(dyn, k, reset_step, reset_state, r_next, F):
    """Dense ``F`` (d, d) from sample ``k`` to ``k+1``, resets at ``k+1`` (from ``r_next``) applied."""
    A, G, phi, cpl, dt = dyn.A, dyn.G, dyn.phi, dyn.couplings, dyn.dt
    d = F.shape[0]
    nd = G.shape[2]
    F[:, :] = 0.0
    for i in range(9):
        for j in range(9):
            F[i, j] = A[k, i, j]
        for j in range(nd):
            F[i, 9 + j] = G[k, i, j]
    for a in range(9, d):
        F[a, a] = phi[a - 9]
    for e in range(cpl.shape[0]):
        F[cpl[e, 0], cpl[e, 1]] += dt
    ri = r_next
    while ri < reset_step.shape[0] and reset_step[ri] == k + 1:
        F[reset_state[ri], :] = 0.0
        ri += 1


@njit(cache=True)
def _copy_columns(F, k, copy_step, copy_dst, copy_src):
    """``F <- F T_k``: the clone copies at the end of sample ``k`` (:mod:`lunarnav.aiding.models.states`)
    composed into the transition from ``k`` to ``k + 1`` (column of each clone added to its
    source's, then zeroed). ``T_k`` is singular; the gains use the pseudo-inverse of the
    predicted covariance, whose null space the copy creates and no information crosses."""
    ci = np.searchsorted(copy_step, k)
    while ci < copy_step.shape[0] and copy_step[ci] == k:
        c, src = copy_dst[ci], copy_src[ci]
        for i in range(F.shape[0]):
            F[i, src] += F[i, c]
            F[i, c] = 0.0
        ci += 1


@njit(cache=True)
def _segment_buffers(Pck, dec, n_steps):
    """Work arrays of a backward pass over the checkpoints ``Pck`` (n_dec, d, d) at samples
    ``dec``: the filtered and predicted covariances ``Pf``, ``Pp`` of the longest segment and the
    propagation's and update's work arrays ``Y, Pn, PhT, K, Mh`` (:mod:`lunarnav.aiding.filter._kalman`)."""
    d = Pck.shape[1]
    n_dec = dec.shape[0]
    seg_max = 1
    for j in range(n_dec - 1):
        seg_max = max(seg_max, dec[j + 1] - dec[j])
    seg_max = max(seg_max, n_steps - dec[n_dec - 1])
    Pf = np.empty((seg_max + 1, d, d))
    Pp = np.empty((seg_max + 1, d, d))
    return Pf, Pp, (np.zeros((9, d)), np.empty((9, 9)), np.zeros(d), np.zeros(d), np.zeros(d))


@njit(cache=True)
def _forward_segment(dyn, resets, rows, P, k0, k1, live, work, Pf, Pp, r_at):
    """Rerun the forward filter over samples ``[k0, k1]`` from the checkpoint ``P`` at ``k0``.

    Each step in the order of the filter (:func:`lunarnav.aiding.filter.covariance._kf_kernel`):
    the clone copies at the end of sample ``k``, the propagation, the resets at ``k + 1``
    (``Pp[k + 1 - k0]`` the predicted covariance), the scalar updates at ``k + 1``
    (``Pf[k + 1 - k0]`` the filtered one); ``Pf[0]`` the checkpoint. ``r_at[k - k0]``: the
    position in the reset schedule of sample ``k + 1``'s resets (:func:`_transition`). The
    same compiled steps as the forward pass (dense ``P``, the ``live`` states), so
    bit-identical to it.
    """
    Y, Pn, PhT, K, Mh = work
    m_step = rows.step
    reset_step = resets.reset_step
    no_est = np.empty(0)
    Pf[0] = P
    mi = np.searchsorted(m_step, k0 + 1)
    ri = np.searchsorted(reset_step, k0 + 1)
    ci = np.searchsorted(resets.copy_step, k0)
    for k in range(k0, k1):
        r_at[k - k0] = ri
        ci = _kalman.copy_states(P, k, resets.copy_step, resets.copy_dst, resets.copy_src, ci)
        _kalman.propagate(
            P, dyn.A[k], dyn.G[k], dyn.B[k], dyn.qin, dyn.phi, dyn.q, dyn.couplings, dyn.q_cross, dyn.dt,
            Y, Pn, live,
        )  # fmt: skip
        ri = _kalman.reset_states(P, k + 1, reset_step, resets.reset_state, resets.reset_sigma, ri, no_est)
        Pp[k + 1 - k0] = P
        while mi < m_step.shape[0] and m_step[mi] == k + 1:
            if rows.usable[mi]:
                _kalman.joseph_update(
                    P, rows.h_nav[mi], rows.idx[mi], rows.val[mi], rows.R[mi], PhT, K, Mh, live
                )
            mi += 1
        Pf[k + 1 - k0] = P
    return 0


@njit(cache=True)
def _smoother_gain(dyn, resets, k, k0, r_at, Pf, Pp, F):
    """The RTS gain ``C_k = P_k|k F_k^T P_k+1|k^+`` of sample ``k`` of the segment from ``k0``
    (:func:`_forward_segment`), ``F`` (d, d) work array: the transition with the resets at
    ``k + 1`` and the clone copies at the end of ``k`` composed in."""
    _transition(dyn, k, resets.reset_step, resets.reset_state, r_at[k - k0], F)
    _copy_columns(F, k, resets.copy_step, resets.copy_dst, resets.copy_src)
    return Pf[k - k0] @ np.ascontiguousarray(F.T) @ _pinv_sym(Pp[k + 1 - k0])


@njit(cache=True)
def _smooth_kernel(dyn, resets, Pck, dec, rows, Cni, omega, var_s, P_s_dec):
    """Backward pass over the checkpoints ``Pck`` (n_dec, d, d) at samples ``dec``.

    ``dyn`` :data:`lunarnav.aiding.filter._kalman.Dynamics`, ``resets``
    :data:`lunarnav.aiding.filter._kalman.Resets`, ``rows``
    :data:`lunarnav.aiding.filter._kalman.Rows`. Writes the smoothed ENU variances ``var_s``
    (n_time, 9) and the smoothed covariance at the decimated samples ``P_s_dec`` (n_dec, d, d).
    """
    n_steps = dyn.A.shape[0]
    d = Pck.shape[1]
    n_dec = dec.shape[0]
    Pf, Pp, work = _segment_buffers(Pck, dec, n_steps)
    live = _kalman.live_states(
        Pck[0], dyn.q, dyn.couplings, np.concatenate((resets.reset_state, resets.copy_dst))
    )
    F = np.empty((d, d))
    Co = np.zeros((9, 9))
    Mo = np.empty((9, 9))
    Ps_next = np.empty((d, d))
    for jseg in range(n_dec - 1, -1, -1):
        k0 = dec[jseg]
        k1 = dec[jseg + 1] if jseg + 1 < n_dec else n_steps
        # ---- rerun the forward filter over [k0, k1] from its checkpoint
        r_at = np.empty(max(k1 - k0, 1), np.int64)
        _forward_segment(dyn, resets, rows, Pck[jseg].copy(), k0, k1, live, work, Pf, Pp, r_at)
        if jseg == n_dec - 1:
            Ps_next[:, :] = Pf[k1 - k0]  # the last sample: smoothed = filtered
            var_s[k1, :] = 0.0
            _lincov.add_enu_variances(Cni, k1, omega, Ps_next, Co, Mo, var_s)
        # ---- backward over the segment
        for k in range(k1 - 1, k0 - 1, -1):
            C = _smoother_gain(dyn, resets, k, k0, r_at, Pf, Pp, F)
            D = Ps_next - Pp[k + 1 - k0]
            Ps = Pf[k - k0] + C @ D @ np.ascontiguousarray(C.T)
            for i in range(d):
                for j in range(i, d):
                    a = 0.5 * (Ps[i, j] + Ps[j, i])
                    Ps_next[i, j] = a
                    Ps_next[j, i] = a
            var_s[k, :] = 0.0
            _lincov.add_enu_variances(Cni, k, omega, Ps_next, Co, Mo, var_s)
        P_s_dec[jseg] = Ps_next
    return 0


def smoothed_covariance(aided, dyn, Cni, omega):
    """RTS-smoothed covariance of an aided covariance analysis.

    Parameters
    ----------
    aided : lunarnav.aiding.filter.covariance.AidedCovariance
        The filter run (its checkpoints ``P`` at the decimated samples and its schedule).
    dyn : lunarnav.aiding.filter._kalman.Dynamics
        The same dynamics the filter ran with.
    Cni : (n_time, 3, 3)
        Error frame (:func:`lunarnav.core.navigation_errors.C_ni_along`).
    omega : float [rad/s]
        Moon rotation rate (velocity output map).

    Returns
    -------
    sigma : (n_time, 9) [m, m/s, rad]
        Smoothed 1-sigma of position, velocity and attitude in the error frame.
    P_s : (n_dec, n_state, n_state)
        Smoothed covariance at the decimated samples.
    """
    sched = aided.schedule
    st = sched.states
    t = aided.t
    dec = np.searchsorted(t, aided.t_cov).astype(np.int64)
    var_s = np.zeros((t.size, 9))
    P_s = np.zeros_like(aided.P)
    _smooth_kernel(
        dyn,
        _kalman.resets_of(st),
        np.ascontiguousarray(aided.P),
        dec,
        _kalman.rows_of(sched),
        np.ascontiguousarray(Cni),
        float(omega),
        var_s,
        P_s,
    )
    return np.sqrt(np.maximum(var_s, 0.0)), P_s


def feedback_rts(P_f, P_p, F, corrections):
    """RTS smoother of a closed-loop (feedback) filter over stored arrays (module docstring).

    Parameters
    ----------
    P_f : (n, d, d)
        Filtered covariances ``P_k|k``.
    P_p : (n, d, d)
        Predicted covariances ``P_k|k-1`` (row 0 unused).
    F : (n - 1, d, d)
        Transitions.
    corrections : (n, d)
        The correction ``c_k`` the filter fed back at sample ``k`` (the navigated state
        moved by ``-c_k``; zero where no measurement; row 0 unused).

    Returns
    -------
    (n, d)
        ``delta_k``: the smoothed estimate of the navigated state's error at every sample
        (smoothed state = navigated state - ``delta_k``); zero at the last sample.
    """
    P_f = np.asarray(P_f, float)
    P_p = np.asarray(P_p, float)
    F = np.asarray(F, float)
    c = np.asarray(corrections, float)
    n, d = c.shape
    out = np.zeros((n, d))
    for k in range(n - 2, -1, -1):
        A = P_f[k] @ F[k].T @ _pinv_sym(P_p[k + 1])
        out[k] = A @ (out[k + 1] + c[k + 1])
    return out


@njit(cache=True)
def _feedback_kernel(dyn, resets, Pck, dec, rows, gains, M, W):
    """Shared smoother gains (:data:`FeedbackGains`) over the checkpoints ``Pck`` (n_dec, d, d)
    (bundles as for :func:`_smooth_kernel`)."""
    n_steps = dyn.A.shape[0]
    d = Pck.shape[1]
    n_dec = dec.shape[0]
    m_step = rows.step
    Pf, Pp, work = _segment_buffers(Pck, dec, n_steps)
    live = _kalman.live_states(
        Pck[0], dyn.q, dyn.couplings, np.concatenate((resets.reset_state, resets.copy_dst))
    )
    F = np.empty((d, d))
    for jseg in range(n_dec):
        k0 = dec[jseg]
        k1 = dec[jseg + 1] if jseg + 1 < n_dec else n_steps
        r_at = np.empty(max(k1 - k0, 1), np.int64)
        _forward_segment(dyn, resets, rows, Pck[jseg].copy(), k0, k1, live, work, Pf, Pp, r_at)
        # forward products T = A_k0 ... A_k, and W_row = T K_row for the rows at k + 1
        T = np.eye(d)
        mi = np.searchsorted(m_step, k0 + 1)
        for k in range(k0, k1):
            T = T @ _smoother_gain(dyn, resets, k, k0, r_at, Pf, Pp, F)
            while mi < m_step.shape[0] and m_step[mi] == k + 1:
                if rows.usable[mi]:
                    W[mi] = T @ gains[mi]
                mi += 1
        M[jseg] = T
    return 0


def feedback_gains(aided, dyn):
    """The smoother gains of the linearised closed-loop filter, once for every history.

    Parameters
    ----------
    aided : lunarnav.aiding.filter.covariance.AidedCovariance
        With its gains (``store_gains=True``) and checkpoints.
    dyn : lunarnav.aiding.filter._kalman.Dynamics
        The dynamics it ran with.

    Returns
    -------
    FeedbackGains
    """
    if aided.gains is None:
        raise ValueError("feedback_gains: needs the covariance analysis' gains (store_gains=True)")
    sched = aided.schedule
    st = sched.states
    dec = np.searchsorted(aided.t, aided.t_cov).astype(np.int64)
    d = st.n_state
    M = np.zeros((dec.size, d, d))
    W = np.zeros((sched.step.size, d))
    _feedback_kernel(
        dyn,
        _kalman.resets_of(st),
        np.ascontiguousarray(aided.P),
        dec,
        _kalman.rows_of(sched),
        np.ascontiguousarray(aided.gains, dtype=float),
        M,
        W,
    )
    return FeedbackGains(dec, M, W, np.asarray(sched.step, np.int64), OMEGA_MOON)


@njit(cache=True, nogil=True)
def _feedback_smooth_kernel(dec, M, W, step, omega, res, Cni, out_r, out_v, out_sr, out_sv):
    n_dec = dec.shape[0]
    d = M.shape[1]
    m = step.shape[0]
    delta = np.zeros(d)
    nxt = np.zeros(d)
    mi = m - 1
    for j in range(n_dec - 1, -1, -1):
        k0 = dec[j]
        for i in range(d):
            acc = 0.0
            for l in range(d):
                acc += M[j, i, l] * delta[l]
            nxt[i] = acc
        while mi >= 0 and step[mi] > k0:
            rr = res[mi]
            if rr != 0.0:
                for i in range(d):
                    nxt[i] += W[mi, i] * rr
            mi -= 1
        for i in range(d):
            delta[i] = nxt[i]
        # smoothed error = error - delta, output map of the filter (error frame, Moon-relative v)
        f0 = delta[3] + omega * delta[1]
        f1 = delta[4] - omega * delta[0]
        f2 = delta[5]
        for a in range(3):
            out_sr[j, a] = out_r[j, a] - (
                Cni[j, a, 0] * delta[0] + Cni[j, a, 1] * delta[1] + Cni[j, a, 2] * delta[2]
            )
            out_sv[j, a] = out_v[j, a] - (Cni[j, a, 0] * f0 + Cni[j, a, 1] * f1 + Cni[j, a, 2] * f2)
    return 0


def feedback_smooth(gains, res, Cni, out_r, out_v, out_sr, out_sv):
    """One closed-loop history's RTS-smoothed errors at the output samples.

    Parameters
    ----------
    gains : FeedbackGains
        :func:`feedback_gains` of the covariance analysis the history ran on.
    res : (m,)
        The history's sequential residuals (``Shared.res`` of
        :data:`lunarnav.aiding.montecarlo._history.shared_history`).
    Cni : (n_dec, 3, 3)
        Inertial -> error frame at the output samples.
    out_r, out_v : (n_dec, 3) [m, m/s]
        The history's filtered position and Moon-relative velocity errors (error frame).
    out_sr, out_sv : (n_dec, 3) [m, m/s]
        Outputs: the smoothed ones.
    """
    _feedback_smooth_kernel(
        gains.dec,
        gains.M,
        gains.W,
        gains.step,
        float(gains.omega),
        np.ascontiguousarray(res, dtype=float),
        np.ascontiguousarray(Cni, dtype=float),
        out_r,
        out_v,
        out_sr,
        out_sv,
    )

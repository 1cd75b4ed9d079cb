"""Compiled steps of the aided filter (numba): propagation, scalar update, resets.

Shared by the covariance analysis (:mod:`lunarnav.aiding.filter.covariance`) and the closed-loop
Monte Carlo (:mod:`lunarnav.aiding.montecarlo`), so both run the same recursion.

Propagation over one IMU step, partitioned (:mod:`lunarnav.aiding.filter.covariance`)::

    F = [[A_k, G_k], [0, Phi_s]],   Q = B_k diag(q_in) B_k^T  (+)  Q_s

with ``A_k, B_k, H_k`` the per-step matrices of :func:`lunarnav.core.lincov.step_matrices`,
``G_k = B_k [H_k, E_gm]`` (sensor constants and Gauss-Markov biases driving the navigation
errors) and ``Phi_s``/``Q_s`` the slow states' transition and noise of a
:class:`lunarnav.aiding.models.states.StateLayout` (diagonal ``phi``, ``q``, plus integrating
pairs ``x_a += dt x_b`` with cross noise ``q_ab``).

Both steps visit only the *live* states (:func:`live_states`): a slow state with zero
prior, no driving noise, no reset and no coupling (a sensor term of zero sigma, e.g. the
paper IMU's non-orthogonality and misalignment, or a range bias of zero sigma) has a zero
row and column of ``P`` forever, so its entries are left at zero instead of being
recomputed as sums of zero products -- the same numbers (``tests/test_smoother.py``), a
quarter to a half fewer operations per step.

The covariance analysis (:mod:`lunarnav.aiding.filter.covariance`) goes one step further and
keeps ``P`` *compact*: only the live states, ordered ``[dr, dv, psi (9), the live drive
states (sensor constants and Gauss-Markov biases, n_f - 9), the other live states]``, so
``F`` acts through one dense ``9 x n_f`` block ``[A_k, G_k]`` (:func:`drive_columns`) and
every loop of :func:`compact_propagate` and :func:`symmetric_update` runs over contiguous
memory with fixed bounds. Its numbers equal the dense recursion's to rounding
(``tests/test_covariance_kernel.py``).

Bundles (conventions)
---------------------
The compiled kernels take their per-run arrays as named tuples (numba reads a field by name
at compile time: no cost over loose arguments) and read them by field name only. All SI,
inertial frame ``i``; ``n_steps`` IMU steps, ``d`` states
(:class:`lunarnav.aiding.models.states.StateLayout`), ``m`` scheduled scalar rows:

:data:`Dynamics`
    The propagation of :func:`propagate`: ``A`` (n_steps, 9, 9), ``G`` (n_steps, 9, nd),
    ``B`` (n_steps, 9, 6) per-step matrices, ``qin`` (6,) the ARW/VRW variance per step
    [rad^2, m^2/s^2], ``phi``, ``q`` (d - 9,) the slow states' transition and driving
    noise per step, ``couplings`` (n_c, 2) int64 integrating pairs ``x_a += dt x_b``,
    ``q_cross`` (n_c,) their cross noise, ``dt`` [s] the IMU step.
:data:`Rows`
    One layout of the schedule's rows (:class:`lunarnav.aiding.filter.schedule.Schedule`)
    for every kernel: ``step`` (m,) int64 sample, ``mtype`` (m,) int64 type code, ``h_nav``
    (m, 9) the Jacobian on ``[dr, dv, psi]`` at the truth, ``idx`` (m, K) int64 and ``val``
    (m, K) the further entries (``idx < 0`` unused), ``R`` (m,) white-noise variance,
    ``usable`` (m,) bool, ``r_src, v_src`` (m, 3) the measurement functions' row parameters
    (the Monte Carlo's, :func:`lunarnav.aiding.montecarlo.runner.row_parameters`; (0, 3)
    where no kernel evaluates the rows).
:data:`Resets`
    The state bookkeeping of :func:`reset_states` and :func:`copy_states`: ``reset_step``,
    ``reset_state`` (n_r,) int64 and ``reset_sigma`` (d,) the prior 1-sigma a reset state is
    redrawn from; the clone copies ``copy_step``, ``copy_dst``, ``copy_src`` (n_cp,) int64
    (:mod:`lunarnav.aiding.models.states`).
"""

from collections import namedtuple

import numpy as np

from lunarnav.core.jit import njit

__all__ = [
    "Dynamics",
    "Resets",
    "Rows",
    "compact_propagate",
    "copy_states",
    "drive_columns",
    "joseph_update",
    "live_states",
    "nav_entry",
    "propagate",
    "reset_states",
    "row_dot",
    "resets_of",
    "rows_of",
    "symmetric_update",
]

#: Per-run arrays of the propagation (module docstring, *Bundles*).
Dynamics = namedtuple("Dynamics", "A G B qin phi q couplings q_cross dt")
#: The schedule's rows, one layout for every kernel (module docstring, *Bundles*).
Rows = namedtuple("Rows", "step mtype h_nav idx val R usable r_src v_src")
#: Reset and clone-copy bookkeeping of a state layout (module docstring, *Bundles*).
Resets = namedtuple("Resets", "reset_step reset_state reset_sigma copy_step copy_dst copy_src")


def rows_of(sched, idx=None, r_src=None, v_src=None):
    """:data:`Rows` of a :class:`lunarnav.aiding.filter.schedule.Schedule`.

    ``idx`` (m, K) int64 replaces the schedule's state indices (the covariance analysis'
    compact ones); ``r_src, v_src`` (m, 3) the row parameters (None: (0, 3), not evaluated).
    """
    none = np.zeros((0, 3))
    return Rows(
        sched.step,
        sched.mtype,
        sched.h_nav,
        sched.idx if idx is None else idx,
        sched.val,
        sched.R,
        sched.usable,
        none if r_src is None else r_src,
        none if v_src is None else v_src,
    )


def resets_of(states):
    """:data:`Resets` of a :class:`lunarnav.aiding.models.states.StateLayout`."""
    return Resets(
        states.reset_step,
        states.reset_state,
        states.reset_sigma,
        states.copy_step,
        states.copy_dst,
        states.copy_src,
    )


@njit(cache=True, inline="always")
def nav_width(hn):
    """6 when the row has no attitude (``psi``) entries, else 9: the columns the update reads."""
    return 9 if (hn[6] != 0.0 or hn[7] != 0.0 or hn[8] != 0.0) else 6


@njit(cache=True)
def live_states(P0, q, cpl, reset_state):
    """Indices (int64) of the states whose row of ``P`` can be nonzero.

    All navigation errors, and every slow state (index ``>= 9``) with a nonzero entry in
    its row of ``P0``, driving noise ``q > 0``, a reset or an integrating coupling.
    The work arrays ``Y``, ``PhT``, ``K``, ``Mh`` of :func:`propagate` and
    :func:`joseph_update` must start zeroed: their entries of the other states are never written.
    """
    d = P0.shape[0]
    keep = np.zeros(d, np.bool_)
    for i in range(min(9, d)):
        keep[i] = True
    for c in range(9, d):
        if q[c - 9] != 0.0:
            keep[c] = True
        for j in range(d):
            if P0[c, j] != 0.0:
                keep[c] = True
    for e in range(cpl.shape[0]):
        keep[cpl[e, 0]] = True
        keep[cpl[e, 1]] = True
    for r in range(reset_state.shape[0]):
        keep[reset_state[r]] = True
    return np.flatnonzero(keep).astype(np.int64)


@njit(cache=True, inline="always")
def row_dot(hn, nh, idx, val, v, s):
    """``s + h v``, accumulated onto ``s`` in this order: ``hn[l] v[l]`` for ``l < nh`` (the
    row on ``[dr, dv, psi]``, :func:`nav_width`), then ``val[q] v[idx[q]]`` (``idx < 0``
    unused; ``nh`` 0: the further entries alone). The innovation variance ``h P h^T + R``
    (``v = P h^T``, ``s = R``) and a row's prediction of an estimate (``v = x``)."""
    for l in range(nh):
        s += hn[l] * v[l]
    for q in range(idx.shape[0]):
        j = idx[q]
        if j >= 0:
            s += val[q] * v[j]
    return s


@njit(cache=True, inline="always")
def p_h(P, hn, idx, val, live, out):
    """``out[i] = (P h^T)_i`` over the ``live`` states, ``h`` as in :func:`joseph_update`."""
    nh = nav_width(hn)
    for ii in range(live.shape[0]):
        i = live[ii]
        out[i] = row_dot(hn, nh, idx, val, P[i], 0.0)


@njit(cache=True, inline="always")
def scalar_gain(P, hn, idx, val, R, PhT, K, live):
    """The gain ``K = P h^T / (h P h^T + R)`` of one scalar row into ``K``, ``P`` unchanged
    (the first half of :func:`joseph_update`, and the iterated update's relinearised gains);
    ``PhT`` holds ``P h^T``."""
    nl = live.shape[0]
    p_h(P, hn, idx, val, live, PhT)
    s = row_dot(hn, nav_width(hn), idx, val, PhT, R)
    for ii in range(nl):
        i = live[ii]
        K[i] = PhT[i] / s
    return 0


@njit(cache=True, inline="always")
def joseph_update(P, hn, idx, val, R, PhT, K, Mh, live):
    """One scalar update of ``P`` in place (Joseph form); leaves the gain in ``K``.

    ``P <- (I - K h) P (I - K h)^T + K R K^T``, ``K = P h^T / (h P h^T + R)`` with ``h`` =
    ``hn`` (9,) on ``[dr, dv, psi]`` plus ``val[q]`` at state ``idx[q]`` (``idx < 0``
    unused). ``PhT``, ``K``, ``Mh`` (n_state,) are work arrays (zeroed once). Rows without
    attitude entries (all radio rows) skip the three zero ``psi`` columns (:func:`nav_width`);
    only the ``live`` states (:func:`live_states`) are visited.
    """
    scalar_gain(P, hn, idx, val, R, PhT, K, live)
    nl = live.shape[0]
    # (I - K h) P
    for ii in range(nl):
        i = live[ii]
        for jj in range(nl):
            j = live[jj]
            P[i, j] -= K[i] * PhT[j]
    # ... (I - K h)^T + K R K^T
    p_h(P, hn, idx, val, live, Mh)
    for ii in range(nl):
        i = live[ii]
        for jj in range(nl):
            j = live[jj]
            P[i, j] += -Mh[i] * K[j] + R * K[i] * K[j]
    for ii in range(nl):
        i = live[ii]
        for jj in range(ii + 1, nl):
            j = live[jj]
            a = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = a
            P[j, i] = a


@njit(cache=True, inline="always")
def nav_entry(Pn, i, j, acc, B, qin):
    """Entry ``(i, j)`` and ``(j, i)`` of the propagated navigation block ``Pn``: ``acc``
    (``(F P F^T)_ij``) plus the IMU noise ``(B_k diag(q_in) B_k^T)_ij``, added in that order."""
    for l in range(6):
        acc += B[i, l] * qin[l] * B[j, l]
    Pn[i, j] = acc
    Pn[j, i] = acc


def _slow_block(indexed):
    """The end of a propagation step, one source for both layouts of ``P``: the slow block
    ``Phi_s P_ss Phi_s^T + Q_s`` in place (``Phi_s`` diagonal ``phi`` plus the integrating
    pairs ``cpl``, cross noise ``qx``), then the navigation block from ``Pn`` (9, 9).

    ``indexed`` True (:func:`propagate`): the slow states are ``live[9:nl]`` of a full ``P``;
    False (:func:`compact_propagate`): they are ``9..nl-1`` of a compact ``P`` and ``live`` is
    not read. The flag is a constant of the compiled code (a closure's), so the compact
    kernel's loops run over contiguous memory as if written out. ``Phi_s`` acts on the rows
    (from the left), then on the rows of ``P^T`` (the columns, from the right): the same
    element operations in the same order as the two passes written out.
    """

    @njit(cache=True, inline="always")
    def phi_rows(M, live, nl, phi, cpl, dt):
        for aa in range(9, nl):
            a = live[aa] if indexed else aa
            f = phi[a - 9]
            if f != 1.0:
                for jj in range(9, nl):
                    M[a, live[jj] if indexed else jj] *= f
        for e in range(cpl.shape[0]):
            a, b = cpl[e, 0], cpl[e, 1]
            for jj in range(9, nl):
                j = live[jj] if indexed else jj
                M[a, j] += dt * M[b, j]

    @njit(cache=True, inline="always")
    def slow_block(P, live, nl, phi, q, cpl, qx, dt, Pn):
        phi_rows(P, live, nl, phi, cpl, dt)
        phi_rows(P.T, live, nl, phi, cpl, dt)
        for aa in range(9, nl):
            a = live[aa] if indexed else aa
            P[a, a] += q[a - 9]
        for e in range(cpl.shape[0]):
            a, b = cpl[e, 0], cpl[e, 1]
            P[a, b] += qx[e]
            P[b, a] += qx[e]
        for i in range(9):
            for j in range(9):
                P[i, j] = Pn[i, j]

    return slow_block


_slow_block_live = _slow_block(True)
_slow_block_compact = _slow_block(False)
_NO_LIVE = np.zeros(0, np.int64)  # the compact layout's ``live``: not read


@njit(cache=True, inline="always")
def propagate(P, A, G, B, qin, phi, q, cpl, qx, dt, Y, Pn, live):
    """``P <- F P F^T + Q`` for one step (module docstring), in place.

    ``A`` (9, 9), ``G`` (9, nd), ``B`` (9, 6) of this step; ``Y`` (9, n_state) (zeroed once)
    and ``Pn`` (9, 9) are work arrays; only the ``live`` states (:func:`live_states`) are visited.
    """
    nl = live.shape[0]
    nd = G.shape[1]
    nc = cpl.shape[0]
    # Y = [A G] P[:9+nd]
    for i in range(9):
        for jj in range(nl):
            j = live[jj]
            acc = 0.0
            for l in range(9):
                acc += A[i, l] * P[l, j]
            for l in range(nd):
                acc += G[i, l] * P[9 + l, j]
            Y[i, j] = acc
    for i in range(9):
        for j in range(i, 9):
            acc = 0.0
            for l in range(9):
                acc += Y[i, l] * A[j, l]
            for l in range(nd):
                acc += Y[i, 9 + l] * G[j, l]
            nav_entry(Pn, i, j, acc, B, qin)
    for i in range(9):
        for cc in range(9, nl):
            c = live[cc]
            acc = phi[c - 9] * Y[i, c]
            for e in range(nc):
                if cpl[e, 0] == c:
                    acc += dt * Y[i, cpl[e, 1]]
            P[i, c] = acc
            P[c, i] = acc
    _slow_block_live(P, live, nl, phi, q, cpl, qx, dt, Pn)


@njit(cache=True, inline="always")
def symmetric_update(P, hn, idx, val, R, PhT, K, Mh):
    """:func:`joseph_update` of a compact ``P`` (all its states live), one pass over the upper triangle.

    The same arithmetic as :func:`joseph_update` -- ``P1 = (I - K h) P``, ``Mh = P1 h^T``,
    ``P <- P1 - Mh K^T + R K K^T``, then the mean of ``(i, j)`` and ``(j, i)`` -- with
    ``P1`` never stored: ``Mh`` reads the few columns of ``P1`` that ``h`` touches, and both
    entries of a pair are formed and averaged in one visit of ``j >= i``. (The expanded
    rank-two form ``P - K (P h^T)^T - (P h^T) K^T + s K K^T`` is cheaper but loses the
    Joseph form's stability: for a measurement far more precise than the prior it cancels
    the prior's size to rounding.) ``h`` as in :func:`joseph_update` with ``idx`` compact
    indices (``< 0`` unused); leaves the gain in ``K``; ``PhT``, ``Mh`` work arrays.
    """
    n = P.shape[0]
    ne = idx.shape[0]
    nh = nav_width(hn)
    for i in range(n):
        PhT[i] = row_dot(hn, nh, idx, val, P[i], 0.0)
    s = row_dot(hn, nh, idx, val, PhT, R)
    for i in range(n):
        K[i] = PhT[i] / s
    for i in range(n):
        ki = K[i]
        acc = 0.0
        for l in range(nh):
            acc += (P[i, l] - ki * PhT[l]) * hn[l]
        for q in range(ne):
            j = idx[q]
            if j >= 0:
                acc += (P[i, j] - ki * PhT[j]) * val[q]
        Mh[i] = acc
    for i in range(n):
        ki = K[i]
        pi = PhT[i]
        mi = Mh[i]
        rki = R * ki
        for j in range(i, n):
            kj = K[j]
            a_ij = (P[i, j] - ki * PhT[j]) + (-mi * kj + rki * kj)
            a_ji = (P[j, i] - kj * pi) + (-Mh[j] * ki + R * kj * ki)
            a = 0.5 * (a_ij + a_ji)
            P[i, j] = a
            P[j, i] = a


@njit(cache=True, inline="always")
def drive_columns(B, H, dt, drv, gm_col, F):
    """This step's ``G = B [H, E_gm]`` on the live drive columns ``drv`` into ``F[:, 9:]``.

    ``drv`` (n_f - 9,): drive columns ``0..20`` (sensor constants, ``G = B H``) or
    ``21 + 3 g + m`` (component ``m`` of Gauss-Markov process ``g``: ``dt B[:, gm_col[g] + m]``,
    ``gm_col`` 0 for a gyro process, 3 for an accelerometer one); ``F`` (9, n_f) holds
    ``[A_k, G_k]`` for :func:`compact_propagate`.
    """
    for q in range(drv.shape[0]):
        c = drv[q]
        if c < 21:
            for i in range(9):
                acc = 0.0
                for l in range(6):
                    acc += B[i, l] * H[l, c]
                F[i, 9 + q] = acc
        else:
            col = gm_col[(c - 21) // 3] + (c - 21) % 3
            for i in range(9):
                F[i, 9 + q] = dt * B[i, col]


@njit(cache=True, inline="always")
def compact_propagate(P, F, B, qin, phi, q, cpl, qx, dt, Y, Pn):
    """``P <- F P F^T + Q`` for one step on a compact ``P`` (module docstring), in place.

    ``F`` (9, n_f) = ``[A_k, G_k]`` on the navigation errors and the live drive states
    (compact ``0..n_f-1``); ``phi``, ``q`` (n - 9,) of the compact slow states ``9..n-1``,
    ``cpl`` (n_c, 2) compact indices; ``Y`` (9, n) and ``Pn`` (9, 9) work arrays. The
    navigation block is computed on its upper triangle; the loops run over contiguous rows.
    """
    n = P.shape[0]
    nf = F.shape[1]
    nc = cpl.shape[0]
    # Y = F P[:n_f]
    for i in range(9):
        for j in range(n):
            Y[i, j] = 0.0
        for l in range(nf):
            f = F[i, l]
            if f != 0.0:
                for j in range(n):
                    Y[i, j] += f * P[l, j]
    for i in range(9):
        for j in range(i, 9):
            acc = 0.0
            for l in range(nf):
                acc += Y[i, l] * F[j, l]
            nav_entry(Pn, i, j, acc, B, qin)
    for i in range(9):
        for c in range(9, n):
            P[i, c] = phi[c - 9] * Y[i, c]
        for e in range(nc):
            P[i, cpl[e, 0]] += dt * Y[i, cpl[e, 1]]
        for c in range(9, n):
            P[c, i] = P[i, c]
    _slow_block_compact(P, _NO_LIVE, n, phi, q, cpl, qx, dt, Pn)


@njit(cache=True, inline="always")
def reset_states(P, k, reset_step, reset_state, reset_sigma, ri, est):
    """Apply the resets scheduled at sample ``k`` from position ``ri``; return the next position.

    Each reset state is redrawn from its prior: its row and column of ``P`` (if given, size
    > 0: the linearised closed-loop filter carries no covariance) are zeroed, its variance set
    to ``reset_sigma^2``, and its estimate ``est`` (if given, size > 0) returns to the prior
    mean 0.
    """
    d = P.shape[0]
    n = reset_step.shape[0]
    while ri < n and reset_step[ri] == k:
        i = reset_state[ri]
        if d > 0:
            for j in range(d):
                P[i, j] = 0.0
                P[j, i] = 0.0
            P[i, i] = reset_sigma[i] * reset_sigma[i]
        if est.shape[0] > 0:
            est[i] = 0.0
        ri += 1
    return ri


@njit(cache=True, inline="always")
def copy_states(P, k, copy_step, copy_dst, copy_src, ci):
    """Apply the clone copies scheduled at the end of sample ``k`` from position ``ci``; return
    the next position.

    Each clone state ``copy_dst[j]`` becomes a copy of ``copy_src[j]``
    (:mod:`lunarnav.aiding.models.states`): its row and column of ``P`` are set to the source's, its
    variance to the source's variance (``x <- T x``, ``P <- T P T^T``). Clones copy
    non-clone states only, so the copies of one sample commute.
    """
    d = P.shape[0]
    n = copy_step.shape[0]
    while ci < n and copy_step[ci] == k:
        c, s = copy_dst[ci], copy_src[ci]
        for j in range(d):
            P[c, j] = P[s, j]
        for j in range(d):
            P[j, c] = P[j, s]
        P[c, c] = P[s, s]
        ci += 1
    return ci

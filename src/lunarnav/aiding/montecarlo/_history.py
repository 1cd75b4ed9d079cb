"""The closed-loop epoch loop of both Monte Carlo filters (numba): one history, one source.

Each of its two compiled functions runs one history of the aided filter on its IMU increments and
measurements, in the filter's step order (:mod:`lunarnav.aiding.filter._kalman`): at each sample
the estimate resets, the epoch's rows (each met by the gate's lock-out recovery,
:func:`lunarnav.aiding.montecarlo._closed_loop.row_admission`, then updated), the feedback of the
epoch's estimate, the outputs, the clone copies, the end of the sample (clone, compensated IMU
step, slow estimates) and the covariance propagation. The two filters differ only in where the
gains come from:

* :data:`extended_history` (its ``own`` an
  :data:`lunarnav.aiding.montecarlo._extended_filter.Extended`): the extended Kalman filter --
  the history propagates its own covariance and each row is
  :func:`lunarnav.aiding.montecarlo._extended_filter.extended_row` (Jacobian and gain at the
  navigated state, Joseph update);
* :data:`shared_history` (its ``own`` a :data:`lunarnav.aiding.montecarlo._gain_filter.Shared`):
  the linearised filter on the covariance analysis' stored gains
  (:func:`lunarnav.aiding.montecarlo._gain_filter.shared_row`); no covariance per history (its
  resets redraw the estimates only).

Both are compiled from the one source in :func:`_closed_loop_history`: the factory's flag
``extended`` is a constant of each compiled function (a closure's), so numba prunes the other
filter's branches before typing and each filter's machine code holds only its own steps, with
the same flags (``fastmath``). Each is cached on its own (numba keys a closure's cache entry by
its cell contents; the folder by the package's source, :mod:`lunarnav.core.jit`).

The extended filter's row is called, not inlined (``inline="always"``): numba's inliner copies
a callee's IR block by block, each copy with the callee's whole variable scope, so its cost grows
with the square of the callee's size, and the extended row holds the iterated, ZARU and Joseph
updates with their observation kernels. Inlined, the row made the extended loop's inlining pass
61 s of a 128 s compile against 17 s of 70 s for the loop written out (benchmarks/aiding.py
``--hours 0.1 --histories 2 --threads 1``, fresh cache, CPU seconds); compiled on its own, with
the loop's flags, it is typed and lowered once and the extended filter's products stay
bit-identical (nothing is computed across the call: the row reads and writes the loop's arrays).
Inside the row, the covariance kernels it met three times over (the Joseph update, the gate's
test, the gain; the re-admission's inflation) are called the same way
(:func:`lunarnav.aiding.montecarlo._closed_loop.joseph_row` and its kin, compiled once with the
row's flags): the extended history's cold compile went from 94 to 58 CPU seconds
(``benchmarks/compile.py``; the row 65 -> 33 s), its products bit for bit the same.
The row's function of the state (every observation kernel, by type code) is met in three places
of the row (the plain row's prediction, the iterated update, the second-order range row): it is
called the same way (:func:`lunarnav.aiding.montecarlo._closed_loop.evaluate_row`, through
:data:`lunarnav.aiding.montecarlo._closed_loop.predict_called`): the paper circle's extended
history compiled cold in 35-37 CPU seconds against 46 (the row 22 -> 9 s and ``evaluate_row``
3 s; its signature from the aiding job, the two trees compiled side by side on one loaded
machine), every history of the Monte Carlo tests bit for bit the same. Calling the loop's
covariance propagation (:func:`lunarnav.aiding.filter._kalman.propagate`) the same way saved
nothing (37.0 s either way, measured side by side): it stays inlined.
The linearised filter's empty Jacobian ``no_h`` (size 0: the observation kernels compute the
value only) is allocated in the loop, not passed in: from its allocation the compiler knows its
size, drops the kernels' Jacobian branches and compiles the prediction exactly as the linearised
filter's own loop did before the two loops were one; passed in from Python (a field of
``Shared``), the branches stay and ``fastmath`` arranged the prediction's sums differently, so
121 of the suite's 2,205 linearised histories moved by up to 2.3e-10 m (found by recording every
history of the Monte Carlo tests before and after the merge and comparing them bit for bit).
The linearised filter's row is small and stays inlined
(:mod:`lunarnav.aiding.montecarlo._gain_filter`). The row's sample ``kc`` and index ``mi`` start
as ``np.int64(0)``: from a literal ``0`` numba typed the call while the loop's phi was still
``Literal[int](0)`` and compiled the row twice.
"""

import numpy as np

from lunarnav.aiding.filter import _kalman
from lunarnav.aiding.filter import gate as _gate
from lunarnav.aiding.montecarlo import _closed_loop as _loop
from lunarnav.aiding.montecarlo import _extended_filter as _ext
from lunarnav.aiding.montecarlo import _gain_filter as _lin
from lunarnav.core import _mechanization as _mech
from lunarnav.core.jit import njit

__all__ = ["extended_history", "shared_history"]


def _closed_loop_history(extended):
    """The epoch loop compiled for one filter: ``extended`` True the extended filter, False the
    linearised filter on the shared gains (module docstring)."""
    linearised = not extended

    @njit(cache=True, nogil=True, fastmath=True)
    def closed_loop_history(
        dth, dvm, truth, rows, z, sensor, book, dyn, const, r0, v0, C0, out_r, out_v, out_a, out_g, gate,
        group, recover, rbook, status, own,
    ):  # fmt: skip
        """One closed-loop history.

        Parameters
        ----------
        dth, dvm : (n_steps, 3) [rad, m/s]
            Measured IMU increments, body frame.
        truth, rows, sensor, book, dyn, const
            The bundles of :mod:`lunarnav.aiding.montecarlo.runner` (``Truth``, ``Sensor``,
            ``Bookkeeping``, ``Constants``) and :mod:`lunarnav.aiding.filter._kalman` (``Rows``:
            its ``h_nav`` the schedule's Jacobian rows on ``[dr_i, dv_i, psi_i]`` at the true state,
            which the shared gains go with; ``Dynamics``).
        z : (m,) [m or m/s]
            The history's measurements.
        r0, v0 : (3,) [m, m/s]; C0 : (3, 3)
            Initial navigated position, velocity (frame ``i``) and attitude ``C_ib``.
        out_r, out_v : (n_dec, 3) [m, m/s]
            Outputs: position and Moon-relative velocity error (error frame) at the output samples.
        out_a : (n_dec, 3) [rad]
            Output: attitude error ``psi`` (``C_nav = (I - [psi x]) C_true``) in the error frame.
        out_g : (n_dec, 3) [rad/s]
            Output: the gyro bias estimate at the output samples.
        gate : (m,)
            Each row's chi-square threshold on ``nu^2 / S`` (0: not gated;
            :mod:`lunarnav.aiding.filter.gate`).
        group : (m,) int64; recover : int; rbook : (5, n_groups) int64
            Each row's gate group, the gate's ``recover_after`` (0: no lock-out recovery) and its
            :func:`lunarnav.aiding.filter.gate.recovery_book`.
        status : (m,) int8
            Output: each row's :data:`lunarnav.aiding.filter.gate.ACCEPTED` or ``REJECTED`` (0: not
            processed).
        own
            The filter's own inputs and outputs (module docstring): the extended filter's
            ``Extended(P0, out_P)``, the linearised filter's ``Shared(gains, S, res)``.
        """
        dec = truth.dec
        m_step, m_ok = rows.step, rows.usable
        fb_sign, clone_steps, c0, rs = book.fb_sign, book.clone_steps, book.clone0, book.resets
        n_steps = dth.shape[0]
        if extended:
            w = _ext.workspace(own.P0, dyn, rs, rows.val.shape[1])
            P = w.P
            d = P.shape[0]
        else:
            P = np.empty((0, 0))  # no covariance per history: resets redraw the estimates only
            d = own.gains.shape[1]
            no_h = np.empty(0)  # the kernels skip the Jacobian (allocated here: module docstring)
        pr = r0.copy()  # the visual odometry's cloned pose (position, C_ib) and its sample
        pC = C0.copy()
        # the row's sample and index typed int64 from the start: from a literal 0 numba would
        # compile the row function twice (once while the loop's phi still types them Literal[int])
        kc = np.int64(0)
        ci = 0
        qi = 0
        r = r0.copy()
        v = v0.copy()
        C = C0.copy()
        est = np.zeros(d)  # sensor and augmented estimates (state-indexed; nav entries unused)
        x = np.zeros(d)
        eg = np.empty(3)
        ea = np.empty(3)
        n_m = m_step.shape[0]
        mi = np.int64(0)
        di = 0
        ri = 0
        gx, gy, gz = _mech.gravity(r[0], r[1], r[2], const.gm)
        for k in range(n_steps + 1):
            ri = _kalman.reset_states(P, k, rs.reset_step, rs.reset_state, rs.reset_sigma, ri, est)
            if mi < n_m and m_step[mi] == k:
                for i in range(d):
                    x[i] = 0.0
                while mi < n_m and m_step[mi] == k:
                    if not m_ok[mi]:
                        if linearised:
                            own.res[mi] = 0.0
                        mi += 1
                        continue
                    # ---- the gate's lock-out recovery (lunarnav.aiding.filter.gate): how the row is met
                    g = group[mi]
                    mode, thr = _loop.row_admission(gate[mi], g, rbook)
                    if mode == 0:  # its source excluded
                        status[mi] = _gate.REJECTED
                        if linearised:
                            own.res[mi] = 0.0
                        mi += 1
                        continue
                    if extended:
                        status[mi] = _ext.extended_row(
                            mi, k, kc, thr, g, z, dth, rows, sensor, book, dyn, const, recover, rbook, r, v,
                            C, pr, pC, est, x, w,
                        )  # fmt: skip
                    else:
                        status[mi] = _lin.shared_row(
                            mi, k, kc, thr, g, z, dth, rows, sensor, dyn, recover, rbook, r, v, C, pr, pC,
                            est, x, no_h, own,
                        )  # fmt: skip
                    mi += 1
                gx, gy, gz = _loop.end_epoch(x, r, v, C, est, fb_sign, const, c0, pr, pC)
            if di < dec.shape[0] and dec[di] == k:
                _loop.history_out(
                    r, v, C, est, truth, k, const.omega, out_r[di], out_v[di], out_a[di], out_g[di]
                )
                if extended:
                    for a in range(3):
                        for b in range(3):
                            own.out_P[di, a, b] = P[a, b]
                di += 1
            if k == n_steps:
                break
            if extended:  # ---- the clone copies at the end of the sample (covariance)
                ci = _kalman.copy_states(P, k, rs.copy_step, rs.copy_dst, rs.copy_src, ci)
            # ---- the cloned pose, the compensated IMU step, the slow states' estimates
            qi, kc, gx, gy, gz = _loop.end_sample(
                k, clone_steps, qi, kc, dth[k], dvm[k], est, sensor, dyn, const, eg, ea, r, v, C, gx, gy, gz,
                pr, pC,
            )  # fmt: skip
            if extended:
                _kalman.propagate(
                    P, dyn.A[k], dyn.G[k], dyn.B[k], dyn.qin, dyn.phi, dyn.q, dyn.couplings, dyn.q_cross,
                    dyn.dt, w.Y, w.Pn, w.live,
                )  # fmt: skip
        return 0

    return closed_loop_history


#: The extended Kalman filter's history (``own``: ``Extended``).
extended_history = _closed_loop_history(True)
#: The linearised filter's history on the covariance analysis' gains (``own``: ``Shared``).
shared_history = _closed_loop_history(False)

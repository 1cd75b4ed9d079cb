"""Covariance analysis of the aided filter: LinCov with measurement updates.

Filter state: :mod:`lunarnav.aiding.models.states` (the LinCov error state of
:mod:`lunarnav.core.lincov` -- navigation errors, random-constant sensor parameters,
Gauss-Markov biases -- plus augmented states: rover clock bias [m] and drift [m/s] when
a one-way (relay) source is used, a range bias per source with a nonzero
``bias_sigma`` (:class:`lunarnav.aiding.models.measurements.LinkModel`), ...).

Propagation uses lincov's per-step matrices (``A_k``, ``B_k``, ``H_k`` of
:func:`lunarnav.core.lincov.step_matrices`, surface projection included: on a draped track the
hold to the ground under the truth, docs/physics.md#surface-mode-terrain) in the partitioned
form ``F = [[A_k, G_k], [0, Phi_s]]`` with ``G_k = B_k [H_k, E_gm]`` and ``Phi_s`` the
transition of the slow states (1 for constants and biases, ``exp(-dt/tau)`` for
Gauss-Markov, ``[[1, dt], [0, 1]]`` for the clock); process noise ``B_k diag(q_in) B_k^T``
(ARW/VRW), the Gauss-Markov driving noise and the clock's ``h_0``/``h_-2`` noise
(:func:`lunarnav.aiding.models.measurements.clock_process_noise`); compiled steps in
:mod:`lunarnav.aiding.filter._kalman`. With no measurement this is *the same linear recursion*
as :func:`lunarnav.core.lincov.covariance` (only the bookkeeping differs), so the covariance
equals the IMU-only LinCov to rounding, on the smooth sphere and on draped tracks alike
(``tests/test_aiding.py``, ``tests/test_aided_ground.py``).

Updates: at each measurement epoch every scalar measurement of the
:class:`lunarnav.aiding.filter.schedule.Schedule` is processed in turn (measurements are
independent given the state) with the Joseph form
``P <- (I - K h) P (I - K h)^T + K R K^T``, ``K = P h^T / (h P h^T + R)``. The filter is
linearised about the truth; the Jacobians ``h`` are those of
:mod:`lunarnav.aiding.models.measurements`. States with reset steps are redrawn from their prior
at those samples, before the sample's measurements.

Speed: the recursion costs ``O(9 (9 + n_drive) n_live)`` per step, in numba, over the
live states only (:func:`lunarnav.aiding.filter._kalman.live_states`: zero-sigma sensor terms are
skipped); about 0.2-0.4 s for 6 h at 1 Hz with the paper's IMU (``benchmarks/aiding.py``).
"""

import dataclasses
import weakref
from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from lunarnav.aiding.filter import _kalman
from lunarnav.aiding.filter import schedule as _schedule
from lunarnav.aiding.filter import smoother as _smoother
from lunarnav.aiding.models import states as _states
from lunarnav.aiding.models.measurements import DEFAULT_CLOCK, DEFAULT_LINKS
from lunarnav.core import imu as _imu
from lunarnav.core import lincov as _lincov
from lunarnav.core.constants import OMEGA_MOON
from lunarnav.core.jit import njit
from lunarnav.core.navigation_errors import C_ni_along

__all__ = ["AidedCovariance", "Compact", "Slow", "Steps", "covariance", "dynamics", "flop_count"]

#: The per-step arrays of the compact recursion (:func:`_step_arrays`): ``A`` (n_steps, 9, 9),
#: ``B`` (n_steps, 9, 6), ``H`` (n_steps, 6, 21) of :func:`lunarnav.core.lincov.step_matrices`,
#: ``qin`` (6,) the ARW/VRW variance per step [rad^2, m^2/s^2], ``dt`` [s].
Steps = namedtuple("Steps", "A B H qin dt")
#: The compact slow states' ``phi``, ``q`` (n - 9,), ``couplings`` (n_c, 2) int64 (compact
#: indices) and ``q_cross`` (n_c,): the fields of :data:`lunarnav.aiding.filter._kalman.Dynamics`
#: of the same names, in the compact order (:func:`_compact_layout`).
Slow = namedtuple("Slow", "phi q couplings q_cross")
#: The compact order (:func:`_compact_layout`): ``order`` (n,) int64 the full index of each
#: compact state, ``drv`` (n_f - 9,) int64 the drive columns of the live drive states,
#: ``gm_col`` (n_gm,) int64 the column of ``B`` each Gauss-Markov process drives
#: (:func:`_gm_columns`).
Compact = namedtuple("Compact", "order drv gm_col")


@dataclass(frozen=True)
class AidedCovariance:
    """Covariance analysis of the aided filter along one track.

    Attributes
    ----------
    t : (n_time,) [s]
    position_sigma, velocity_sigma, attitude_sigma : (n_time, 3) [m, m/s, rad]
        Posterior 1-sigma in the error frame of :func:`lunarnav.core.navigation_errors.C_ni_along`
        (as :class:`lunarnav.core.lincov.LinCov`).
    t_cov : (n_dec,) [s]; P : (n_dec, n_state, n_state); C_ni : (n_dec, 3, 3)
    schedule : lunarnav.aiding.filter.schedule.Schedule
    n_meas : (n_time,) int
        Scalar measurements processed at each sample.
    gains : (m, n_state) or None
        The Kalman gain of every scalar measurement (``store_gains``).
    P0 : (n_state, n_state)
    attitude_extra : (3, 3) [rad^2]
        The initial attitude knowledge beyond the IMU model's
        (:func:`lunarnav.aiding.models.states.attitude_prior`).
    smoothed_position_sigma, smoothed_velocity_sigma, smoothed_attitude_sigma : (n_time, 3) or None
        RTS-smoothed 1-sigma (``smooth=True``; :mod:`lunarnav.aiding.filter.smoother`): the
        uncertainty of a post-processed solution that uses every measurement of the run.
    P_smoothed : (n_dec, n_state, n_state) or None
        Smoothed covariance at ``t_cov``.
    """

    t: np.ndarray
    position_sigma: np.ndarray
    velocity_sigma: np.ndarray
    attitude_sigma: np.ndarray
    t_cov: np.ndarray
    P: np.ndarray
    C_ni: np.ndarray
    schedule: _schedule.Schedule
    n_meas: np.ndarray
    gains: np.ndarray
    P0: np.ndarray
    attitude_extra: np.ndarray
    smoothed_position_sigma: np.ndarray = None
    smoothed_velocity_sigma: np.ndarray = None
    smoothed_attitude_sigma: np.ndarray = None
    P_smoothed: np.ndarray = None


def dynamics(track, model, states, vertical):
    """Per-step arrays of the partitioned recursion (:class:`lunarnav.aiding.filter._kalman.Dynamics`).

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    model : lunarnav.core.imu.ImuModel (resolved)
    states : lunarnav.aiding.models.states.StateLayout
    vertical : {"surface", "free"}
    """
    A, B, H, qin, dt = _step_arrays(track, model, vertical)
    gms = states.gm
    nd = 21 + 3 * len(gms)
    n = A.shape[0]
    G = np.empty((n, 9, nd))
    G[:, :, :21] = B @ H
    for i, col in enumerate(_gm_columns(states)):
        G[:, :, 21 + 3 * i : 24 + 3 * i] = dt * B[:, :, col : col + 3]
    return _kalman.Dynamics(
        A,
        np.ascontiguousarray(G),
        B,
        qin,
        np.ascontiguousarray(states.phi),
        np.ascontiguousarray(states.q),
        np.ascontiguousarray(states.couplings),
        np.ascontiguousarray(states.q_cross),
        dt,
    )


#: The step matrices of the last track analysed, per vertical mode (:func:`_step_arrays`),
#: weakly keyed: one entry, dropped with its track.
_STEP_CACHE = weakref.WeakKeyDictionary()


def _step_arrays(track, model, vertical):
    """``A, B, H`` (:func:`_step_matrices`), ``qin`` (6,) the ARW/VRW variance per step, ``dt`` [s]."""
    dt = float(track.dt)
    A, B, H = _step_matrices(track, vertical)
    qin = np.r_[np.full(3, model.gyro_arw**2 * dt), np.full(3, model.accel_vrw**2 * dt)]
    return A, B, H, qin, dt


def _step_matrices(track, vertical):
    """``A, B, H`` of :func:`lunarnav.core.lincov.step_matrices`, contiguous.

    They depend on the track and the vertical mode only, not on the IMU or the sources, so
    the architectures of a trade (:func:`lunarnav.aiding.trades.trades.run`) and the Monte
    Carlo that follows share one computation: the arrays of the last track are kept
    (:data:`_STEP_CACHE`; a :class:`lunarnav.core.tracks.Track` is immutable and compares by
    identity). Callers must not modify them (no kernel does).
    """
    per_mode = _STEP_CACHE.get(track)
    if per_mode is None:
        _STEP_CACHE.clear()
        per_mode = _STEP_CACHE[track] = {}
    if vertical not in per_mode:
        per_mode[vertical] = tuple(np.ascontiguousarray(a) for a in _lincov.step_matrices(track, vertical))
    return per_mode[vertical]


def _gm_columns(states):
    """(n_gm,) int64: the column of ``B`` (0 gyro, 3 accelerometer) driven by each Gauss-Markov process."""
    return np.array([0 if kind == "gyro" else 3 for kind, _s, _t in states.gm], np.int64)


def _compact_layout(P0, states, schedule):
    """The compact state order of :mod:`lunarnav.aiding.filter._kalman` and the run's arrays in it.

    Returns ``order`` (n,) the full index of each compact state (the live states of
    :func:`lunarnav.aiding.filter._kalman.live_states`, the clones' sources included, in
    index order: navigation, live drive states, the others), ``drv`` (n_f - 9,) the drive
    columns of the live drive states, ``slow`` (:data:`Slow` of the compact slow states),
    ``resets`` (:data:`lunarnav.aiding.filter._kalman.Resets` in compact indices), ``idx``
    (m, K_EXTRA) the rows' extra Jacobian entries in compact indices (-1: unused, or a state
    that is not live -- ``P`` is zero there, so the term is zero) and ``P0`` compact.
    """
    st = states
    order = _kalman.live_states(P0, st.q, st.couplings, np.concatenate((st.always_live, st.copy_src)))
    n_drive = 21 + 3 * len(st.gm)
    drv = order[(order >= 9) & (order < 9 + n_drive)] - 9
    pos = np.full(st.n_state + 1, -1, np.int64)  # pos[-1]: the "unused" index -1 maps to -1
    pos[order] = np.arange(order.size)
    slow_full = order[9:] - 9
    slow = Slow(
        np.ascontiguousarray(st.phi[slow_full]),
        np.ascontiguousarray(st.q[slow_full]),
        np.ascontiguousarray(pos[st.couplings].reshape(-1, 2)),
        np.ascontiguousarray(st.q_cross),
    )
    resets = _kalman.Resets(
        st.reset_step,
        np.ascontiguousarray(pos[st.reset_state]),
        np.ascontiguousarray(st.reset_sigma[order]),
        st.copy_step,
        np.ascontiguousarray(pos[st.copy_dst]),
        np.ascontiguousarray(pos[st.copy_src]),
    )
    idx = np.ascontiguousarray(pos[schedule.idx])
    return order, drv.astype(np.int64), slow, resets, idx, np.ascontiguousarray(P0[np.ix_(order, order)])


@njit(cache=True)
def _kf_kernel(steps, slow, compact, resets, P0, Cni, omega, dec, rows, store, var, P_dec, K_out, n_meas):
    """The covariance recursion along the track on the compact ``P`` (:func:`_compact_layout`).

    ``steps`` :data:`Steps`, ``slow`` :data:`Slow`, ``compact`` :data:`Compact`, ``resets``
    :data:`lunarnav.aiding.filter._kalman.Resets` (the clone copies at the end of a sample,
    after its outputs), ``rows`` :data:`lunarnav.aiding.filter._kalman.Rows` of the schedule;
    ``P0`` and every state index compact. Outputs (full state indices): ``var`` (n_time, 9)
    ENU variances, ``P_dec`` (n_dec, d, d) (zeroed), ``K_out`` (m, d) (zeroed) if ``store``,
    ``n_meas`` (n_time,).
    """
    A, B, H, qin, dt = steps.A, steps.B, steps.H, steps.qin, steps.dt
    phi, q, cpl, qx = slow.phi, slow.q, slow.couplings, slow.q_cross
    order, drv, gm_col = compact.order, compact.drv, compact.gm_col
    m_step, m_hn, m_idx, m_val, m_R, m_ok = rows.step, rows.h_nav, rows.idx, rows.val, rows.R, rows.usable
    n_steps = A.shape[0]
    n = P0.shape[0]
    P = P0.copy()
    F = np.zeros((9, 9 + drv.shape[0]))
    Y = np.zeros((9, n))
    Pn = np.empty((9, 9))
    PhT = np.zeros(n)
    K = np.zeros(n)
    Mh = np.zeros(n)
    Co = np.zeros((9, 9))
    Mo = np.empty((9, 9))
    no_est = np.empty(0)
    n_m = m_step.shape[0]
    n_dec = dec.shape[0]
    mi = 0
    di = 0
    ri = 0
    ci = 0
    for k in range(n_steps + 1):
        ri = _kalman.reset_states(P, k, resets.reset_step, resets.reset_state, resets.reset_sigma, ri, no_est)
        # ---- measurement updates at sample k (sequential scalars, Joseph form)
        while mi < n_m and m_step[mi] == k:
            if m_ok[mi]:
                _kalman.symmetric_update(P, m_hn[mi], m_idx[mi], m_val[mi], m_R[mi], PhT, K, Mh)
                if store:
                    for i in range(n):
                        K_out[mi, order[i]] = K[i]
                n_meas[k] += 1
            mi += 1
        # ---- outputs: pos C dr; vel C (dv - w x dr); att C psi
        var[k, :] = 0.0
        _lincov.add_enu_variances(Cni, k, omega, P, Co, Mo, var)
        if di < n_dec and dec[di] == k:
            for i in range(n):
                for j in range(n):
                    P_dec[di, order[i], order[j]] = P[i, j]
            di += 1
        if k == n_steps:
            break
        ci = _kalman.copy_states(P, k, resets.copy_step, resets.copy_dst, resets.copy_src, ci)
        for i in range(9):
            for j in range(9):
                F[i, j] = A[k, i, j]
        _kalman.drive_columns(B[k], H[k], dt, drv, gm_col, F)
        _kalman.compact_propagate(P, F, B[k], qin, phi, q, cpl, qx, dt, Y, Pn)
    return 0


def covariance(
    track,
    model,
    sources=(),
    links=None,
    clock=None,
    vertical="surface",
    initial_position_sigma=0.0,
    initial_velocity_sigma=0.0,
    decimate_s=60.0,
    store_gains=False,
    initial_attitude_sigma=0.0,
    initial_heading_sigma=0.0,
    smooth=False,
    rover=None,
):
    """Covariance analysis (LinCov with measurement updates) of the aided filter.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    model : lunarnav.core.imu.ImuModel or anything :func:`lunarnav.core.imu.resolve_imu` takes
    sources : sequence of lunarnav.aiding.models.measurements.Source
        Empty: the IMU-only LinCov.
    links : mapping kind -> LinkModel or None
        Default :data:`lunarnav.aiding.models.measurements.DEFAULT_LINKS`.
    clock : lunarnav.aiding.models.measurements.ClockModel or None
    vertical : {"surface", "free"}
    initial_position_sigma, initial_velocity_sigma : float [m, m/s]
        Isotropic prior of the initial position and velocity error (horizontal only in
        surface mode); 0 for the paper's known start.
    decimate_s : float [s]
        Spacing of the stored full covariance.
    store_gains : bool
        Keep the gain of every scalar measurement.
    initial_attitude_sigma, initial_heading_sigma : float [rad]
        Initial level (tilt) and heading 1-sigma beyond the IMU model's initial attitude
        error; 0 (the paper's assumption) adds nothing.
    rover : lunarnav.aiding.models.rover.RoverSensors or None
        The rover's own sensors (:mod:`lunarnav.aiding.models.rover`); None: radio only.
    smooth : bool
        Also run the fixed-interval RTS smoother (:mod:`lunarnav.aiding.filter.smoother`; about
        twice the filter's cost plus a ``d x d`` eigen-decomposition per sample).

    Returns
    -------
    AidedCovariance
    """
    _lincov._check_vertical(vertical)
    model = _imu.resolve_imu(model)
    links = dict(DEFAULT_LINKS) if links is None else dict(links)
    clock = DEFAULT_CLOCK if clock is None else clock
    sched = _schedule.schedule(track, model, list(sources), links, clock, rover=rover)
    st = sched.states
    att = _states.attitude_prior(track, initial_attitude_sigma, initial_heading_sigma)
    P0 = _states.initial_covariance(
        track, model, st, float(initial_position_sigma), float(initial_velocity_sigma), vertical, att
    )
    A, B, H, qin, dt = _step_arrays(track, model, vertical)
    order, drv, slow, resets, idx, P0c = _compact_layout(P0, st, sched)
    dec = _lincov._decimation(track, decimate_s)
    Cni = np.ascontiguousarray(C_ni_along(track))
    n_time = track.t.size
    var = np.zeros((n_time, 9))
    P_dec = np.zeros((dec.size, st.n_state, st.n_state))
    m = sched.step.size
    K_out = np.zeros((m if store_gains else 1, st.n_state))
    n_meas = np.zeros(n_time, np.int64)
    _kf_kernel(
        Steps(A, B, H, qin, dt),
        slow,
        Compact(order, drv, _gm_columns(st)),
        resets,
        P0c,
        Cni,
        OMEGA_MOON,
        dec,
        _kalman.rows_of(sched, idx),
        bool(store_gains),
        var,
        P_dec,
        K_out,
        n_meas,
    )
    sig = np.sqrt(np.maximum(var, 0.0))
    out = AidedCovariance(
        np.asarray(track.t, float),
        sig[:, 0:3],
        sig[:, 3:6],
        sig[:, 6:9],
        np.asarray(track.t, float)[dec],
        P_dec,
        Cni[dec],
        sched,
        n_meas,
        K_out if store_gains else None,
        P0,
        att,
    )
    if not smooth:
        return out
    sig_s, P_s = _smoother.smoothed_covariance(out, dynamics(track, model, st, vertical), Cni, OMEGA_MOON)
    return dataclasses.replace(
        out,
        smoothed_position_sigma=sig_s[:, 0:3],
        smoothed_velocity_sigma=sig_s[:, 3:6],
        smoothed_attitude_sigma=sig_s[:, 6:9],
        P_smoothed=P_s,
    )


def flop_count(aided, track, vertical="surface"):
    """Floating-point operations of one covariance analysis, counted from the compiled loops.

    ``aided`` an :class:`AidedCovariance` of ``track``. A multiply or add is one flop.
    Returns a dict: ``live`` (states of the compact ``P``), ``kernel`` (what
    :func:`_kf_kernel` performs: :func:`lunarnav.aiding.filter._kalman.drive_columns`,
    :func:`lunarnav.aiding.filter._kalman.compact_propagate` over the nonzero entries of
    ``[A_k, G_k]`` -- the ``A`` entries counted per step, the ``G`` columns from their
    pattern over the run -- :func:`lunarnav.aiding.filter._kalman.symmetric_update` per
    scalar row, the ENU output per sample) and ``dense`` (the straightforward recursion over
    all ``d`` states: ``F P F^T + Q`` as two ``d x d x d`` products, ``4 d^3 + d^2``, and each
    scalar Joseph update in its rank-one form, ``11 d^2 + 3 d``, plus the same outputs).
    """
    sched = aided.schedule
    st = sched.states
    A, B, H = _step_matrices(track, vertical)
    order, drv, slow, _resets, idx, _P0c = _compact_layout(aided.P0, st, sched)
    n, nf, d = order.size, 9 + drv.size, st.n_state
    n_steps = A.shape[0]
    nz_b, nz_h = np.any(B != 0.0, axis=0), np.any(H != 0.0, axis=0)
    gm_col = _gm_columns(st)
    g_nnz = sum(
        int((nz_b @ nz_h[:, c]).astype(bool).sum()) if c < 21 else int(nz_b[:, gm_col[(c - 21) // 3]].sum())
        for c in drv
    )
    nc = slow.couplings.shape[0]
    n_gm = int(np.count_nonzero(slow.phi != 1.0))
    per_step = (
        sum(108 if c < 21 else 9 for c in drv)  # drive_columns
        + 2 * n * g_nnz  # Y: the G part
        + 45 * (2 * nf + 18)  # the navigation block, upper triangle
        + 9 * (n - 9)
        + 18 * nc  # cross block
        + 2 * n_gm * (n - 9)
        + 4 * nc * (n - 9)
        + (n - 9)
        + 2 * nc  # slow block
    )
    y_a = 2 * n * int(np.count_nonzero(A))  # Y: the A part, nonzero entries of every step
    output = 9 * 9 * 9 * 2 + 81 * 2
    ok = sched.usable
    nh = np.where(np.any(sched.h_nav[:, 6:9] != 0.0, axis=1), 9, 6)[ok]
    ne = np.count_nonzero(idx[ok] >= 0, axis=1)
    upd = int(np.sum(6 * n * (nh + ne) + 2 * (nh + ne) + n)) + int(ok.sum()) * (15 * n * (n + 1) // 2)
    kernel = n_steps * per_step + y_a + upd + (n_steps + 1) * output
    dense = n_steps * (4 * d**3 + d**2) + int(ok.sum()) * (11 * d**2 + 3 * d) + (n_steps + 1) * output
    return {"live": n, "kernel": kernel, "dense": dense}

"""Compiled steps the two closed-loop filters of the Monte Carlo share (numba, inlined).

The extended Kalman filter (:func:`lunarnav.aiding.montecarlo._extended_filter.extended_row`) and the
linearised filter on the covariance analysis' gains
(:func:`lunarnav.aiding.montecarlo._gain_filter.shared_row`) differ only in where their gains come
from; what they do to the navigation state is the same and lives here once:

* :func:`feed_back` -- apply an epoch's error estimate ``x`` (``r -= dr^``, ``v -= dv^``,
  ``C <- exp([psi^ x]) C``, sensor and augmented estimates ``p^ += fb_sign dp^``), hold a
  surface rover on the sphere (on a draped track the hold is the step's, below);
* :func:`imu_step` -- compensate one IMU step's increments with the current sensor
  estimates (biases, scale factors and non-orthogonalities, Gauss-Markov biases) and
  mechanise it with the strapdown engine's step (:func:`lunarnav.core._mechanization.advance`),
  surface-held as the IMU-only kernel holds it (:mod:`lunarnav.core._strapdown_kernel`): on the
  sphere, or on a draped track to the ground under the truth
  (:func:`lunarnav.core._mechanization.ground`, the Monte Carlo's ``Constants.ground``);
* :func:`propagate_estimates` -- the slow states' estimates over one step (Gauss-Markov
  decay, integrating pairs such as the clock's bias and drift);
* :func:`navigation_error_out`, :func:`attitude_error_out` -- the position, velocity and attitude
  errors in the error frame, the filters' output;
* :func:`feed_back_clone`, :func:`take_clone` -- the visual odometry's clone of the pose
  (position and ``C_ib`` at the baseline start, :mod:`lunarnav.aiding.models.rover`): corrected by
  the clone states' estimates like the pose itself, re-taken at each baseline start.
* :func:`iterated_update` -- the iterated extended filter's update of a row whose Jacobian
  depends on the state (the odometer's ``(1 + s) v_bx``): Gauss-Newton relinearisation;
* :func:`zaru_innovation`, :func:`zaru_residual` -- a ZARU row's innovation: the history's
  own gyro output over the row's interval, compensated as :func:`imu_step` compensates it
  (:func:`gyro_error_estimate`), less the Moon's rate in the navigated body axes; its residual
  less the row's share of the epoch's estimate so far;
* :data:`predict`, :func:`augmented_prediction`, :func:`partial_prediction` -- the other rows'
  prediction at the navigated state (visual odometry against the cloned pose), the augmented
  estimates' part and the row's ``h x`` of the epoch's estimate so far (sequential scalars);
* :func:`row_admission` -- how the innovation gate's lock-out recovery meets a row;
* :func:`end_epoch`, :func:`history_out`, :func:`end_sample` -- the epoch's feedback (pose and
  clone), the outputs at an output sample, and the end of a sample (the clone taken at a
  baseline start, the compensated IMU step, the slow states' estimates).
* :func:`joseph_row`, :func:`gain_row`, :func:`rejects_row`, :func:`inflate_row` -- the
  extended filter's covariance kernels
  (:mod:`lunarnav.aiding.filter._kalman`, :mod:`lunarnav.aiding.filter.gate`) compiled once each
  with its flags (``fastmath``) and called rather than inlined: the extended row met the Joseph
  update and the gate's test up to three times, and every inlined copy cost its compilation
  (:mod:`lunarnav.aiding.montecarlo._history`); nothing is computed across the calls (they read
  and write the row's arrays; the gate's test returns its verdict). :func:`evaluate_row`, the
  observation kernels' dispatch, likewise (the extended row's three evaluations of a row's
  function: :data:`predict_called`, :func:`iterated_update`, the second-order range row); the
  linearised filter's :data:`predict` keeps it inlined (its Jacobian of size 0, which the
  compiler drops from the kernels, :mod:`lunarnav.aiding.montecarlo._history`).

Both filters run one epoch loop (:mod:`lunarnav.aiding.montecarlo._history`)
of these steps; what is each one's own is its row
(:func:`lunarnav.aiding.montecarlo._extended_filter.extended_row`,
:func:`lunarnav.aiding.montecarlo._gain_filter.shared_row`): the gain (the history's Joseph
update, or the covariance analysis' stored gain) and the gate's test (the history's ``S``, or
the analysis').

State layout (:mod:`lunarnav.aiding.models.states`): ``[dr_i 0:3, dv_i 3:6, psi_i 6:9, gyro bias
9:12, gyro scale/non-orthogonality 12:18, accelerometer bias 18:21, accelerometer
scale/non-orthogonality 21:30, ...]``.
"""

from lunarnav.aiding.filter import _kalman
from lunarnav.aiding.filter import gate as _gate
from lunarnav.aiding.models import _observation_kernels as _obs
from lunarnav.core import _mechanization as _mech
from lunarnav.core.jit import njit

__all__ = [
    "attitude_error_out",
    "augmented_prediction",
    "end_epoch",
    "end_sample",
    "evaluate_row",
    "feed_back",
    "feed_back_clone",
    "gain_row",
    "gyro_error_estimate",
    "history_out",
    "imu_step",
    "inflate_row",
    "iterated_update",
    "joseph_row",
    "navigation_error_out",
    "partial_prediction",
    "predict",
    "predict_called",
    "propagate_estimates",
    "rejects_row",
    "row_admission",
    "take_clone",
    "zaru_innovation",
    "zaru_residual",
]


@njit(cache=True, nogil=True, fastmath=True)
def joseph_row(P, hn, idx, val, R, PhT, K, Mh, live):
    """:func:`lunarnav.aiding.filter._kalman.joseph_update` compiled once with the extended
    filter's flags (``fastmath``) and called, not inlined: each inlined copy of its loops over
    the live states cost the extended row's compilation (module docstring of
    :mod:`lunarnav.aiding.montecarlo._history`); nothing is computed across the call."""
    _kalman.joseph_update(P, hn, idx, val, R, PhT, K, Mh, live)
    return 0


@njit(cache=True, nogil=True, fastmath=True)
def rejects_row(res, thr, P, hn, idx, val, R, PhT, live):
    """:func:`lunarnav.aiding.filter.gate.rejects` compiled once with the extended filter's flags
    and called, as :func:`joseph_row` (its ``P h^T`` left in ``PhT``)."""
    return _gate.rejects(res, thr, P, hn, idx, val, R, PhT, live)


@njit(cache=True, nogil=True, fastmath=True)
def gain_row(P, hn, idx, val, R, PhT, K, live):
    """:func:`lunarnav.aiding.filter._kalman.scalar_gain` compiled once with the extended filter's
    flags and called, as :func:`joseph_row`."""
    _kalman.scalar_gain(P, hn, idx, val, R, PhT, K, live)
    return 0


@njit(cache=True, nogil=True, fastmath=True)
def inflate_row(P, res, hn, idx, val, R, PhT, live, whole):
    """:func:`lunarnav.aiding.filter.gate.inflate` compiled once with the extended filter's flags
    and called, as :func:`joseph_row`."""
    _gate.inflate(P, res, hn, idx, val, R, PhT, live, whole)
    return 0


@njit(cache=True, inline="always")
def feed_back(x, r, v, C, est, fb_sign, surface, radius, omega, gm):
    """Apply the estimate ``x`` (n_state,) to ``r, v`` (3,) [m, m/s], ``C`` (3, 3) and the
    sensor and augmented estimates ``est`` (n_state,), in place; returns the gravity
    ``gx, gy, gz`` [m/s^2] at the corrected position."""
    for a in range(3):
        r[a] -= x[a]
        v[a] -= x[3 + a]
    e00, e01, e02, e10, e11, e12, e20, e21, e22 = _mech.rodrigues(x[6], x[7], x[8])
    for j in range(3):
        c0, c1, c2 = C[0, j], C[1, j], C[2, j]
        C[0, j] = e00 * c0 + e01 * c1 + e02 * c2
        C[1, j] = e10 * c0 + e11 * c1 + e12 * c2
        C[2, j] = e20 * c0 + e21 * c1 + e22 * c2
    for i in range(9, x.shape[0]):
        est[i] += fb_sign[i] * x[i]
    if surface:
        r[0], r[1], r[2], v[0], v[1], v[2] = _mech.surface(r[0], r[1], r[2], v[0], v[1], v[2], radius, omega)
    return _mech.gravity(r[0], r[1], r[2], gm)


@njit(cache=True, inline="always")
def imu_step(
    dth_k, dvm_k, est, Mg, Ma, gm_off, eg, ea, r, v, C, gx, gy, gz, dt, gm, omega, radius, surface, ground, k
):  # fmt: skip
    """One IMU step ``k -> k+1``: the increments ``dth_k, dvm_k`` (3,) [rad, m/s] less the
    estimated sensor errors (work arrays ``eg, ea`` (3,)), mechanised; ``r, v, C`` in place;
    returns the gravity ``gx, gy, gz`` at the new position.

    ``surface``: held on the sphere of ``radius`` or, where ``ground`` (n_time, 6) has rows (a
    draped track: the true position and the ground's unit normal at each sample), to the ground
    under the truth at ``k + 1`` -- the step free, then :func:`lunarnav.core._mechanization.ground`
    and the gravity there, the IMU-only kernel's lines (:mod:`lunarnav.core._strapdown_kernel`).
    ``ground`` (0, 6): the sphere's arithmetic as before, operation for operation."""
    for a in range(3):
        eg[a] = est[9 + a] * dt
        ea[a] = est[18 + a] * dt
    for j in range(6):
        pj = est[12 + j]
        if pj != 0.0:
            for a in range(3):
                eg[a] += pj * (Mg[j, a, 0] * dth_k[0] + Mg[j, a, 1] * dth_k[1] + Mg[j, a, 2] * dth_k[2])
    for j in range(9):
        pj = est[21 + j]
        if pj != 0.0:
            for a in range(3):
                ea[a] += pj * (Ma[j, a, 0] * dvm_k[0] + Ma[j, a, 1] * dvm_k[1] + Ma[j, a, 2] * dvm_k[2])
    if gm_off[0] >= 0:
        for a in range(3):
            eg[a] += est[gm_off[0] + a] * dt
    if gm_off[1] >= 0:
        for a in range(3):
            ea[a] += est[gm_off[1] + a] * dt
    (
        C[0, 0], C[0, 1], C[0, 2], C[1, 0], C[1, 1], C[1, 2], C[2, 0], C[2, 1], C[2, 2],
        r[0], r[1], r[2], v[0], v[1], v[2], gx, gy, gz,
    ) = _mech.advance(
        C[0, 0], C[0, 1], C[0, 2], C[1, 0], C[1, 1], C[1, 2], C[2, 0], C[2, 1], C[2, 2],
        r[0], r[1], r[2], v[0], v[1], v[2], gx, gy, gz,
        dth_k[0] - eg[0], dth_k[1] - eg[1], dth_k[2] - eg[2],
        dvm_k[0] - ea[0], dvm_k[1] - ea[1], dvm_k[2] - ea[2],
        dt, gm, omega, radius, surface and ground.shape[0] == 0,
    )  # fmt: skip
    if surface and ground.shape[0] > 0:  # draped: held to the ground under the truth, gravity there
        g = ground[k + 1]
        r[0], r[1], r[2], v[0], v[1], v[2] = _mech.ground(
            r[0], r[1], r[2], v[0], v[1], v[2], g[0], g[1], g[2], g[3], g[4], g[5], omega
        )
        gx, gy, gz = _mech.gravity(r[0], r[1], r[2], gm)
    return gx, gy, gz


@njit(cache=True, inline="always")
def gyro_error_estimate(dth_k, est, Mg, gm_off, a, dt):
    """The estimated gyro error [rad] on body axis ``a`` of one step's angle increment
    ``dth_k`` (3,) [rad]: the same compensation :func:`imu_step` removes (bias, scale factor
    and non-orthogonality on the measured increment, Gauss-Markov bias), for the ZARU."""
    e = est[9 + a] * dt
    for j in range(6):
        pj = est[12 + j]
        if pj != 0.0:
            e += pj * (Mg[j, a, 0] * dth_k[0] + Mg[j, a, 1] * dth_k[1] + Mg[j, a, 2] * dth_k[2])
    if gm_off[0] >= 0:
        e += est[gm_off[0] + a] * dt
    return e


@njit(cache=True, inline="always")
def zaru_innovation(z, dth, est, Mg, gm_off, r, v, C, rs, vs, dt, hn):
    """A ZARU row's measured minus predicted [rad/s]: the gyro output ``z`` of the row's
    interval ``dth[int(vs[0])]`` less its estimated errors, less the Moon's rate in the
    navigated body axes (:func:`lunarnav.aiding.models._observation_kernels.zaru_value`); with
    ``hn`` (9,) the row's Jacobian on ``[dr, dv, psi]`` (``c x w`` on ``psi``)."""
    y = z - gyro_error_estimate(dth[int(vs[0])], est, Mg, gm_off, int(vs[1]), dt) / dt
    y -= _obs.zaru_value(r, v, C, rs, vs, hn)
    if hn.shape[0] > 0:
        for a in range(6, 9):
            hn[a] = -hn[a]
    return y


@njit(cache=True, inline="always")
def partial_prediction(hn, nh, x, idx, val):
    """A row's ``h x`` of the epoch's estimate ``x`` (n_state,) so far (sequential scalar
    updates): ``hn[:nh]`` on ``[dr, dv, psi]`` (``nh`` 6 or 9,
    :func:`lunarnav.aiding.filter._kalman.nav_width`) plus ``val[e]`` at state ``idx[e]``
    (``idx < 0`` unused)."""
    return _kalman.row_dot(hn, nh, idx, val, x, 0.0)


@njit(cache=True, inline="always")
def augmented_prediction(y, idx, val, est):
    """``y`` plus the augmented states' part of a row's prediction: ``val[e] est[idx[e]]``
    (clock, range bias, scale factor: their current estimates ``est``)."""
    return _kalman.row_dot(val, 0, idx, val, est, y)  # nh 0: the entries alone


@njit(cache=True, inline="always")
def zaru_residual(z, dth, est, Mg, gm_off, r, v, C, rs, vs, dt, hn, h_row, x, idx, val):
    """A ZARU row's residual: :func:`zaru_innovation` (its Jacobian into ``hn``, size 0:
    none) less the row's :func:`partial_prediction` with ``h_row`` (9,) on ``[dr, dv, psi]``
    (the Jacobian at the navigated state, or the schedule's at the truth)."""
    y = zaru_innovation(z, dth, est, Mg, gm_off, r, v, C, rs, vs, dt, hn)
    return y - partial_prediction(h_row, 9, x, idx, val)


@njit(cache=True, nogil=True, fastmath=True)
def evaluate_row(ty, r, v, C, rs, vs, hn):
    """:func:`lunarnav.aiding.models._observation_kernels.evaluate` compiled once with the extended
    filter's flags and called, as :func:`joseph_row`: the extended row evaluates a row's function
    in three places (the plain row's :data:`predict_called`, the iterated update, the second-order
    range row), and each inlined copy held every observation kernel."""
    return _obs.evaluate(ty, r, v, C, rs, vs, hn)


def _predictor(evaluate):
    """:data:`predict` with the rows of :func:`lunarnav.aiding.models._observation_kernels.evaluate`
    computed by ``evaluate`` (inlined, or the called :func:`evaluate_row`)."""

    @njit(cache=True, inline="always")
    def predict(ty, r, v, C, rs, vs, pr, pC, dtb, hn, val, no_h):
        if _obs.is_relative(ty):
            y = _obs.relative_position_value(r, pr, pC, rs, dtb, no_h, no_h)
            if hn.shape[0] > 0:
                _obs.relative_reference_jacobian(val, dtb, hn)
        else:
            y = evaluate(ty, r, v, C, rs, vs, hn)
        return y

    return predict


#: A (non-ZARU) row's function at the navigated state ``r, v, C``: a visual-odometry row
#: against the cloned pose ``pr, pC`` over its baseline ``dtb`` [s]
#: (:func:`lunarnav.aiding.models._observation_kernels.relative_position_value`), the others by
#: type code (:func:`lunarnav.aiding.models._observation_kernels.evaluate`). With ``hn`` (9,)
#: the Jacobian on ``[dr, dv, psi]`` (the VO row's at the reference trajectory, from its
#: entries ``val``); ``hn`` of size 0 (``no_h``): the value only. Signature
#: ``predict(ty, r, v, C, rs, vs, pr, pC, dtb, hn, val, no_h)``.
predict = _predictor(_obs.evaluate)
#: :data:`predict` with the other rows by the called :func:`evaluate_row` (the extended row's).
predict_called = _predictor(evaluate_row)


@njit(cache=True, inline="always")
def row_admission(thr_row, g, rbook):
    """How the innovation gate meets a row of group ``g`` (:func:`lunarnav.aiding.filter.gate.admit`;
    ``thr_row`` its chi-square threshold, 0: not gated): returns ``mode`` (0 excluded, 1 in a
    re-admission window, 2 tested) and the threshold it is tested against (0: untested)."""
    mode = _gate.admit(g, rbook) if thr_row > 0.0 else 2
    thr = thr_row if mode == 2 else 0.0
    return mode, thr


@njit(cache=True, inline="always")
def zaru_update(
    z, dth, est, Mg, gm_off, r, v, C, rs, vs, dt, hn, x, idx, val, R, P, PhT, K, Mh, live, thr=0.0
):  # fmt: skip
    """The extended filter's sequential update on one ZARU row (:func:`zaru_innovation`): the
    residual less the row's ``h x`` of the epoch's estimate ``x`` so far, Joseph update of
    ``P`` (:func:`lunarnav.aiding.filter._kalman.joseph_update`), ``x += K res``. Returns the
    row's gate status (:mod:`lunarnav.aiding.filter.gate`; ``thr`` 0: not gated): a rejected
    row leaves ``x`` and ``P`` unchanged."""
    res = zaru_residual(z, dth, est, Mg, gm_off, r, v, C, rs, vs, dt, hn, hn, x, idx, val)
    # ---- the innovation gate (lunarnav.aiding.filter.gate)
    if thr > 0.0 and rejects_row(res, thr, P, hn, idx, val, R, PhT, live):
        return _gate.REJECTED
    joseph_row(P, hn, idx, val, R, PhT, K, Mh, live)
    for i in range(x.shape[0]):
        x[i] += K[i] * res
    return _gate.ACCEPTED


@njit(cache=True, inline="always")
def iterated_update(
    ty, z, r, v, C, rs, vs, idx, val, R, est, fb_sign, x, P, PhT, K, Mh, live, n_iter, nominal, w, thr=0.0
):  # fmt: skip
    """The iterated extended Kalman filter's update on one state-dependent row (Gauss-Newton;
    Bell & Cathey 1993, IEEE Trans. Autom. Control 38(2)).

    With ``x0`` the epoch's error estimate before the row, iterate ``x_0 = 0`` (the plain
    update's linearisation at the navigated state) and ``x_{i+1} = x0 + K_i (rho(x_i) - H_i
    (x0 - x_i))``, ``rho(x) = h(nav - x) - z`` the residual at the state corrected by ``x``
    (position and velocity less ``x``, attitude ``exp([x_psi x]) C``, augmented estimates
    ``est + fb_sign x``), ``H_i`` its Jacobian there
    (:func:`lunarnav.aiding.models._observation_kernels.augmented_entries`), ``K_i`` its gain on the
    unchanged ``P``; after ``n_iter`` relinearisations ``x`` holds the last iterate and ``P``
    the Joseph update with the last ``H``. ``n_iter = 0`` is the plain update's arithmetic.
    ``nominal``: the augmented entries stay at the schedule's (reference) values.
    ``w`` = (x0, xi, est_i (n_state,), hn (9,), vrow (K,), ri, vi (3,), Ci (3, 3)) work arrays.
    Returns the row's gate status (:mod:`lunarnav.aiding.filter.gate`): the first iterate's
    residual is the plain update's innovation, tested against ``thr`` (0: not gated); a
    rejected row leaves ``x`` and ``P`` unchanged.
    """
    x0, xi, est_i, hn, vrow, ri, vi, Ci = w
    d = x.shape[0]
    for i in range(d):
        x0[i] = x[i]
        xi[i] = 0.0
    res = 0.0
    for _it in range(n_iter + 1):
        for a in range(3):
            ri[a] = r[a] - xi[a]
            vi[a] = v[a] - xi[3 + a]
        e00, e01, e02, e10, e11, e12, e20, e21, e22 = _mech.rodrigues(xi[6], xi[7], xi[8])
        for j in range(3):
            Ci[0, j] = e00 * C[0, j] + e01 * C[1, j] + e02 * C[2, j]
            Ci[1, j] = e10 * C[0, j] + e11 * C[1, j] + e12 * C[2, j]
            Ci[2, j] = e20 * C[0, j] + e21 * C[1, j] + e22 * C[2, j]
        for e in range(idx.shape[0]):
            j = idx[e]
            if j >= 0:
                est_i[j] = est[j] + fb_sign[j] * xi[j]
        y = evaluate_row(ty, ri, vi, Ci, rs, vs, hn)
        for e in range(vrow.shape[0]):
            vrow[e] = val[e]
        _obs.augmented_entries(ty, y, idx, vrow, est_i, hn, nominal)
        for e in range(idx.shape[0]):
            j = idx[e]
            if j >= 0:
                y += vrow[e] * est_i[j]
        y -= z
        hx = 0.0
        for a in range(9):
            hx += hn[a] * (x0[a] - xi[a])
        for e in range(idx.shape[0]):
            j = idx[e]
            if j >= 0:
                hx += vrow[e] * (x0[j] - xi[j])
        res = _obs.wrap(ty, y - hx)
        # ---- the innovation gate on the plain update's innovation (lunarnav.aiding.filter.gate)
        if _it == 0 and thr > 0.0 and rejects_row(res, thr, P, hn, idx, vrow, R, PhT, live):
            return _gate.REJECTED
        gain_row(P, hn, idx, vrow, R, PhT, K, live)
        for i in range(d):
            xi[i] = x0[i] + K[i] * res
    for i in range(d):
        x[i] = xi[i]
    joseph_row(P, hn, idx, vrow, R, PhT, K, Mh, live)
    return _gate.ACCEPTED


@njit(cache=True, inline="always")
def propagate_estimates(est, phi, cpl, dt):
    """The slow states' estimates ``est[9:]`` over one step: ``est *= phi`` (Gauss-Markov; 1 for
    a random constant), then ``est[a] += dt est[b]`` for each integrating pair ``cpl`` (n_c, 2)."""
    for a in range(9, est.shape[0]):
        f = phi[a - 9]
        if f != 1.0:
            est[a] *= f
    for e in range(cpl.shape[0]):
        est[cpl[e, 0]] += dt * est[cpl[e, 1]]
    return 0


@njit(cache=True, inline="always")
def navigation_error_out(r, v, r_true, v_true, Cni, omega, out_r, out_v):
    """The navigated state's position and Moon-relative velocity errors in the error frame.

    ``r, v`` (3,) navigated and ``r_true, v_true`` (3,) true inertial position and velocity
    [m, m/s]; ``Cni`` (3, 3) inertial -> error frame; ``omega`` [rad/s] the Moon's rate about
    inertial z. ``out_r = Cni (r - r_true)`` [m], ``out_v = Cni (dv - w x dr)`` [m/s].
    """
    e0, e1, e2 = r[0] - r_true[0], r[1] - r_true[1], r[2] - r_true[2]
    f0 = v[0] - v_true[0] + omega * e1
    f1 = v[1] - v_true[1] - omega * e0
    f2 = v[2] - v_true[2]
    for a in range(3):
        out_r[a] = Cni[a, 0] * e0 + Cni[a, 1] * e1 + Cni[a, 2] * e2
        out_v[a] = Cni[a, 0] * f0 + Cni[a, 1] * f1 + Cni[a, 2] * f2
    return 0


@njit(cache=True, inline="always")
def attitude_error_out(C, C_true, Cni, out):
    """The navigated attitude's error ``psi`` (``C_nav = (I - [psi x]) C_true``, frame ``i``,
    small-angle part of ``C_nav C_true^T``) rotated into the error frame: ``out = Cni psi``.

    ``C, C_true`` (3, 3) navigated and true ``C_ib``; ``Cni`` (3, 3) inertial -> error frame;
    ``out`` (3,) [rad] (east and north tilt, heading).
    """
    # psi_i = -vee(skew(C_nav C_true^T))
    p0, p1, p2 = 0.0, 0.0, 0.0
    for j in range(3):
        p0 += 0.5 * (C[1, j] * C_true[2, j] - C[2, j] * C_true[1, j])
        p1 += 0.5 * (C[2, j] * C_true[0, j] - C[0, j] * C_true[2, j])
        p2 += 0.5 * (C[0, j] * C_true[1, j] - C[1, j] * C_true[0, j])
    for a in range(3):
        out[a] = Cni[a, 0] * p0 + Cni[a, 1] * p1 + Cni[a, 2] * p2
    return 0


@njit(cache=True, inline="always")
def feed_back_clone(x, c0, pr, pC):
    """Apply the clone states' estimate ``x[c0:c0+6]`` (``[dr, psi]`` of the cloned pose) to
    the cloned position ``pr`` (3,) and attitude ``pC`` (3, 3), in place (as :func:`feed_back`
    does to the pose; no surface projection: the clone is a past pose)."""
    for a in range(3):
        pr[a] -= x[c0 + a]
    e00, e01, e02, e10, e11, e12, e20, e21, e22 = _mech.rodrigues(x[c0 + 3], x[c0 + 4], x[c0 + 5])
    for j in range(3):
        c0_, c1_, c2_ = pC[0, j], pC[1, j], pC[2, j]
        pC[0, j] = e00 * c0_ + e01 * c1_ + e02 * c2_
        pC[1, j] = e10 * c0_ + e11 * c1_ + e12 * c2_
        pC[2, j] = e20 * c0_ + e21 * c1_ + e22 * c2_


@njit(cache=True, inline="always")
def take_clone(k, clone_steps, qi, r, C, pr, pC):
    """At a baseline start ``clone_steps[qi] == k`` (end of the sample), clone the pose
    ``r, C`` into ``pr, pC``; returns the next position in ``clone_steps``."""
    if qi < clone_steps.shape[0] and clone_steps[qi] == k:
        for a in range(3):
            pr[a] = r[a]
            for b in range(3):
                pC[a, b] = C[a, b]
        qi += 1
    return qi


@njit(cache=True, inline="always")
def end_epoch(x, r, v, C, est, fb_sign, const, c0, pr, pC):
    """The epoch's feedback (:func:`feed_back`; ``const`` the Monte Carlo's ``Constants``) and,
    with visual odometry (``c0 >= 0`` its first clone state), the cloned pose's
    (:func:`feed_back_clone`); returns the gravity at the corrected position.

    The sphere's surface hold follows the feedback; a draped track's (``const.ground`` has rows)
    is left to the next step (:func:`imu_step`), as the covariance analysis models it: its
    update has no projection. After a step the correction lies in the hold's tangent plane to
    first order (the propagated covariance's position block does, :mod:`lunarnav.core.lincov`),
    so a re-hold would only remove second-order terms; before the first step the prior is
    horizontal on the sphere, and a re-hold would move it onto the ground at first order where
    LinCov and the IMU-only Monte Carlo leave it to the first step's hold."""
    held = const.surface and const.ground.shape[0] == 0
    gx, gy, gz = feed_back(x, r, v, C, est, fb_sign, held, const.radius, const.omega, const.gm)
    if c0 >= 0:
        feed_back_clone(x, c0, pr, pC)
    return gx, gy, gz


@njit(cache=True, inline="always")
def history_out(r, v, C, est, truth, k, omega, out_r, out_v, out_a, out_g):
    """The outputs at output sample ``k``: position and Moon-relative velocity errors
    (:func:`navigation_error_out`), attitude error (:func:`attitude_error_out`) in the error
    frame, and the gyro bias estimate ``est[9:12]`` [rad/s] (``truth`` the Monte Carlo's
    ``Truth``; ``out_*`` (3,))."""
    navigation_error_out(r, v, truth.r_true[k], truth.v_true[k], truth.Cni[k], omega, out_r, out_v)
    attitude_error_out(C, truth.C_ib[k], truth.Cni[k], out_a)
    for a in range(3):
        out_g[a] = est[9 + a]


@njit(cache=True, inline="always")
def end_sample(
    k, clone_steps, qi, kc, dth_k, dvm_k, est, sensor, dyn, const, eg, ea, r, v, C, gx, gy, gz, pr, pC
):
    """The end of sample ``k`` (after the clone copies of the covariance, if any): at a
    baseline start the pose cloned into ``pr, pC`` (:func:`take_clone`; ``kc`` the clone's
    sample), the compensated IMU step (:func:`imu_step`) and the slow states' estimates
    (:func:`propagate_estimates`). Returns ``qi, kc, gx, gy, gz``."""
    if qi < clone_steps.shape[0] and clone_steps[qi] == k:
        kc = k
    qi = take_clone(k, clone_steps, qi, r, C, pr, pC)
    gx, gy, gz = imu_step(
        dth_k, dvm_k, est, sensor.Mg, sensor.Ma, sensor.gm_off, eg, ea, r, v, C, gx, gy, gz, dyn.dt,
        const.gm, const.omega, const.radius, const.surface, const.ground, k,
    )  # fmt: skip
    propagate_estimates(est, dyn.phi, dyn.couplings, dyn.dt)
    return qi, kc, gx, gy, gz

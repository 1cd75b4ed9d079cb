"""Compiled strapdown kernel (numba). See :mod:`lunarnav.core.strapdown` for the equations.

One history per call (``nogil``: :mod:`lunarnav.core.strapdown` runs histories on a thread
pool), in one pass over time that emits only the stored samples and the full-rate
statistics. Its step is :func:`lunarnav.core._mechanization.advance` (the one mechanization
step, shared with the aided Monte Carlo); the sensor model :func:`sensor_increment` and the
errors of a sample :func:`navigation_errors` are here, inline pieces that other compiled
loops may reuse. This is the fast twin of
``strapdown._propagate_numpy`` and must stay equation for equation identical to it (tests
compare the two). Point-mass gravity is inlined here: a richer gravity model must be added
to both engines.
"""

import math

import numpy as np

from lunarnav.core._extrema_kernel import fold_extrema, horizontal_value
from lunarnav.core._mechanization import advance, gravity, ground
from lunarnav.core.jit import njit

#: Samples whose errors are folded into the statistics at a time (a 18-kB buffer that stays in
#: the L1 cache; :func:`lunarnav.core._extrema_kernel.fold_extrema`).
BLOCK = 256


# --------------------------------------------------------------------------- per-step pieces
# Compiled with inline="always": numba inlines them into the caller's IR, so they take the
# caller's fast-math setting and cost nothing over writing the lines out (measured with
# benchmarks/ceiling.py). Scalars and tuples in and out: the state stays in registers.
# The mechanization step itself is lunarnav.core._mechanization.advance (shared with the
# aided Monte Carlo); these are the kernel's own: the sensor model and the errors.


@njit(cache=True, inline="always")
def sensor_increment(T, d, dt, x, y, z):
    """``T @ (x, y, z) + d dt``: a sensor's increment from the true one, before noise.

    ``T`` (3, 3) error matrix (``I + S + Gamma`` ...), ``d`` (3,) bias [rad/s or m/s^2],
    ``dt`` [s]; ``x, y, z`` the true increment [rad or m/s]. Returns 3 floats.
    """
    return (
        T[0, 0] * x + T[0, 1] * y + T[0, 2] * z + d[0] * dt,
        T[1, 0] * x + T[1, 1] * y + T[1, 2] * z + d[1] * dt,
        T[2, 0] * x + T[2, 1] * y + T[2, 2] * z + d[2] * dt,
    )


@njit(cache=True, inline="always")
def navigation_errors(rx, ry, rz, vx, vy, vz, c, k, r_true, v_true, C_true, C_ni, omega):
    """Errors of the navigated state at truth sample ``k`` in the error frame (9 floats).

    ``r, v`` [m, m/s] and ``c`` (row-major 9-tuple ``C_ib``) navigated; ``r_true`` (n, 3),
    ``v_true`` (n, 3), ``C_true`` (n, 3, 3), ``C_ni`` (n, 3, 3) the truth and the inertial to
    error-frame DCMs; ``omega`` [rad/s]. Returns position [m], Moon-relative velocity [m/s]
    and attitude [rad] errors, each (e, n, u), as
    :func:`lunarnav.core.navigation_errors.enu_errors` defines them.
    """
    ex = rx - r_true[k, 0]
    ey = ry - r_true[k, 1]
    ez = rz - r_true[k, 2]
    fx = vx - v_true[k, 0] - (-omega * ey)
    fy = vy - v_true[k, 1] - (omega * ex)
    fz = vz - v_true[k, 2]
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = c
    # M = C_nav C_true^T ; phi_i = -rotvec(M)
    t00, t01, t02 = C_true[k, 0, 0], C_true[k, 0, 1], C_true[k, 0, 2]
    t10, t11, t12 = C_true[k, 1, 0], C_true[k, 1, 1], C_true[k, 1, 2]
    t20, t21, t22 = C_true[k, 2, 0], C_true[k, 2, 1], C_true[k, 2, 2]
    m01 = c00 * t10 + c01 * t11 + c02 * t12
    m10 = c10 * t00 + c11 * t01 + c12 * t02
    m02 = c00 * t20 + c01 * t21 + c02 * t22
    m20 = c20 * t00 + c21 * t01 + c22 * t02
    m12 = c10 * t20 + c11 * t21 + c12 * t22
    m21 = c20 * t10 + c21 * t11 + c22 * t12
    m00 = c00 * t00 + c01 * t01 + c02 * t02
    m11 = c10 * t10 + c11 * t11 + c12 * t12
    m22 = c20 * t20 + c21 * t21 + c22 * t22
    ux = 0.5 * (m21 - m12)
    uy = 0.5 * (m02 - m20)
    uz = 0.5 * (m10 - m01)
    s2 = ux * ux + uy * uy + uz * uz
    cc = 0.5 * (m00 + m11 + m22 - 1.0)
    if s2 < 1e-6 and cc > 0.0:
        # theta/sin(theta) = asin(s)/s series, |error| < 5 s^6/112 < 5e-20
        kk = 1.0 + s2 / 6.0 + 0.075 * s2 * s2
    else:
        s = math.sqrt(s2)
        kk = math.atan2(s, cc) / s
    px, py, pz = -kk * ux, -kk * uy, -kk * uz
    n00, n01, n02 = C_ni[k, 0, 0], C_ni[k, 0, 1], C_ni[k, 0, 2]
    n10, n11, n12 = C_ni[k, 1, 0], C_ni[k, 1, 1], C_ni[k, 1, 2]
    n20, n21, n22 = C_ni[k, 2, 0], C_ni[k, 2, 1], C_ni[k, 2, 2]
    return (
        n00 * ex + n01 * ey + n02 * ez,
        n10 * ex + n11 * ey + n12 * ez,
        n20 * ex + n21 * ey + n22 * ez,
        n00 * fx + n01 * fy + n02 * fz,
        n10 * fx + n11 * fy + n12 * fz,
        n20 * fx + n21 * fy + n22 * fz,
        n00 * px + n01 * py + n02 * pz,
        n10 * px + n11 * py + n12 * pz,
        n20 * px + n21 * py + n22 * pz,
    )


#: Fast-math (FMA contraction, reassociation): noise drawn inside the kernel and the same
#: noise passed in as arrays then agree to rounding, not bit for bit; each path on its
#: own is deterministic (same inputs, same bits, any thread count or batch).
FASTMATH = True


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def strapdown_history(
    dtheta_b,  # (n_steps, 3) true angle increments [rad]
    dv_b,  # (n_steps, 3) true velocity increments [m/s]
    r_true,  # (n_time, 3) [m]
    v_true,  # (n_time, 3) [m/s]
    C_true,  # (n_time, 3, 3) true C_ib
    C_ni,  # (n_time, 3, 3) inertial -> true ENU
    T_g,  # (3, 3) gyro error matrix I + S_g + Gamma_g
    d_g,  # (3,) gyro bias [rad/s]
    T_a,  # (3, 3) accel error matrix I + S_a + Gamma_a + B_a
    b_a,  # (3,) accel bias [m/s^2]
    w_g,  # (n_steps, 3) gyro white angle noise [rad], or (0, 3): then drawn from gen_g
    w_a,  # (n_steps, 3) accel white velocity noise [m/s], or (0, 3): then drawn from gen_a
    gen_g,  # numpy Generator of the gyro white stream (used when w_g is empty and s_g > 0)
    gen_a,  # numpy Generator of the accel white stream (used when w_a is empty and s_a > 0)
    s_g,  # ARW sqrt(dt) [rad]: scale of the drawn gyro noise
    s_a,  # VRW sqrt(dt) [m/s]: scale of the drawn accel noise
    gm_g,  # (n_steps, 3) or (0, 3): gyro Gauss-Markov bias [rad/s]
    gm_a,  # (n_steps, 3) or (0, 3): accel Gauss-Markov bias [m/s^2]
    C0,  # (3, 3) navigated initial C_ib
    r0,  # (3,) navigated initial position [m] (the truth's unless an initial error is drawn)
    v0,  # (3,) navigated initial inertial velocity [m/s]
    dt,
    gm,
    omega,
    radius,
    surface,
    stride,  # IMU samples per stored sample (1: every sample)
    check_idx,  # (n_checks,) int64 sample indices of the checkpoint values
    out_r,  # (n_stored, 3) or (0, 3): position error [m] at samples 0, stride, 2 stride, ...
    out_v,  # (n_stored, 3) or (0, 3): velocity error [m/s]
    out_a,  # (n_stored, 3) or (0, 3): attitude error [rad]
    stat_i,  # (3, 4) int64: first-maximum sample of |e|, |n|, |u|, e^2 + n^2 per variable
    stat_f,  # (3, 6) float64: those maxima (|e|, |n|, |u|, hypot(e, n)), then e and n at the last
    at_check,  # (3, n_checks, 3) float64: the errors at the checkpoints
    last,  # (3, 3) float64: the errors at the last sample
    normal=None,  # (n_time, 3) the ground's unit normal under the truth (inertial), or omitted
):
    """One history in one pass over time; only what is kept leaves the registers.

    The navigated state and the error of the sample stay in local variables; every
    ``stride``-th sample's errors are written to ``out_*`` (cast to their dtype, float32 or
    float64: numba's cast rounds to nearest like numpy's ``astype``), and every sample's errors
    go into a block buffer of :data:`BLOCK` samples that is folded into the full-rate
    statistics when full (:func:`lunarnav.core._extrema_kernel.fold_extrema`, exact
    arithmetic, the maxima in registers). Variables
    whose ``out_*`` has no rows are not stored (their statistics still are). White noise drawn
    here follows numpy's fill order of an (n_steps, 3) array (step-major, x y z) with
    numba's bit-identical port of numpy's ziggurat, so it equals
    :func:`lunarnav.core.imu.sample_noise` exactly.

    ``normal`` (a draped track's ground normal along the truth) switches the surface hold from
    the sphere of ``radius`` to the ground under the truth
    (:func:`lunarnav.core._mechanization.ground`, with ``r_true[k + 1]`` and ``normal[k + 1]``);
    omitted (the smooth sphere), numba prunes that branch at compile time and the kernel is the
    sphere's, instruction for instruction."""
    n_steps = dtheta_b.shape[0]
    n_checks = check_idx.shape[0]
    keep_r = out_r.shape[0] > 0
    keep_v = out_v.shape[0] > 0
    keep_a = out_a.shape[0] > 0
    stat_f[:, :] = -1.0  # below any |error|: sample 0 is the first maximum until beaten
    stat_i[:, :] = 0
    next_store = 0
    j_store = 0
    has_wg = w_g.shape[0] > 0
    has_wa = w_a.shape[0] > 0
    draw_g = (not has_wg) and s_g > 0.0
    draw_a = (not has_wa) and s_a > 0.0
    has_gg = gm_g.shape[0] > 0
    has_ga = gm_a.shape[0] > 0
    c00, c01, c02 = C0[0, 0], C0[0, 1], C0[0, 2]
    c10, c11, c12 = C0[1, 0], C0[1, 1], C0[1, 2]
    c20, c21, c22 = C0[2, 0], C0[2, 1], C0[2, 2]
    rx, ry, rz = r0[0], r0[1], r0[2]
    vx, vy, vz = v0[0], v0[1], v0[2]
    gx, gy, gz = gravity(rx, ry, rz, gm)
    buf = np.empty((BLOCK, 9))  # the errors of the current block of samples
    n_buf = 0
    # sample index of buf[0], typed int64 from the start: from a literal 0 numba compiled
    # fold_extrema twice (once while the loop's phi still typed it Literal[int](0))
    k_buf = np.int64(0)
    order = np.argsort(check_idx)  # checkpoints in time order (any order, repeats allowed)
    j_check = 0
    next_check = check_idx[order[0]] if n_checks > 0 else -1
    for k in range(n_steps + 1):
        # ---- errors at sample k (navigated minus truth, error frame), kept in registers
        c = (c00, c01, c02, c10, c11, c12, c20, c21, c22)
        re, rn, ru, ve, vn, vu, ae, an, au = navigation_errors(
            rx, ry, rz, vx, vy, vz, c, k, r_true, v_true, C_true, C_ni, omega
        )
        buf[n_buf, 0], buf[n_buf, 1], buf[n_buf, 2] = re, rn, ru
        buf[n_buf, 3], buf[n_buf, 4], buf[n_buf, 5] = ve, vn, vu
        buf[n_buf, 6], buf[n_buf, 7], buf[n_buf, 8] = ae, an, au
        n_buf += 1
        if n_buf == BLOCK or k == n_steps:
            for v in range(3):
                fold_extrema(buf, n_buf, 3 * v, k_buf, stat_f[v], stat_i[v])
            k_buf += n_buf
            n_buf = 0
        while k == next_check:
            j = order[j_check]
            at_check[0, j, 0], at_check[0, j, 1], at_check[0, j, 2] = re, rn, ru
            at_check[1, j, 0], at_check[1, j, 1], at_check[1, j, 2] = ve, vn, vu
            at_check[2, j, 0], at_check[2, j, 1], at_check[2, j, 2] = ae, an, au
            j_check += 1
            next_check = check_idx[order[j_check]] if j_check < n_checks else -1
        if k == next_store:
            if keep_r:
                out_r[j_store, 0], out_r[j_store, 1], out_r[j_store, 2] = re, rn, ru
            if keep_v:
                out_v[j_store, 0], out_v[j_store, 1], out_v[j_store, 2] = ve, vn, vu
            if keep_a:
                out_a[j_store, 0], out_a[j_store, 1], out_a[j_store, 2] = ae, an, au
            j_store += 1
            next_store += stride
        if k == n_steps:
            last[0, 0], last[0, 1], last[0, 2] = re, rn, ru
            last[1, 0], last[1, 1], last[1, 2] = ve, vn, vu
            last[2, 0], last[2, 1], last[2, 2] = ae, an, au
            break
        # ---- corrupted increments: gyro, then accelerometer. Written out for each sensor: one
        # inline helper for both (arrays and the noise generator as its arguments) made the
        # kernel 8-9 % slower, measured on 2026-12-20 as in docs/architecture.md
        ax, ay, az = sensor_increment(T_g, d_g, dt, dtheta_b[k, 0], dtheta_b[k, 1], dtheta_b[k, 2])
        if has_gg:
            ax += gm_g[k, 0] * dt
            ay += gm_g[k, 1] * dt
            az += gm_g[k, 2] * dt
        if has_wg:
            ax += w_g[k, 0]
            ay += w_g[k, 1]
            az += w_g[k, 2]
        elif draw_g:
            ax += s_g * gen_g.standard_normal()
            ay += s_g * gen_g.standard_normal()
            az += s_g * gen_g.standard_normal()
        bx, by, bz = sensor_increment(T_a, b_a, dt, dv_b[k, 0], dv_b[k, 1], dv_b[k, 2])
        if has_ga:
            bx += gm_a[k, 0] * dt
            by += gm_a[k, 1] * dt
            bz += gm_a[k, 2] * dt
        if has_wa:
            bx += w_a[k, 0]
            by += w_a[k, 1]
            bz += w_a[k, 2]
        elif draw_a:
            bx += s_a * gen_a.standard_normal()
            by += s_a * gen_a.standard_normal()
            bz += s_a * gen_a.standard_normal()
        # ---- one mechanization step (attitude, velocity, position, vertical channel, gravity)
        if normal is None:
            (c00, c01, c02, c10, c11, c12, c20, c21, c22, rx, ry, rz, vx, vy, vz, gx, gy, gz) = advance(
                c00, c01, c02, c10, c11, c12, c20, c21, c22, rx, ry, rz, vx, vy, vz, gx, gy, gz,
                ax, ay, az, bx, by, bz, dt, gm, omega, radius, surface,
            )  # fmt: skip
        else:  # draped: the step free, then held to the ground under the truth, gravity there
            (c00, c01, c02, c10, c11, c12, c20, c21, c22, rx, ry, rz, vx, vy, vz, gx, gy, gz) = advance(
                c00, c01, c02, c10, c11, c12, c20, c21, c22, rx, ry, rz, vx, vy, vz, gx, gy, gz,
                ax, ay, az, bx, by, bz, dt, gm, omega, radius, False,
            )  # fmt: skip
            if surface:
                rx, ry, rz, vx, vy, vz = ground(
                    rx, ry, rz, vx, vy, vz, r_true[k + 1, 0], r_true[k + 1, 1], r_true[k + 1, 2],
                    normal[k + 1, 0], normal[k + 1, 1], normal[k + 1, 2], omega,
                )  # fmt: skip
                gx, gy, gz = gravity(rx, ry, rz, gm)
    for v in range(3):
        # the horizontal maximum's value is hypot at its sample (as error_extrema reports it)
        stat_f[v, 3] = horizontal_value(stat_f[v])
    return j_store

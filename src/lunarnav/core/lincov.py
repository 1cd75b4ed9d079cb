"""Linear covariance analysis (LinCov) of the strapdown mechanization and the error budget.

The error-state model is the *exact first-order linearisation of the discrete
mechanization* of :mod:`lunarnav.core.strapdown` about the truth track, step by step at the
IMU rate, driven by the same increment-level sensor model as
:func:`lunarnav.core.imu.corrupt`. It is therefore the covariance counterpart of the Monte
Carlo, not of a continuous-time approximation of it (the continuous model is given by
:func:`continuous_matrix`, and the two agree to first order in the step; tested against
``scipy.linalg.expm``).

Error state (inertial frame ``i``; body axes for the sensor parameters)
----------------------------------------------------------------------
``x = [dr_i (3), dv_i (3), psi_i (3), p (21), m (0, 3 or 6)]`` with

* ``dr_i = r_nav - r_true``, ``dv_i = v_nav - v_true`` (inertial velocity), and the
  attitude error ``psi_i`` defined by ``C_ib,nav = exp(-[psi_i x]) C_ib,true``
  (``~ (I - [psi_i x]) C_ib,true``), as in :mod:`lunarnav.core.navigation_errors`;
* random constants ``p`` (see :data:`PARAM_NAMES`): gyro bias ``d`` [rad/s], gyro scale
  factor ``s_g``, gyro non-orthogonality ``gamma_g`` [rad], accelerometer bias ``b``
  [m/s^2], scale factor ``s_a``, non-orthogonality ``gamma_a`` [rad] and the
  gyro-to-accelerometer misalignment ``beta`` [rad] -- always present (zero variance
  where the model has zero sigma), in the conventions of :mod:`lunarnav.core.imu`
  (``T_g = I + diag(s_g) + Gamma_g(gamma_g)``, ``T_a = I + diag(s_a) + Gamma_a(gamma_a)
  + B_a(beta)``; the sensitivities are taken from :func:`lunarnav.core.imu.gyro_error_matrix`
  and :func:`lunarnav.core.imu.accel_error_matrix` themselves, so the conventions cannot
  drift apart);
* first-order Gauss-Markov biases ``m`` (gyro [rad/s], then accelerometer [m/s^2]),
  only where enabled (sigma > 0).

Sensor errors per interval ``k`` (increments, as :func:`lunarnav.core.imu.corrupt`)::

    e_g = dtheta~ - dtheta = (T_g - I) dtheta_b + (d + m_g) dt + w_g,  Var w_g = ARW^2 dt
    e_a = dv~ - dv         = (T_a - I) dv_b     + (b + m_a) dt + w_a,  Var w_a = VRW^2 dt

so e.g. the sensitivity of a step to ``s_g`` is ``diag(dtheta_b)``, not ``diag(w) dt``.

Discrete error dynamics (one step ``k -> k+1``)
-----------------------------------------------
With ``C = C_ib[k]``, ``f = C dv_b[k]`` (true inertial specific-force increment),
``G_k = dg/dr(r_k)``, ``G_p = dg/dr(r_p)`` at the true gravity predictor ``r_p``, and
the left Jacobian ``J_l(dtheta)`` of the rotation vector
(``exp([(a + e) x]) ~ exp([J_l(a) e x]) exp([a x])``)::

    psi'  = psi - C J_l(dtheta_b) e_g                      (C' = C exp([dtheta~ x]))
    a     = [f x] psi + C e_a                              (error of dv_i = C_nav dv~)
    dr_p  = (I + dt^2/2 G_k) dr + dt dv + dt/2 a
    dv'   = dv + a + dt/2 (G_k dr + G_p dr_p)
    dr'   = dr + dt/2 (dv + dv')

Surface mode: after every step the mechanization sets ``r <- r rho/|r|`` (``rho`` the
track radius ``R + h``) and removes the radial part of ``v_rel = v - w x r`` along the
navigated up ``u_nav = r/|r|``. Linearising about the truth (``|r_true| = rho``, true
``v_rel`` horizontal: ``u . v_rel = 0``), with ``u = r_true/rho`` and
``P = I - u u^T``:

* position: ``|r + dr| = rho + u.dr + O(dr^2)`` so
  ``rho (r + dr)/|r + dr| = r + dr - u (u.dr)``, i.e. ``dr <- P dr``;
* navigated up: ``u_nav = u + du`` with ``du = P dr / rho``;
* relative velocity before the constraint: ``dv_rel = dv - w x (P dr)``; after it,
  ``v_rel,nav - (v_rel,nav . u_nav) u_nav`` with
  ``v_rel,nav . u_nav = u.dv_rel + v_rel.du + O(2)`` (the zeroth-order term vanishes)
  gives ``dv_rel <- P dv_rel - u (v_rel^T P dr) / rho``;
* back to inertial: ``dv <- dv_rel + w x (P dr)``, i.e.
  ``dv <- P dv + (u u^T [w x] P - u v_rel^T P / rho) dr``; ``psi`` and the parameters
  are unchanged.

This is a linear map ``T_k`` applied after every step (the identity in ``"free"`` mode).
It assumes the truth keeps the constraint radius (``|r_true| = |r_true[0]|``, the
constant-height tracks of :mod:`lunarnav.core.tracks`), as the mechanization does.

On a draped track the mechanization holds to the ground under the truth instead
(:mod:`lunarnav.core.strapdown`, vertical channel: ``|r| - G.r = rho`` with
``G = u - N``, ``N = n / (n.u)``, ``n`` the ground's unit normal,
:func:`lunarnav.core.tracks.ground_normal`). Linearised: ``|r + dr| - G.(r + dr) =
rho + N.dr + O(dr^2)`` and the scaling moves ``dr`` along ``u``, so
``dr <- Pi dr`` with ``Pi = I - u N^T`` (the error along the ground's normal is removed
radially; ``P Pi = P``). The velocity loses its component along ``m = r/|r| - G``
(``m = N`` at the truth, ``|N|^2 = 1/(n.u)^2``, ``dm = P dr / rho``), and with
``v_rel . N = 0``::

    dv_rel <- (I - n n^T) dv_rel - (n.u) n (v_rel^T P dr) / rho
    dv     <- (I - n n^T) dv + (n n^T [w x] Pi - (n.u) n v_rel^T P / rho) dr

which is the sphere's map above when ``n = u`` (:func:`surface_projection` on a draped
track). It is the one surface map of every engine: the aided filter, its smoother and its
closed-loop Monte Carlo (:mod:`lunarnav.aiding`) propagate with these step matrices and hold a
draped track to the same ground.
Free mode keeps the unstable vertical channel: ``dh`` grows like
``cosh(sqrt(2g/R) t)``, time constant ``1/OMEGA_VERTICAL = sqrt(R/2g)`` = 731 s (about
12 min), so it is meaningful for short runs only.

Propagation (why it is fast)
----------------------------
The constants ``p`` (and the initial navigation error) never change, so instead of a
30 x 30 covariance the nav error is written as ``n_k = S_k c + n_k^noise`` with
``c = [n_0; p]`` and the sensitivity recursion ``S_{k+1} = A_k S_k + B_k H_k``
(``A_k = T_k Phi_k`` 9 x 9, ``B_k`` 9 x 6, ``H_k`` 6 x 30). Propagating ``S_k L``
(``L L^T = P0``, only the columns with nonzero variance) gives the constants' share
``(S_k L)(S_k L)^T`` column by column -- with a diagonal ``P0`` each column is one
error source, which is the error budget for free. White noise enters only through
9 x 9 recursions ``P' = A P A^T + B Q B^T`` (one per noise source), Gauss-Markov
biases through 12 x 12 ones. The per-step matrices are built vectorised in numpy and
the short recursions run in numba (``cache=True``): about 0.1 s for a 6-h, 1-Hz track
with the paper's IMU (0.2 s with Gauss-Markov states), after the one-off compilation.

Outputs (:class:`LinCov`) are in the true local ENU frame, matching
:mod:`lunarnav.core.navigation_errors`: position ``C_ni dr``, Moon-relative velocity
``C_ni (dv - w x dr)``, attitude ``C_ni psi``; the decimated full covariance ``P`` is in
the inertial error state above (names :attr:`LinCov.state_names`) and
:func:`enu_covariance` rotates its navigation block to ENU.

Why one module (about 940 lines)
--------------------------------
It is one concept: the first-order error model of one mechanization. The step matrices
(:func:`step_matrices`, :func:`discrete_transition`, :func:`surface_projection`), the
initial covariance and its sources (:func:`param_matrices`, ``_Spec``), the compiled
sensitivity and noise recursions and the results (:func:`covariance`, :func:`budget`,
:func:`covariance_from_P0`, :func:`enu_covariance`) share the error-state layout above and
its conventions line by line; split apart, each part would only be readable with the others
open. The aided filter (:mod:`lunarnav.aiding`) builds on the same step matrices and
initial covariance by import; the closed-form continuous model (:func:`continuous_matrix`)
stays beside the discrete one it is tested against.
"""

from dataclasses import dataclass, replace

import numpy as np

from lunarnav.core import guard as _guard
from lunarnav.core import imu as _imu
from lunarnav.core.constants import OMEGA_MOON, VERTICAL_MODES
from lunarnav.core.frames import ENU, skew
from lunarnav.core.gravity import gravity_i, point_mass_gradient
from lunarnav.core.initial_knowledge import initial_columns
from lunarnav.core.jit import njit
from lunarnav.core.navigation_errors import C_ni_along
from lunarnav.core.tracks import ground_normal

__all__ = [
    "LinCov",
    "SOURCES",
    "BASE_SOURCES",
    "NAV_NAMES",
    "PARAM_NAMES",
    "PARAM_GROUPS",
    "COVARIANCE_SPACING_S",
    "covariance",
    "budget",
    "covariance_from_P0",
    "enu_covariance",
    "step_matrices",
    "surface_projection",
    "param_matrices",
    "discrete_transition",
    "continuous_matrix",
]


#: The nine sources always reported by :func:`budget` (the paper's list plus
#: misalignment and initial attitude).
BASE_SOURCES = (
    "gyro_bias",
    "gyro_scale_factor",
    "gyro_random_walk",
    "gyro_nonorthogonality",
    "accel_bias",
    "accel_scale_factor",
    "accel_nonorthogonality",
    "misalignment",
    "initial_attitude",
)
#: All error sources; the last four are reported by :func:`budget` only when nonzero
#: (``initial_navigation``: the scenario's ``initial:`` block, :mod:`lunarnav.core.initial_knowledge`).
SOURCES = BASE_SOURCES + (
    "accel_random_walk",
    "gyro_bias_instability",
    "accel_bias_instability",
    "initial_navigation",
)

#: Default spacing of the stored full covariance [s] (the LinCov files hold it once a minute).
COVARIANCE_SPACING_S = 60.0

_AX = ("x", "y", "z")
#: Names of the navigation error states (inertial frame, SI).
NAV_NAMES = tuple(f"{q}_{a}" for q in ("dr", "dv", "psi") for a in _AX)
#: The random-constant parameter groups (ImuErrors field names) in state order (body axes, SI).
PARAM_GROUPS = (
    "gyro_bias",
    "gyro_scale_factor",
    "gyro_nonorthogonality",
    "accel_bias",
    "accel_scale_factor",
    "accel_nonorthogonality",
    "misalignment",
)
#: Random-constant sensor parameter states, in state order.
PARAM_NAMES = tuple(f"{g}_{a}" for g in PARAM_GROUPS for a in _AX)
_GM_NAMES = {
    "gyro_bias_instability": tuple(f"gyro_gm_{a}" for a in _AX),
    "accel_bias_instability": tuple(f"accel_gm_{a}" for a in _AX),
}
_ENU_NAMES = tuple(f"{q}_{a}" for q in ("position", "velocity", "attitude") for a in ENU)
_N_NAV, _N_PAR = 9, 21


@dataclass(frozen=True)
class LinCov:
    """LinCov result along one track.

    Attributes
    ----------
    t : array (n_time,) [s]
    position_sigma : array (n_time, 3) [m]
        1-sigma east/north/up position error at the true position.
    velocity_sigma : array (n_time, 3) [m/s]
        1-sigma ENU error of the Moon-relative velocity.
    attitude_sigma : array (n_time, 3) [rad]
        1-sigma ENU components of the attitude error ``phi_n = C_ni psi_i``.
    state_names : tuple of str (n_state,)
        :data:`NAV_NAMES` (inertial ``dr``, ``dv``, ``psi``), :data:`PARAM_NAMES`, then the
        enabled Gauss-Markov states (``gyro_gm_x`` ..., ``accel_gm_x`` ...).
    t_cov : array (n_dec,) [s]
        Times of the decimated covariance (every ``decimate_s`` from t = 0).
    P : array (n_dec, n_state, n_state)
        Full error-state covariance (SI; inertial nav block, body-axis parameters).
    C_ni : array (n_dec, 3, 3)
        Inertial to true ENU at ``t_cov`` (used by :func:`enu_covariance`).
    vertical : str
    sources : tuple of str
        The error sources with nonzero sigma that this result contains.
    """

    t: np.ndarray
    position_sigma: np.ndarray
    velocity_sigma: np.ndarray
    attitude_sigma: np.ndarray
    state_names: tuple
    t_cov: np.ndarray
    P: np.ndarray
    C_ni: np.ndarray
    vertical: str
    sources: tuple


# --------------------------------------------------------------------------- helpers
def _check_vertical(vertical):
    if vertical not in VERTICAL_MODES:
        raise ValueError(f"vertical: must be one of {', '.join(VERTICAL_MODES)}, got {vertical!r}")


def _decimation(track, decimate_s):
    if not np.isfinite(decimate_s) or decimate_s <= 0:
        raise ValueError(f"decimate_s: must be a positive number of seconds, got {decimate_s!r}")
    step = max(1, int(round(float(decimate_s) / float(track.dt))))
    return np.arange(0, track.t.size, step, dtype=np.int64)


def _left_jacobian(phi):
    """Left Jacobian of SO(3), (..., 3) -> (..., 3, 3): ``I + b [phi x] + c [phi x]^2``."""
    th2 = np.sum(phi * phi, axis=-1)
    th = np.sqrt(th2)
    small = th < 1e-3
    ths = np.where(small, 1.0, th)
    b = np.where(small, 0.5 - th2 / 24.0 + th2 * th2 / 720.0, (1.0 - np.cos(ths)) / ths**2)
    c = np.where(small, 1.0 / 6.0 - th2 / 120.0 + th2 * th2 / 5040.0, (ths - np.sin(ths)) / ths**3)
    S = skew(phi)
    return np.eye(3) + b[..., None, None] * S + c[..., None, None] * (S @ S)


_PARAM_MATS = None


def param_matrices():
    """Sensitivity matrices of the sensor error matrices to each parameter.

    Returns
    -------
    Mg : array (6, 3, 3)
        ``d(T_g)/d[s_g, gamma_g]``, so that ``(T_g - I) x = sum_j p_j Mg[j] x``.
    Ma : array (9, 3, 3)
        ``d(T_a)/d[s_a, gamma_a, beta]``.

    Taken from :func:`lunarnav.core.imu.gyro_error_matrix` / ``accel_error_matrix`` with unit
    parameters (the matrices are linear in the parameters; tested).
    """
    global _PARAM_MATS
    if _PARAM_MATS is None:
        zero = _imu.sample_errors(_imu.resolve_imu("perfect"), 0, np.arange(3))
        eye = np.eye(3)
        Mg, Ma = [], []
        for field in ("gyro_scale_factor", "gyro_nonorthogonality"):
            Mg.append(_imu.gyro_error_matrix(replace(zero, **{field: eye})) - eye)
        for field in ("accel_scale_factor", "accel_nonorthogonality", "misalignment"):
            Ma.append(_imu.accel_error_matrix(replace(zero, **{field: eye})) - eye)
        _PARAM_MATS = (np.concatenate(Mg), np.concatenate(Ma))
    return _PARAM_MATS


def _sensor_sensitivity(dtheta, dv, dt):
    """``H`` (..., 6, 21): d[e_g; e_a]/dp for increments ``dtheta``, ``dv`` (..., 3)."""
    Mg, Ma = param_matrices()
    shp = dtheta.shape[:-1]
    H = np.zeros(shp + (6, _N_PAR))
    H[..., 0:3, 0:3] = dt * np.eye(3)
    H[..., 0:3, 3:9] = np.einsum("jab,...b->...aj", Mg, dtheta)
    H[..., 3:6, 9:12] = dt * np.eye(3)
    H[..., 3:6, 12:21] = np.einsum("jab,...b->...aj", Ma, dv)
    return H


def step_matrices(track, vertical="surface"):
    """Per-step linear maps of the error state along a track.

    ``n_{k+1} = A[k] n_k + B[k] [e_g; e_a]_k`` for the navigation error
    ``n = [dr_i, dv_i, psi_i]`` and the increment errors of interval ``k``, and
    ``[e_g; e_a]_k = H[k] p + (GM and white terms)``. ``A`` and ``B`` include the
    surface-mode projection ``T_k`` (module docstring).

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
        ``n_time`` samples, ``n_steps = n_time - 1`` intervals.
    vertical : {"surface", "free"}
        ``"surface"`` on a draped track holds to the ground under the truth
        (:func:`surface_projection`), as every engine does: the IMU-only Monte Carlo
        (:mod:`lunarnav.core.strapdown`), this module's covariance analyses, the aided filter and
        its closed-loop Monte Carlo (:mod:`lunarnav.aiding`); on the smooth sphere, the sphere.

    Returns
    -------
    A : array (n_steps, 9, 9)
    B : array (n_steps, 9, 6)
    H : array (n_steps, 6, 21)
    """
    _check_vertical(vertical)
    dt = float(track.dt)
    C = track.C_ib[:-1]
    dth = np.asarray(track.dtheta_b, float)
    dvb = np.asarray(track.dv_b, float)
    n = dth.shape[0]
    eye = np.eye(3)
    r_k, v_k = track.r_i[:-1], track.v_i[:-1]
    f_i = np.einsum("nij,nj->ni", C, dvb)
    r_p = r_k + dt * v_k + 0.5 * dt * (f_i + dt * gravity_i(r_k))
    Gk = point_mass_gradient(r_k)
    Gp = point_mass_gradient(r_p)
    Mvr = 0.5 * dt * (Gk + Gp @ (eye + 0.5 * dt * dt * Gk))
    Mvv = eye + 0.5 * dt * dt * Gp
    Mva = eye + 0.25 * dt * dt * Gp
    Fx = skew(f_i)
    Phi = np.zeros((n, 9, 9))
    Phi[:, 0:3, 0:3] = eye + 0.5 * dt * Mvr
    Phi[:, 0:3, 3:6] = 0.5 * dt * (eye + Mvv)
    Phi[:, 0:3, 6:9] = 0.5 * dt * Mva @ Fx
    Phi[:, 3:6, 0:3] = Mvr
    Phi[:, 3:6, 3:6] = Mvv
    Phi[:, 3:6, 6:9] = Mva @ Fx
    Phi[:, 6:9, 6:9] = eye
    Bm = np.zeros((n, 9, 6))
    MC = Mva @ C
    Bm[:, 0:3, 3:6] = 0.5 * dt * MC
    Bm[:, 3:6, 3:6] = MC
    Bm[:, 6:9, 0:3] = -C @ _left_jacobian(dth)
    H = _sensor_sensitivity(dth, dvb, dt)
    if vertical == "free":
        return Phi, Bm, H
    T = surface_projection(track)
    return T @ Phi, T @ Bm, H


def surface_projection(track):
    """Linearised surface constraint ``T_k`` (n_steps, 9, 9) applied after step k -> k+1.

    ``dr <- P dr``; ``dv <- P dv + (u u^T [w x] P - u v_rel^T P / rho) dr``; ``psi``
    unchanged; ``u``, ``rho``, ``v_rel`` of the truth at sample k+1 (module docstring).
    On a draped track (:func:`lunarnav.core.tracks.ground_normal` not None), the ground's:
    ``dr <- Pi dr``, ``dv <- (I - n n^T) dv + (n n^T [w x] Pi - (n.u) n v_rel^T P / rho) dr``.
    """
    normal = ground_normal(track)
    if normal is not None:
        return _ground_projection(track, normal[1:])
    r = track.r_i[1:]
    rho = np.linalg.norm(r, axis=-1)
    u = r / rho[:, None]
    w = np.array([0.0, 0.0, OMEGA_MOON])
    v_rel = track.v_i[1:] - np.cross(w, r)
    P = np.eye(3) - u[:, :, None] * u[:, None, :]
    W = skew(w)
    n = r.shape[0]
    T = np.zeros((n, 9, 9))
    T[:, 0:3, 0:3] = P
    T[:, 3:6, 3:6] = P
    T[:, 6:9, 6:9] = np.eye(3)
    uuT = u[:, :, None] * u[:, None, :]
    T[:, 3:6, 0:3] = uuT @ W @ P - (u[:, :, None] * (v_rel[:, None, :] @ P)) / rho[:, None, None]
    return T


def _ground_projection(track, n):
    """:func:`surface_projection` on a draped track, ``n`` (n_steps, 3) the ground normals at k+1."""
    r = track.r_i[1:]
    rho = np.linalg.norm(r, axis=-1)
    u = r / rho[:, None]
    nu = np.sum(n * u, axis=-1)
    w = np.array([0.0, 0.0, OMEGA_MOON])
    v_rel = track.v_i[1:] - np.cross(w, r)
    eye = np.eye(3)
    P = eye - u[:, :, None] * u[:, None, :]
    Pi = eye - u[:, :, None] * (n / nu[:, None])[:, None, :]
    nnT = n[:, :, None] * n[:, None, :]
    T = np.zeros((r.shape[0], 9, 9))
    T[:, 0:3, 0:3] = Pi
    T[:, 3:6, 3:6] = eye - nnT
    T[:, 6:9, 6:9] = eye
    vP = v_rel[:, None, :] @ P  # (n, 1, 3)
    T[:, 3:6, 0:3] = nnT @ skew(w) @ Pi - (nu / rho)[:, None, None] * n[:, :, None] * vP
    return T


def discrete_transition(track, k, vertical="free"):
    """Full 30 x 30 transition of ``[n; p]`` over step ``k`` (for tests and users).

    Returns
    -------
    F : array (30, 30)
        ``[[A_k, B_k H_k], [0, I]]``.
    """
    A, B, H = step_matrices(_Slice(track, k), vertical)
    F = np.eye(_N_NAV + _N_PAR)
    F[:9, :9] = A[0]
    F[:9, 9:] = B[0] @ H[0]
    return F


class _Slice:
    """The two samples / one interval of a track that step ``k`` needs."""

    def __init__(self, track, k):
        self.dt = track.dt
        self.t = track.t[k : k + 2]
        self.r_i = track.r_i[k : k + 2]
        self.v_i = track.v_i[k : k + 2]
        self.C_ib = track.C_ib[k : k + 2]
        self.dtheta_b = track.dtheta_b[k : k + 1]
        self.dv_b = track.dv_b[k : k + 1]
        self.relief = track.relief


def continuous_matrix(C_ib, w_ib_b, f_b, r_i):
    """Continuous-time error dynamics ``dx/dt = F x`` of ``x = [dr, dv, psi, p]`` (30,).

    ``d(dr) = dv``; ``d(dv) = G(r) dr + [f_i x] psi + C_ib df_b``;
    ``d(psi) = -C_ib dw_b`` with ``dw_b = d + (T_g - I) w_ib_b`` and
    ``df_b = b + (T_a - I) f_b`` (the rate form of the increment model).

    Parameters
    ----------
    C_ib : (3, 3); w_ib_b : (3,) [rad/s]; f_b : (3,) [m/s^2]; r_i : (3,) [m]

    Returns
    -------
    F : array (30, 30) [1/s and mixed SI]
    """
    F = np.zeros((30, 30))
    H = _sensor_sensitivity(np.asarray(w_ib_b, float), np.asarray(f_b, float), 1.0)
    f_i = C_ib @ f_b
    F[0:3, 3:6] = np.eye(3)
    F[3:6, 0:3] = point_mass_gradient(r_i)
    F[3:6, 6:9] = skew(f_i)
    F[3:6, 9:] = C_ib @ H[3:6]
    F[6:9, 9:] = -C_ib @ H[0:3]
    return F


# --------------------------------------------------------------------------- kernels
@njit(cache=True)
def _sens_kernel(A, B, Hs, S0, Cni, omega, grp, dec, var, S_dec):
    """Sensitivity recursion S <- A S + B Hs; per-group ENU variances at every sample."""
    n_steps = A.shape[0]
    nc = S0.shape[1]
    S = S0.copy()
    Sn = np.empty_like(S)
    n_dec = dec.shape[0]
    di = 0
    for k in range(n_steps + 1):
        for c in range(nc):
            g = grp[c]
            rx, ry, rz = S[0, c], S[1, c], S[2, c]
            vx = S[3, c] + omega * ry
            vy = S[4, c] - omega * rx
            vz = S[5, c]
            px, py, pz = S[6, c], S[7, c], S[8, c]
            for i in range(3):
                c0, c1, c2 = Cni[k, i, 0], Cni[k, i, 1], Cni[k, i, 2]
                a = c0 * rx + c1 * ry + c2 * rz
                b = c0 * vx + c1 * vy + c2 * vz
                e = c0 * px + c1 * py + c2 * pz
                var[k, g, i] += a * a
                var[k, g, 3 + i] += b * b
                var[k, g, 6 + i] += e * e
        if di < n_dec and dec[di] == k:
            for i in range(9):
                for c in range(nc):
                    S_dec[di, i, c] = S[i, c]
            di += 1
        if k == n_steps:
            break
        for i in range(9):
            for c in range(nc):
                acc = 0.0
                for j in range(9):
                    acc += A[k, i, j] * S[j, c]
                for j in range(6):
                    acc += B[k, i, j] * Hs[k, j, c]
                Sn[i, c] = acc
        S, Sn = Sn, S
    return 0


@njit(cache=True, inline="always")
def add_enu_variances(Cni, k, omega, P, Co, M, var):
    """Add the ENU variances of the navigation block of ``P`` at sample ``k`` to ``var[k]``.

    The output map takes the inertial error state to position C dr, velocity C (dv - w x dr)
    and attitude C psi in the error frame (C = ``Cni[k]``, w = (0, 0, omega)). ``Co`` (9, 9)
    and ``M`` (9, 9) are work arrays. Shared by the LinCov and the aided-filter kernels.
    """
    for i in range(3):
        for j in range(3):
            c = Cni[k, i, j]
            Co[i, j] = c
            Co[3 + i, 3 + j] = c
            Co[6 + i, 6 + j] = c
        # -C [w x] with w = (0, 0, omega): [w x] dr = (-omega dr_y, omega dr_x, 0)
        Co[3 + i, 0] = -Cni[k, i, 1] * omega
        Co[3 + i, 1] = Cni[k, i, 0] * omega
        Co[3 + i, 2] = 0.0
    for i in range(9):
        for j in range(9):
            acc = 0.0
            for l in range(9):
                acc += Co[i, l] * P[l, j]
            M[i, j] = acc
    for i in range(9):
        acc = 0.0
        for l in range(9):
            acc += M[i, l] * Co[i, l]
        var[k, i] += acc


@njit(cache=True)
def _cov_kernel(A, B, E, phim, qin, qm, P0, Cni, omega, dec, var, P_dec):
    """Covariance recursion of [n; m] (9 + nm): F = [[A, B E], [0, diag(phim)]],
    Q = blockdiag(B diag(qin) B^T, diag(qm)); ENU nav variances at every sample."""
    n_steps = A.shape[0]
    nm = phim.shape[0]
    d = 9 + nm
    P = P0.copy()
    FP = np.empty((d, d))
    F = np.zeros((d, d))
    Co = np.zeros((9, 9))
    M = np.empty((9, 9))
    n_dec = dec.shape[0]
    di = 0
    for j in range(nm):
        F[9 + j, 9 + j] = phim[j]
    for k in range(n_steps + 1):
        add_enu_variances(Cni, k, omega, P, Co, M, var)
        if di < n_dec and dec[di] == k:
            for i in range(d):
                for j in range(d):
                    P_dec[di, i, j] = P[i, j]
            di += 1
        if k == n_steps:
            break
        for i in range(9):
            for j in range(9):
                F[i, j] = A[k, i, j]
            for j in range(nm):
                acc = 0.0
                for l in range(6):
                    acc += B[k, i, l] * E[l, j]
                F[i, 9 + j] = acc
        # FP = F P
        for i in range(d):
            for j in range(d):
                acc = 0.0
                for l in range(d):
                    acc += F[i, l] * P[l, j]
                FP[i, j] = acc
        # P = FP F^T + Q
        for i in range(d):
            for j in range(i, d):
                acc = 0.0
                for l in range(d):
                    acc += FP[i, l] * F[j, l]
                if i < 9 and j < 9:
                    for l in range(6):
                        acc += B[k, i, l] * qin[l] * B[k, j, l]
                elif i >= 9 and i == j:
                    acc += qm[i - 9]
                P[i, j] = acc
                P[j, i] = acc
    return 0


# --------------------------------------------------------------------------- engine
@dataclass
class _Spec:
    """What to propagate: constant columns, white-noise and Gauss-Markov sources."""

    L: np.ndarray  # (30, nc) square-root columns of the initial covariance of [n0; p]
    col_group: np.ndarray  # (nc,) int group of each column
    whites: list  # (group, qin (6,) variance per step of [e_g; e_a])
    gms: list  # (group, name, sigma (3,), tau, kind "gyro"/"accel")
    groups: tuple  # group names


def _run(track, spec, vertical, decimate_s):
    """Propagate all groups in one pass. Returns per-group variances and decimated blocks."""
    _check_vertical(vertical)
    _guard.warn_free_vertical(float(track.t[-1] - track.t[0]), vertical)
    dec = _decimation(track, decimate_s)
    n_time = track.t.size
    dt = float(track.dt)
    A, B, H = step_matrices(track, vertical)
    A = np.ascontiguousarray(A)
    B = np.ascontiguousarray(B)
    Cni = np.ascontiguousarray(C_ni_along(track))
    n_grp = len(spec.groups)
    var = np.zeros((n_time, n_grp, 9))
    nc = spec.L.shape[1]
    S_dec = np.zeros((dec.size, 9, nc))
    if nc:
        Hs = np.ascontiguousarray(H @ spec.L[9:])
        _sens_kernel(
            A,
            B,
            Hs,
            np.ascontiguousarray(spec.L[:9]),
            Cni,
            OMEGA_MOON,
            spec.col_group.astype(np.int64),
            dec,
            var,
            S_dec,
        )

    def noise_pass(E, phi, q_white, q_gm, P0):
        """One white or Gauss-Markov source through the 9 (+3) state recursion."""
        P_dec = np.zeros((dec.size,) + P0.shape)
        vg = np.zeros((n_time, 9))
        _cov_kernel(A, B, E, phi, q_white, q_gm, P0, Cni, OMEGA_MOON, dec, vg, P_dec)
        return vg, P_dec

    white_dec = {}
    for g, qin in spec.whites:
        vg, white_dec[g] = noise_pass(
            np.zeros((6, 0)), np.zeros(0), np.asarray(qin, float), np.zeros(0), np.zeros((9, 9))
        )
        var[:, g] += vg
    gm_dec = {}
    for g, _name, sigma, tau, kind in spec.gms:
        phi = np.exp(-dt / tau)
        E = np.zeros((6, 3))
        off = 0 if kind == "gyro" else 3
        E[off : off + 3, :] = dt * np.eye(3)
        P0 = np.zeros((12, 12))
        P0[9:, 9:] = np.diag(sigma**2)
        vg, gm_dec[g] = noise_pass(E, np.full(3, phi), np.zeros(6), sigma**2 * (1.0 - phi * phi), P0)
        var[:, g] += vg
    return dict(var=var, dec=dec, S_dec=S_dec, white=white_dec, gm=gm_dec, Cni=Cni[dec])


def _assemble(track, spec, res, vertical, groups_in):
    """LinCov from the groups ``groups_in`` (indices) of a :func:`_run` result."""
    gset = set(groups_in)
    var = res["var"][:, sorted(gset)].sum(axis=1) if gset else np.zeros((track.t.size, 9))
    sig = np.sqrt(np.maximum(var, 0.0))
    gm_names = [name for (_g, name, _s, _t, _k) in spec.gms]
    state_names = NAV_NAMES + PARAM_NAMES + tuple(n for name in gm_names for n in _GM_NAMES[name])
    ns = len(state_names)
    dec = res["dec"]
    P = np.zeros((dec.size, ns, ns))
    cols = np.isin(spec.col_group, list(gset))
    S = res["S_dec"][:, :, cols]
    L = spec.L[:, cols]
    Lp = L[9:]
    P[:, :9, :9] = S @ np.swapaxes(S, 1, 2)
    P[:, :9, 9:30] = S @ Lp.T
    P[:, 9:30, :9] = np.swapaxes(P[:, :9, 9:30], 1, 2)
    P[:, 9:30, 9:30] = Lp @ Lp.T
    for g, Pw in res["white"].items():
        if g in gset:
            P[:, :9, :9] += Pw
    for i, (g, _name, _s, _t, _k) in enumerate(spec.gms):
        if g in gset:
            o = 30 + 3 * i
            Pg = res["gm"][g]
            P[:, :9, :9] += Pg[:, :9, :9]
            P[:, :9, o : o + 3] = Pg[:, :9, 9:]
            P[:, o : o + 3, :9] = Pg[:, 9:, :9]
            P[:, o : o + 3, o : o + 3] = Pg[:, 9:, 9:]
    srcs = tuple(spec.groups[g] for g in sorted(gset))
    # numerical guard: NaN/Inf anywhere (per-step variances, stored covariance) stops here
    _guard.check_series([(var, track.t), (P, track.t[dec])], track.t, track.spec.name)
    return LinCov(
        t=np.asarray(track.t, float),
        position_sigma=sig[:, 0:3],
        velocity_sigma=sig[:, 3:6],
        attitude_sigma=sig[:, 6:9],
        state_names=state_names,
        t_cov=np.asarray(track.t, float)[dec],
        P=P,
        C_ni=res["Cni"],
        vertical=vertical,
        sources=srcs,
    )


def _model_spec(track, model, sources, initial=None, vertical="surface"):
    """Diagonal-P0 spec of an ImuModel: one group per error source (nonzero sigma only).

    ``initial`` (InitialKnowledge, mapping or None) adds the initial navigation error's
    columns (:func:`lunarnav.core.initial_knowledge.initial_columns`) as one group.
    """
    model = _imu.resolve_imu(model)
    if sources is None:
        sources = SOURCES
    sources = tuple(sources)
    bad = [s for s in sources if s not in SOURCES]
    if bad:
        raise ValueError(f"sources: unknown {bad[0]!r}; allowed: {', '.join(SOURCES)}")
    dt = float(track.dt)
    groups = tuple(s for s in SOURCES if s in sources)
    gid = {s: i for i, s in enumerate(groups)}
    Lcols, cgroup, whites, gms = [], [], [], []
    for j, name in enumerate(PARAM_GROUPS):
        sigma = float(getattr(model, name))
        if name in gid and sigma > 0:
            for a in range(3):
                col = np.zeros(30)
                col[9 + 3 * j + a] = sigma
                Lcols.append(col)
                cgroup.append(gid[name])
    sigma = float(model.initial_attitude)
    if "initial_attitude" in gid and sigma > 0:
        # psi0_i = C_ib[0] psi0_b, psi0_b ~ N(0, sigma^2 I) in body axes
        for a in range(3):
            col = np.zeros(30)
            col[6:9] = track.C_ib[0][:, a] * sigma
            Lcols.append(col)
            cgroup.append(gid["initial_attitude"])
    if "initial_navigation" in gid:
        for col9 in initial_columns(track, initial, vertical).T:
            col = np.zeros(30)
            col[:9] = col9
            Lcols.append(col)
            cgroup.append(gid["initial_navigation"])
    if "gyro_random_walk" in gid and model.gyro_arw > 0:
        whites.append((gid["gyro_random_walk"], np.r_[np.full(3, model.gyro_arw**2 * dt), np.zeros(3)]))
    if "accel_random_walk" in gid and model.accel_vrw > 0:
        whites.append((gid["accel_random_walk"], np.r_[np.zeros(3), np.full(3, model.accel_vrw**2 * dt)]))
    for kind in ("gyro", "accel"):
        name = f"{kind}_bias_instability"
        sigma = float(getattr(model, name))
        if name in gid and sigma > 0:
            gms.append((gid[name], name, np.full(3, sigma), float(getattr(model, f"{kind}_bias_tau")), kind))
    L = np.array(Lcols).T.reshape(30, len(Lcols))
    return _Spec(L=L, col_group=np.asarray(cgroup, np.int64), whites=whites, gms=gms, groups=groups)


# --------------------------------------------------------------------------- public
def covariance(track, model, vertical="surface", sources=None, decimate_s=COVARIANCE_SPACING_S, initial=None):
    """LinCov of an IMU error model along a track.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
        Truth on a uniform grid (IMU rate).
    model : lunarnav.core.imu.ImuModel or str or mapping
        Anything :func:`lunarnav.core.imu.resolve_imu` takes (1-sigma values).
    vertical : {"surface", "free"}
        Vertical mode of the mechanization being analysed.
    sources : sequence of str or None
        Subset of :data:`SOURCES` to include (the others are set to zero); None: all.
    decimate_s : float [s]
        Spacing of the stored full covariance ``P`` (default one a minute).
    initial : lunarnav.core.initial_knowledge.InitialKnowledge or mapping or None
        1-sigma initial navigation errors (the scenario's ``initial:`` block, SI); they enter
        the initial covariance's navigation block (source ``initial_navigation``). None or
        zero: the paper's known start.

    Returns
    -------
    LinCov
    """
    spec = _model_spec(track, model, sources, initial, vertical)
    res = _run(track, spec, vertical, decimate_s)
    used = _used_groups(spec)
    return _assemble(track, spec, res, vertical, used)


def _used_groups(spec):
    used = set(int(g) for g in spec.col_group)
    used |= {g for g, _ in spec.whites}
    used |= {g for g, *_ in spec.gms}
    return sorted(used)


def budget(track, model, vertical="surface", decimate_s=COVARIANCE_SPACING_S, initial=None):
    """Error budget: one LinCov per error source, all from a single propagation.

    The system is linear and the sources independent, so the per-source variances
    (and covariances ``P``) add up to those of :func:`covariance` with all sources.

    Parameters
    ----------
    track, model, vertical, decimate_s, initial : see :func:`covariance`.

    Returns
    -------
    dict str -> LinCov
        Keys: :data:`BASE_SOURCES` (always, zero where the sigma is zero), then
        ``accel_random_walk``, ``gyro_bias_instability``, ``accel_bias_instability``,
        ``initial_navigation`` where nonzero. Each result holds only that source.
    """
    spec = _model_spec(track, model, None, initial, vertical)
    res = _run(track, spec, vertical, decimate_s)
    used = set(_used_groups(spec))
    out = {}
    for g, name in enumerate(spec.groups):
        if name in BASE_SOURCES or g in used:
            out[name] = _assemble(track, spec, res, vertical, [g] if g in used else [])
    return out


def covariance_from_P0(
    track,
    P0,
    gyro_arw=0.0,
    accel_vrw=0.0,
    gyro_gm_sigma=0.0,
    gyro_gm_tau=3600.0,
    accel_gm_sigma=0.0,
    accel_gm_tau=3600.0,
    vertical="surface",
    decimate_s=COVARIANCE_SPACING_S,
):
    """Lower-level LinCov from an arbitrary initial covariance (per-axis sources).

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    P0 : array (30, 30)
        Initial covariance of ``[dr_i, dv_i, psi_i, p]`` (:data:`NAV_NAMES` +
        :data:`PARAM_NAMES`, SI; symmetric positive semi-definite).
    gyro_arw : float or (3,) [rad/sqrt(s)]
        Angle random walk per body axis.
    accel_vrw : float or (3,) [m/s/sqrt(s)]
        Velocity random walk per body axis.
    gyro_gm_sigma, accel_gm_sigma : float or (3,) [rad/s, m/s^2]
        Steady-state sigma of first-order Gauss-Markov biases (0: not modelled).
    gyro_gm_tau, accel_gm_tau : float [s]
        Correlation times.
    vertical, decimate_s : see :func:`covariance`.

    Returns
    -------
    LinCov
    """
    P0 = np.asarray(P0, float)
    if P0.shape != (30, 30):
        raise ValueError(f"P0: must have shape (30, 30), got {P0.shape}")
    Ps = 0.5 * (P0 + P0.T)
    w, V = np.linalg.eigh(Ps)
    if w.min(initial=0.0) < -1e-12 * max(1.0, abs(w).max()):
        raise ValueError("P0: must be positive semi-definite")
    keep = w > 0
    L = V[:, keep] * np.sqrt(w[keep])
    dt = float(track.dt)
    groups = (
        "constants",
        "gyro_random_walk",
        "accel_random_walk",
        "gyro_bias_instability",
        "accel_bias_instability",
    )
    whites, gms = [], []
    qg = np.broadcast_to(np.asarray(gyro_arw, float), (3,)) ** 2 * dt
    qa = np.broadcast_to(np.asarray(accel_vrw, float), (3,)) ** 2 * dt
    if qg.any():
        whites.append((1, np.r_[qg, np.zeros(3)]))
    if qa.any():
        whites.append((2, np.r_[np.zeros(3), qa]))
    for g, name, sig, tau, kind in (
        (3, "gyro_bias_instability", gyro_gm_sigma, gyro_gm_tau, "gyro"),
        (4, "accel_bias_instability", accel_gm_sigma, accel_gm_tau, "accel"),
    ):
        sig = np.broadcast_to(np.asarray(sig, float), (3,)).copy()
        if sig.any():
            if not tau > 0:
                raise ValueError(f"{kind}_gm_tau: must be positive seconds, got {tau!r}")
            gms.append((g, name, sig, float(tau), kind))
    spec = _Spec(L=L, col_group=np.zeros(L.shape[1], np.int64), whites=whites, gms=gms, groups=groups)
    res = _run(track, spec, vertical, decimate_s)
    lc = _assemble(track, spec, res, vertical, _used_groups(spec))
    # P0 may carry correlations that the square-root columns reproduce exactly; the
    # parameter block is restored verbatim.
    lc.P[:, 9:30, 9:30] = Ps[9:, 9:]
    return lc


def enu_covariance(lc):
    """Rotate the navigation block of a LinCov's ``P`` to the true local ENU frame.

    ``[position, Moon-relative velocity, attitude]`` in ENU:
    ``M = [[C, 0, 0], [-C [w x], C, 0], [0, 0, C]]`` with ``C = C_ni``; parameter and
    Gauss-Markov states are unchanged (body axes).

    Parameters
    ----------
    lc : LinCov

    Returns
    -------
    names : tuple of str (n_state,)
        ``position_east`` ... ``attitude_up`` then the parameter names.
    P_enu : array (n_dec, n_state, n_state)
    """
    n_dec, ns, _ = lc.P.shape
    M = np.zeros((n_dec, ns, ns))
    M[:] = np.eye(ns)
    C = lc.C_ni
    W = skew(np.array([0.0, 0.0, OMEGA_MOON]))
    M[:, 0:3, 0:3] = C
    M[:, 3:6, 0:3] = -C @ W
    M[:, 3:6, 3:6] = C
    M[:, 6:9, 6:9] = C
    P = M @ lc.P @ np.swapaxes(M, 1, 2)
    return _ENU_NAMES + tuple(lc.state_names[9:]), P

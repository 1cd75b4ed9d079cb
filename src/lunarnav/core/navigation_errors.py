"""Navigation errors (navigated minus truth) in a local-level frame at the true position; statistics.

Definitions (used by the Monte Carlo engines, the LinCov module and every output file):

local-level frame ``n`` (the track's *error frame*, :func:`error_frame`)
    ``enu``: true local east/north/up. ``grid``: polar-safe "grid" east/north/up, the
    east/north/up frame at the track's centre transported along the great circle from
    the centre to the true position, ``C_mn(p) = Q(u_c -> u_p) C_mn(centre)`` with ``Q``
    the smallest rotation taking the centre's up ``u_c`` to the rover's up ``u_p``
    (Rodrigues: ``Q = I + [v x] + [v x]^2 / (1 + c)``, ``v = u_c x u_p``,
    ``c = u_c . u_p``). Both share the true up axis, so vertical and horizontal
    *magnitudes* are identical; only the split of the horizontal error between the two
    level axes differs. ``grid`` is smooth everywhere except at the antipode of the
    centre (20 000 km away). For a track centred on a pole it equals the
    polar-stereographic grid axes (grid north along the meridian ``center_lon`` at the
    south pole, as in UPS South for ``center_lon = 0``; along ``center_lon + 180 deg`` at
    the north pole); elsewhere it is the centre's "north" carried over the track without
    meridian convergence. True east/north is singular at the poles: a rover crossing the
    south pole sees its east/north errors swap sign in one second.
    The track selects the frame: ``spec.error_frame`` ``auto`` means ``grid`` if the
    track comes within ``spec.polar_distance`` (default 300 km) of a pole, else ``enu``.
position error
    ``dr_n = C_ni (r_nav - r_true)`` [m], local level at the true position.
velocity error
    of the Moon-relative velocity, ``dv_n = C_nm (v_m,nav - v_m,true)`` with
    ``v_m = C_mi (v_i - w_im x r_i)`` [m/s]. In inertial terms
    ``dv_n = C_ni (dv_i - w_im x dr_i)``.
attitude error
    the small rotation ``phi`` with ``C_ib,nav C_ib,true^T = exp(-[phi_i x])``
    (``~ I - [phi_i x]``), resolved in ENU: ``phi_n = C_ni phi_i`` [rad]. A positive
    ``phi_up`` means the navigated body frame is rotated counter-clockwise (seen
    from above) from the true one.
"""

import numpy as np

from lunarnav.core.constants import HOUR, R_MOON
from lunarnav.core.frames import C_im, C_mn, dcm_to_rotvec, skew, w_im_i

__all__ = [
    "CHECKPOINTS_H",
    "checkpoint_times",
    "ERROR_VARIABLES",
    "FRAME_DESCRIPTIONS",
    "axis_label",
    "error_frame",
    "C_mn_along",
    "transported_frames",
    "C_ni_along",
    "enu_errors",
    "horizontal",
    "rms_over_histories",
    "percentiles_at",
    "set_maxima",
    "checkpoint_index",
]

#: The propagated error variables, in the strapdown kernel's order (the fields of
#: :class:`lunarnav.core.strapdown.Propagation`, the stored variables of an archive). Here,
#: beside the errors' definition, so that the file layer names them without importing the
#: strapdown engine (a job's code dependency is what it imports: docs/architecture.md).
ERROR_VARIABLES = ("position_error", "velocity_error", "attitude_error")


#: Resolved error frame -> the words that name it in file attributes and long names.
FRAME_DESCRIPTIONS = {
    "enu": "true local east/north/up",
    "grid": "grid east/north/up (the track-centre east/north/up frame transported along the "
    "great circle to the true position; polar-safe)",
}


def axis_label(axis, frame):
    """The name of an error axis in a table or text: ``"east"`` or, in the grid frame, ``"grid east"``.

    Parameters
    ----------
    axis : str
        ``east``, ``north``, ``up`` or a derived quantity (``horizontal``).
    frame : str
        The file's ``error_frame`` attribute (``enu`` or ``grid``).

    Returns
    -------
    str
        ``axis`` itself, but ``grid east`` / ``grid north`` for the level axes of the grid
        frame (its up is the true up, and magnitudes are frame-free).
    """
    if frame == "grid" and axis in ("east", "north"):
        return f"grid {axis}"
    return axis


def error_frame(track):
    """The resolved error frame of a track: ``"enu"`` or ``"grid"``.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track

    Returns
    -------
    str
        ``spec.error_frame`` unless it is ``auto``; then ``grid`` if the closest approach
        of the track to a pole, ``(R_MOON + h) (pi/2 - max |lat|)``, is within
        ``spec.polar_distance``, else ``enu``.
    """
    spec = track.spec
    if spec.error_frame != "auto":
        return spec.error_frame
    lat = np.asarray(track.lat, dtype=float)
    closest = (R_MOON + spec.height) * (0.5 * np.pi - np.max(np.abs(lat)))
    return "grid" if closest <= spec.polar_distance else "enu"


def transported_frames(u_c, C_mn_c, u_p):
    """The frame ``C_mn_c`` at unit up ``u_c`` (3,) carried to the unit ups ``u_p`` (n, 3).

    Returns
    -------
    array (n, 3, 3): ``Q(u_c -> u_p) @ C_mn_c`` (see the module docstring).
    """
    u_p = np.asarray(u_p, dtype=float)
    v = np.cross(u_c, u_p)
    c = u_p @ u_c
    S = skew(v)
    Q = np.eye(3) + S + (S @ S) / (1.0 + c)[:, None, None]
    return Q @ C_mn_c


def C_mn_along(track):
    """Error-frame (local level, columns e, n, u) to Moon-fixed DCM along a track, (n_time, 3, 3).

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    """
    if error_frame(track) == "enu":
        return C_mn(track.lat, track.lon)
    spec = track.spec
    C_c = C_mn(spec.center_lat, spec.center_lon)
    r = np.asarray(track.r_m, dtype=float)
    return transported_frames(C_c[:, 2], C_c, r / np.linalg.norm(r, axis=-1, keepdims=True))


def C_ni_along(track):
    """Inertial to error-frame DCM along a track, (n_time, 3, 3).

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    """
    C_nm = np.swapaxes(C_mn_along(track), -1, -2)
    C_mi = np.swapaxes(C_im(track.t), -1, -2)
    return C_nm @ C_mi


def enu_errors(track, r_i, v_i, C_ib, index=None):
    """Position, velocity and attitude errors of navigated states against the truth.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
        Truth, ``n_time`` samples.
    r_i, v_i : array (n_hist, n, 3) [m, m/s]
        Navigated inertial position and velocity at the samples ``index``.
    C_ib : array (n_hist, n, 3, 3)
        Navigated body-to-inertial DCM.
    index : int array (n,) or None
        Which truth samples the ``n`` navigated samples belong to (all if None).

    Returns
    -------
    dr_n, dv_n, phi_n : arrays (n_hist, n, 3) [m, m/s, rad] in the track's error frame
        (:func:`error_frame`: true ENU, or grid ENU near a pole).
    """
    idx = slice(None) if index is None else np.asarray(index)
    C_ni = C_ni_along(track)[idx]
    dr_i = r_i - track.r_i[idx]
    dv_i = v_i - track.v_i[idx]
    dv_rel = dv_i - np.cross(w_im_i(), dr_i)
    M = C_ib @ np.swapaxes(track.C_ib[idx], -1, -2)
    phi_i = -dcm_to_rotvec(M)
    rot = lambda x: np.einsum("nij,hnj->hni", C_ni, x)  # noqa: E731
    return rot(dr_i), rot(dv_rel), rot(phi_i)


def horizontal(err):
    """Horizontal magnitude ``sqrt(e^2 + n^2)`` of ENU errors (..., 3) -> (...)."""
    err = np.asarray(err)
    return np.hypot(err[..., 0], err[..., 1])


def rms_over_histories(err):
    """Root-mean-square across histories at each time, per axis: (n_hist, n_time, 3) -> (n_time, 3)."""
    err = np.asarray(err)
    return np.sqrt(np.mean(err * err, axis=0))


def percentiles_at(values, t, times, q=(50.0, 95.0, 99.0)):
    """Percentiles across histories of a scalar error at given times.

    Parameters
    ----------
    values : array (n_hist, n_time)
        E.g. :func:`horizontal` of the position error [m].
    t : array (n_time,) [s]
    times : sequence of float [s]
        Evaluation times; each must lie on the grid ``t`` (nearest sample is used).
    q : sequence of float
        Percentiles in [0, 100].

    Returns
    -------
    array (len(times), len(q))
    """
    t = np.asarray(t)
    idx = [int(np.argmin(np.abs(t - s))) for s in times]
    return np.stack([np.percentile(values[:, i], q) for i in idx])


def set_maxima(per_history_max, set_size):
    """Maxima over consecutive sets of histories: the sampling distribution of a study's maximum.

    A study of ``set_size`` histories (the paper: 20) reports the largest error of its
    histories; splitting many histories into consecutive sets of that size gives many
    independent realisations of that reported number.

    Parameters
    ----------
    per_history_max : array (n_hist, ...)
        E.g. :func:`lunarnav.core.strapdown.history_maxima` output (n_hist, 3).
    set_size : int
        Histories per study.

    Returns
    -------
    array (n_hist // set_size, ...)
        The maximum of each complete set (sets in history order: set 0 is histories
        0..set_size-1, i.e. the study's own histories).
    """
    x = np.asarray(per_history_max)
    n_sets = x.shape[0] // int(set_size)
    return x[: n_sets * set_size].reshape((n_sets, int(set_size)) + x.shape[1:]).max(axis=1)


#: Times [h] of the percentile columns (those within the run).
CHECKPOINTS_H = (1.0, 3.0, 6.0)


def checkpoint_times(t):
    """Grid times [s] of the percentile columns.

    Parameters
    ----------
    t : array (n_time,) [s]

    Returns
    -------
    list of float
        The grid samples nearest to 1, 3 and 6 h that lie within the run (to half a
        step), followed by the last sample if it is not already the last of them
        (a 6-h run gives 1, 3, 6 h; a 2-h run 1, 2 h; a 10-min run 10 min).
    """
    t = np.asarray(t, dtype=float)
    half = 0.5 * (t[-1] - t[0]) / max(1, t.size - 1)
    out = [float(t[np.argmin(np.abs(t - c * HOUR))]) for c in CHECKPOINTS_H if c * HOUR <= t[-1] + half]
    if not out or out[-1] != float(t[-1]):
        out.append(float(t[-1]))
    return out


def checkpoint_index(t, checkpoints):
    """Sample indices of checkpoint times: the nearest sample of ``t`` to each (first on a tie).

    Parameters
    ----------
    t : array (n_time,) [s]
    checkpoints : sequence of float [s]

    Returns
    -------
    int64 array (n_checks,)
    """
    t = np.asarray(t, dtype=float)
    return np.array([int(np.argmin(np.abs(t - c))) for c in checkpoints], dtype=np.int64)

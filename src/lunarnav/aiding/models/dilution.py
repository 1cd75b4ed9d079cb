"""Dilutions of precision of a pseudorange geometry: the DOPs of the radio fixes and sky plots.

With the geometry matrix ``G`` of rows ``[-u_e, -u_n, -u_u, 1]`` over the satellites in view
(``u`` the unit line of sight in the local east/north/up frame) and ``Q = (G^T G)^-1``,
``HDOP = sqrt(Q_ee + Q_nn)``, ``VDOP = sqrt(Q_uu)``, ``PDOP = sqrt(Q_ee + Q_nn + Q_uu)``,
``TDOP = sqrt(Q_tt)`` and ``GDOP = sqrt(trace Q)`` (e.g. Misra & Enge, *Global Positioning
System: Signals, Measurements and Performance*, 2nd ed. 2006, sec. 6.1). For equal-weight
pseudoranges of 1-sigma ``sigma`` the fix covariance is ``sigma^2 Q``, so ``sigma_h = sigma
HDOP``. The surface-held fix (height known, :func:`lunarnav.aiding.models.radiofix.radio_fix`)
has rows ``[-u_e, -u_n, 1]`` (``dop(..., height_known=True)``): three satellites suffice
instead of four.

Apart from :mod:`lunarnav.aiding.models.radiofix` (numpy only: no rover sensors, no LinCov)
so that the sky figures read the DOP without the compiled code (``docs/architecture.md``);
:mod:`lunarnav.aiding.models.radiofix` re-exports every name.
"""

from dataclasses import dataclass

import numpy as np

__all__ = ["DOP_NAMES", "Dop", "dop", "inverse_where_observable"]

#: The dilutions of precision of :class:`Dop`, in order.
DOP_NAMES = ("gdop", "pdop", "hdop", "vdop", "tdop")


@dataclass(frozen=True)
class Dop:
    """Dilutions of precision of a one-way (pseudorange) geometry at each epoch.

    Attributes
    ----------
    gdop, pdop, hdop, vdop, tdop : (...) float
        Geometric, position, horizontal, vertical and time DOP (dimensionless); NaN where
        fewer satellites than unknowns are in view or the geometry is singular. With the
        height known, ``vdop`` is NaN and ``pdop = hdop``.
    n_in_view : (...) int
        Satellites used (in view above the mask).
    """

    gdop: np.ndarray
    pdop: np.ndarray
    hdop: np.ndarray
    vdop: np.ndarray
    tdop: np.ndarray
    n_in_view: np.ndarray


def inverse_where_observable(N, enough):
    """``N^-1`` (..., k, k) where ``enough`` and the normal matrix is well conditioned, else NaN."""
    out = np.full(N.shape, np.nan)
    if enough.any():
        with np.errstate(all="ignore"):
            Ne = N[enough]
            ev = np.linalg.eigvalsh(Ne)
            good = ev[..., 0] > 1e-12 * ev[..., -1]
            inv = np.full(Ne.shape, np.nan)
            inv[good] = np.linalg.inv(Ne[good])
        out[enough] = inv
    return out


def dop(los_enu, used, height_known=False):
    """Dilutions of precision of pseudoranges along unit lines of sight.

    Parameters
    ----------
    los_enu : array (..., m, 3)
        Unit lines of sight from the user to the ``m`` satellites, resolved in the local
        east/north/up (or grid) frame.
    used : bool array (..., m)
        Which satellites are in view (above the mask, not occulted).
    height_known : bool
        The surface-held fix: the up column is dropped (3 unknowns: east, north, clock).

    Returns
    -------
    Dop
        Arrays of shape ``(...)`` (module docstring for the definitions).
    """
    u = np.asarray(los_enu, float)
    w = np.asarray(used, bool)
    cols = 2 if height_known else 3
    G = np.concatenate([-u[..., :cols], np.ones(u.shape[:-1] + (1,))], axis=-1)
    G = np.where(w[..., None], G, 0.0)
    N = np.einsum("...mi,...mj->...ij", G, G)
    n = w.sum(axis=-1)
    Q = inverse_where_observable(N, n >= cols + 1)
    d = np.diagonal(Q, axis1=-2, axis2=-1)
    h = np.sqrt(d[..., 0] + d[..., 1])
    v = np.full(h.shape, np.nan) if height_known else np.sqrt(d[..., 2])
    p = h if height_known else np.sqrt(d[..., 0] + d[..., 1] + d[..., 2])
    return Dop(np.sqrt(d.sum(axis=-1)), p, h, v, np.sqrt(d[..., -1]), n)

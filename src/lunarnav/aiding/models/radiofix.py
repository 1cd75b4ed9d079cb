"""Radio-only position fixes: epoch-by-epoch weighted least squares with the rover on the surface.

At each epoch the ranges (two-way) and pseudoranges (one-way) of the visible sources
above their masks are solved for the horizontal position (east, north; the height is
known: the rover is held to the surface as in the paper) plus, when any one-way
measurement is used, the rover clock bias. Linearised at the true position, the
design matrix rows are ``[-u_e, -u_n]`` (plus ``1`` on the clock for a pseudorange),
``u`` the unit line of sight to the source in the local ENU frame, weights
``1 / (sigma^2 + sigma_src^2)`` with ``sigma_src^2`` the variance of the source-side error
at a random epoch (:attr:`lunarnav.aiding.models.measurements.LinkModel.source_error_variance`; a
single epoch cannot separate it from noise).
The fix covariance is ``(H^T W H)^-1`` where the geometry observes the unknowns; where it
does not (fewer measurements than unknowns, or a near-singular normal matrix, e.g. the
Earth at the zenith, whose line of sight has no horizontal component) the epoch is a gap:
NaN sigma and ``fix = False``. Range-rates are not used: they also depend on the unknown
rover velocity (a kinematic epoch fix has no velocity state).

3-D + clock fixes and dilution of precision
-------------------------------------------
GNSS practice reports the unconstrained fix: east, north, up and the clock from four or
more pseudoranges (:func:`radio_fix_3d`), with the accuracies ``sigma_h = sqrt(P_ee +
P_nn)`` and ``sigma_v = sqrt(P_uu)`` and the dilutions of precision of the one-way
geometry (:func:`dop`, defined in :mod:`lunarnav.aiding.models.dilution` and re-exported
here). The surface-held fix of :func:`radio_fix` is the same least squares with the height
taken from the track (a DEM-height aid in the sense of Melman et al. 2022, Remote Sens.
14(16):3942): three satellites suffice instead of four (``dop(..., height_known=True)``).

Held to the DEM (``dem``, a draped track: :func:`lunarnav.aiding.trades.trades.run`): the
height is not known but measured, the DEM height of :mod:`lunarnav.aiding.models.rover`
(zero clearance, its noise the DEM's). The unknowns are then east, north, up (and the clock)
and the DEM height one more row, ``N = (-g_E, -g_N, 1)`` in east, north, up
(:func:`lunarnav.aiding.models.rover.dem_normal`) of weight ``1 / sigma_h^2``
(:func:`lunarnav.aiding.models.rover.dem_noise`): a vanishing ``sigma_h`` on a flat floor is
the height-known fix, a large one the unconstrained 3-D fix, and on a slope the DEM row
trades height against the horizontal along the gradient.
"""

from dataclasses import dataclass

import numpy as np

from lunarnav.aiding.models import rover as _rover
from lunarnav.aiding.models.dilution import DOP_NAMES, Dop, dop, inverse_where_observable
from lunarnav.aiding.models.measurements import MEASUREMENT_KINDS, elevation, line_of_sight
from lunarnav.core.navigation_errors import C_ni_along

__all__ = [
    "DOP_NAMES",
    "MAX_HORIZONTAL_SIGMA",
    "Dop",
    "RadioFix",
    "RadioFix3D",
    "dop",
    "radio_fix",
    "radio_fix_3d",
]

#: A fix whose horizontal 1-sigma exceeds this [m] counts as unobserved (gap).
MAX_HORIZONTAL_SIGMA = 1.0e5


@dataclass(frozen=True)
class RadioFix:
    """Epoch fixes along a track.

    Attributes
    ----------
    t : (n_ep,) [s]
    position_sigma : (n_ep, 3) [m]
        1-sigma east, north, up (up is 0: held to the surface; held to a DEM, the DEM
        height's share); NaN where no fix.
    clock_sigma : (n_ep,) [m]
        1-sigma clock bias where estimated, else NaN.
    fix : (n_ep,) bool
    n_used : (n_ep,) int
        Measurements used at each epoch.
    """

    t: np.ndarray
    position_sigma: np.ndarray
    clock_sigma: np.ndarray
    fix: np.ndarray
    n_used: np.ndarray


def _usable_ranges(r, Cni, sources, links, index):
    """Per ranging source: ``(usable (n,), unit line of sight in the error frame (n, 3),
    weight 1 / (receiver noise^2 + source-side variance) (n,) [1/m^2] (0 where not usable),
    one-way)``; a source is usable where it is visible, above its mask and outside its minimum
    range. The one selection both fixes use."""
    for src in sources:
        if src.kind not in MEASUREMENT_KINDS:
            continue
        lk = links[src.kind]
        if lk.range_sigma <= 0:
            continue
        ok = np.asarray(src.visible, bool)[index] & (elevation(r, src.r_i[index]) >= lk.elevation_mask)
        rho, u = line_of_sight(r, src.r_i[index])
        ok &= rho >= lk.min_range
        u_n = np.einsum("nij,nj->ni", Cni, u)
        w = np.where(ok, 1.0 / (lk.range_sigma**2 + lk.source_error_variance), 0.0)
        yield ok, u_n, w, src.kind == "relay"


def radio_fix(track, sources, links, index=None, max_horizontal_sigma=MAX_HORIZONTAL_SIGMA, dem=None):
    """Covariance of epoch-by-epoch surface-constrained WLS fixes.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    sources : sequence of lunarnav.aiding.models.measurements.Source
    links : mapping kind -> lunarnav.aiding.models.measurements.LinkModel
    index : int array (n_ep,) or None
        Track samples of the fix epochs (default: all).
    max_horizontal_sigma : float [m]
    dem : lunarnav.aiding.models.rover.RoverSensors or None
        Hold the height to the DEM with the noise of its ``dem_sigma`` and ``dem_cell``
        (module docstring); None: the height known, as in the paper.

    Returns
    -------
    RadioFix
    """
    if dem is not None:
        return _dem_held_fix(track, sources, links, index, max_horizontal_sigma, dem)
    index = np.arange(track.t.size) if index is None else np.asarray(index, np.int64)
    n = index.size
    r = track.r_i[index]
    Cni = C_ni_along(track)[index]
    rows, oneway, used = [], np.zeros(n, bool), np.zeros(n, np.int64)
    for ok, u_n, w, one in _usable_ranges(r, Cni, sources, links, index):
        rows.append((np.stack([-u_n[:, 0], -u_n[:, 1], np.full(n, 1.0 if one else 0.0)], -1), w))
        oneway |= ok & one
        used += ok
    N = np.zeros((n, 3, 3))
    for h, w in rows:
        N += w[:, None, None] * h[:, :, None] * h[:, None, :]
    n_unk = np.where(oneway, 3, 2)
    # without one-way data the clock column is zero: solve the 2 x 2 block
    N[~oneway, 2, 2] = 1.0
    N[~oneway, 0:2, 2] = N[~oneway, 2, 0:2] = 0.0
    sig = np.full((n, 3), np.nan)
    clk = np.full(n, np.nan)
    fix = np.zeros(n, bool)
    enough = used >= n_unk
    if rows and enough.any():
        with np.errstate(all="ignore"):
            ev = np.linalg.eigvalsh(N[enough])
            good = ev[:, 0] > 1e-12 * ev[:, -1]
            Pinv = np.full((enough.sum(), 3, 3), np.nan)
            Pinv[good] = np.linalg.inv(N[enough][good])
        Pe = np.full((n, 3, 3), np.nan)
        Pe[enough] = Pinv
        h = np.sqrt(Pe[:, 0, 0] + Pe[:, 1, 1])
        fix = np.isfinite(h) & (h <= max_horizontal_sigma)
        sig[fix, 0] = np.sqrt(Pe[fix, 0, 0])
        sig[fix, 1] = np.sqrt(Pe[fix, 1, 1])
        sig[fix, 2] = 0.0
        cf = fix & oneway
        clk[cf] = np.sqrt(Pe[cf, 2, 2])
    return RadioFix(np.asarray(track.t, float)[index], sig, clk, fix, used)


def _dem_held_fix(track, sources, links, index, max_horizontal_sigma, dem):
    """:func:`radio_fix` with the height held to the DEM: unknowns east, north, up (and the
    clock), the DEM height one more row (module docstring)."""
    index = np.arange(track.t.size) if index is None else np.asarray(index, np.int64)
    n = index.size
    r = track.r_i[index]
    Cni = C_ni_along(track)[index]
    N_enu = np.einsum("nij,nj->ni", Cni, _rover.dem_normal(track)[index])
    rows = [(np.concatenate([N_enu, np.zeros((n, 1))], -1), 1.0 / _rover.dem_noise(dem, N_enu) ** 2)]
    oneway, used = np.zeros(n, bool), np.zeros(n, np.int64)
    for ok, u_n, w, one in _usable_ranges(r, Cni, sources, links, index):
        rows.append((np.concatenate([-u_n, np.full((n, 1), 1.0 if one else 0.0)], -1), w))
        oneway |= ok & one
        used += ok
    M = np.zeros((n, 4, 4))
    for h, w in rows:
        M += w[:, None, None] * h[:, :, None] * h[:, None, :]
    # without one-way data the clock column is zero: solve the 3 x 3 block
    M[~oneway, 3, 3] = 1.0
    M[~oneway, 0:3, 3] = M[~oneway, 3, 0:3] = 0.0
    Pe = inverse_where_observable(M, used + 1 >= np.where(oneway, 4, 3))
    h = np.sqrt(Pe[:, 0, 0] + Pe[:, 1, 1])
    fix = np.isfinite(h) & (h <= max_horizontal_sigma)
    sig = np.full((n, 3), np.nan)
    clk = np.full(n, np.nan)
    sig[fix] = np.sqrt(np.diagonal(Pe[fix], axis1=1, axis2=2)[:, 0:3])
    cf = fix & oneway
    clk[cf] = np.sqrt(Pe[cf, 3, 3])
    return RadioFix(np.asarray(track.t, float)[index], sig, clk, fix, used)


@dataclass(frozen=True)
class RadioFix3D:
    """Unconstrained 3-D + clock epoch fixes along a track (GNSS practice).

    Attributes
    ----------
    t, fix, n_used
        As :class:`RadioFix` (``n_used`` counts every kind).
    position_sigma : (n_ep, 3) [m]
        1-sigma east, north, up of the weighted least-squares fix in the track's error
        frame (true east/north/up, or the polar grid frame near a pole); NaN where no fix.
    horizontal_sigma, vertical_sigma : (n_ep,) [m]
        ``sqrt(sigma_e^2 + sigma_n^2)`` and ``sigma_u``: the horizontal and vertical
        1-sigma accuracy.
    clock_sigma : (n_ep,) [m]
        1-sigma receiver clock bias (times c) where one-way data are used, else NaN.
    dop : Dop
        DOPs of the one-way (relay) pseudoranges in view, unweighted (:func:`dop`).
    """

    t: np.ndarray
    position_sigma: np.ndarray
    horizontal_sigma: np.ndarray
    vertical_sigma: np.ndarray
    clock_sigma: np.ndarray
    fix: np.ndarray
    n_used: np.ndarray
    dop: Dop


def radio_fix_3d(track, sources, links, index=None, max_horizontal_sigma=MAX_HORIZONTAL_SIGMA):
    """Covariance and DOP of epoch-by-epoch unconstrained 3-D (+ clock) WLS fixes.

    The same measurements, masks and weights as :func:`radio_fix`, but the up component
    is an unknown too: design rows ``[-u_e, -u_n, -u_u]`` (plus ``1`` on the clock for a
    pseudorange) and covariance ``(H^T W H)^-1``. Four pseudoranges (or three two-way
    ranges) are the minimum.

    Parameters
    ----------
    track, sources, links, index
        As :func:`radio_fix`.
    max_horizontal_sigma : float [m]
        A fix whose horizontal 1-sigma exceeds this counts as a gap.

    Returns
    -------
    RadioFix3D
    """
    index = np.arange(track.t.size) if index is None else np.asarray(index, np.int64)
    n = index.size
    r = track.r_i[index]
    Cni = C_ni_along(track)[index]
    N = np.zeros((n, 4, 4))
    oneway = np.zeros(n, bool)
    used = np.zeros(n, np.int64)
    los_1w, in_view = [], []
    for ok, u_n, w, one in _usable_ranges(r, Cni, sources, links, index):
        h = np.concatenate([-u_n, np.full((n, 1), 1.0 if one else 0.0)], axis=-1)
        N += w[:, None, None] * h[:, :, None] * h[:, None, :]
        oneway |= ok & one
        used += ok
        if one:
            los_1w.append(u_n)
            in_view.append(ok)
    N[~oneway, 3, 3] = 1.0
    N[~oneway, 0:3, 3] = N[~oneway, 3, 0:3] = 0.0
    P = inverse_where_observable(N, used >= np.where(oneway, 4, 3))
    d = np.diagonal(P, axis1=-2, axis2=-1)
    h = np.sqrt(d[:, 0] + d[:, 1])
    fix = np.isfinite(h) & (h <= max_horizontal_sigma) & np.isfinite(d[:, 2])
    sig = np.where(fix[:, None], np.sqrt(np.abs(d[:, :3])), np.nan)
    clk = np.where(fix & oneway, np.sqrt(np.abs(d[:, 3])), np.nan)
    if los_1w:
        g = dop(np.stack(los_1w, axis=1), np.stack(in_view, axis=1))
    else:
        nan = np.full(n, np.nan)
        g = Dop(nan, nan, nan, nan, nan, np.zeros(n, np.int64))
    return RadioFix3D(
        np.asarray(track.t, float)[index],
        sig,
        np.where(fix, h, np.nan),
        sig[:, 2],
        clk,
        fix,
        used,
        g,
    )

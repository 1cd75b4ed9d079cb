"""Published lunar navigation results as cases of this study: their numbers and our computation.

Each case follows what its publication states; every choice the publication leaves open is
ours and is named here and in ``results/aiding/published.md``. The numbers read in the
publications are tagged as the project does (V read in the source, U unverified).

navi.613: radio-only 3-D + clock fixes on a south-polar grid
------------------------------------------------------------
Bhamidipati, Mina, Gao, "A case study analysis for designing a lunar navigation satellite
system with time transfer from the Earth GPS", NAVIGATION 70(4), navi.613 (2023). Stated
(V): SmallSat constellations of 8, 12 and 16 satellites in 12-h elliptical lunar frozen
orbits (their table 1: :data:`lunarnav.sky.orbits.CONSTELLATIONS` ``navi613-*``), a lunar
user equivalent range error (UERE) of 3.86 m 1-sigma, elevation masks of 5 and 20 deg, and
per constellation and mask the availability and the horizontal / vertical position RMSE
(mean over their south-polar grid and time, and at the worst grid point). Their
simulation is in Systems Tool Kit; what we could read does not state the grid, the time
span, the step, the epoch, the propagator, nor how availability is defined.

Ours (:func:`grid_dop`, :func:`epoch_statistics`, :func:`step_convergence`): the DOP of
:func:`lunarnav.aiding.models.dilution.dop` (3-D + clock, equal-weight pseudoranges) at every grid
point and epoch; a fix is *available* where at least four satellites are above the mask and
the geometry matrix's condition number (:func:`geometry_condition`) is at most a cut
(``published.navi613.cond_max``); the epochs above it are flagged near-singular and counted.
At a grid point the figure is the time mean of ``UERE x HDOP`` (resp. VDOP) over its
available epochs, the accuracy figure of merit Systems Tool Kit averages over a coverage
interval, with the RMS over time, ``UERE sqrt(mean_t HDOP^2)`` (the RMS error of a
least-squares fix with white UERE), beside it; the mean over the grid and the worst
(largest) grid point are reported. The statistics are taken on a ladder of time steps and
used at the coarsest from which every finer step changes them by less than a tolerance: a
600-s grid from the epoch lands on the symmetric instants of the in-phase constellations,
where the geometry is singular and the DOP grows as ``1 / |t - t0|`` (its time mean has no
limit without the cut). Case B (:data:`NAVI613_NOT_AS_PRINTED`) is also computed with an
inter-plane phase offset (:func:`lunarnav.sky.orbits.interplane_phased`), a labelled
sensitivity. The defaults of the grid, span, steps, cut and offsets are in
``workflow/schemas/config.schema.yaml`` (``published``).

Melman et al. 2022: the height aid
----------------------------------
Melman, Zoccarato, Orgel, Swinden, Giordano, Ventura-Traveset, "LCNS positioning of a lunar
surface rover using a DEM-based altitude constraint", Remote Sens. 14(16):3942 (2022).
Stated in the abstract (V): with LCNS ranging, a LOLA DEM altitude constraint, a
navigation-grade IMU and an OCXO, a 3-sigma position accuracy of less than 10 m; the
DEM-aided solution gives a position with only 3 satellites in view ("availability is
substantially improved": no number in what we read). Ours: the availability gain of the
surface-held fix (:func:`lunarnav.aiding.models.dilution.dop` with the height known: three
satellites suffice) over the 3-D fix on the navi.613 grid (:func:`navi613_statistics`,
``surface_availability``), and the 3-sigma of the aided south-pole case after its filter
has converged from the landing-site prior (``published.navi613.melman_after_s``; read from
its product by :mod:`lunarnav.report.published_table`).

Welch 2008: DSN only, and terrain for one-way
---------------------------------------------
Welch, "Regionalized lunar south pole surface navigation system analysis", NASA/TP-2008-214950
and IJNO 2008 art. 435961. Stated in the abstract (V): the DSN stations alone give no
kinematic or integrated solution at the south pole; a one-way system needs local terrain
information. Its DoP tables could not be read. Ours: the ``radio-earth`` fix share of the
south-pole Earth-up case, and ``surface_horizontal_rmse_mean`` beside the 3-D fix's on the
navi.613 grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from lunarnav.aiding.models.dilution import dop
from lunarnav.core import frames
from lunarnav.core.constants import DEG, R_MOON
from lunarnav.sky import geometry as _sky
from lunarnav.sky import orbits as _orbits

__all__ = [
    "NAVI613",
    "NAVI613_MASKS_DEG",
    "NAVI613_UERE_M",
    "MELMAN_2022",
    "WELCH_2008",
    "NAVI613_NOT_AS_PRINTED",
    "CONVERGED_KEYS",
    "GridDop",
    "EpochDop",
    "polar_grid",
    "grid_dop",
    "geometry_condition",
    "epoch_dops",
    "epoch_statistics",
    "navi613_statistics",
    "step_convergence",
    "constellation_epoch_dops",
    "navi613_case",
]

#: navi.613's lunar UERE [m], 1-sigma (V).
NAVI613_UERE_M = 3.86
#: navi.613's elevation masks [deg] (V).
NAVI613_MASKS_DEG = (5.0, 20.0)

#: navi.613's published values (V; their text and tables as compiled in the project's
#: aiding anchors): (constellation, mask_deg, quantity) -> (value, unit, how it is stated).
#: Quantities: ``availability`` [%], ``horizontal_rmse_mean`` / ``_worst`` and
#: ``vertical_rmse_mean`` [m] (mean over the grid and time; worst grid point).
NAVI613 = {
    ("navi613-8", 5.0, "horizontal_rmse_mean"): (5.6, "m", "table, 0.1 m"),
    ("navi613-12", 5.0, "horizontal_rmse_mean"): (3.8, "m", "table, 0.1 m"),
    ("navi613-16", 5.0, "horizontal_rmse_mean"): (3.2, "m", "table, 0.1 m"),
    ("navi613-8", 5.0, "horizontal_rmse_worst"): (61.6, "m", "table, 0.1 m"),
    ("navi613-12", 5.0, "horizontal_rmse_worst"): (5.7, "m", "table, 0.1 m"),
    ("navi613-16", 5.0, "horizontal_rmse_worst"): (4.7, "m", "table, 0.1 m"),
    ("navi613-8", 5.0, "vertical_rmse_mean"): (15.0, "m", "table, 0.1 m"),
    ("navi613-12", 5.0, "vertical_rmse_mean"): (10.2, "m", "table, 0.1 m"),
    ("navi613-16", 5.0, "vertical_rmse_mean"): (7.6, "m", "table, 0.1 m"),
    ("navi613-8", 20.0, "availability"): (77.5, "%", "text, 0.1 %"),
    ("navi613-8", 20.0, "horizontal_rmse_worst"): (4700.0, "m", "text, 0.1 km"),
    ("navi613-12", 20.0, "horizontal_rmse_mean"): (4.6, "m", "text, 0.1 m"),
    ("navi613-16", 20.0, "horizontal_rmse_mean"): (4.1, "m", "text, 0.1 m"),
}

#: The statistics whose relative change decides the step convergence (:func:`step_convergence`).
CONVERGED_KEYS = ("availability", "horizontal_rmse_mean", "horizontal_rmse_worst", "vertical_rmse_mean")

#: navi.613 constellations whose table-1 elements, read literally, do not give their printed
#: numbers (ours, C): the 12-satellite case B. Its four planes carry the same mean anomalies,
#: so the satellites in view often lie on one cone of the sky and the 3-D + clock geometry
#: is singular over whole stretches of time (the condition number exceeds 1e6; any
#: inter-plane phase offset removes it). Its printed rows are kept and marked; a labelled
#: sensitivity over the inter-plane phase offset stands beside them.
NAVI613_NOT_AS_PRINTED = ("navi613-12",)

#: Melman et al. 2022 (V, the abstract): 3-sigma position accuracy bound [m].
MELMAN_2022 = {"position_3sigma_below_m": 10.0, "satellites_for_a_fix_with_dem": 3}

#: Welch 2008 (NASA/TP-2008-214950; IJNO 2008 art. 435961), the abstract (V): the DSN stations
#: alone give no kinematic (and no integrated) fix at the south pole, and a one-way system
#: needs local terrain information (no number). Its DoP tables could not be read (no number
#: is taken from them).
WELCH_2008 = {"dsn_only_kinematic_fix_fraction": 0.0}


@dataclass(frozen=True)
class GridDop:
    """DOP of a constellation over a grid of surface points and epochs.

    Attributes
    ----------
    lat, lon : (P,) [rad]
        Grid points (on the sphere of radius ``R_MOON``).
    t : (T,) [s] since the epoch
    elevation : (P, T, N) [rad]
        Elevation of each satellite above each point's local horizontal.
    los_enu : (P, T, N, 3)
        Unit lines of sight in each point's local east/north/up (any horizontal axes: the
        DOPs do not depend on the azimuth reference).
    """

    lat: np.ndarray
    lon: np.ndarray
    t: np.ndarray
    elevation: np.ndarray
    los_enu: np.ndarray


def polar_grid(lat_min_deg, lat_step_deg, lon_step_deg):
    """South-polar grid: rings from ``lat_min_deg`` (< 0) to the pole, plus the pole itself.

    Parameters
    ----------
    lat_min_deg : float [deg], in [-90, 0)
    lat_step_deg, lon_step_deg : float [deg], > 0

    Returns
    -------
    lat, lon : arrays (P,) [rad]
    """
    if not (-90.0 <= lat_min_deg < 0.0 and lat_step_deg > 0.0 and lon_step_deg > 0.0):
        raise ValueError(
            "published.navi613: lat_min_deg must be in [-90, 0) and the steps > 0, got "
            f"{lat_min_deg!r}, {lat_step_deg!r}, {lon_step_deg!r}"
        )
    rings = np.arange(lat_min_deg, -90.0 + 1e-9, -lat_step_deg)
    rings = rings[rings > -90.0 + 1e-9]
    lons = np.arange(0.0, 360.0 - 1e-9, lon_step_deg)
    lat = np.concatenate([np.repeat(rings, lons.size), [-90.0]])
    lon = np.concatenate([np.tile(lons, rings.size), [0.0]])
    return lat * DEG, lon * DEG


def _local_axes(up):
    """(P, 3, 3) east/north/up columns at unit ``up`` (P, 3); at a pole east is the x axis."""
    east = np.cross(np.array([0.0, 0.0, 1.0]), up)
    norm = np.linalg.norm(east, axis=-1, keepdims=True)
    east = np.where(norm > 1e-12, east / np.where(norm > 0, norm, 1.0), np.array([1.0, 0.0, 0.0]))
    north = np.cross(up, east)
    return np.stack([east, north, up], axis=-1)


def grid_dop(sat_m, t, lat, lon):
    """Lines of sight and elevations from surface grid points to satellites.

    Parameters
    ----------
    sat_m : array (N, T, 3) [m]
        Satellite positions in the Moon-fixed frame (e.g. from
        :func:`lunarnav.sky.geometry.relay_states`).
    t : array (T,) [s]
    lat, lon : arrays (P,) [rad]

    Returns
    -------
    GridDop
        For a surface point above the horizon the line of sight clears the Moon, so the
        elevation alone decides visibility.
    """
    p = frames.llh_to_m(np.asarray(lat), np.asarray(lon), 0.0, R_MOON)  # (P, 3)
    up = p / np.linalg.norm(p, axis=-1, keepdims=True)
    C = _local_axes(up)  # (P, 3, 3)
    d = np.asarray(sat_m)[None, :, :, :] - p[:, None, None, :]  # (P, N, T, 3)
    u = d / np.linalg.norm(d, axis=-1, keepdims=True)
    u_enu = np.einsum("pji,pntj->ptni", C, u)  # (P, T, N, 3)
    el = np.arcsin(np.clip(u_enu[..., 2], -1.0, 1.0))
    return GridDop(np.asarray(lat), np.asarray(lon), np.asarray(t, float), el, u_enu)


@dataclass(frozen=True)
class EpochDop:
    """The navi.613 fix quantities at every grid point and epoch of one elevation mask.

    Attributes
    ----------
    hdop, vdop, pdop : (P, T)
        DOPs of the 3-D + clock fix (:func:`lunarnav.aiding.models.dilution.dop`); NaN where fewer
        than four satellites are in view or the normal matrix is numerically singular.
    surface_hdop : (P, T)
        HDOP of the surface-held fix (height known: three satellites suffice).
    cond : (P, T)
        Condition number of the 3-D + clock geometry matrix (:func:`geometry_condition`);
        infinite with fewer than four satellites in view.
    in_view : (P, T) int
        Satellites above the mask.
    """

    hdop: np.ndarray
    vdop: np.ndarray
    pdop: np.ndarray
    surface_hdop: np.ndarray
    cond: np.ndarray
    in_view: np.ndarray


def geometry_condition(los_enu, used):
    """Condition number of the 3-D + clock geometry matrix of the satellites in view.

    The geometry matrix ``G`` has one row ``[-u_e, -u_n, -u_u, 1]`` per satellite in view
    (zero rows for the others change no singular value); its condition number is
    ``sigma_max / sigma_min = sqrt(lambda_max / lambda_min)`` of ``G^T G``. It is infinite
    with fewer than four satellites and grows without bound as the lines of sight approach
    one cone about any axis (``u . a`` the same for all: the position moves along ``a`` and
    the clock absorbs it), the singularity of the in-phase constellations.

    Parameters
    ----------
    los_enu : array (..., m, 3)
        Unit lines of sight.
    used : bool array (..., m)

    Returns
    -------
    array (...)
    """
    u = np.asarray(los_enu, float)
    w = np.asarray(used, bool)
    G = np.concatenate([-u, np.ones(u.shape[:-1] + (1,))], axis=-1) * w[..., None]
    ev = np.linalg.eigvalsh(np.einsum("...mi,...mj->...ij", G, G))
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.sqrt(ev[..., -1] / ev[..., 0])
    return np.where((w.sum(axis=-1) >= 4) & (ev[..., 0] > 0.0), c, np.inf)


def epoch_dops(g, mask_deg):
    """:class:`EpochDop` of a :class:`GridDop` at one elevation mask [deg]."""
    used = g.elevation >= mask_deg * DEG
    d3 = dop(g.los_enu, used)
    ds = dop(g.los_enu, used, height_known=True)
    cond = geometry_condition(g.los_enu, used)
    return EpochDop(d3.hdop, d3.vdop, d3.pdop, ds.hdop, cond, used.sum(axis=-1))


def _time_mean(x, ok, uere):
    """Per point ``uere mean_t(x)`` and ``uere sqrt(mean_t x^2)`` over ``ok`` epochs (inf if none)."""
    cnt = ok.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = np.where(ok, x, 0.0).sum(axis=1) / cnt
        r = np.sqrt(np.where(ok, x * x, 0.0).sum(axis=1) / cnt)
    return np.where(cnt > 0, uere * m, np.inf), np.where(cnt > 0, uere * r, np.inf)


def _grid_mean(x):
    has = np.isfinite(x)
    return float(x[has].mean()) if has.any() else math.inf


def epoch_statistics(e, cond_max, uere=NAVI613_UERE_M):
    """navi.613's figures of merit of an :class:`EpochDop` (module docstring).

    Parameters
    ----------
    e : EpochDop
    uere : float [m]
    cond_max : float
        Geometry-matrix condition number above which an epoch is flagged near-singular and
        gives no fix (``published.navi613.cond_max``; its default and why in
        ``workflow/schemas/config.schema.yaml``).

    Returns
    -------
    dict
        ``availability`` [%] (share of grid points x epochs with a 3-D + clock fix: >= 4
        satellites above the mask and a geometry not flagged); ``near_singular_epochs``
        (point-epochs with >= 4 in view flagged: condition number above ``cond_max``) and
        ``near_singular_share`` [%] (of the point-epochs with >= 4 in view);
        ``surface_availability`` [%] (the height known: >= 3 satellites);
        ``horizontal_rmse_mean``, ``horizontal_rmse_worst``, ``vertical_rmse_mean``,
        ``vertical_rmse_worst`` [m]: per point the time mean of ``uere x HDOP`` (``VDOP``)
        over its fixes, the accuracy figure of merit Systems Tool Kit averages over time;
        mean over the points that have any fix, and the largest (infinite if a point never
        has one); ``horizontal_rms_mean``, ``horizontal_rms_worst``, ``vertical_rms_mean``,
        ``vertical_rms_worst`` [m]: the same with the RMS over time, ``uere sqrt(mean
        DOP^2)`` (the RMS error of the least-squares fix; beside it, labelled);
        ``surface_horizontal_rmse_mean`` [m] (time mean for the surface-held fix);
        ``points``, ``epochs``; ``mean_in_view``; diagnostics of the spread:
        ``horizontal_median``, ``vertical_median`` [m] (``uere`` times the median DOP over
        every fix) and ``pdop_over_6`` [%] (their share with PDOP > 6).
    """
    enough = e.in_view >= 4
    ok = enough & np.isfinite(e.pdop) & (e.cond <= cond_max)
    flagged = enough & ~ok
    oks = np.isfinite(e.surface_hdop)
    h, h_rms = _time_mean(e.hdop, ok, uere)
    v, v_rms = _time_mean(e.vdop, ok, uere)
    hs, _ = _time_mean(e.surface_hdop, oks, uere)
    return {
        "availability": 100.0 * float(ok.mean()),
        "near_singular_epochs": int(flagged.sum()),
        "near_singular_share": 100.0 * float(flagged.sum() / max(int(enough.sum()), 1)),
        "surface_availability": 100.0 * float(oks.mean()),
        "horizontal_rmse_mean": _grid_mean(h),
        "horizontal_rmse_worst": float(h.max()),
        "vertical_rmse_mean": _grid_mean(v),
        "vertical_rmse_worst": float(v.max()),
        "horizontal_rms_mean": _grid_mean(h_rms),
        "horizontal_rms_worst": float(h_rms.max()),
        "vertical_rms_mean": _grid_mean(v_rms),
        "vertical_rms_worst": float(v_rms.max()),
        "surface_horizontal_rmse_mean": _grid_mean(hs),
        "horizontal_median": uere * float(np.median(e.hdop[ok])) if ok.any() else math.inf,
        "vertical_median": uere * float(np.median(e.vdop[ok])) if ok.any() else math.inf,
        "pdop_over_6": 100.0 * float(np.mean(e.pdop[ok] > 6.0)) if ok.any() else math.nan,
        "points": int(e.hdop.shape[0]),
        "epochs": int(e.hdop.shape[1]),
        "mean_in_view": float(e.in_view.mean()),
    }


def navi613_statistics(g, mask_deg, cond_max, uere=NAVI613_UERE_M):
    """:func:`epoch_statistics` of a :class:`GridDop` at one elevation mask [deg]."""
    return epoch_statistics(epoch_dops(g, mask_deg), cond_max, uere)


def _subsample(e, stride):
    return EpochDop(*(getattr(e, f.name)[:, ::stride] for f in fields(EpochDop)))


def step_convergence(e, dt, steps_s, cond_max, rel, uere=NAVI613_UERE_M):
    """The statistics at every step of a ladder, and the step at which they have converged.

    Parameters
    ----------
    e : EpochDop
        On a time grid of step ``dt`` starting at the epoch.
    dt : float [s]
    steps_s : sequence of float [s]
        Integer multiples of ``dt``; each statistic at step ``s`` uses the epochs
        ``0, s, 2 s, ...`` (every coarser grid lands on the same instants as the finest).
    cond_max : float
        :func:`epoch_statistics`.
    rel : float
        Convergence tolerance (``published.navi613.convergence_rel``): relative change of
        every compared statistic (:data:`CONVERGED_KEYS`) between a step and the next finer one.

    Returns
    -------
    ladder : list of (step_s, dict)
        :func:`epoch_statistics` at each step, coarsest first.
    chosen : int
        Index into ``ladder`` of the coarsest step from which every finer step of the
        ladder stays within ``rel`` of the next finer one; the finest if none does.
    converged : bool
        Whether ``chosen`` meets that (False: the finest step, not shown converged).
    """
    steps = sorted((float(s) for s in steps_s), reverse=True)
    ladder = []
    for s in steps:
        k = round(s / dt)
        if k < 1 or abs(k * dt - s) > 1e-6 * s:
            raise ValueError(f"published.navi613: step {s:g} s is not a multiple of the finest {dt:g} s")
        ladder.append((s, epoch_statistics(_subsample(e, k), cond_max, uere)))

    def close(a, b):
        return all(
            math.isfinite(a[q]) and math.isfinite(b[q]) and abs(a[q] - b[q]) <= rel * abs(b[q])
            for q in CONVERGED_KEYS
        )

    ok = [close(ladder[i][1], ladder[i + 1][1]) for i in range(len(ladder) - 1)]
    chosen = len(ladder) - 1
    for i in range(len(ok) - 1, -1, -1):
        if not ok[i]:
            break
        chosen = i
    return ladder, chosen, chosen < len(ladder) - 1


def constellation_epoch_dops(elements, frame, epoch, t, lat, lon, propagator="j2+earth", chunk=400):
    """:class:`EpochDop` at every mask of :data:`NAVI613_MASKS_DEG`, computed in blocks of epochs.

    Parameters
    ----------
    elements : tuple of lunarnav.sky.orbits.KeplerElements; frame : str
    epoch : str
        UTC instant of ``t = 0`` (the elements hold there).
    t : array (T,) [s]; lat, lon : arrays (P,) [rad]
    propagator : str, one of :data:`lunarnav.sky.orbits.PROPAGATORS`
    chunk : int
        Epochs per block (memory: the lines of sight of one block only).

    Returns
    -------
    dict mask_deg -> EpochDop
    """
    src = _sky.SourceSpec("navi613", "relay", elements=elements, element_frame=frame, propagator=propagator)
    sat = _sky.relay_positions_m(src, epoch, t)
    parts = {m: [] for m in NAVI613_MASKS_DEG}
    for a in range(0, t.size, chunk):
        g = grid_dop(sat[:, a : a + chunk], t[a : a + chunk], lat, lon)
        for m in NAVI613_MASKS_DEG:
            parts[m].append(epoch_dops(g, m))
    return {
        m: EpochDop(*(np.concatenate([getattr(x, f.name) for x in p], axis=1) for f in fields(EpochDop)))
        for m, p in parts.items()
    }


def navi613_case(
    constellation,
    epoch,
    t,
    lat,
    lon,
    propagator="j2+earth",
    *,
    cond_max,
    rel,
    steps_s=None,
    phase_offset=0.0,
    cuts=(),
):
    """navi.613's figures of merit of one constellation at both of its masks, step-converged.

    Parameters
    ----------
    constellation : str
        A key of :data:`lunarnav.sky.orbits.CONSTELLATIONS` (``navi613-8/12/16``).
    epoch : str
        UTC instant of ``t = 0`` (the elements hold there, in the Earth-Moon orbit-plane frame).
    t : array (T,) [s]
        The finest time grid (uniform, from 0).
    lat, lon : arrays (P,) [rad]
    propagator : str, one of :data:`lunarnav.sky.orbits.PROPAGATORS`
    steps_s : sequence of float [s] or None
        The convergence ladder (:func:`step_convergence`); None: the grid's own step only.
    cond_max, rel : float
        :func:`epoch_statistics`, :func:`step_convergence`.
    phase_offset : float [rad]
        Inter-plane phase offset (:func:`lunarnav.sky.orbits.interplane_phased`); 0: table 1
        as printed.
    cuts : sequence of float
        Other condition-number cuts at which the statistics are also taken (at the chosen
        step): the dependence of the in-phase sets' figures on the cut.

    Returns
    -------
    dict mask_deg -> dict
        ``stats`` (:func:`epoch_statistics` at the chosen step), ``step_s``, ``converged``,
        ``ladder`` (list of (step_s, stats)) and ``cuts`` (list of (cut, stats)).
    """
    frame, els = _orbits.CONSTELLATIONS[constellation]
    els = _orbits.interplane_phased(els, phase_offset)
    t = np.asarray(t, float)
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    out = {}
    for m, e in constellation_epoch_dops(els, frame, epoch, t, lat, lon, propagator).items():
        ladder, k, conv = step_convergence(e, dt, steps_s or [dt], cond_max, rel)
        at = _subsample(e, round(ladder[k][0] / dt))
        out[m] = {
            "stats": ladder[k][1],
            "step_s": ladder[k][0],
            "converged": conv,
            "ladder": ladder,
            "cuts": [(float(c), epoch_statistics(at, c)) for c in cuts],
        }
    return out

"""The summary numbers of the navigation architectures: the summary columns and their figures.

What an aiding case's summary table reads of an architecture result (:class:`ArchitectureResult`,
made by :func:`lunarnav.aiding.trades.trades.run`): the horizontal 3-sigma
``3 sqrt(sigma_e^2 + sigma_n^2)`` at fixed times, its peak, the share of time with a fix, the
time to converge and the open-traverse figures (:func:`summary_row`, :data:`SUMMARY_COLUMNS`).
Apart from :mod:`lunarnav.aiding.trades.trades` (numpy only, no filter or radio fix) so that the
summary, report and figure jobs start without the compiled filter (``docs/architecture.md``);
:mod:`lunarnav.aiding.trades.trades` re-exports every name.
"""

from dataclasses import dataclass

import numpy as np

from lunarnav.core.constants import R_MOON

__all__ = [
    "CLOSED_LOOP_FRACTION",
    "MIN_DISTANCE_M",
    "SUMMARY_COLUMNS",
    "SUMMARY_TIMES_S",
    "ArchitectureResult",
    "displacement_from_start",
    "distance_figures",
    "summary_row",
]

#: Times of the summary columns [s] -> column suffix.
SUMMARY_TIMES_S = {300.0: "5min", 3600.0: "1h", 10800.0: "3h", 21600.0: "6h"}
#: Summary columns (in order) and their descriptions (units in the name).
SUMMARY_COLUMNS = {
    "track": "track name",
    "architecture": "navigation architecture (lunarnav.aiding.trades.trades.ARCHITECTURES)",
    **{
        f"horizontal_3sigma_{s}_m": f"horizontal 3-sigma position error 3 sqrt(sigma_e^2 + sigma_n^2) "
        f"at {s} [m]; "
        "empty where the run is shorter or a radio-only epoch has no fix"
        for s in SUMMARY_TIMES_S.values()
    },
    "horizontal_3sigma_peak_m": "largest horizontal 3-sigma over the run (fix epochs only for "
    "radio-only) [m]",
    "horizontal_3sigma_final_m": "horizontal 3-sigma at the end of the run [m]",
    "distance_km": "distance the rover drove by the end of the run (the arc length of its path) [km]",
    "horizontal_3sigma_final_percent_of_distance": "horizontal 3-sigma at the end of the run as a share of "
    "the distance driven [%] (the rover field's metric); empty for a parked rover",
    "max_displacement_km": "largest straight-line (great-circle) distance from the start over the run [km]",
    "horizontal_3sigma_max_displacement_m": "horizontal 3-sigma where the rover is farthest from its start "
    "[m]: on a track that returns to its start, the figure errors proportional to the displacement "
    "(a constant heading error, an odometer scale factor) are not hidden in",
    "horizontal_3sigma_worst_percent_of_distance": "largest horizontal 3-sigma at a point as a share of the "
    "distance driven to that point [%], over the points after the first MIN_DISTANCE_M of driving (the "
    "rover field's figure of merit, worst point); empty for a rover that drives less",
    "worst_percent_distance_km": "distance driven to the point of "
    "horizontal_3sigma_worst_percent_of_distance [km]",
    "closed_loop": "whether the track ends near its start (within CLOSED_LOOP_FRACTION of its maximum "
    "displacement): the end-point figures then hide the displacement-proportional errors",
    "fix_fraction": "share of output epochs with a position fix: radio-only, the epoch WLS observes the "
    "horizontal position; IMU + radio, at least one source of the architecture is in view and usable "
    "(above its mask, outside its minimum range); IMU only, 0",
    "time_to_converge_h": "first time from which the horizontal 3-sigma stays at or below the convergence "
    "threshold to the end of the run [h]; empty if never",
    "montecarlo_histories": "Monte Carlo histories run for this row (0: covariance analysis only)",
    "nees_in_band_fraction": "share of output epochs whose mean horizontal NEES lies in its two-sided 95 % "
    "chi-square band (Monte Carlo rows)",
    "within_3sigma_fraction": "share of Monte Carlo east/north errors within the filter's +-3 sigma",
}


#: Driving before the worst-point "% of distance" counts [m]: one leg between the stops of a
#: planetary rover (about every 110 m: Kilic et al., rover-anchors), so that the start's own
#: uncertainty over a few metres does not read as a large share.
MIN_DISTANCE_M = 100.0
#: A track whose end lies within this share of its maximum displacement from its start is a
#: closed loop (the paper's circle and out-and-back: 0).
CLOSED_LOOP_FRACTION = 0.01


@dataclass(frozen=True)
class ArchitectureResult:
    """One architecture along one track.

    Attributes
    ----------
    name : str
    t : (n_out,) [s]
    position_sigma : (n_out, 3) [m]
        1-sigma east/north/up; NaN where a radio-only epoch has no fix.
    fix : (n_out,) bool
    covariance : lunarnav.aiding.filter.covariance.AidedCovariance or None
        The filter's covariance analysis (IMU architectures).
    sources : list
        The sources used.
    smoothed_position_sigma : (n_out, 3) [m] or None
        RTS-smoothed 1-sigma east/north/up (IMU architectures with ``smooth``).
    distance : (n_out,) [m] or None
        Distance driven since the start (arc length of the true path).
    """

    name: str
    t: np.ndarray
    position_sigma: np.ndarray
    fix: np.ndarray
    covariance: object
    sources: list
    smoothed_position_sigma: np.ndarray = None
    distance: np.ndarray = None


def displacement_from_start(lat, lon):
    """Great-circle distance from the first point on the mean sphere, (n,) [m] (haversine).

    ``lat, lon`` (n,) [rad]; ``R_MOON`` (the height of a surface rover is constant).
    """
    lat = np.asarray(lat, float)
    lon = np.asarray(lon, float)
    h = np.sin(0.5 * (lat - lat[0])) ** 2 + np.cos(lat) * np.cos(lat[0]) * np.sin(0.5 * (lon - lon[0])) ** 2
    return 2.0 * R_MOON * np.arcsin(np.sqrt(np.clip(h, 0.0, 1.0)))


def distance_figures(h3, distance, displacement):
    """The open-traverse figures of one horizontal 3-sigma series (:data:`SUMMARY_COLUMNS`).

    Parameters
    ----------
    h3, distance, displacement : (n,) [m]
        Horizontal 3-sigma, distance driven and displacement from the start at the outputs.

    Returns
    -------
    dict ``max_displacement_km, horizontal_3sigma_max_displacement_m,
    horizontal_3sigma_worst_percent_of_distance, worst_percent_distance_km, closed_loop``
    """
    out = dict.fromkeys(
        (
            "max_displacement_km",
            "horizontal_3sigma_max_displacement_m",
            "horizontal_3sigma_worst_percent_of_distance",
            "worst_percent_distance_km",
        ),
        np.nan,
    )
    out["closed_loop"] = False
    if displacement is not None:
        i = int(np.argmax(displacement))
        dmax = float(displacement[i])
        out["max_displacement_km"] = dmax / 1000.0
        out["horizontal_3sigma_max_displacement_m"] = float(h3[i])
        out["closed_loop"] = bool(dmax > 0 and displacement[-1] <= CLOSED_LOOP_FRACTION * dmax)
    if distance is not None:
        ok = (np.asarray(distance) >= MIN_DISTANCE_M) & np.isfinite(h3)
        if ok.any():
            pct = np.where(ok, 100.0 * h3 / np.where(ok, distance, 1.0), -np.inf)
            j = int(np.argmax(pct))
            out["horizontal_3sigma_worst_percent_of_distance"] = float(pct[j])
            out["worst_percent_distance_km"] = float(distance[j]) / 1000.0
    return out


def _at(t, h, when):
    if when > t[-1] + 1e-9:
        return np.nan
    return float(h[int(np.argmin(np.abs(t - when)))])


def summary_row(track_name, res, converge_threshold_m, mc=None, displacement=None):
    """One summary row (:data:`SUMMARY_COLUMNS`) of an architecture result.

    Parameters
    ----------
    track_name : str
    res : ArchitectureResult
    converge_threshold_m : float [m]
    mc : dict or None
        ``histories``, ``nees_in_band_fraction``, ``within_3sigma_fraction`` of a Monte Carlo.
    displacement : (n_out,) [m] or None
        Distance from the start at the outputs (:func:`displacement_from_start`); None: the
        displacement columns are empty.

    Returns
    -------
    dict
    """
    h3 = 3.0 * np.hypot(res.position_sigma[:, 0], res.position_sigma[:, 1])
    row = {"track": track_name, "architecture": res.name}
    for when, suffix in SUMMARY_TIMES_S.items():
        row[f"horizontal_3sigma_{suffix}_m"] = _at(res.t, h3, when)
    finite = np.isfinite(h3)
    row["horizontal_3sigma_peak_m"] = float(np.max(h3[finite])) if finite.any() else np.nan
    row["horizontal_3sigma_final_m"] = float(h3[-1])
    d = float(res.distance[-1]) if res.distance is not None else np.nan
    row["distance_km"] = d / 1000.0
    row["horizontal_3sigma_final_percent_of_distance"] = 100.0 * float(h3[-1]) / d if d > 0 else np.nan
    row.update(distance_figures(h3, res.distance, displacement))
    row["fix_fraction"] = float(np.mean(res.fix))
    bad = ~(np.isfinite(h3) & (h3 <= converge_threshold_m))
    if bad[-1]:
        row["time_to_converge_h"] = np.nan
    else:
        last_bad = np.flatnonzero(bad)
        row["time_to_converge_h"] = (
            float(res.t[last_bad[-1] + 1] / 3600.0) if last_bad.size else float(res.t[0])
        )
    row["montecarlo_histories"] = int(mc["histories"]) if mc else 0
    row["nees_in_band_fraction"] = float(mc["nees_in_band_fraction"]) if mc else np.nan
    row["within_3sigma_fraction"] = float(mc["within_3sigma_fraction"]) if mc else np.nan
    return row

"""Sweep summaries: one track of a sweep point reduced to its summary quantities, one row per point.

:func:`lincov_stats` and :func:`montecarlo_stats` reduce one track (:func:`point_stats`),
:func:`summary_rows` gives one row per point and track, and :func:`sweep_point_stats` and
:func:`summary_from_points` read the point files back (through :mod:`lunarnav.io.netcdf`).
Horizontal means ``sqrt(sigma_e**2 + sigma_n**2)`` for sigmas and ``sqrt(e**2 + n**2)`` for
errors; Monte Carlo sigmas are sample standard deviations across histories (``ddof=1``) at
each time.

Apart from :mod:`lunarnav.study.sweep_points` (which runs a point: the engines, the aiding
case and its sky) so that a sweep summary job reads its point files without them
(``docs/architecture.md``); :mod:`lunarnav.study.sweep_points` re-exports every name.
"""

from __future__ import annotations

import json
import math

import numpy as np

from lunarnav.core.constants import HOUR
from lunarnav.core.errors import fail
from lunarnav.core.frames import ENU
from lunarnav.io.netcdf import elapsed_seconds, open_product
from lunarnav.io.sweep_columns import MONTECARLO_COLUMNS, STAT_COLUMNS
from lunarnav.study.sweeps_paths import METHODS, parse_point_path

__all__ = [
    "lincov_stats",
    "montecarlo_stats",
    "point_stats",
    "summary_rows",
    "sweep_point_params",
    "sweep_point_stats",
    "summary_from_points",
]


def _sigma_stats(t, sigma):
    """Peak/final 1- and 3-sigma of horizontal and up from (n_time, 3) ENU sigmas."""
    t = np.asarray(t, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    if sigma.ndim != 2 or sigma.shape != (t.size, 3):
        raise ValueError(f"sigma: must have shape (n_time, 3) = ({t.size}, 3), got {sigma.shape}")
    out = {}
    series = {"horizontal": np.hypot(sigma[:, 0], sigma[:, 1]), "up": sigma[:, 2]}
    for name, s in series.items():
        k = int(np.argmax(s))
        out[f"{name}_1sigma_peak_m"] = float(s[k])
        out[f"{name}_1sigma_peak_time_h"] = float(t[k] / HOUR)
        out[f"{name}_1sigma_final_m"] = float(s[-1])
        out[f"{name}_3sigma_peak_m"] = 3.0 * float(s[k])
        out[f"{name}_3sigma_final_m"] = 3.0 * float(s[-1])
    return out


def lincov_stats(t, position_sigma):
    """Summary quantities of one LinCov track.

    Parameters
    ----------
    t : array (n_time,) [s]
    position_sigma : array (n_time, 3) [m]
        1-sigma east/north/up position error.

    Returns
    -------
    dict
        :data:`STAT_COLUMNS` (horizontal = ``sqrt(sigma_e**2 + sigma_n**2)``; peak = max
        over time, final = last sample) and :data:`MONTECARLO_COLUMNS` as NaN.
    """
    out = _sigma_stats(t, position_sigma)
    out.update({c: math.nan for c in MONTECARLO_COLUMNS})
    return out


def montecarlo_stats(t, position_error):
    """Summary quantities of one Monte Carlo track.

    Parameters
    ----------
    t : array (n_time,) [s]
    position_error : array (n_hist, n_time, 3) [m]
        East/north/up position error of every history (n_hist >= 2).

    Returns
    -------
    dict
        :data:`STAT_COLUMNS` from the sample standard deviation across histories
        (``ddof=1``) at each time, and :data:`MONTECARLO_COLUMNS`: max |error| per axis
        and of ``sqrt(e**2 + n**2)``, over all histories and times.
    """
    e = np.asarray(position_error, dtype=float)
    if e.ndim != 3 or e.shape[1:] != (np.size(t), 3):
        raise ValueError(f"position_error: must have shape (n_hist, {np.size(t)}, 3), got {e.shape}")
    if e.shape[0] < 2:
        raise ValueError(f"position_error: a sample std needs >= 2 histories, got {e.shape[0]}")
    out = _sigma_stats(t, e.std(axis=0, ddof=1))
    amax = np.abs(e).max(axis=(0, 1))
    out["max_abs_east_m"], out["max_abs_north_m"], out["max_abs_up_m"] = (float(a) for a in amax)
    out["max_abs_horizontal_m"] = float(np.hypot(e[..., 0], e[..., 1]).max())
    return out


def point_stats(method, t, values):
    """:func:`lincov_stats` (``values`` = sigmas) or :func:`montecarlo_stats` (errors)."""
    if method in ("lincov", "aiding"):
        return lincov_stats(t, values)
    if method == "montecarlo":
        return montecarlo_stats(t, values)
    fail("method", f"must be one of {', '.join(METHODS)}, got {method!r}")


def summary_rows(points):
    """One row per point and track.

    Parameters
    ----------
    points : sequence of (params, stats)
        ``params``: :func:`lunarnav.study.sweeps.point_params` of a point; ``stats``: ``{track: dict}`` from
        :func:`point_stats`, in track order.

    Returns
    -------
    list of dict
        Keys ``sweep, point, method, track``, the grid parameters (``PARAM`` names),
        ``duration_h``, ``histories`` (Monte Carlo; None for LinCov), then
        :data:`STAT_COLUMNS` and :data:`MONTECARLO_COLUMNS`.
    """
    rows = []
    for params, stats in points:
        sc = params["scenario"]
        for track, st in stats.items():
            row = {
                "sweep": params["sweep"],
                "point": params["point"],
                "method": params["method"],
                "track": track,
            }
            values = params["values"]
            row.update({p: values[p] for p in parse_point_path(params["point"])})  # grid order
            row["duration_h"] = sc["duration_h"]
            row["histories"] = sc.get("histories") if params["method"] == "montecarlo" else None
            for c in STAT_COLUMNS + MONTECARLO_COLUMNS:
                row[c] = st[c]
            rows.append(row)
    return rows


# ---------------------------------------------------------------------- point files
def sweep_point_params(ds):
    """The :func:`lunarnav.study.sweeps.point_params` stored in a sweep point file."""
    return json.loads(ds.attrs["lunarnav_sweep_params"])


def sweep_point_stats(ds):
    """Summary quantities of a sweep point file, per track.

    Parameters
    ----------
    ds : xarray.Dataset
        :func:`lunarnav.io.products.sweep_point_dataset` (as read by
        :func:`lunarnav.io.netcdf.open_product`).

    Returns
    -------
    params : dict
        The point's :func:`lunarnav.study.sweeps.point_params`.
    stats : dict
        ``track -> lunarnav.study.sweeps.point_stats(...)`` in file order.
    """
    params = sweep_point_params(ds)
    t = elapsed_seconds(ds)
    stats = {}
    for track in [str(x) for x in ds["track"].values]:
        if params["method"] in ("lincov", "aiding"):
            values = ds["position_sigma"].sel(track=track).transpose("time", "enu").sel(enu=list(ENU)).values
        else:
            values = (
                ds["position_error"]
                .sel(track=track, enu=list(ENU))
                .transpose("history", "time", "enu")
                .values
            )
        stats[track] = point_stats(params["method"], t, values)
    return params, stats


def summary_from_points(definition, files):
    """Rows of a sweep summary from its point files, checked against the sweep definition.

    Parameters
    ----------
    definition : Mapping
        :meth:`lunarnav.study.sweeps.Sweep.definition` (``name``, ``method``, ``paths`` in grid order).
    files : sequence of str or Path
        The point files (:func:`lunarnav.io.products.sweep_point_dataset`), in the order of
        ``definition["paths"]`` (:func:`lunarnav.study.sweeps.point_files`).

    Returns
    -------
    list of dict
        :func:`summary_rows` of the points.

    Raises
    ------
    ValueError
        If the number of files or a file's point, sweep or method does not match
        (one line naming the point and what to rerun).
    """
    paths = list(definition["paths"])
    files = list(files)
    if len(files) != len(paths):
        raise ValueError(f"sweep {definition['name']}: {len(files)} point files for {len(paths)} points")
    points = []
    for path, file in zip(paths, files):
        params, stats = sweep_point_stats(open_product(file, decode_times=False))
        if (
            params["point"] != path
            or params["sweep"] != definition["name"]
            or params["method"] != definition["method"]
        ):
            raise ValueError(
                f"{file}: holds point {params['point']!r} of sweep {params['sweep']!r} "
                f"({params['method']}), expected {path!r} of {definition['name']!r}; rerun it"
            )
        points.append((params, stats))
    return summary_rows(points)

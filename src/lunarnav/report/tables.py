"""Summary, budget, maxima, LinCov-comparison and aiding-summary tables of a scenario (pandas)
and their Markdown text (written by :func:`lunarnav.report.table_writer.write_table`).

The paper's metric (Welch & Connolly 2006, section 5 "Results") is the maximum error "in
any case" -- over all 20 histories and the whole 6-h run -- per topocentric axis x/y/z,
which are east/north/up. It quotes upper bounds read off its figures 3 and 4
(:data:`lunarnav.core.paper.PAPER_BOUNDS_KM`). :func:`summary_table` puts our maximum |error|
beside them and adds what the paper does not give: the across-history RMS at the end of
the run and the 50th/95th/99th percentiles across histories at 1, 3 and 6 h (those within
the run) and at the end of the run.

Verdict per axis (:func:`verdict`): the paper's numbers are "less than" bounds, i.e. the
largest excursion rounded up to half a kilometre, so a reproduction *agrees* when its
maximum lies below the bound but within a factor of two of it
(``0.5 <= max / bound <= 1``); it is *smaller* below that and *exceeds* above 1.

The plain-language report built from these tables is :mod:`lunarnav.report.markdown`.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from lunarnav.core import navigation_errors
from lunarnav.core.constants import HOUR, KM
from lunarnav.core.frames import ENU
from lunarnav.core.navigation_errors import CHECKPOINTS_H, checkpoint_times
from lunarnav.core.paper import paper_bounds
from lunarnav.io.netcdf import elapsed_seconds, seconds_since_epoch
from lunarnav.report.table_writer import to_markdown

__all__ = [
    "CHECKPOINTS_H",
    "QUANTILES",
    "AXES",
    "checkpoint_times",
    "checkpoint_label",
    "summary_table",
    "cube_statistics",
    "verdict",
    "summary_markdown",
    "BUDGET_RTOL",
    "BUDGET_RESOLUTION",
    "budget_table",
    "budget_sum_error",
    "lincov_position_sigma",
    "lincov_comparison",
    "axis_column",
    "MAXIMA_QUANTILES",
    "maxima_table",
    "observed_maxima",
]

#: Percentiles across histories.
QUANTILES = (50.0, 95.0, 99.0)
#: Rows per track: the three ENU axes and the horizontal magnitude.
AXES = (*ENU, "horizontal")


def checkpoint_label(seconds):
    """Column label of a time: ``"1h"``, ``"6h"``, ``"10min"``, ``"90s"``."""
    if abs(seconds / HOUR - round(seconds / HOUR)) < 1e-9 and seconds > 0:
        return f"{round(seconds / HOUR)}h"
    if abs(seconds / 60 - round(seconds / 60)) < 1e-9 and seconds > 0:
        return f"{round(seconds / 60)}min"
    return f"{seconds:g}s"


def verdict(ratio):
    """``"agrees"`` (0.5 <= ratio <= 1), ``"smaller"`` (< 0.5), ``"exceeds"`` (> 1) or ``""`` (no bound)."""
    if ratio is None or not np.isfinite(ratio):
        return ""
    if ratio > 1.0:
        return "exceeds"
    return "agrees" if ratio >= 0.5 else "smaller"


def summary_table(cubes, scenario="", bounds=None):
    """Per track and axis: max |error| beside the paper's bound, RMS at the end, percentiles.

    Parameters
    ----------
    cubes : Mapping[str, xarray.Dataset]
        Track name -> cube (:func:`lunarnav.io.products.cube_dataset` /
        :func:`lunarnav.io.netcdf.open_product`);
        only its full-rate statistics are read (:func:`cube_statistics`), never the stored errors.
    scenario : str
        Scenario name for the first column.
    bounds : Mapping or None
        Track -> axis -> bound [km]; default the paper's (:func:`paper_bounds`: only for
        runs of the full 6 h and the paper's tracks).

    Returns
    -------
    pandas.DataFrame
        One row per track and axis (east, north, up, horizontal); ``error_frame``: the
        cube's ``error_frame`` attribute (``enu`` or ``grid``: the axes east/north are
        then grid east/north, :func:`lunarnav.core.navigation_errors.axis_label`); values in km and hours:
        ``max_abs_km`` (over all histories and times), ``t_max_h``, ``history_max``,
        ``paper_bound_km``, ``ratio_to_paper``, ``verdict``, ``rms_end_km`` (across
        histories at the last time), and ``p50_<t>_km``, ``p95_<t>_km``, ``p99_<t>_km``
        for each checkpoint ``t`` of :func:`checkpoint_times` (percentiles across
        histories of |error|, linear interpolation, ``numpy.percentile``).
    """
    rows = []
    for track, cube in cubes.items():
        st = cube_statistics(cube)
        t = elapsed_seconds(cube)
        hist = st["history"]
        checks = st["checkpoints"]
        at = st["at_checkpoint"]  # (n_hist, n_checks, 3) m
        frame = str(cube.attrs.get("error_frame", "enu"))
        # the paper's bounds hold for its 6-h runs only (paper_bounds); explicit bounds always
        tb = (paper_bounds(track, float(t[-1] - t[0])) if bounds is None else bounds.get(track)) or {}
        for axis in AXES:
            if axis == "horizontal":
                val, tv, cp = (
                    st["horizontal_max"],
                    st["horizontal_time_of_max"],
                    navigation_errors.horizontal(at),
                )
            else:
                j = AXES.index(axis)
                val, tv, cp = st["max_abs"][:, j], st["time_of_max"][:, j], np.abs(at[..., j])
            k = int(np.argmax(val))
            vmax = float(val[k]) / KM
            bound = tb.get(axis)
            ratio = vmax / bound if bound else math.nan
            rms = float(np.sqrt(np.mean(cp[:, -1] ** 2))) / KM
            row = {
                "scenario": scenario,
                "track": track,
                "axis": axis,
                "error_frame": frame,
                "histories": int(hist.size),
                "max_abs_km": vmax,
                "t_max_h": float(tv[k]) / HOUR,
                "history_max": int(hist[k]),
                "paper_bound_km": float(bound) if bound else math.nan,
                "ratio_to_paper": ratio,
                "verdict": verdict(ratio),
                "rms_end_km": rms,
            }
            pct = np.percentile(cp, QUANTILES, axis=0).T / KM  # (n_checks, n_q)
            for j, tc in enumerate(checks):
                for q, p in zip(QUANTILES, pct[j]):
                    row[f"p{q:g}_{checkpoint_label(tc)}_km"] = float(p)
            rows.append(row)
    return pd.DataFrame(rows)


def cube_statistics(cube, name="position_error"):
    """The full-rate per-history statistics of a cube (its index variables), package layout.

    Parameters
    ----------
    cube : xarray.Dataset
        A cube (:func:`lunarnav.io.netcdf.open_product` / :func:`lunarnav.io.netcdf.open_cube`).
    name : str
        Error variable.

    Returns
    -------
    dict
        ``history`` (n_hist,), ``checkpoints`` [s] (n_checks,), ``max_abs`` and
        ``time_of_max`` [s] (n_hist, 3), ``at_checkpoint`` (n_hist, n_checks, 3) and, for
        the position, ``horizontal_max`` and ``horizontal_time_of_max`` (n_hist,); as
        computed at the full IMU rate by the propagation
        (:func:`lunarnav.core.error_statistics.history_statistics`).
    """
    enu = list(ENU)
    out = {
        "history": np.asarray(cube["history"].values),
        "checkpoints": [float(c) for c in seconds_since_epoch(cube["checkpoint"])],
        "max_abs": np.asarray(cube[f"{name}_max_abs"].sel(enu=enu).transpose("history", "enu").values),
        "time_of_max": seconds_since_epoch(
            cube[f"{name}_time_of_max"].sel(enu=enu).transpose("history", "enu")
        ),
        "at_checkpoint": np.asarray(
            cube[f"{name}_at_checkpoint"].sel(enu=enu).transpose("history", "checkpoint", "enu").values
        ),
    }
    if name == "position_error":
        out["horizontal_max"] = np.asarray(cube["horizontal_position_error_max"].values)
        out["horizontal_time_of_max"] = seconds_since_epoch(cube["horizontal_position_error_time_of_max"])
    return out


def _percentile_columns(df):
    return [c for c in df.columns if c.startswith("p") and c.endswith("_km") and c[1:3].isdigit()]


def axis_column(df):
    """``df`` with its ``axis`` cells named in each row's error frame (``grid east`` ...).

    The frame is the row's ``error_frame`` (from the files' attribute; ``enu`` if the
    column is missing, as in tables written before it existed).
    """
    if "error_frame" not in df.columns:
        return df
    out = df.copy()
    out["axis"] = [navigation_errors.axis_label(a, f) for a, f in zip(df["axis"], df["error_frame"])]
    return out


def _frame_note(df):
    """A sentence on the grid frame if some rows use it, else ``""``."""
    if "error_frame" not in df.columns or not (df["error_frame"] == "grid").any():
        return ""
    tracks = ", ".join(f"`{t}`" for t in dict.fromkeys(df.loc[df["error_frame"] == "grid", "track"]))
    return (
        f" Tracks {tracks} come near a pole: their axes are {navigation_errors.FRAME_DESCRIPTIONS['grid']}, "
        "not the true east/north, which is singular at the pole."
    )


def summary_markdown(df, title=None):
    """Markdown text of a summary table: the maxima (against the paper where it applies), then
    the statistics.

    The paper's columns (bound, ratio, verdict) and its axis names appear only if some row
    has a bound (:func:`lunarnav.report.paper_scope.track_bounds`); a table of the user's own
    tracks says nothing of the paper.
    """
    note = _frame_note(df)
    paper = bool(df["paper_bound_km"].notna().any()) if "paper_bound_km" in df.columns else False
    df = axis_column(df)
    out = []
    if title:
        out += [f"# {title}", ""]
    cols = ["track", "axis", "max_abs_km", "t_max_h", "history_max"]
    heads = ["track", "axis", "max abs error [km]", "at [h]", "history"]
    if paper:
        cols += ["paper_bound_km", "ratio_to_paper", "verdict"]
        heads += ["paper: less than [km]", "ratio", "verdict"]
        out += [
            "## Maximum |position error| over all histories and the whole run, against the paper",
            "",
            to_markdown(df, cols, heads),
            "",
            "Verdict: *agrees* when 0.5 <= max / bound <= 1 (the paper's bounds are its maxima rounded "
            "up); *smaller* below 0.5; *exceeds* above 1. Axes x/y/z of the paper are east/north/up." + note,
            "",
        ]
    else:
        out += [
            "## Maximum |position error| over all histories and the whole run",
            "",
            to_markdown(df, cols, heads),
            "",
            *([note.strip(), ""] if note else []),
        ]
    out += ["## Across-history statistics", ""]
    pcols = _percentile_columns(df)
    heads = [c[:-3].replace("_", " at ", 1) + " [km]" for c in pcols]
    out += [
        to_markdown(
            df,
            ["track", "axis", "histories", "rms_end_km", *pcols],
            ["track", "axis", "histories", "RMS at end [km]", *heads],
        ),
        "",
        "RMS across histories at the last time; percentiles (50/95/99) across histories of "
        "|error| per axis and of the horizontal error sqrt(east^2 + north^2) (the same in either "
        "error frame).",
        "",
    ]
    return "\n".join(out)


# ---------------------------------------------------------------------- LinCov, budget
#: Relative tolerance of "the per-source variances add up to the total".
BUDGET_RTOL = 1e-9
#: An axis whose total variance is at most this fraction of the summed east/north/up
#: position variance is zero to first order (the up axis in surface mode, where the
#: linearised height constraint removes the radial error; the values left are rounding
#: noise of about 1e-20 of it): its variances are reported as 0 and its shares as empty.
BUDGET_RESOLUTION = 1e-12
_ZERO_NOTE = "zero to first order (below the LinCov's numerical resolution)"


def lincov_position_sigma(ds):
    """(t [s] (n_time,), position_sigma [m] (n_time, 3)) of a lincov dataset."""
    sig = ds["position_sigma"].sel(enu=list(ENU)).transpose("time", "enu").values
    return elapsed_seconds(ds), np.asarray(sig, dtype=float)


def budget_table(budgets, lincovs, scenario=""):
    """Error budget of the position at the checkpoints: each source's variance and share.

    Parameters
    ----------
    budgets : Mapping[str, Mapping[str, lunarnav.core.lincov.LinCov]]
        Track -> :func:`lunarnav.core.lincov.budget` of that track (one LinCov per source).
    lincovs : Mapping[str, xarray.Dataset]
        Track -> the LinCov file of the track with all sources
        (:func:`lunarnav.io.products.lincov_dataset`): the ``TOTAL`` rows.
    scenario : str

    Returns
    -------
    pandas.DataFrame
        Per track, checkpoint (:func:`checkpoint_times`: 1, 3, 6 h within the run) and
        axis (east, north, up): one row per source (the budget's order) and a ``TOTAL``
        row. Columns ``scenario, track, source, axis, time_h, sigma_m`` (1-sigma),
        ``variance_m2``, ``share`` (of the total variance; 1 for ``TOTAL``) and
        ``note``. An axis that is zero to first order (:data:`BUDGET_RESOLUTION`) has
        zero variances, empty shares and a note.

    Raises
    ------
    ValueError
        If the per-source variances of any row group do not add up to the total within
        :data:`BUDGET_RTOL` (relative), or the grids differ.
    """
    rows = []
    for track, per_source in budgets.items():
        t, total = lincov_position_sigma(lincovs[track])
        for src, lc in per_source.items():
            if lc.t.shape != t.shape or np.max(np.abs(lc.t - t)) > 1e-6:
                raise ValueError(f"budget: {track}/{src} is not on the time grid of the LinCov file")
        for tc in checkpoint_times(t):
            k = int(np.argmin(np.abs(t - tc)))
            tot_var = total[k] ** 2
            floor = BUDGET_RESOLUTION * float(tot_var.sum())
            for j, axis in enumerate(ENU):
                var = {src: float(lc.position_sigma[k, j]) ** 2 for src, lc in per_source.items()}
                T = float(tot_var[j])
                zero = T <= floor
                note = _ZERO_NOTE if zero else ""
                if zero:
                    var = dict.fromkeys(var, 0.0)
                    T = 0.0
                elif abs(sum(var.values()) - T) > BUDGET_RTOL * T:
                    raise ValueError(
                        f"budget: {track} {axis} at {tc / HOUR:g} h: the sources' variances add up to "
                        f"{sum(var.values()):.12g} m^2, the LinCov total is {T:.12g} m^2"
                    )
                base = {"scenario": scenario, "track": track, "axis": axis, "time_h": tc / HOUR, "note": note}
                for src, v in var.items():
                    rows.append(
                        {
                            **base,
                            "source": src,
                            "sigma_m": math.sqrt(v),
                            "variance_m2": v,
                            "share": math.nan if zero else v / T,
                        }
                    )
                rows.append(
                    {
                        **base,
                        "source": "TOTAL",
                        "sigma_m": math.sqrt(T),
                        "variance_m2": T,
                        "share": math.nan if zero else 1.0,
                    }
                )
    cols = ["scenario", "track", "source", "axis", "time_h", "sigma_m", "variance_m2", "share", "note"]
    return pd.DataFrame(rows, columns=cols)


def budget_sum_error(df):
    """Largest relative difference between the sum of the sources' variances and the TOTAL.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`budget_table` (or its CSV).

    Returns
    -------
    float
        ``max |sum - total| / total`` over the row groups with a nonzero total (0 if none).
    """
    worst = 0.0
    for _, g in df.groupby(["track", "axis", "time_h"], sort=False):
        tot = float(g.loc[g["source"] == "TOTAL", "variance_m2"].iloc[0])
        s = float(g.loc[g["source"] != "TOTAL", "variance_m2"].sum())
        if tot > 0:
            worst = max(worst, abs(s - tot) / tot)
    return worst


def lincov_comparison(cubes, lincovs):
    """LinCov 1-sigma beside the Monte Carlo sample std of the east and north position error.

    Parameters
    ----------
    cubes : Mapping[str, xarray.Dataset]
        Track -> Monte Carlo cube.
    lincovs : Mapping[str, xarray.Dataset]
        Track -> LinCov file of the same scenario.

    Returns
    -------
    pandas.DataFrame
        Per track, axis (east, north) and checkpoint (:func:`checkpoint_times` of the
        cube): ``lincov_sigma_m``, ``mc_std_m`` (sample std across histories, ddof = 1;
        NaN for one history), ``ratio`` (``mc_std_m / lincov_sigma_m``), ``histories``
        ``ratio_se`` (the relative standard error of a Gaussian sample std,
        ``1 / sqrt(2 (N - 1))``) and ``error_frame`` (the LinCov file's attribute, which
        must equal the cube's).
    """
    rows = []
    for track, cube in cubes.items():
        st = cube_statistics(cube)
        at = st["at_checkpoint"]
        t_lc, sig = lincov_position_sigma(lincovs[track])
        frame = str(lincovs[track].attrs.get("error_frame", "enu"))
        if frame != str(cube.attrs.get("error_frame", "enu")):
            raise ValueError(
                f"lincov comparison: {track}: the cube's errors are in the {cube.attrs.get('error_frame')} "
                f"frame, the LinCov's in {frame}; rerun both"
            )
        n = at.shape[0]
        for c, tc in enumerate(st["checkpoints"]):
            kl = int(np.argmin(np.abs(t_lc - tc)))
            if abs(t_lc[kl] - tc) > 1e-6:
                raise ValueError(f"lincov comparison: {track}: no LinCov sample at {tc:g} s")
            for j, axis in enumerate(ENU[:2]):
                mc = float(np.std(at[:, c, j], ddof=1)) if n > 1 else math.nan
                lc = float(sig[kl, j])
                rows.append(
                    {
                        "track": track,
                        "axis": axis,
                        "time_h": tc / HOUR,
                        "lincov_sigma_m": lc,
                        "mc_std_m": mc,
                        "ratio": mc / lc if lc > 0 else math.nan,
                        "histories": n,
                        "ratio_se": 1.0 / math.sqrt(2 * (n - 1)) if n > 1 else math.nan,
                        "error_frame": frame,
                    }
                )
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- maxima
#: Percentiles of the sampling distribution of a study's maximum |error|.
MAXIMA_QUANTILES = (5.0, 50.0, 95.0)


def maxima_table(maxima, set_size, duration_s, scenario="", observed=None, bounds=None):
    """How the maximum |error| that a study of ``set_size`` histories reports is distributed.

    The paper's metric (the largest error of 20 histories) is itself a random number.
    Many histories split into consecutive sets of ``set_size`` give its distribution;
    the paper's quoted bound is then placed in it.

    Parameters
    ----------
    maxima : Mapping[str, array (n_hist, 3)]
        Track -> per-history max |position error| east/north/up [m]
        (:func:`lunarnav.core.strapdown.history_maxima`).
    set_size : int
        Histories per study (the scenario's ``histories``; the paper: 20).
    duration_s : float [s]
        Length of the run (the paper's bounds apply to 6-h runs only).
    scenario : str
    observed : Mapping[str, Mapping[str, float]] or None
        Track -> axis -> max |error| [km] of the scenario's own histories (set 0).
    bounds : Mapping or None
        Track -> axis -> bound [km]; default the paper's (:func:`paper_bounds`).

    Returns
    -------
    pandas.DataFrame
        One row per track and axis: ``histories``, ``set_size``, ``sets``, the 5/50/95th
        percentiles of the set maximum [km] (``set_max_p5_km`` ...), the mean, the
        scenario's own maximum, the paper's bound and the fraction of sets whose maximum
        stays below it.
    """
    rows = []
    for track, m in maxima.items():
        m = np.asarray(m, dtype=float)
        sets = navigation_errors.set_maxima(m, set_size) / KM  # (n_sets, 3)
        b = (bounds or {}).get(track) if bounds is not None else paper_bounds(track, duration_s)
        for i, axis in enumerate(ENU):
            row = {
                "scenario": scenario,
                "track": track,
                "axis": axis,
                "histories": int(m.shape[0]),
                "set_size": int(set_size),
                "sets": int(sets.shape[0]),
            }
            q = np.percentile(sets[:, i], MAXIMA_QUANTILES) if sets.shape[0] else [math.nan] * 3
            for p_, v in zip(MAXIMA_QUANTILES, q):
                row[f"set_max_p{p_:g}_km"] = float(v)
            row["set_max_mean_km"] = float(sets[:, i].mean()) if sets.shape[0] else math.nan
            row["own_max_km"] = float(observed[track][axis]) if observed and track in observed else math.nan
            bound = b.get(axis) if b else None
            row["paper_bound_km"] = float(bound) if bound is not None else math.nan
            row["fraction_below_bound"] = (
                float(np.mean(sets[:, i] < bound)) if bound is not None and sets.shape[0] else math.nan
            )
            rows.append(row)
    return pd.DataFrame(rows)


def observed_maxima(summary):
    """Max |position error| [km] per track and axis of a scenario's own histories.

    Parameters
    ----------
    summary : pandas.DataFrame
        :func:`summary_table` (or its CSV as read by ``pandas.read_csv``).

    Returns
    -------
    dict
        Track -> {"east", "north", "up"} -> ``max_abs_km`` (the ``observed`` of
        :func:`maxima_table`).
    """
    return {
        track: {axis: float(g.loc[g["axis"] == axis, "max_abs_km"].iloc[0]) for axis in ENU}
        for track, g in summary.groupby("track", sort=False)
    }

"""The paper's figures 3 (circle) and 4 (straight): position error of the Monte Carlo histories.

:func:`position_error_figure` draws three stacked panels, topocentric x/y/z = east/north/up
position error against time in hours, one line per Monte Carlo history (the first
:data:`LINES`; more are summarised as percentile bands, :func:`percentile_bands`);
optionally the paper's quoted maxima as dotted lines and a LinCov +/-3-sigma envelope (the
LinCov file ``results/lincov/{scenario}/{track}.nc``, variable ``position_sigma`` (enu,
time) [m]). :func:`figure_title` and :func:`history_caption` are its title and caption line.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from lunarnav.core.constants import HOUR, KM
from lunarnav.core.frames import ENU
from lunarnav.io.netcdf import elapsed_seconds
from lunarnav.io.storage import BAND_TIMES
from lunarnav.report.plots.style import GRID_ALPHA, caption_legend, length_scale, ordered_colors, suptitle

__all__ = [
    "BAND_PERCENTILES",
    "BOUND_OFF_SCALE",
    "LINES",
    "figure_title",
    "history_caption",
    "percentile_bands",
    "position_error_figure",
]

_PAPER_AXIS = {"east": "x", "north": "y", "up": "z"}


def figure_title(track, imu_label, vertical, n_hist, figure=None):
    """Title naming the track, the IMU and the vertical mode (and the paper's figure, if given).

    ``figure`` is the number of the paper's figure that this one redraws; pass it only for
    the paper's own scenario (:func:`lunarnav.report.paper_scope.paper_figure`).
    """
    ref = f" (cf. NASA/TM-2006-214354 fig. {figure})" if figure else ""
    return f"Position error, {track} track{ref}\nIMU {imu_label}, vertical {vertical}, {n_hist} histories"


#: Histories drawn as lines (the paper's 20); more are summarised as percentile bands.
LINES = 20
#: Percentiles of the bands (outer pair, inner pair).
BAND_PERCENTILES = (1.0, 5.0, 95.0, 99.0)
_BAND_PAIRS = ((0, 3), (1, 2))


def percentile_bands(errors, q=BAND_PERCENTILES, n_times=BAND_TIMES):
    """Percentiles across histories of an error variable at up to ``n_times`` times.

    Reads only those time slices (chunk by chunk along ``history`` when ``errors`` is a
    dask-backed variable of :func:`lunarnav.io.netcdf.open_cube`): memory
    ``n_hist * 3 * n_times`` values.

    Parameters
    ----------
    errors : xarray.DataArray (history, enu, time)
    q : sequence of float
    n_times : int

    Returns
    -------
    index : int array (n,)
        The time indices used.
    values : array (len(q), 3, n)
        East/north/up percentiles (units of ``errors``).
    """
    n = errors.sizes["time"]
    idx = np.unique(np.linspace(0, n - 1, min(n, n_times)).round().astype(int))
    sub = errors.isel(time=idx).sel(enu=list(ENU)).transpose("history", "enu", "time")
    vals = np.asarray(sub.values, dtype=float)
    return idx, np.percentile(vals, q, axis=0)


#: A quoted bound more than this many times the panel's data is not drawn (it would flatten
#: the data to a line, as the paper's 5-km up bound does to a 6-m up error); it is named in
#: the panel instead.
BOUND_OFF_SCALE = 20.0


def history_caption(n_lines, n_hist, bands, full_rate_max):
    """The caption line of an error figure: which histories are drawn, over what the maxima are.

    Parameters
    ----------
    n_lines, n_hist : int
        Histories drawn as lines (the first ``n_lines``) and in the cube.
    bands : bool
        Percentile bands of all histories are drawn.
    full_rate_max : bool
        The "max |error|" of each panel comes from the cube's full-rate statistics.

    Returns
    -------
    str
    """
    lines = (
        f"lines: all {n_hist} histories"
        if n_lines >= n_hist
        else f"lines: the first {n_lines} of {n_hist} histories (0-{n_lines - 1})"
    )
    band = (
        f"; shading: {BAND_PERCENTILES[0]:g}-{BAND_PERCENTILES[3]:g}th and {BAND_PERCENTILES[1]:g}-"
        f"{BAND_PERCENTILES[2]:g}th percentiles of all {n_hist}"
        if bands
        else ""
    )
    peak = (
        f"max |error|: over all {n_hist} histories, at every IMU sample"
        if full_rate_max
        else f"max |error|: over the {n_lines} drawn histories, at the stored samples"
    )
    return f"{lines}{band}; {peak}"


def position_error_figure(cube, title=None, bounds_km=None, envelope=None, n_sigma=3.0):
    """Stacked east/north/up position-error panels of one cube.

    Each panel is in km, or in m where everything it draws stays below 1 km (the up error
    of a surface-held rover). The legend and the caption line (which histories are drawn,
    over what the maxima are taken: :func:`history_caption`) sit below the panels, the
    maximum |error| above each panel: nothing covers the data.

    Parameters
    ----------
    cube : xarray.Dataset
        A Monte Carlo cube (``position_error`` (history, enu, time) [m]).
    title : str or None
        Figure title (wrapped to the width, :func:`lunarnav.report.plots.style.wrap_title`);
        default from the cube's attributes (:func:`figure_title`).
    bounds_km : Mapping[str, float] or None
        Axis -> the paper's quoted maximum [km], drawn as dotted +/- lines (named in the
        panel instead when it is over :data:`BOUND_OFF_SCALE` times the panel's data).
    envelope : xarray.Dataset or None
        LinCov result with ``position_sigma`` (enu, time) [m] on any time grid within the
        run; drawn as +/- ``n_sigma`` sigma.
    n_sigma : float

    Returns
    -------
    matplotlib.figure.Figure
    """
    t_h = elapsed_seconds(cube) / HOUR
    pe = cube["position_error"]
    n_hist = pe.sizes["history"]
    if title is None:
        title = figure_title(
            cube.attrs.get("lunarnav_track", "?"),
            cube.attrs.get("imu_label", "?"),
            cube.attrs.get("vertical_mode", "?"),
            n_hist,
        )
    grid = str(cube.attrs.get("error_frame", "enu")) == "grid"
    width_in = 8.0
    fig, axes = plt.subplots(3, 1, figsize=(width_in, 9.2), sharex=True, layout="constrained")
    n_lines = min(n_hist, LINES)
    colors = ordered_colors(n_lines, 0.9)
    lines = pe.isel(history=slice(0, n_lines)).sel(enu=list(ENU)).transpose("enu", "history", "time").values
    bands = percentile_bands(pe, BAND_PERCENTILES) if n_hist > LINES else None
    full_rate = "position_error_max_abs" in cube
    peaks = (
        cube["position_error_max_abs"].sel(enu=list(ENU)).max("history").values
        if full_rate
        else np.abs(lines).max(axis=(1, 2))
    )
    sig = (
        envelope["position_sigma"].sel(enu=list(ENU)).transpose("enu", "time").values
        if envelope is not None
        else None
    )
    handles = {}
    for a_, (ax, axis) in enumerate(zip(axes, ENU)):
        extent = max(float(np.abs(lines[a_]).max()), float(peaks[a_]))
        if bands is not None:
            extent = max(extent, float(np.abs(bands[1][:, a_]).max()))
        if sig is not None:
            extent = max(extent, n_sigma * float(np.max(sig[a_])))
        scale, unit = length_scale(extent)
        if bands is not None:
            ib, q = bands
            for (lo, hi), alpha in zip(_BAND_PAIRS, (0.18, 0.32)):
                label = (
                    f"{BAND_PERCENTILES[lo]:g}-{BAND_PERCENTILES[hi]:g}th percentile of {n_hist} histories"
                )
                handles[label] = ax.fill_between(
                    t_h[ib], q[lo][a_] / scale, q[hi][a_] / scale, color="tab:blue", alpha=alpha, lw=0
                )
        for k in range(n_lines):
            (ln,) = ax.plot(t_h, lines[a_][k] / scale, lw=0.8, color=colors[k], alpha=0.85)
        handles["one history" + (f" (the first {n_lines} of {n_hist})" if n_lines < n_hist else "")] = ln
        if sig is not None:
            te = elapsed_seconds(envelope) / HOUR
            (handles[f"LinCov ±{n_sigma:g}σ"],) = ax.plot(te, n_sigma * sig[a_] / scale, "k--", lw=1.2)
            ax.plot(te, -n_sigma * sig[a_] / scale, "k--", lw=1.2)
        if bounds_km and axis in bounds_km:
            b = bounds_km[axis] * KM
            if b <= BOUND_OFF_SCALE * max(extent, 1e-9):
                handles["paper: |error| < its quoted bound"] = ax.axhline(
                    b / scale, color="0.45", ls=":", lw=1.2
                )
                ax.axhline(-b / scale, color="0.45", ls=":", lw=1.2)
            else:
                ax.set_title(
                    f"paper: |error| < {bounds_km[axis]:g} km (off this scale)",
                    loc="left",
                    fontsize=8,
                    color="0.3",
                )
        ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)
        peak = float(peaks[a_])
        ax.set_title(
            f"max |error| = {peak / KM:.2f} km" if peak >= KM else f"max |error| = {peak:.3g} m",
            loc="right",
            fontsize=8,
            color="0.2",
        )
        word = f"Grid {axis}" if grid and axis != "up" else axis.capitalize()
        ax.set_ylabel(f"{word} ({_PAPER_AXIS[axis]}) error [{unit}]")
        ax.grid(True, alpha=GRID_ALPHA)
    note = "; grid east/north: track-centre frame transported along the great circle (polar-safe)"
    axes[-1].set_xlabel("Time since start [h]" + (note if grid else ""))
    axes[-1].set_xlim(t_h[0], t_h[-1])
    caption = history_caption(n_lines, n_hist, bands is not None, full_rate)
    caption_legend(fig, handles.values(), handles, min(len(handles), 3), caption, width_in)
    suptitle(fig, title, width_in)
    return fig

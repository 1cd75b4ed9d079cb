"""The summary figure of a parameter sweep (:mod:`lunarnav.study.sweeps`), one panel per track."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator

from lunarnav.core.constants import KM
from lunarnav.core.units import split_key
from lunarnav.report.plots.style import GRID_ALPHA, length_scale, ordered_colors, suptitle

__all__ = ["sweep_summary_figure"]


def _is_number(v):
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def _param_text(param, value=None):
    """``"gyro bias [deg/h]"`` for a sweep parameter, ``"gyro bias = 0.01 deg/h"`` with a value."""
    stem, u = split_key(param)
    unit = u.symbol if u is not None else None
    words = stem.replace("_", " ")
    if value is None:
        return f"{words} [{unit}]" if unit else words
    v = f"{value:g}" if _is_number(value) else str(value)
    return f"{words} = {v} {unit}" if unit else f"{words} = {v}"


def _plain_log_ticks(axis):
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
    axis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}"))


def sweep_summary_figure(rows, grid_params, method, title=None):
    """Summary figure of a sweep, one panel per track.

    If a grid parameter takes numeric values only and at least two of them (the first
    such parameter is the x axis), a line plot: the final (end-of-run) horizontal
    3-sigma position error against it, one line per combination of the other
    parameters, log-log when both span a factor of 10 or more; Monte Carlo sweeps add
    the max |horizontal error| (dashed). Otherwise grouped bars per point: max |east|,
    |north| and |horizontal| error (Monte Carlo), peak and final horizontal 3-sigma.

    Parameters
    ----------
    rows : sequence of dict
        :func:`lunarnav.study.sweep_points.summary_rows`.
    grid_params : sequence of str
        The grid parameters, in order.
    method : {"lincov", "montecarlo"}
    title : str or None

    Returns
    -------
    matplotlib.figure.Figure
    """
    tracks = list(dict.fromkeys(r["track"] for r in rows))
    points = list(dict.fromkeys(r["point"] for r in rows))
    by = {(r["point"], r["track"]): r for r in rows}
    first = {p: by[(p, tracks[0])] for p in points}
    xparam = None
    for param in grid_params:
        vals = {first[p][param] for p in points}
        if len(vals) >= 2 and all(_is_number(v) for v in vals):
            xparam = param
            break
    duration = rows[0]["duration_h"]
    sig = {"lincov": "LinCov", "aiding": "aided-filter"}.get(method, "sample-std")
    # kilometres for the IMU-only studies, metres where every plotted error is below 1 km
    # (aided filters): one unit for the whole figure
    cols = ["horizontal_3sigma_final_m", "horizontal_3sigma_peak_m", "max_abs_horizontal_m"]
    values = [float(r[c]) for r in rows for c in cols if _is_number(r.get(c)) and np.isfinite(float(r[c]))]
    scale, unit = length_scale(max(values) if values else KM)
    width_in = 5.2 * len(tracks) + 0.6
    fig, axes = plt.subplots(1, len(tracks), figsize=(width_in, 4.6), squeeze=False, constrained_layout=True)
    for ax, track in zip(axes[0], tracks):
        if xparam is not None:
            others = [p for p in grid_params if p != xparam]
            groups = {}
            for p in points:
                key = tuple(first[p][o] for o in others)
                groups.setdefault(key, []).append(p)
            xs_all, ys_all = [], []
            colors = ordered_colors(len(groups), 0.85)
            for color, (key, pts) in zip(colors, groups.items()):
                pts = sorted(pts, key=lambda p: first[p][xparam])
                x = np.array([first[p][xparam] for p in pts], dtype=float)
                y = np.array([by[(p, track)]["horizontal_3sigma_final_m"] for p in pts]) / scale
                label = ", ".join(_param_text(o, v) for o, v in zip(others, key)) or f"{sig} 3σ"
                ax.plot(x, y, "o-", color=color, lw=1.5, ms=4, label=label)
                xs_all.append(x)
                ys_all.append(y)
                if method == "montecarlo":
                    ym = np.array([by[(p, track)]["max_abs_horizontal_m"] for p in pts]) / scale
                    ax.plot(x, ym, "s--", color=color, lw=1.0, ms=3, label=f"max |error|, {label}")
                    ys_all.append(ym)
            x = np.concatenate(xs_all)
            y = np.concatenate(ys_all)
            if np.all(x > 0) and x.max() / x.min() >= 10:
                ax.set_xscale("log")
            if np.all(y > 0) and y.max() / y.min() >= 10:
                ax.set_yscale("log")
                _plain_log_ticks(ax.yaxis)
            ax.set_xlabel(_param_text(xparam))
            ax.set_ylabel(f"horizontal 3σ position error at {duration:g} h [{unit}]")
            ax.grid(True, which="both", alpha=GRID_ALPHA)
        else:
            labels = ["\n".join(_param_text(g, first[p][g]) for g in grid_params) for p in points]
            series = []
            if method == "montecarlo":
                series += [
                    ("max |east error|", "max_abs_east_m"),
                    ("max |north error|", "max_abs_north_m"),
                    ("max |horizontal error|", "max_abs_horizontal_m"),
                ]
            series += [
                (f"{sig} 3σ horizontal, peak", "horizontal_3sigma_peak_m"),
                (f"{sig} 3σ horizontal at {duration:g} h", "horizontal_3sigma_final_m"),
            ]
            n = len(series)
            width = 0.8 / n
            xpos = np.arange(len(points))
            colors = plt.get_cmap("tab10")(np.arange(n))
            for i, (label, col) in enumerate(series):
                y = np.array([by[(p, track)][col] for p in points]) / scale
                bars = ax.bar(xpos + (i - (n - 1) / 2) * width, y, width, color=colors[i], label=label)
                ax.bar_label(bars, fmt="%.2f", fontsize=6, padding=1)
            ax.set_xticks(xpos, labels, fontsize=8)
            ax.set_ylim(0.0, 1.4 * ax.get_ylim()[1])
            ax.set_ylabel(f"position error [{unit}]")
            ax.grid(True, axis="y", alpha=GRID_ALPHA)
        ax.set_title(f"{track} track", fontsize=10)
        ax.legend(fontsize=7, frameon=False, loc="upper left", ncols=2 if xparam is None else 1)
    suptitle(fig, title, width_in)
    return fig

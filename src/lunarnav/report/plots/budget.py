"""The error budget figure: each error source's share of the position-error variance."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from lunarnav.core.constants import KM
from lunarnav.core.frames import ENU
from lunarnav.report.plots.style import GRID_ALPHA, caption_legend, suptitle

__all__ = ["budget_figure"]


def _length_text(m):
    """``"1.35 km"``, ``"42 m"``, ``"3.1 mm"`` for a length in metres."""
    if m >= 1000.0:
        return f"{m / KM:.3g} km"
    if m >= 1.0:
        return f"{m:.3g} m"
    return f"{m * 1000:.2g} mm"


def budget_figure(df, title=None):
    """Stacked bars of each error source's share of the position-error variance, per track.

    One panel per track; for each checkpoint of the run (1, 3, 6 h within it, and its end)
    three bars, east, north and up,
    each stacked to 100 % from the sources' shares of the variance (variances add,
    sigmas do not), with the total 1-sigma written above it. Sources that never reach
    0.1 % are left out of the legend. Axes that are zero to first order (no shares:
    the up axis in surface mode) get a "0" label instead of a bar.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`lunarnav.report.tables.budget_table` (or its CSV).
    title : str or None

    Returns
    -------
    matplotlib.figure.Figure
    """
    tracks = list(dict.fromkeys(df["track"]))
    src_rows = df[df["source"] != "TOTAL"]
    sources = list(dict.fromkeys(src_rows["source"]))
    peak = src_rows.groupby("source")["share"].max().reindex(sources).fillna(0.0)
    shown = [s for s in sources if peak[s] >= 1e-3]
    cmap = plt.get_cmap("tab10" if len(sources) <= 10 else "tab20")
    colors = {s: cmap(i % cmap.N) for i, s in enumerate(sources)}
    times = sorted(df["time_h"].unique())
    width_in = 4.6 * len(tracks) + 0.8
    fig, axes = plt.subplots(
        1,
        len(tracks),
        figsize=(width_in, 5.2),
        squeeze=False,
        sharey=True,
        constrained_layout=True,
    )
    width = 0.8
    for ax, track in zip(axes[0], tracks):
        d = df[df["track"] == track]
        ticks, labels = [], []
        for g, th in enumerate(times):
            for j, axis in enumerate(ENU):
                x = 4 * g + j
                ticks.append(x)
                labels.append(axis[0].upper())
                cell = d[(d["time_h"] == th) & (d["axis"] == axis)]
                if cell.empty:
                    continue
                total = cell[cell["source"] == "TOTAL"].iloc[0]
                parts = cell[cell["source"] != "TOTAL"].set_index("source")["share"]
                if not np.isfinite(total["share"]):
                    ax.text(x, 2.0, "0*", ha="center", va="bottom", fontsize=8, color="0.3")
                    continue
                bottom = 0.0
                for s in sources:
                    v = 100.0 * float(parts.get(s, 0.0))
                    if v > 0:
                        ax.bar(x, v, width, bottom=bottom, color=colors[s], edgecolor="white", linewidth=0.4)
                        bottom += v
                ax.text(
                    x,
                    101.5,
                    _length_text(float(total["sigma_m"])),
                    ha="center",
                    va="bottom",
                    fontsize=6.5,
                    rotation=90,
                )
            ax.annotate(
                f"{th:g} h" if th >= 1 else f"{th * 60:g} min",
                xy=(4 * g + 1, 0),
                xycoords=("data", "axes fraction"),
                xytext=(0, -22),
                textcoords="offset points",
                ha="center",
                va="top",
                fontsize=9,
            )
        ax.set_xticks(ticks, labels, fontsize=8)
        ax.set_xlim(-0.7, 4 * len(times) - 1.3)
        ax.set_ylim(0.0, 125.0)
        ax.set_yticks(np.arange(0, 101, 20))
        ax.grid(True, axis="y", alpha=GRID_ALPHA)
        ax.set_title(f"{track} track", fontsize=10)
    axes[0][0].set_ylabel("share of the position-error variance [%]")
    note = "E/N/U: east/north/up; number above a bar: total 1-sigma"
    if not np.all(np.isfinite(df.loc[df["source"] == "TOTAL", "share"])):
        note += "; 0*: zero to first order (surface mode holds the height)"
    handles = [plt.Rectangle((0, 0), 1, 1, color=colors[s]) for s in shown]
    labels = [s.replace("_", " ") for s in shown]
    caption_legend(fig, handles, labels, min(len(shown), 5) or 1, note, width_in)
    suptitle(fig, title, width_in)
    return fig

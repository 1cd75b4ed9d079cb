"""The mission scorecard figure: horizontal 3-sigma against distance driven, with the anchors.

One panel per track, one line per architecture, and the published lines of
:data:`lunarnav.study.rover_anchors.SCORECARD_LINES` (1 %, 2 %, 21 % of the distance driven;
600 m per LRV traverse; the 5-m LunarNav goal), each labelled with its source in the
Markdown. The figure answers the rover engineer's question: which sensor set stays under
which line, at every point of the drive (the summary's worst-point column is the same
comparison in numbers).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from lunarnav.aiding.trades.summary import distance_figures
from lunarnav.report.plots.style import GRID_ALPHA, caption_legend, cycle_color, suptitle
from lunarnav.study.rover_anchors import SCORECARD_LINES

__all__ = ["scorecard_figure"]


def scorecard_figure(datasets, title=None):
    """Horizontal 3-sigma [m] against distance driven [km], log-log, with the anchors' lines.

    Parameters
    ----------
    datasets : sequence of xarray.Dataset
        The aiding products of one case (:func:`lunarnav.io.products.aiding_dataset`), each with
        ``distance_driven``.
    title : str or None

    Each sensor set's worst point (its largest 3-sigma against the distance driven after
    :data:`~lunarnav.aiding.trades.summary.MIN_DISTANCE_M`, the summary's figure of merit,
    :func:`~lunarnav.aiding.trades.summary.distance_figures`) is circled (line gid
    ``worst:<architecture>``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(datasets)
    width_in = 6.4 * n
    fig, axes = plt.subplots(1, n, figsize=(width_in, 5.2), squeeze=False, sharey=True, layout="constrained")
    handles = {}
    for ax, ds in zip(axes[0], datasets):
        d = ds["distance_driven"].values
        ok = d > 0
        for i, name in enumerate(ds["architecture"].values):
            h = ds["horizontal_3sigma"].values[i]
            good = ok & np.isfinite(h) & (h > 0)
            if good.any():
                style = "--" if str(name).startswith("radio") else "-"
                (ln,) = ax.loglog(d[good] / 1000.0, h[good], style, lw=1.4, color=cycle_color(i))
                handles.setdefault(str(name), ln)
                fom = distance_figures(np.where(good, h, np.nan), d, None)
                if np.isfinite(fom["worst_percent_distance_km"]):
                    km = fom["worst_percent_distance_km"]
                    ax.loglog(
                        km, fom["horizontal_3sigma_worst_percent_of_distance"] / 100.0 * 1000.0 * km, "o",
                        ms=5, mfc="none", color=cycle_color(i), gid=f"worst:{name}",
                    )  # fmt: skip
        if ok.any():
            x = np.geomspace(d[ok].min(), d[ok].max(), 50)
            for j, line in enumerate(SCORECARD_LINES):
                y = line.share * x if line.share is not None else np.full_like(x, line.metres)
                (la,) = ax.loglog(x / 1000.0, y, color="0.35", lw=0.9, ls=(0, (1, 1 + j)))
                handles.setdefault(line.label, la)
                # the tag: a share at the line's right end, a constant above its left end
                k, off, va = (-1, (2, 0), "center") if line.share is not None else (0, (0, 1), "bottom")
                ax.annotate(line.label.split(" (")[0], (x[k] / 1000.0, y[k]), xytext=off,
                            textcoords="offset points", fontsize=7, color="0.35", va=va)  # fmt: skip
        ax.set_xlabel("distance driven [km]")
        ax.set_title(f"track {ds.attrs['lunarnav_track']}")
        ax.grid(True, which="both", alpha=GRID_ALPHA)
    axes[0, 0].set_ylabel("horizontal 3-sigma position error [m]")
    caption = (
        "sensor set (dashed: radio only; circle: its worst point against distance) "
        "and published bounds (grey, dotted)"
    )
    caption_legend(fig, handles.values(), handles, min(len(handles), 2 * n), caption, width_in, 8.0)
    suptitle(fig, title, width_in, 12.0)
    return fig

"""What every figure of the study shares: sizes, colours, the title and caption line, the write.

One home for the look of the figures (:mod:`lunarnav.report.plots`): the title wrapped to
the figure's width (:func:`wrap_title`, :func:`suptitle`), the legend with its caption line
below the panels, off the data (:func:`caption_legend`), the unit of a drawn length
(:func:`length_scale`), the colours of ordered series (histories, sweep values:
:func:`ordered_colors`) and of cycled ones (tracks, architectures: :func:`cycle_color`), the
grid (:data:`GRID_ALPHA`), and the atomic write of the image files (:func:`save_figure`).
"""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np

from lunarnav.core.constants import KM
from lunarnav.io.atomic import atomic_path

__all__ = [
    "CAPTION_FONTSIZE",
    "DPI",
    "GRID_ALPHA",
    "LEGEND_FONTSIZE",
    "TITLE_FONTSIZE",
    "caption_legend",
    "cycle_color",
    "length_scale",
    "ordered_colors",
    "save_figure",
    "suptitle",
    "wrap_title",
]

#: Font size of a figure's title [pt].
TITLE_FONTSIZE = 11.0
#: Font size of the entries of the legend below the panels [pt].
LEGEND_FONTSIZE = 8
#: Font size of the caption line (the title of the legend below the panels) [pt].
CAPTION_FONTSIZE = 7.5
#: Opacity of the grid lines.
GRID_ALPHA = 0.3
#: Resolution of the raster images [dots per inch].
DPI = 150


def wrap_title(title, width_in, fontsize=11.0):
    """Each line of a title wrapped to a figure's width, so that a long label is never cut off.

    Parameters
    ----------
    title : str
        Lines separated by ``"\\n"``.
    width_in : float [inch]
        Width of the figure.
    fontsize : float [pt]

    Returns
    -------
    str
        About 11 characters per inch at 11 pt (DejaVu Sans), scaled with the font size; at
        least 30 per line; words are not broken at hyphens (IMU labels keep their dashes).
    """
    width = max(30, int(11.0 * width_in * 11.0 / fontsize))
    return "\n".join(
        textwrap.fill(line, width=width, break_on_hyphens=False, break_long_words=False) or line
        for line in str(title).split("\n")
    )


def length_scale(extent_m):
    """``(metres per unit, unit)`` for values up to ``extent_m`` [m]: km from 1 km up, else m."""
    return (KM, "km") if extent_m >= KM else (1.0, "m")


def suptitle(fig, title, width_in, fontsize=TITLE_FONTSIZE):
    """The figure's title, wrapped to its width ``width_in`` [inch] at ``fontsize`` [pt]; none if empty."""
    if title:
        fig.suptitle(wrap_title(title, width_in, fontsize), fontsize=fontsize)


def caption_legend(fig, handles, labels, ncols, caption, width_in, caption_fontsize=CAPTION_FONTSIZE):
    """The legend below the panels, off the data, with the caption line as its title.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure with a constrained layout (the legend takes its place outside the panels).
    handles, labels : sequence
        The legend's entries.
    ncols : int
        Columns of entries.
    caption : str
        What the reader must know to read the figure (which histories are drawn, what a
        line style means); wrapped to the width ``width_in`` [inch] at ``caption_fontsize`` [pt].
    width_in : float [inch]
    caption_fontsize : float [pt]

    Returns
    -------
    matplotlib.legend.Legend
    """
    return fig.legend(
        list(handles),
        list(labels),
        loc="outside lower center",
        ncols=ncols,
        fontsize=LEGEND_FONTSIZE,
        frameon=False,
        title=wrap_title(caption, width_in, caption_fontsize),
        title_fontsize=caption_fontsize,
    )


def ordered_colors(n, stop=0.9):
    """RGBA colours (array (max(n, 1), 4)) of ``n`` ordered series: viridis from its dark end to ``stop``."""
    return plt.get_cmap("viridis")(np.linspace(0.0, stop, max(n, 1)))


def cycle_color(i):
    """The colour of the ``i``-th of a set of unordered series (tracks, architectures): tab10, cycled."""
    return f"C{i % 10}"


def save_figure(fig, *paths, dpi=DPI):
    """Save a figure to each path (format from the suffix) atomically, then close it."""
    try:
        for path in paths:
            with atomic_path(path) as tmp:
                fig.savefig(tmp, format=str(path).rsplit(".", 1)[-1], dpi=dpi)
    finally:
        plt.close(fig)

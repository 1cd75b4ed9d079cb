"""Figures of the study (matplotlib, Agg backend: no display needed), one module per figure family.

Modules
-------
:mod:`~lunarnav.report.plots.style`
    What every figure shares: the title wrapped to the figure's width, the legend and caption
    line below the panels, the unit of a drawn length, the colours of ordered and of cycled
    series, the grid, and the atomic write of the image files (:func:`save_figure`).
:mod:`~lunarnav.report.plots.errors`
    The paper's figures 3 (circle) and 4 (straight): east/north/up position error of the
    Monte Carlo histories (:func:`position_error_figure`), percentile bands, a LinCov envelope.
:mod:`~lunarnav.report.plots.budget`
    The error budget: each source's share of the position-error variance (:func:`budget_figure`).
:mod:`~lunarnav.report.plots.allan`
    Allan deviation of the sampled IMU noise against its closed form (:func:`allan_figure`).
:mod:`~lunarnav.report.plots.sweeps`
    The summary of a parameter sweep (:func:`sweep_summary_figure`).
:mod:`~lunarnav.report.plots.sky`
    The sky of a site: visibility timeline, the Earth's elevation over a month, the sky plot,
    the radio sources in view and the relays' DOP.
:mod:`~lunarnav.report.plots.aiding`
    The aided filters' horizontal 3-sigma by architecture (:func:`aiding_figure`).

A workflow script imports the family it draws and :mod:`~lunarnav.report.plots.style`
(``from lunarnav.report.plots import errors, style``). This package's ``__init__`` selects
the backend and imports no family, so a job's code digest (:mod:`lunarnav.study.codedeps`)
covers the figures it draws and not the others: editing the sky figures reruns the sky
figure jobs only, editing :mod:`~lunarnav.report.plots.style` every figure job.
"""

import matplotlib

# before any family module imports pyplot (each imports this package first)
matplotlib.use("Agg")

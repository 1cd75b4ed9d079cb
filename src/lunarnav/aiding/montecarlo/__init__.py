"""Aiding, Monte Carlo wing: the closed-loop aided Monte Carlo and its measurement errors.

The runner (``runner``: ``montecarlo``, ``filter_history``, ``observables``, ...) is
re-exported here, so ``from lunarnav.aiding import montecarlo; montecarlo.montecarlo(...)``
reads as one name. Beside it: the seeded measurement-error draws (``measurement_errors``:
imported from there, the package attribute of that name is the module), the compiled step
shared by both closed-loop filters (``_closed_loop``), the extended filter
(``_extended_filter``) and the linearised filter on the covariance analysis' gains
(``_gain_filter``). Imports the filter and models wings of :mod:`lunarnav.aiding`, never the
trades (``docs/architecture.md``).
"""

from lunarnav.aiding.montecarlo.runner import (
    ENTRY_MODES,
    GAIN_MODES,
    ITERATIONS,
    RANGE_UPDATES,
    AidedSolution,
    MonteCarlo,
    Observables,
    filter_history,
    montecarlo,
    nees_band,
    observables,
    row_parameters,
)

__all__ = [
    "ENTRY_MODES",
    "GAIN_MODES",
    "ITERATIONS",
    "RANGE_UPDATES",
    "AidedSolution",
    "MonteCarlo",
    "Observables",
    "filter_history",
    "montecarlo",
    "nees_band",
    "observables",
    "row_parameters",
]

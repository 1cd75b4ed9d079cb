"""Aiding, Monte Carlo wing: the closed-loop aided Monte Carlo and its measurement errors.

The runner's public names (``runner.__all__``: ``montecarlo``, ``filter_history``,
``observables``, ...) are re-exported here, so ``from lunarnav.aiding import montecarlo;
montecarlo.montecarlo(...)`` reads as one name. Beside it: the seeded measurement-error draws
(``measurement_errors``: imported from there, the package attribute of that name is the
module), the closed-loop epoch loop of both filters (``_history``), the compiled steps they
share (``_closed_loop``), the extended filter's row (``_extended_filter``) and the linearised
filter's on the covariance analysis' gains (``_gain_filter``). Imports the filter and models
wings of :mod:`lunarnav.aiding`, never the trades (``docs/architecture.md``).

``nees_band`` lives in the filter wing (:func:`lunarnav.aiding.filter.consistency.nees_band`,
light, so the report jobs read it without this package); the runner re-exports it.
"""

from lunarnav.aiding.montecarlo import runner as _runner
from lunarnav.aiding.montecarlo.runner import *  # noqa: F403 (the runner's __all__, re-exported)

#: The runner's public names, one list (the runner's ``__all__``).
__all__ = list(_runner.__all__)

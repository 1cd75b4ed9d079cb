"""Per-history full-rate statistics of navigation errors: the maxima and checkpoint values tables need.

Apart from :mod:`lunarnav.core.navigation_errors` (the errors' definitions, light) because it
runs the compiled extrema pass (:mod:`lunarnav.core._extrema_kernel`, numba): the jobs that only
read stored errors or their statistics (tables, figures, reports) import the definitions
without loading numba (``docs/architecture.md``: a job's start-up is its imports).
"""

import numpy as np

from lunarnav.core._extrema_kernel import error_extrema
from lunarnav.core.navigation_errors import checkpoint_index

__all__ = ["history_statistics"]


def history_statistics(t, err, checkpoints):
    """Per-history full-rate statistics of one error series (what tables and reports need).

    Computed by the propagation job at the full IMU rate, before the errors are stored
    at a coarser step or precision, so maxima and checkpoint statistics never depend on
    the storage settings.

    Parameters
    ----------
    t : array (n_time,) [s]
    err : array (n_hist, n_time, 3)
        ENU errors (any unit).
    checkpoints : sequence of float [s]
        Times on the grid ``t`` (nearest sample is used).

    Returns
    -------
    dict of arrays
        ``max_abs`` (n_hist, 3): max over time of |error| per axis; ``time_of_max``
        (n_hist, 3) [s]: its first time; ``horizontal_max`` (n_hist,) and
        ``horizontal_time_of_max`` (n_hist,) [s]: the same for ``sqrt(e^2 + n^2)``;
        ``at_checkpoint`` (n_hist, n_checks, 3): the errors at the checkpoints.
    """
    t = np.asarray(t, dtype=float)
    err = np.ascontiguousarray(err, dtype=float)
    i_max, i_h, h_max = error_extrema(err)  # one pass per history (numba)
    idx = checkpoint_index(t, checkpoints)
    return {
        "max_abs": np.abs(np.take_along_axis(err, i_max[:, None, :], axis=1)[:, 0, :]),
        "time_of_max": t[i_max],
        "horizontal_max": h_max,
        "horizontal_time_of_max": t[i_h],
        "at_checkpoint": err[:, idx, :],
    }

"""The fault-tolerance table: each measurement fault alone, the aided filter with and without its gate.

For every fault of a case (:class:`lunarnav.aiding.models.faults.Fault`) the Monte Carlo
(:func:`lunarnav.aiding.montecarlo.montecarlo`, same histories and streams) runs twice with
that fault alone in its truth: with the innovation gate at ``p_false``
(:mod:`lunarnav.aiding.filter.gate`) and without. Per fault, :func:`fault_tolerance` gives

* the aided horizontal position error, RMS over histories and the output samples from the
  fault's start on, gated and ungated [m];
* the gate's rejection rate on the fault's target: rows rejected over rows processed, over the
  histories and the whole run (the false alarms of the clean part at ``p_false`` included); for
  an IMU fault (``bias_jump``, :data:`lunarnav.aiding.models.faults.IMU_KINDS`), which has no
  rows of its own and reaches every row through the navigation state, over every aiding row;
* the share of those rejected rows rejected in a lock-out of the gate's recovery
  (``recover_after``; :func:`lunarnav.aiding.filter.gate.lockout_rows`, ``MonteCarlo.gate_lockout``):
  the rest are the chi-square test's own rejections, the fault's and the false alarms (0
  without recovery);
* the time back inside the NEES band after the fault's start [s], gated and ungated: from
  the start to the first output sample after the last one whose mean horizontal NEES is
  outside the two-sided 99.9 % chi-square band of :func:`lunarnav.aiding.montecarlo.nees_band`
  (so a 95 % band's chance excursions do not count); 0 if it never left, inf if it is
  outside at the end of the run.
"""

from dataclasses import dataclass

import numpy as np

from lunarnav.aiding.models import faults as _faults
from lunarnav.aiding.montecarlo import runner as _mc

__all__ = ["NEES_LEVEL", "FaultTolerance", "fault_tolerance", "time_back_in_band"]

#: Two-sided level of the NEES band of the time back (module docstring).
NEES_LEVEL = 0.999


@dataclass(frozen=True)
class FaultTolerance:
    """Per fault (n_fault,) each; SI.

    Attributes
    ----------
    faults : tuple of lunarnav.aiding.models.faults.Fault
    p_false : float
    error_gated, error_ungated : [m]
    rejection_rate, lockout_share : [1]
    time_back_gated, time_back_ungated : [s]
    histories : int
    """

    faults: tuple
    p_false: float
    error_gated: np.ndarray
    error_ungated: np.ndarray
    rejection_rate: np.ndarray
    time_back_gated: np.ndarray
    time_back_ungated: np.ndarray
    histories: int
    lockout_share: np.ndarray | None = None


def time_back_in_band(t, nees, start, level=NEES_LEVEL):
    """Seconds from ``start`` until the mean NEES (over histories, ``nees`` (n_hist, n_t)) is back
    inside its band for good (module docstring): 0 never out, inf out at the end."""
    lo, hi = _mc.nees_band(nees.shape[0], level=level)
    fin = np.isfinite(nees)
    cnt = fin.sum(axis=0)
    mean = np.where(cnt > 0, np.where(fin, nees, 0.0).sum(axis=0) / np.maximum(cnt, 1), np.nan)
    after = np.flatnonzero(np.asarray(t) >= start)
    out = after[~((mean[after] >= lo) & (mean[after] <= hi)) & np.isfinite(mean[after])]
    if out.size == 0:
        return 0.0
    if out[-1] == len(t) - 1:
        return np.inf
    return float(t[out[-1] + 1] - start)


def fault_tolerance(cov, track, model, sources, master_seed, histories, faults, p_false, **mc_kwargs):
    """The fault-tolerance table (module docstring).

    Parameters
    ----------
    cov, track, model, sources, master_seed, histories
        As for :func:`lunarnav.aiding.montecarlo.montecarlo`.
    faults : sequence of lunarnav.aiding.models.faults.Fault
    p_false : float in (0, 1)
        The gate's false-alarm probability.
    **mc_kwargs
        Passed to :func:`lunarnav.aiding.montecarlo.montecarlo` (clock, vertical, increments,
        gains, ...).

    Returns
    -------
    FaultTolerance
    """
    faults = tuple(faults)
    n = len(faults)
    err = np.zeros((2, n))
    back = np.zeros((2, n))
    rate = np.zeros(n)
    lock = np.zeros(n)
    t = np.asarray(cov.t_cov, float)
    n_hist = np.atleast_1d(histories).size
    for i, f in enumerate(faults):
        after = t >= f.start
        for g, pf in enumerate((p_false, 0.0)):
            mc = _mc.montecarlo(
                cov, track, model, sources, master_seed, histories, faults=[f], gate=pf, **mc_kwargs
            )
            e = mc.position_error[:, after, :2]
            err[g, i] = float(np.sqrt(np.mean(np.sum(e**2, axis=-1)))) if e.size else np.nan
            back[g, i] = time_back_in_band(t, mc.nees, f.start)
            if g == 0:
                if f.kind in _faults.IMU_KINDS:  # every row (module docstring)
                    grp = slice(None)
                else:
                    grp = mc.gate_groups.index(f.target) if f.target in mc.gate_groups else None
                if grp is not None:
                    acc = mc.gate_accepted[:, grp].sum()
                    rej = mc.gate_rejected[:, grp].sum()
                    rate[i] = rej / (acc + rej) if acc + rej else np.nan
                    lock[i] = mc.gate_lockout[:, grp].sum() / rej if rej else np.nan
                else:
                    rate[i] = lock[i] = np.nan
    return FaultTolerance(faults, float(p_false), err[0], err[1], rate, back[0], back[1], n_hist, lock)

"""Consistency statistics of a filter: the chi-square quantiles and the band of an averaged NEES.

Light on purpose (``scipy.special`` only): the report jobs read the band of the stored NEES
without loading the Monte Carlo runner or numba (``docs/architecture.md``: a job's start-up is
its imports). The Monte Carlo (:mod:`lunarnav.aiding.montecarlo`) and the reports
(:mod:`lunarnav.report`) both take it from here.
"""

from scipy.special import gammaincinv

__all__ = ["chi2_quantile", "nees_band"]


def chi2_quantile(q, dof):
    """The ``q`` quantile of the chi-square distribution of ``dof`` degrees of freedom.

    ``2 P^-1(dof/2, q)``, ``P^-1`` the inverse regularised lower incomplete gamma function
    (``scipy.special.gammaincinv``): ``scipy.stats.chi2.ppf``'s own formula, without the
    0.4 s that importing ``scipy.stats`` costs every job (``scipy.stats`` is the tests' oracle).
    """
    return 2.0 * gammaincinv(dof / 2.0, q)


def nees_band(n_hist, dof=2, level=0.95):
    """Two-sided chi-square band of the NEES averaged over ``n_hist`` histories.

    ``n_hist * mean NEES ~ chi2(n_hist * dof)``; returns ``(lo, hi)`` of the mean
    (:func:`chi2_quantile` of ``(1 - level) / 2`` and ``(1 + level) / 2``, over ``n_hist``).
    """
    a = (1.0 - level) / 2.0
    n = n_hist * dof
    return chi2_quantile(a, n) / n_hist, chi2_quantile(1.0 - a, n) / n_hist

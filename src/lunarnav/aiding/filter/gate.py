"""The innovation gate of the aided filter: a chi-square test on every scalar row.

A scalar row with innovation ``nu`` and predicted innovation variance ``S = h P h^T + R``
(``P`` the covariance before the row, the sequential update's) has, when the filter's model
holds, ``nu^2 / S ~ chi2(1)``. The gate rejects the row when ``nu^2 / S`` exceeds
``chi2.ppf(1 - p_false, 1)`` (:func:`threshold`), so a clean row is rejected with probability
``p_false`` (a false alarm) and a row carrying an error of many sigma almost always; a
rejected row is skipped (no update). ``p_false`` is the aiding key ``gate.p_false``
(``workflow/schemas/config.schema.yaml``; 0, the default, turns the gate off and every row
is processed as before).

Where it acts:

* the Monte Carlo's extended filter (:mod:`lunarnav.aiding.montecarlo._extended_filter`):
  ``S`` from the history's own covariance (:func:`rejects`), on every row; an iterated
  (odometer) row is tested on its plain innovation, the first iterate's, before iterating;
* the linearised filter on the covariance analysis' gains
  (:mod:`lunarnav.aiding.montecarlo._gain_filter`): ``S`` of the covariance analysis, recovered
  from its stored gain by ``h K = h P h^T / S = 1 - R / S`` (:func:`innovation_variance`),
  on every row; a rejected row leaves the later rows of its epoch on gains that assumed it
  was used (a linearised filter's approximation, second order where rejections are rare);
* the covariance analysis (:func:`expected_rejections`): applying each row with probability
  ``1 - p_false`` is not a linear-Gaussian operation, so its covariance stays the one with
  every row (the gate's availability ``1 - p_false`` per row is reported beside it: the count
  of rows the gate expects to reject per type, on fault-free data).

Lock-out (a limit of gating, not of the model). The test is per row, but a random constant
that only the gated rows observe makes a row's rejection persist. The odometer's first row
has ``nu ~ s v + n`` with ``S ~ sigma_s^2 v^2 + R``; when ``sigma_s v >> sqrt(R)`` its
``nu^2 / S ~ (s / sigma_s)^2``, so a history whose drawn scale factor has
``(s / sigma_s)^2 > threshold`` (probability ``p_false`` itself) rejects its first row, learns
nothing of ``s``, and meets the same ``s v`` with the same ``S`` on the next row: it rejects
every row until ``S`` has grown (the unaided velocity error; the linearised filter's shared
``S`` shrinks instead, after the covariance analysis' first update, so it stays locked) or the
rover slows down. The fault-free rate on such rows is then about ``p_false + p_false (1 -
p_false) ~ 2 p_false``, not ``p_false``. Measured (2026-12-24) on the 600-s ``circle`` (157.5
m/s, no stop), navigation-grade IMU, 1 % scale factor, odometer only, 40 histories,
``p_false = 0.05``: odometer rows rejected at 10.1 % (EKF) and 12.7 % (linearised gains),
all of the excess in the three histories with ``|s| > 1.96 sigma_s`` (EKF: those at 2.33 and
2.39 sigma_s reject every row, the one at 2.04 sigma_s its first ~45 until ``S`` has grown
the 8 % it needs; linearised gains: all three every row); the other histories 5.2 %,
pooled, inside the binomial band. At
``p_false = 0.01`` no history has ``|s| > 2.58 sigma_s`` and the rate is 1.1 %, at 0.1 five
do (``|s| > 1.64 sigma_s``) and it is 19.6 % -- not the ``chi2(1)`` tail of a uniformly
underestimated ``S`` (``S`` 1.43x too small would give 3.1 % at 0.01). The same track with a
stop at 200 s (``tests/test_aiding_faults.py``) unlocks on the ramp down. With a
1 % scale factor at 15.75 m/s, or 0.1 % at 157.5 m/s (``sigma_s v = 0.16`` m/s against
``sqrt(R) = 0.05`` m/s) the noise breaks the lock within a few rows (5.0-5.3 %). Without
recovery (``recover_after`` 0) a locked-out row stays locked out.

A lock-out from the linearisation of a near-field range (measured 2026-12-24 on the extras
case ``chelmins-2009-faults``: 1 h at 89.5 S, a beacon 1 km north ranging at 1 m every
second, two relays and the DSN, 100-m initial position prior, ``p_false = 0.01``, extended
filter, no fault at all). The first beacon row, at ``t = 0``, meets a prior-dominated
``sqrt(S) = 56`` m (after the relays' rows of the epoch) and passes: its ``S`` is right. But
the update is linear in a range whose curvature the prior spans: the navigated position is
off by ``e`` with ``|e_perp|`` (across the line of sight) up to a few hundred metres, and the
range's second-order term ``|e_perp|^2 / (2 rho)`` (``rho`` = 1,000 m) stays in the
estimate, while the covariance after the row says the along-line error is known to
``sqrt(S) = 1.41`` m at ``t = 1`` s. Per history that term, computed from the drawn initial
error, was 14.0, 7.8, 0.0, 4.8, 0.1, 9.8 m for histories 0-5: ratios to 1.41 m of 9.9, 5.5,
0.0, 3.4, 0.1, 6.9, and exactly the four above ``sqrt(threshold) = 2.58`` (0, 1, 3, 5) had
their second beacon row rejected at ``t = 1`` s (12 of the first 20 histories have a ratio
above 2.58). From there on it is the lock-out: the relays keep shrinking ``P`` while the
beacon, the only source that sees the 14 m, is refused; history 0 rejected 1,867 of its 1,900
beacon rows (last accepted at 143 s) and ended 2,761 m off against 70.3 m ungated. So the
first rows are rejected neither because ``S`` is wrong for a prior-dominated row nor by
chance, but because the first accepted row's linearisation error is far larger than the
covariance it leaves behind, and then the lock-out keeps them out.

Lock-out recovery (``recover_after = n``, the aiding key ``gate.recover_after``; 0, the
default, is the plain gate, bit for bit). Rejection of a persistently inconsistent
measurement is either a fault of the source (to be excluded) or of the filter (a covariance
too small for its error, to be re-admitted with a larger covariance); with several sources
the two are told apart by whether the others agree -- the fault detection and exclusion of
Groves, *Principles of GNSS, Inertial, and Multisensor Integrated Navigation Systems*, 2nd
ed. (2013), ch. 17 (measurement innovation tests, FDE, recovery of a filter whose rejections
persist), and the divergence remedies of Brown & Hwang, *Introduction to Random Signals and
Applied Kalman Filtering*, 4th ed. (2012). Per recovery group (one source's or sensor's rows of
one measurement type: a relay's range apart from its range rate) the filters count
consecutive rejections (:func:`recovery_book`, :func:`admit`, :func:`after_test`); at the
``n``-th:

* no other group has passed its last ``n`` rows (every source failing together: an IMU bias
  jump, a divergence): the filter is suspect; the extended filter inflates its whole
  covariance, ``P <- lam P``, ``lam = nu^2 / S`` of the row (:func:`inflate`), and updates;
* the others pass and the group has never been validated (``REVALIDATE n`` consecutive passes):
  the filter's knowledge of what only this group observes is suspect (the beacon's lock-out
  above); the extended filter inflates ``P`` along the row alone, ``P <- P + a (P h^T)(P h^T)^T``
  with ``h P' h^T + R = nu^2``, and updates;
* the others pass and the group had been validated: the group changed, not the filter (a relay
  ephemeris step, a ramp): it is excluded for the rest of the run (its rows rejected untested).

The linearised filter (shared gains) cannot inflate the covariance analysis' ``S``: its
re-admission updates the row and the group's next ``n - 1`` rows untested with their shared
gains. Neither branch changes anything until a group has ``n`` consecutive rejections, so a
recovery that never triggers leaves the gated results bit for bit
(``tests/test_gate_recovery.py``). Measured on ``chelmins-2009-faults`` with ``n = 10``
(extended filter, 6 histories, no fault; the same to the digit with validation at ``10 n`` and
``2 n`` passes): histories 0-5 end 93.9, 390, 99.5, 143, 155, 201 m (ungated 70.3, 384, 84.5,
136, 154, 192 m; plain gate 2,761, 405, 99.5, 143, 155, 221 m), history 0's beacon rows
rejected 27 of 1,900; a 50-m step on relay1 at 600 s: relay1 excluded (6,010-6,021 of its 7,202
rows rejected, every one after the step), the others at their false-alarm rate. 20 histories
from 600 s (horizontal NEES within its 2-dof 99.73 % point, the 3-sigma equivalent; horizontal
RMS): fault-free gated with recovery 99.5 %, 51.6 m; ungated 99.8 %, 51.6 m; plain gate 80.2 %,
745 m; the 50-m relay1 step gated with recovery 99.4 %, 174 m; plain gate 29.2 %, 721 m;
ungated 0 %, 57.6 km. Validation at ``10 n`` passes was out of reach of the test case's relays
(60 rows every 10 s before their step: never validated, so re-admitted again and again); at
``REVALIDATE n = 2 n`` they are. The fault-tolerance table of that case (100 histories,
``REVALIDATE = 2``): ``docs/aiding.md``; its beacon outliers at 1 % of the rows were rejected at
2.23 % against the ``0.01 + 0.99 p_false = 1.99 %`` of the chi-square threshold with the
linear range rows (2.058 % with the second-order rows, below).

Where that excess comes from, row by row (measured 2026-12-25, the same 100 histories, every
beacon row's status; :func:`lockout_rows` splits the rejections, ``benchmarks/gate_split.py``):
of the 190,000 rows 1,872 carry an outlier and 1,870 of them are rejected; 342 rejected rows
(0.18 %) are lock-out rows, in runs of exactly ``n - 1 = 9`` (the recovery re-admits the 10th),
38 runs in 36 histories, 35 of them starting at the second row (t = 1 s), the last at 68 s.
Without the lock-out rows the rate is 3,901 / 189,658 = 2.057 %, inside the 99.73 % binomial
band of 1.99 % (1.894-2.087 %); from 60 s on it is 2.066 % (band 1.893-2.089 %), from 600 s
2.063 %. Fault-free, the same histories reject 1.25 % (37 of 100 at the second row), 1.077 %
without the lock-out rows against ``p_false`` 1 % (band 0.932-1.069 %: ``S`` about 2 % small,
the case's early inconsistency, 1.081 % from 600 s, band 0.918-1.084 %). The second-row
lock-out is the curvature term above: with the beacon's first row taken on a prior of
``s0 = 100`` m across its line of sight and the far relays then fixing that direction, the
second row's ``nu^2 / S`` exceeds the threshold when ``|e_perp|^2 / (2 rho) > sqrt(thr 2
sigma^2)``, i.e. ``|e_perp| > 85.4`` m, probability ``2 Q(0.854) = 39.3 %`` (a 2-D toy of
200,000 draws: 41.0 %; measured 37 %). The iterated update (``iterations``) does not touch
it: it relinearises only the odometer's rows, and even on a range row a Gauss-Newton
iteration cannot, since the first row does not observe ``e_perp`` (toy: 41.0 % with 3
iterations). What would is the second-order filter's range row (Gelb, *Applied Optimal
Estimation*, 1974, sec. 6.1; Jazwinski 1970): the range's Hessian ``(I - u u^T) / rho``
adds ``1/2 tr(H_xx P H_xx P) = s0^4 / (2 rho^2)`` (50 m^2 here) to ``R`` in ``S`` and the
update, and ``1/2 tr(H_xx P)`` to the predicted range (toy: 3.1 % of second rows rejected).

That row is the extended filter's ``range_update: second-order``
(:data:`lunarnav.aiding.montecarlo.RANGE_UPDATES`,
:func:`lunarnav.aiding.models._observation_kernels.range_second_order`), expanded about the
epoch's current estimate ``r - x`` (the relays' rows before it in the first epoch move the
estimate by the prior's size; the terms at the navigated state alone left 38 of 100 second
rows rejected, 2.210 %), and ``chelmins-2009-faults`` flies it. Measured 2026-12-25
(``benchmarks/gate_split.py``, the same 100 histories): the beacon's outliers rejected at
3,911 / 190,000 = 2.058 % (band 1.895-2.087 %: inside), 1,870 of the 1,872 outlier rows;
27 lock-out rows in 3 histories (second row rejected in 4 of 100); without them 2.045 %.
Fault-free 2,030 / 190,000 = 1.068 % (band 0.932-1.069 %: inside), 9 lock-out rows in one
history (second row rejected in 1 of 100), 1.058 % from 60 s and 1.081 % from 600 s as before
(the rows after the start are not near-field-limited).
"""

import numpy as np
from scipy.special import gammaincinv

from lunarnav.aiding.filter import _kalman
from lunarnav.aiding.models.measurements import TYPE_CODES
from lunarnav.core.jit import njit

__all__ = [
    "ACCEPTED",
    "REJECTED",
    "REVALIDATE",
    "admit",
    "after_test",
    "inflate",
    "recover_after",
    "recovery_book",
    "expected_rejections",
    "innovation_variance",
    "lockout_rows",
    "rejects",
    "row_thresholds",
    "threshold",
]

#: Row status codes of the Monte Carlo filters' ``status`` output: 0 not processed (unusable,
#: e.g. a dropout), :data:`ACCEPTED` updated, :data:`REJECTED` skipped by the gate.
ACCEPTED = 1
REJECTED = 2

#: Consecutive passes, in units of ``recover_after``, after which a group is validated: a
#: later lock-out while the others pass excludes it (module docstring, lock-out recovery).
REVALIDATE = 2

# modes of :func:`admit` and actions of :func:`after_test`
_EXCLUDED, _FREE, _TEST = 0, 1, 2
#: The rows of the recovery book (:func:`recovery_book`), one column per group: the consecutive
#: rejections, the rows left of the re-admission window, the validated flag, the consecutive
#: passes, the exclusion flag.
_RUN, _WINDOW, _VALIDATED, _PASSES, _OUT = range(5)
_ACCEPT, _REJECT, _READMIT, _READMIT_ALL = 0, 1, 2, 3


def threshold(p_false):
    """``chi2.ppf(1 - p_false, 1) = 2 P^-1(1/2, 1 - p_false)`` (``P^-1`` the inverse regularised
    lower incomplete gamma function); 0 for ``p_false = 0`` (the gate off)."""
    p = float(p_false)
    if not 0.0 <= p < 1.0:
        raise ValueError(f"gate: p_false must be in [0, 1), got {p_false!r}")
    return 0.0 if p == 0.0 else float(2.0 * gammaincinv(0.5, 1.0 - p))


def row_thresholds(sched, p_false):
    """``(m,)`` the threshold on ``nu^2 / S`` of every row of a schedule (0: not gated)."""
    return np.full(sched.step.size, threshold(p_false))


def innovation_variance(sched, gains):
    """``S = R / (1 - h K)`` (m,) of every row from the covariance analysis' gains ``K`` (m, n).

    ``h K = h P h^T / (h P h^T + R)``; ``h`` is the row's ``h_nav`` and its extra entries.
    """
    hk = np.einsum("mi,mi->m", sched.h_nav, gains[:, :9])
    on = sched.idx >= 0
    hk += np.where(on, sched.val * np.take_along_axis(gains, np.where(on, sched.idx, 0), axis=1), 0.0).sum(1)
    with np.errstate(divide="ignore"):
        return np.where(hk < 1.0, sched.R / np.maximum(1.0 - hk, 1e-300), np.inf)


def expected_rejections(sched, p_false):
    """The gate's expectation on fault-free rows: ``{type name: (rows, expected rejected)}``.

    Each usable row is rejected with probability ``p_false``, so ``p_false`` times the count
    of rows of a type; the covariance that goes with it is the covariance analysis' own, with
    every row (module docstring).
    """
    names = {c: n for n, c in TYPE_CODES.items()}
    out = {}
    for code in np.unique(sched.mtype[sched.usable]):
        n = int(np.count_nonzero(sched.usable & (sched.mtype == code)))
        out[names[int(code)]] = (n, float(p_false) * n)
    return out


def lockout_rows(status, n):
    """Which rejected rows of one recovery group were rejected in a lock-out: bool, shape of ``status``.

    ``status`` (..., m): the group's row statuses (:data:`ACCEPTED`, :data:`REJECTED`, 0 not
    processed) in time order, one history per leading index; ``n`` its ``recover_after``. At
    a group's ``n``-th consecutive rejection the recovery acts (:func:`after_test`): it
    re-admits that row, so a lock-out it ends is a run of ``n - 1`` rejected rows, or excludes
    the group, whose run then goes on. A lock-out row is a rejected row of a run of at least
    ``max(n - 1, 1)`` consecutive rejections of the group's processed rows (unprocessed
    rows, e.g. dropouts, neither extend nor break a run, as in :func:`after_test`); the others
    are the gate's own rejections, a fault's or a false alarm's. On rows whose ``nu^2 / S``
    is ``chi2(1)`` a chance run of ``n - 1`` has probability about ``q^(n - 1)`` per row
    (``q`` the rejection probability: 5e-16 for 1 % outliers at ``p_false = 0.01`` and
    ``n = 10``), so the split tells the chi-square test's rate apart from the rows the
    lock-outs cost. ``n`` 0 (no recovery): no row.
    """
    status = np.asarray(status)
    out = np.zeros(status.shape, bool)
    if n <= 0:
        return out
    least = max(int(n) - 1, 1)
    flat, res = status.reshape(-1, status.shape[-1]), out.reshape(-1, status.shape[-1])
    for h in range(flat.shape[0]):
        done = np.flatnonzero(flat[h] != 0)
        rej = flat[h, done] == REJECTED
        edges = np.flatnonzero(np.diff(np.r_[0, rej.astype(np.int8), 0]))
        for a, b in zip(edges[::2], edges[1::2]):  # runs [a, b) of rejections
            if b - a >= least:
                res[h, done[a:b]] = True
    return out


@njit(cache=True, inline="always")
def rejects(res, thr, P, hn, idx, val, R, PhT, live):
    """Whether the gate rejects a row of innovation ``res``: ``res^2 > thr (h P h^T + R)``.

    ``P h^T`` is left in ``PhT`` (the update that follows recomputes it).
    """
    _kalman.p_h(P, hn, idx, val, live, PhT)
    s = _kalman.row_dot(hn, _kalman.nav_width(hn), idx, val, PhT, R)
    return res * res > thr * s


def recover_after(n):
    """The lock-out recovery's ``recover_after`` checked: an integer >= 0 (0: no recovery)."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"gate: recover_after must be an integer >= 0, got {n!r}")
    return int(n)


def recovery_book(n_groups):
    """``(5, n_groups)`` int64 book of the lock-out recovery, one column per recovery group (a
    source's or sensor's rows of one measurement type): the consecutive rejections, the rows
    left of the re-admission window, the validated flag, the consecutive passes and the
    exclusion flag (module docstring)."""
    return np.zeros((_OUT + 1, max(int(n_groups), 1)), np.int64)


@njit(cache=True, inline="always")
def admit(g, book):
    """How a row of group ``g`` is met: 0 excluded (skipped), 1 in its re-admission window
    (updated untested), 2 tested by the gate."""
    if book[_OUT, g]:
        return _EXCLUDED
    if book[_WINDOW, g] > 0:
        book[_WINDOW, g] -= 1
        return _FREE
    return _TEST


@njit(cache=True, inline="always")
def after_test(g, rejected, book, n, window):
    """The recovery's action after the gate's test of a row of group ``g`` (module docstring):
    0 accept, 1 reject, 2 re-admit the group alone, 3 re-admit it with the whole filter
    suspect. At the ``n``-th consecutive rejection: no other group has passed its last ``n``
    rows (every source failing together) -> 3; others pass and the group was validated
    (``REVALIDATE n`` consecutive passes once) -> excluded for the rest of the run (its fault,
    FDE); others pass and it never was -> 2 (the filter's knowledge of what only it observes
    is the suspect). A re-admitted row is updated, and the group's next ``window`` rows
    untested. ``n`` 0: no recovery, the plain gate."""
    if not rejected:
        book[_RUN, g] = 0
        book[_PASSES, g] += 1
        if book[_PASSES, g] >= REVALIDATE * n:
            book[_VALIDATED, g] = 1
        return _ACCEPT
    book[_PASSES, g] = 0
    book[_RUN, g] += 1
    if n == 0 or book[_RUN, g] < n:
        return _REJECT
    book[_RUN, g] = 0
    others = False
    for h in range(book.shape[1]):
        if h != g and book[_PASSES, h] >= n:
            others = True
    if not others:
        book[_WINDOW, g] = window
        return _READMIT_ALL
    if book[_VALIDATED, g] == 0:
        book[_WINDOW, g] = window
        return _READMIT
    book[_OUT, g] = 1
    return _REJECT


@njit(cache=True, inline="always")
def inflate(P, res, hn, idx, val, R, PhT, live, whole):
    """Inflate ``P`` so that the re-admitted row's ``nu^2 / S`` is 1 (module docstring): with
    ``whole``, ``P <- lam P``, ``lam = nu^2 / (h P h^T + R)``; otherwise the rank-one
    ``P <- P + a (P h^T)(P h^T)^T``, ``a = (nu^2 - R - h P h^T) / (h P h^T)^2``, only along
    what the row observes. Nothing if ``nu^2 <= S``."""
    _kalman.p_h(P, hn, idx, val, live, PhT)
    hph = _kalman.row_dot(hn, _kalman.nav_width(hn), idx, val, PhT, 0.0)
    nu2 = res * res
    if nu2 <= hph + R or hph <= 0.0:
        return
    if whole:
        lam = nu2 / (hph + R)
        for aa in range(live.shape[0]):
            for bb in range(live.shape[0]):
                P[live[aa], live[bb]] *= lam
        return
    al = (nu2 - R - hph) / (hph * hph)
    for aa in range(live.shape[0]):
        for bb in range(live.shape[0]):
            P[live[aa], live[bb]] += al * PhT[live[aa]] * PhT[live[bb]]

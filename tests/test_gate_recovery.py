"""The innovation gate's lock-out recovery (``gate.recover_after``; :mod:`lunarnav.aiding.filter.gate`).

The case of ``tests/test_aiding_faults.py``: a 30-min circle, the paper's IMU, six two-way
ranging sources 6,000 km away (1 m every 10 s, no bias), so ``nu^2 / S ~ chi2(1)`` on every
clean row. The recovery counts a group's (a source's rows of one type) consecutive
rejections; at ``recover_after`` of them it re-admits the group (the extended filter's
covariance inflated to the row's ``nu^2 / S``: along the row when the others pass, whole when
none does) or, if the group had been validated and the others pass, excludes it (FDE).
Statistics are checked against binomial and chi-square bands.
"""

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

from lunarnav.aiding.filter import covariance
from lunarnav.aiding.filter import gate as G
from lunarnav.aiding.models import faults as F
from lunarnav.aiding.montecarlo import runner as mc_
from lunarnav.core.constants import MILLI_G

sys.path.insert(0, str(Path(__file__).parent))
from test_aiding_faults import N_HIST, PAPER, STEP_T0, _binomial_band, _case, _links, _mc, _sigma  # noqa: E402

N = 10  # recover_after


def test_the_recovery_book_follows_its_rules():
    # two groups; group 1 passes throughout (so "the others pass" for group 0 once it has n passes)
    n = 3
    book = G.recovery_book(2)
    for _ in range(n):
        assert G.after_test(1, False, book, n, 0) == 0
    # group 0 never validated: its n-th consecutive rejection re-admits it alone
    assert [G.after_test(0, True, book, n, 0) for _ in range(n)] == [1, 1, 2]
    # validated after REVALIDATE n passes: its next lock-out, the others passing, excludes it
    for _ in range(G.REVALIDATE * n):
        assert G.after_test(0, False, book, n, 0) == 0
    assert [G.after_test(0, True, book, n, 0) for _ in range(n)] == [1, 1, 1]
    assert G.admit(0, book) == 0 and G.admit(1, book) == 2
    # every group failing together: the whole filter re-admitted, whatever the validation
    book = G.recovery_book(2)
    for _ in range(G.REVALIDATE * n):
        G.after_test(0, False, book, n, 0)
    G.after_test(1, True, book, n, 0)
    assert [G.after_test(0, True, book, n, 2) for _ in range(n)] == [1, 1, 3]
    assert [G.admit(0, book) for _ in range(3)] == [1, 1, 2]  # its window of 2 untested rows
    # n = 0: the plain gate
    book = G.recovery_book(1)
    assert {G.after_test(0, True, book, 0, 0) for _ in range(50)} == {1}
    with pytest.raises(ValueError, match="recover_after"):
        G.recover_after(-1)


@pytest.mark.parametrize("gains", ["own", "covariance"])
def test_a_recovery_that_never_triggers_changes_nothing_bit_for_bit(gains):
    faults = [F.Fault("outlier", "relay2", rate=0.05, size=30.0)]
    plain = _mc(gains, n=4, gate=0.01, faults=faults)
    idle = _mc(gains, n=4, gate=0.01, faults=faults, recover_after=100000)
    np.testing.assert_array_equal(plain.position_error, idle.position_error)
    np.testing.assert_array_equal(plain.gate_rejected, idle.gate_rejected)
    # and without the gate the key is inert
    off = _mc(gains, n=4, faults=faults)
    np.testing.assert_array_equal(
        off.position_error, _mc(gains, n=4, faults=faults, recover_after=N).position_error
    )


def test_outliers_at_one_percent_are_rejected_at_the_chi_square_rate_with_the_recovery_on():
    # 30-sigma outliers on 1 % of every source's rows: rejected with probability 1 - 1e-100,
    # clean rows at p_false; 10 consecutive rejections of one source (probability
    # q^10 ~ 1e-20 per row) never happen, so the rate is 0.01 + 0.99 p_false
    p, rate = 1e-2, 0.01
    _tr, srcs, _cov = _case()
    faults = [F.Fault("outlier", s.name, rate=rate, size=30.0) for s in srcs]
    mc = _mc(gate=p, faults=faults, recover_after=N)
    n = int(mc.gate_accepted.sum() + mc.gate_rejected.sum())
    q = rate + (1.0 - rate) * p
    lo, hi = _binomial_band(n, q)
    assert lo <= mc.gate_rejected.sum() <= hi, (mc.gate_rejected.sum() / n, q)


@pytest.mark.parametrize("gains", ["own", "covariance"])
def test_a_50_m_relay_step_is_excluded_and_the_gated_filter_stays_in_its_3_sigma(gains):
    # the step on relay1 from t0: its rows rejected, relay1 (validated long before) excluded
    # at its 10th consecutive rejection while the five others pass; the gated filter's error
    # within the 3 sigma of the analysis without relay1 after t0, its NEES in the band; the
    # ungated one takes the step
    tr, srcs, cov = _case()
    faults = [F.Fault("step", "relay1", start=STEP_T0, size=50.0)]
    gated = _mc(gains, gate=0.01, faults=faults, recover_after=N)
    plain = _mc(gains, faults=faults)
    rows_after = np.count_nonzero((cov.schedule.source == 0) & (cov.schedule.step >= STEP_T0))
    assert (gated.gate_rejected[:, 0] >= rows_after).all()  # every one after t0: excluded
    cut = dataclasses.replace(srcs[0], visible=srcs[0].visible & (tr.t <= STEP_T0))
    own = covariance.covariance(tr, PAPER, [cut, *srcs[1:]], links=_links(), decimate_s=20.0)
    after = cov.t_cov > STEP_T0
    inside = np.abs(gated.position_error[:, after, :2]) <= 3 * _sigma(own)[None, after]
    # 3 sigma per axis: 99.73 % for the extended filter, whose gains follow its own covariance
    # without relay1; the linearised filter keeps the covariance analysis' gains, which assumed
    # relay1, so its error exceeds the optimal filter's without it (measured 97.2 %)
    assert inside.mean() > (0.99 if gains == "own" else 0.95)
    if gains == "own":
        lo, hi = mc_.nees_band(N_HIST)
        mean = gated.nees[:, after].mean(axis=0)
        out = np.flatnonzero((mean < lo) | (mean > hi))
        assert out.size <= 0.05 * after.sum() + 1, cov.t_cov[after][out]  # a 95 % band's chance
    sig = _sigma(cov)
    assert (np.abs(plain.position_error[:, after, :2]) <= 3 * sig[None, after]).mean() < 0.2


def test_a_large_bias_jump_no_longer_locks_the_gated_filter_out():
    # 1 mg on the x accelerometer at 600 s: every source fails together, the plain gate locks
    # out (tests/test_aiding_faults_imu.py: 2,059 m against 12.7 m ungated); the recovery,
    # seeing no source pass, re-admits with the whole covariance inflated, and the gated filter
    # tracks the jump as the ungated one does
    _tr, _srcs, cov = _case()
    n, t0 = 10, 600.0
    big = [F.Fault("bias_jump", "accel_x", start=t0, size=1.0 * MILLI_G)]
    gated = _mc(n=n, gate=0.01, faults=big, recover_after=N)
    plain = _mc(n=n, faults=big)
    on = cov.t_cov >= t0
    e_g = np.sqrt((gated.position_error[:, on, :2] ** 2).sum(-1).mean())
    e_p = np.sqrt((plain.position_error[:, on, :2] ** 2).sum(-1).mean())
    assert e_g <= 1.1 * e_p, (e_g, e_p)
    # no source excluded: rows are accepted to the end
    last = cov.schedule.step >= cov.schedule.step.max() - 600
    assert (gated.gate_accepted.sum(0) > 0).all() and last.any()


def test_lockout_rows_are_the_runs_that_make_the_recovery_act():
    # n = 3: the recovery acts at the 3rd consecutive rejection, re-admitting that row, so a
    # lock-out is a run of 2 rejected rows; a dropout (0) inside a run neither extends nor
    # breaks it; a single rejection is the gate's own
    a, r = G.ACCEPTED, G.REJECTED
    n = 3
    row = [a, r, a, r, r, a, a, r, 0, r, a, r, a, a]
    mask = G.lockout_rows(np.array([row, row[::-1]]), n)
    want = np.zeros(len(row), bool)
    want[[3, 4, 7, 9]] = True
    np.testing.assert_array_equal(mask[0], want)
    np.testing.assert_array_equal(mask[1], want[::-1])  # one history per leading index
    # the book's own sequence: n - 1 rejections, then the re-admitted row
    book = G.recovery_book(1)
    acts = [G.after_test(0, True, book, n, 0) for _ in range(n)]
    status = np.array([r if act == 1 else a for act in acts])
    assert G.lockout_rows(status, n).sum() == n - 1
    # an excluded group's run goes on; no recovery: no lock-out
    assert G.lockout_rows(np.full(50, r), n).all()
    assert not G.lockout_rows(np.array(row), 0).any()

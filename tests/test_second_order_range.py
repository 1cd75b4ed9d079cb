"""The extended filter's second-order range rows (``montecarlo(..., range_update="second-order")``).

The modified truncated second-order filter (Gelb 1974, *Applied Optimal Estimation*, sec. 6.1):
with the range's Hessian ``H_xx = (I - u u^T) / rho`` on the position error, ``tr(H_xx P) / 2``
joins the predicted range and ``tr(H_xx P H_xx P) / 2`` the innovation variance
(:func:`lunarnav.aiding.models._observation_kernels.range_second_order`; docs/aiding.md, the
innovation gate). Checked: the default is the linear filter bit for bit; the terms against a
numerical second derivative and a sampled range; a far source barely moves (``O(sigma^2 / rho)``);
a near-field beacon under a 100-m prior no longer has its second row rejected far above the
chi-square rate.
"""

import dataclasses
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from lunarnav.aiding.filter import covariance
from lunarnav.aiding.filter import gate as G
from lunarnav.aiding.models import _observation_kernels as K
from lunarnav.aiding.models import faults as F
from lunarnav.aiding.models import measurements as M
from lunarnav.aiding.montecarlo import runner as mc_
from lunarnav.core import tracks
from lunarnav.core.constants import DEG

sys.path.insert(0, str(Path(__file__).parent))
from test_aiding_faults import PAPER, _case, _mc  # noqa: E402
from test_aiding_gains import _distant_source  # noqa: E402

P_FALSE = 0.01


def _random_covariance(rng, scale):
    A = rng.normal(0.0, scale, (3, 3))
    return A @ A.T + scale**2 * np.eye(3)


def test_the_terms_are_the_range_hessian_against_the_covariance():
    rng = np.random.default_rng(5)
    r = np.array([1.7e6, 2.0e4, -3.0e3])
    rs = r + np.array([600.0, -700.0, 120.0])
    P = _random_covariance(rng, 60.0)
    b, c = K.range_second_order(r, rs, P)
    # the Hessian by central differences of the range itself (range_value)
    no_h = np.empty(0)
    z3 = np.zeros(3)
    I3 = np.eye(3)

    def rho(x):
        return K.range_value(x, z3, I3, rs, z3, no_h)

    d = 1.0  # m: the truncation O(d^2 / rho^3) ~ 1e-9 of 1/rho
    H = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            ei, ej = d * I3[i], d * I3[j]
            pp, pm, mp, mm = rho(r + ei + ej), rho(r + ei - ej), rho(r - ei + ej), rho(r - ei - ej)
            H[i, j] = (pp - pm - mp + mm) / (4 * d * d)
    assert b == pytest.approx(0.5 * np.trace(H @ P), rel=1e-5)
    assert c == pytest.approx(0.5 * np.trace(H @ P @ H @ P), rel=1e-5)
    # and what they stand for: the mean and variance of rho(r - dr), dr ~ N(0, P), beyond the
    # linear row (u^T P u its first-order variance); to second order, so within the sample's
    # error plus the third-order terms O(sigma^3 / rho^2) of the mean
    n = 400_000
    dr = rng.multivariate_normal(np.zeros(3), P, n)
    s = rs[None, :] - (r[None, :] - dr)
    samp = np.linalg.norm(s, axis=1) - rho(r)
    u = (rs - r) / rho(r)
    sig = np.sqrt(np.trace(P))
    assert samp.mean() == pytest.approx(b, abs=4 * samp.std() / np.sqrt(n) + 3 * sig**3 / rho(r) ** 2)
    assert samp.var() == pytest.approx(u @ P @ u + c, rel=0.02)


def test_the_default_is_the_linear_filter_bit_for_bit():
    base = _mc(n=3, gate=P_FALSE)
    lin = _mc(n=3, gate=P_FALSE, range_update="linear")
    for f in ("position_error", "velocity_error", "attitude_error", "nees", "gyro_bias_estimate"):
        np.testing.assert_array_equal(getattr(base, f), getattr(lin, f), err_msg=f)
    np.testing.assert_array_equal(base.gate_rejected, lin.gate_rejected)
    with pytest.raises(ValueError, match="range_update"):
        _mc(n=1, range_update="quadratic")
    with pytest.raises(ValueError, match="range_update"):
        _mc("covariance", n=1, range_update="second-order")


def test_far_sources_move_by_their_predicted_order_sigma_squared_over_rho():
    # six 6,000-km sources: the second-order row differs from the linear one by the range's
    # second-order terms, tr(M P_rr) / 2 rho and (the expansion about the epoch's estimate x)
    # |x_perp|^2 / 2 rho, x no larger than the navigation error: ~1e-6 m here. The filter's
    # response to range offsets of that size on every row is of their order (a common shift
    # of the ranges, times the DOP), so the solutions agree to O(sigma^2 / rho)
    tr, srcs, cov = _case()
    lin = _mc(n=3)
    sec = _mc(n=3, range_update="second-order")
    rho = min(np.min(np.linalg.norm(s.r_i - tr.r_i, axis=1)) for s in srcs)
    e2 = np.max(np.sum(lin.position_error**2, axis=-1))
    b_max = (np.max(np.trace(cov.P[:, :3, :3], axis1=1, axis2=2)) + e2) / (2 * rho)
    diff = np.abs(sec.position_error - lin.position_error)
    assert diff.max() > 0.0  # the term acts
    assert diff.max() < 20.0 * b_max, (diff.max(), b_max)


@lru_cache(maxsize=1)
def _near_field():
    """A parked rover, a beacon 1 km north on the ground and four far sources east and west
    (their lines of sight without a north part: only the beacon sees the north error), all
    ranging at 1 m every 10 s, the beacon's rows first in each epoch; 100-m position prior."""
    tr = tracks.make_track(tracks.preset("static", duration=300.0), tracks.time_grid(300.0, 1.0))
    srcs = [_distant_source(tr, 1.0e3, 0.0, 0.0, "beacon")]
    srcs += [
        _distant_source(tr, 6.0e6, a * DEG, e * DEG, f"relay{i + 1}")
        for i, (a, e) in enumerate(((90, 20), (270, 35), (90, 60), (270, 75)))
    ]
    links = dict(M.DEFAULT_LINKS)
    links["earth"] = dataclasses.replace(links["earth"], range_rate_sigma=0.0, bias_sigma=0.0, interval=10.0)
    cov = covariance.covariance(tr, PAPER, srcs, links=links, initial_position_sigma=100.0, decimate_s=20.0)
    return tr, srcs, cov


def _second_row_rejections(range_update, n_hist):
    tr, srcs, cov = _near_field()
    seen, plain = [], mc_._run_history

    def spy(run, dth, dvm, z, *args):  # each history's row statuses, as the filter leaves them
        out = plain(run, dth, dvm, z, *args)
        seen.append(np.array(args[-1]))
        return out

    mc_._run_history = spy
    try:
        mc_.montecarlo(
            cov, tr, PAPER, srcs, 11, np.arange(n_hist), initial_position_sigma=100.0, n_threads=1,
            gate=P_FALSE, range_update=range_update,
        )  # fmt: skip
    finally:
        mc_._run_history = plain
    rows = np.flatnonzero(cov.schedule.source == 0)
    assert cov.schedule.step[rows[1]] > cov.schedule.step[rows[0]]
    st = np.array(seen)[:, rows[1]]
    assert (st != 0).all()
    return int(np.sum(st == G.REJECTED))


def test_a_near_field_beacon_second_row_is_rejected_near_the_chi_square_rate():
    # the linear row: the first update takes the beacon's |e_perp|^2 / 2 rho (~10 m under the
    # 100-m prior) into the north error while P says ~1 m; the relays fix e_perp, and the second
    # row sees the 10 m against S ~ 2 m^2: rejected in a large share of the histories. The
    # second-order row carries that term's variance into S: the second row's nu^2 / S is
    # chi2(1) to second order, rejected at p_false (binomial band, 4 sigma; the third-order
    # rest, O(sigma^3 / rho^2) of the mean, is ~1 % of sigma and moves the rate little)
    n = 300
    lin = _second_row_rejections("linear", n)
    sec = _second_row_rejections("second-order", n)
    band = stats.binom(n, P_FALSE)
    lo, hi = band.mean() - 4 * band.std(), band.mean() + 4 * band.std()
    assert max(lo, 0) <= sec <= hi, (sec, n, lo, hi)
    assert lin > 5 * hi, (lin, n)


def test_the_lockout_count_splits_the_recoverys_rows_from_the_chi_square_tests():
    # 30-sigma outliers on 1 % of every source's rows at p_false 0.01: a chance run of 9
    # rejections has probability ~q^9 ~ 1e-16 per row, so no lock-out row at all, while the
    # gate rejects ~2 %; a 50-m step on relay1 from 600 s: every row after it rejected, runs far
    # longer than 9, so nearly all of relay1's rejections are lock-out rows (the false alarms
    # before the step, ~1 % of its 60 rows, are not)
    _tr, srcs, cov = _case()
    out = _mc(
        n=10,
        gate=P_FALSE,
        recover_after=10,
        faults=[F.Fault("outlier", s.name, rate=0.01, size=30.0) for s in srcs],
    )
    assert out.gate_rejected.sum() > 0 and out.gate_lockout.sum() == 0
    step = _mc(
        n=10, gate=P_FALSE, recover_after=10, faults=[F.Fault("step", "relay1", start=600.0, size=50.0)]
    )
    r1 = step.gate_groups.index("relay1")
    share = step.gate_lockout[:, r1].sum() / step.gate_rejected[:, r1].sum()
    assert share > 0.95, share
    plain = _mc(n=2, gate=P_FALSE, faults=[F.Fault("step", "relay1", start=600.0, size=50.0)])
    assert plain.gate_lockout.sum() == 0  # no recovery: no lock-out to count

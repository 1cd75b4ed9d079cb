"""Aided error-state filter: IMU-only limit, line-of-sight physics, Earth geometry, MC consistency."""

import dataclasses
import threading

import numpy as np
import pytest
from scipy.stats import chi2

from lunarnav.aiding import montecarlo
from lunarnav.aiding.filter import consistency, covariance
from lunarnav.aiding.models import measurements as M
from lunarnav.aiding.models import sources as S
from lunarnav.aiding.montecarlo import runner as mc_
from lunarnav.core import imu, lincov, strapdown, tracks
from lunarnav.core.constants import DEG, HOUR

PAPER = imu.resolve_imu("paper-best-case")


def _track(kind="circle", duration=3600.0, **kw):
    return tracks.make_track(tracks.preset(kind, duration=duration, **kw), tracks.time_grid(duration, 1.0))


def _links(**kw):
    base = dict(M.DEFAULT_LINKS)
    for kind, over in kw.items():
        base[kind] = dataclasses.replace(base[kind], **over)
    return base


@pytest.mark.parametrize("gm", [False, True])
def test_no_measurements_equals_imu_only_lincov(gm):
    tr = _track("circle", 3600.0)
    model = PAPER
    if gm:
        model = dataclasses.replace(
            PAPER,
            gyro_bias_instability=0.003 * DEG / HOUR,
            gyro_bias_tau=1800.0,
            accel_bias_instability=1e-5 * 9.80665,
            accel_bias_tau=900.0,
            accel_vrw=1e-4,
        )
    lc = lincov.covariance(tr, model)
    ac = covariance.covariance(tr, model, sources=())
    np.testing.assert_allclose(ac.position_sigma[:, :2], lc.position_sigma[:, :2], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ac.position_sigma[:, 2], lc.position_sigma[:, 2], atol=1e-4)
    np.testing.assert_allclose(ac.velocity_sigma, lc.velocity_sigma, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ac.attitude_sigma, lc.attitude_sigma, rtol=1e-9, atol=1e-15)
    n = lc.P.shape[1]
    np.testing.assert_allclose(ac.P[:, :n, :n], lc.P, rtol=1e-9, atol=1e-9 * np.abs(lc.P).max())


def _single_update(tr, src, vertical, sigma0=100.0, links=None):
    links = links or _links(beacon=dict(range_sigma=1e-6, bias_sigma=0.0, interval=tr.t[-1] + 1))
    ac = covariance.covariance(
        tr, PAPER, [src], links=links, vertical=vertical, initial_position_sigma=sigma0
    )
    return ac.P[0, 0:3, 0:3], ac


def test_perfect_range_collapses_line_of_sight_only():
    tr = _track("static", 10.0)
    r0 = tr.r_i[0]
    u = np.array([0.3, -0.5, 0.81])
    u /= np.linalg.norm(u)
    src = M.Source(
        "b",
        "beacon",
        np.tile(r0 + 1500.0 * u, (tr.t.size, 1)),
        np.zeros((tr.t.size, 3)),
        np.ones(tr.t.size, bool),
    )
    P, _ = _single_update(tr, src, "free")
    assert u @ P @ u == pytest.approx(1.0 / (1e12 + 1e-4), rel=1e-3)  # 1/sigma^2 + 1/100^2
    # any direction perpendicular to the line of sight keeps its 100 m, and no correlation appears
    a = np.cross(u, [0, 0, 1.0])
    a /= np.linalg.norm(a)
    b = np.cross(u, a)
    for w in (a, b):
        assert w @ P @ w == pytest.approx(100.0**2, rel=1e-12)
    assert a @ P @ b == pytest.approx(0.0, abs=1e-8)


def _enu_sigma(ac, k=0):
    C = ac.C_ni[k]
    P = C @ ac.P[k, 0:3, 0:3] @ C.T
    return P


def test_earth_at_zenith_constrains_height_not_horizontal():
    """The paper's site (0 N, 0 E) with the Earth at the sub-Earth point (0, 0): the zenith."""
    tr = _track("static", 10.0)
    earth = S.earth_source(tr)
    links = _links(earth=dict(range_sigma=1.0, bias_sigma=0.0, range_rate_sigma=0.0))
    ac = covariance.covariance(tr, PAPER, [earth], links=links, vertical="free", initial_position_sigma=100.0)
    P = _enu_sigma(ac)
    assert np.sqrt(P[2, 2]) == pytest.approx(1.0 / np.sqrt(1 + 1e-4), rel=1e-6)  # 1/sigma^2 + 1/100^2
    assert np.sqrt(P[0, 0]) == pytest.approx(100.0, rel=1e-9)
    assert np.sqrt(P[1, 1]) == pytest.approx(100.0, rel=1e-9)


def test_earth_on_horizon_constrains_direction_to_earth():
    """South pole (89.5 S, 0 E): the Earth is on the northern horizon (azimuth 0 along lon 0)."""
    tr = _track("static", 3600.0, center_lat=-89.5 * DEG)
    earth = S.earth_source(tr)
    el = M.elevation(tr.r_i[0], earth.r_i[0])
    assert abs(el) < 1.0 * DEG
    earth = dataclasses.replace(earth, visible=np.ones(tr.t.size, bool))
    links = _links(earth=dict(range_sigma=1.0, bias_sigma=0.0, range_rate_sigma=0.0, elevation_mask=-5 * DEG))
    ac = covariance.covariance(
        tr, PAPER, [earth], links=links, vertical="surface", initial_position_sigma=100.0
    )
    P = _enu_sigma(ac)
    # north (towards the Earth): 1 m / cos(el) combined with the prior; east untouched
    assert np.sqrt(P[1, 1]) == pytest.approx(1.0 / np.sqrt(np.cos(el) ** 2 + 1e-4), rel=1e-4)
    assert np.sqrt(P[0, 0]) == pytest.approx(100.0, rel=1e-9)
    # over the hour the cross-range (east) error grows with the IMU, the range direction stays at metres
    lc = lincov.covariance(tr, PAPER)
    assert ac.position_sigma[-1, 1] < 2.0
    assert ac.position_sigma[-1, 0] > np.hypot(100.0, lc.position_sigma[-1, 0]) * 0.5
    assert ac.position_sigma[-1, 0] > 50 * ac.position_sigma[-1, 1]


def test_far_side_sees_no_earth():
    tr = _track("static", 600.0, center_lon=180 * DEG)
    assert not S.earth_source(tr).visible.any()


def _mc_case(duration=1200.0, **relay):
    tr = _track("circle", duration)
    srcs = S.relay_sources(tr, S.relay_constellation(8)) + [S.beacon_source(tr, 0.45 * DEG, 0.0)]
    srcs = [s for s in srcs if s.visible.any()]
    links = _links(beacon=dict(interval=10.0), **({"relay": relay} if relay else {}))
    cov = covariance.covariance(
        tr, PAPER, srcs, links=links, initial_position_sigma=30.0, store_gains=True, decimate_s=20.0
    )
    return tr, srcs, links, cov


def test_monte_carlo_agrees_with_covariance():
    tr, srcs, links, cov = _mc_case()
    n = 100
    mc = mc_.montecarlo(cov, tr, PAPER, srcs, 11, np.arange(n), initial_position_sigma=30.0)
    lo, hi = mc_.nees_band(n)
    mean = np.nanmean(mc.nees[:, 1:], axis=0)
    inside = (mean >= lo) & (mean <= hi)
    assert inside.mean() >= 0.8, mean
    # errors against the filter's 3-sigma: about 99.7 % inside
    sig = np.stack(
        [
            np.sqrt(
                np.einsum(
                    "ij,njk,ik->ni",
                    np.eye(3)[a : a + 1],
                    cov.C_ni @ cov.P[:, :3, :3] @ np.swapaxes(cov.C_ni, 1, 2),
                    np.eye(3)[a : a + 1],
                )[:, 0]
            )
            for a in range(2)
        ],
        -1,
    )
    frac = (np.abs(mc.position_error[:, 1:, :2]) <= 3 * sig[None, 1:]).mean()
    assert frac > 0.99
    # sample std of east and north against the filter sigma (relative s.e. 1/sqrt(2(n-1)) = 7 %)
    ratio = mc.position_error[:, 1:, :2].std(axis=0) / sig[1:]
    assert 0.8 < np.median(ratio) < 1.2


def test_monte_carlo_is_batch_independent():
    tr, srcs, links, cov = _mc_case(300.0)
    a = mc_.montecarlo(cov, tr, PAPER, srcs, 5, [3, 4], initial_position_sigma=30.0, n_threads=1)
    b = mc_.montecarlo(
        cov, tr, PAPER, srcs, 5, np.arange(6), initial_position_sigma=30.0, block=4, n_threads=2
    )
    np.testing.assert_array_equal(a.position_error, b.position_error[3:5])


class _Counter:
    """A thread-safe fake progress callback (``add`` as :class:`lunarnav.study.progress.Progress`)."""

    def __init__(self):
        self.done, self.calls, self._lock = 0, 0, threading.Lock()

    def add(self, n=1):
        with self._lock:
            self.done += n
            self.calls += 1


def test_monte_carlo_streams_the_imu_data_and_reports_each_filter_run():
    tr, srcs, links, cov = _mc_case(300.0)
    drawn = []

    def inc(hs):  # the default draws, recording how many histories exist at once
        drawn.append(len(hs))
        return mc_._sample_increments(tr, PAPER, 5, hs)

    count = _Counter()
    b = mc_.montecarlo(
        cov,
        tr,
        PAPER,
        srcs,
        5,
        np.arange(7),
        initial_position_sigma=30.0,
        increments=inc,
        n_threads=2,
        block=3,
        progress=count,
    )
    # never more than `block` histories of increments per draw, every history drawn once
    assert max(drawn) <= 3 and sum(drawn) == 7
    # one report per history's filter run
    assert count.done == count.calls == 7
    # streaming changes nothing: one history alone (its own draw) gives the same bits
    a = mc_.montecarlo(cov, tr, PAPER, srcs, 5, [6], initial_position_sigma=30.0, n_threads=1)
    np.testing.assert_array_equal(a.position_error[0], b.position_error[6])
    np.testing.assert_array_equal(a.velocity_error[0], b.velocity_error[6])


def test_bad_interval_is_one_line():
    tr = _track("static", 10.0)
    with pytest.raises(ValueError, match="interval_s"):
        covariance.covariance(tr, PAPER, [S.earth_source(tr)], links=_links(earth=dict(interval=1.5)))


@pytest.mark.parametrize("band", [mc_.nees_band, consistency.nees_band, montecarlo.nees_band])
@pytest.mark.parametrize("n_hist, dof", [(1, 2), (100, 2), (100, 3), (20, 1)])
def test_nees_band_is_the_chi_square_quantiles_of_scipy_stats(band, n_hist, dof):
    lo, hi = band(n_hist, dof)
    n = n_hist * dof
    assert lo == pytest.approx(chi2.ppf(0.025, n) / n_hist, rel=1e-12)
    assert hi == pytest.approx(chi2.ppf(0.975, n) / n_hist, rel=1e-12)


@pytest.mark.parametrize("dof", [1, 2, 9, 99])
def test_chi2_quantile_is_scipy_stats_chi2_ppf(dof):
    """The reports' band of a Monte Carlo std (report.markdown) took scipy.stats' ppf before."""
    for q in (0.025, 0.5, 0.975):
        assert consistency.chi2_quantile(q, dof) == pytest.approx(chi2.ppf(q, dof), rel=1e-14)


def test_observables_are_the_truth_measurement_plus_their_error_parts():
    tr, srcs, links, cov = _mc_case(300.0, bias_model="constant", bias_sigma=10.0)
    mc = mc_.montecarlo(cov, tr, PAPER, srcs, 7, [2], keep_observables=True)
    obs = mc.observables[0]
    np.testing.assert_array_equal(obs.value, mc_.observables(cov, tr, PAPER, srcs, 7, 2).value)
    # the geometric part, recomputed here from the source and truth positions
    rs = np.array([srcs[j].r_i[k] for j, k in zip(obs.source, obs.step)])
    vs = np.array([srcs[j].v_i[k] for j, k in zip(obs.source, obs.step)])
    d = rs - tr.r_i[obs.step]
    rho = np.linalg.norm(d, axis=1)
    rate = np.sum(d * (vs - tr.v_i[obs.step]), axis=1) / rho
    is_rate = np.isin(obs.mtype, [M.TYPE_CODES["range_rate"], M.TYPE_CODES["pseudorange_rate"]])
    geometric = np.where(is_rate, rate, rho)
    np.testing.assert_allclose(
        obs.value - obs.noise - obs.source_error - obs.clock_error, geometric, atol=1e-6
    )
    np.testing.assert_array_equal(obs.t, tr.t[obs.step])
    # one rover clock: every pseudorange of an epoch carries the same clock bias
    pr = obs.mtype == M.TYPE_CODES["pseudorange"]
    for k in np.unique(obs.step[pr])[:20]:
        assert np.ptp(obs.clock_error[pr & (obs.step == k)]) == 0.0
    # a random-constant range bias per satellite: one value per source on its ranges
    for j in np.unique(obs.source[pr]):
        assert np.ptp(obs.source_error[pr & (obs.source == j)]) == 0.0
    # white noise at the filter's sigma (m ~ 2000 rows: the normalised std within 5 %)
    assert np.std(obs.noise / obs.sigma) == pytest.approx(1.0, abs=0.05)


def test_filter_on_exported_imu_and_observables_reproduces_the_monte_carlo_bit_for_bit():
    tr, srcs, links, cov = _mc_case(300.0)
    hs = [4, 9]
    mc = mc_.montecarlo(cov, tr, PAPER, srcs, 5, hs, initial_position_sigma=30.0, keep_observables=True)
    errors = imu.sample_errors(PAPER, 5, hs)
    noise = imu.sample_noise(PAPER, 5, hs, tr.t.size - 1, tr.dt, errors=errors)
    dth, dvm = imu.corrupt(tr.dtheta_b, tr.dv_b, errors, noise, tr.dt)
    C0 = strapdown.initial_attitude(tr, errors)
    for i in range(len(hs)):
        sol = mc_.filter_history(cov, tr, PAPER, srcs, dth[i], dvm[i], mc.observables[i], C0[i])
        np.testing.assert_array_equal(sol.position_error, mc.position_error[i])
        np.testing.assert_array_equal(sol.velocity_error, mc.velocity_error[i])
    assert np.abs(mc.position_error).max() > 0.0


def _prior_case(duration=600.0):
    tr = _track("circle", duration)
    srcs = [s for s in S.relay_sources(tr, S.relay_constellation(8)) if s.visible.any()]
    kw = dict(
        initial_position_sigma=30.0,
        initial_velocity_sigma=0.05,
        initial_attitude_sigma=0.1 * DEG,
        initial_heading_sigma=1.0 * DEG,
    )
    cov = covariance.covariance(tr, PAPER, srcs, decimate_s=20.0, **kw)
    return tr, srcs, cov


def test_initial_attitude_and_heading_priors_enter_the_filter_covariance():
    tr, srcs, cov = _prior_case(60.0)
    u = tr.r_i[0] / np.linalg.norm(tr.r_i[0])
    e = np.cross(u, [0.0, 0.0, 1.0])
    e /= np.linalg.norm(e)
    Ppsi = cov.P0[6:9, 6:9]
    assert u @ Ppsi @ u == pytest.approx(PAPER.initial_attitude**2 + (1.0 * DEG) ** 2, rel=1e-12)
    assert e @ Ppsi @ e == pytest.approx(PAPER.initial_attitude**2 + (0.1 * DEG) ** 2, rel=1e-12)
    assert u @ cov.P0[3:6, 3:6] @ u == pytest.approx(0.0, abs=1e-18)  # surface mode: horizontal only
    assert e @ cov.P0[3:6, 3:6] @ e == pytest.approx(0.05**2, rel=1e-12)


def test_zero_priors_draw_nothing_and_nonzero_priors_are_sampled_from_their_own_streams():
    tr, srcs, _links_, cov0 = _mc_case(120.0)
    obs = mc_.observables(cov0, tr, PAPER, srcs, 3, 1)
    np.testing.assert_array_equal(obs.initial_velocity, tr.v_i[0])
    np.testing.assert_array_equal(obs.initial_attitude_error, np.zeros(3))
    tr, srcs, cov = _prior_case(120.0)
    draws = np.stack([mc_.observables(cov, tr, PAPER, srcs, 3, h).initial_attitude_error for h in range(400)])
    u = tr.r_i[0] / np.linalg.norm(tr.r_i[0])
    # heading part about the local up at its 1-sigma (s.e. of a std over 400: 3.5 %)
    assert np.std(draws @ u) == pytest.approx(1.0 * DEG, rel=4 * 0.035)
    # the position stream is the one of a zero-attitude-prior run (own streams per quantity)
    a = mc_.observables(cov, tr, PAPER, srcs, 3, 5).initial_position
    b = mc_.observables(
        covariance.covariance(tr, PAPER, srcs, initial_position_sigma=30.0), tr, PAPER, srcs, 3, 5
    )
    np.testing.assert_array_equal(a, b.initial_position)


def test_monte_carlo_with_initial_velocity_attitude_and_heading_priors_is_consistent():
    tr, srcs, cov = _prior_case(600.0)
    n = 100
    mc = mc_.montecarlo(cov, tr, PAPER, srcs, 21, np.arange(n), keep_observables=True)
    lo, hi = mc_.nees_band(n)
    # the mean NEES of the 100 histories, averaged over the run (its epochs are strongly
    # correlated, so one set of histories sits high or low as a whole): inside the band
    mean = np.nanmean(mc.nees[:, 1:], axis=0)
    assert lo <= mean.mean() <= hi, mean
    # and the external filter still reproduces a history bit for bit
    errors = imu.sample_errors(PAPER, 21, [7])
    noise = imu.sample_noise(PAPER, 21, [7], tr.t.size - 1, tr.dt, errors=errors)
    dth, dvm = imu.corrupt(tr.dtheta_b, tr.dv_b, errors, noise, tr.dt)
    C0 = strapdown.initial_attitude(tr, errors)
    sol = mc_.filter_history(cov, tr, PAPER, srcs, dth[0], dvm[0], mc.observables[7], C0[0])
    np.testing.assert_array_equal(sol.position_error, mc.position_error[7])

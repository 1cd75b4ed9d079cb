"""Measurement faults in the Monte Carlo's truth and the filters' chi-square innovation gate.

The case: a 30-min circle at 1 Hz with the paper's IMU, known start, and six two-way ranging
sources fixed 6,000 km away in well-spread directions (1 m range noise every 10 s, no bias),
so the filter's model holds exactly and ``nu^2 / S ~ chi2(1)`` on every clean row. Faults live
in the truth only (:mod:`lunarnav.aiding.models.faults`); the gate
(:mod:`lunarnav.aiding.filter.gate`) rejects ``nu^2 / S > chi2.ppf(1 - p_false, 1)``.
Statistics are checked against binomial bands (4 sigma).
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
from lunarnav.aiding.models import faults as F
from lunarnav.aiding.models import measurements as M
from lunarnav.aiding.models import rover as R
from lunarnav.aiding.montecarlo import runner as mc_
from lunarnav.aiding.montecarlo.measurement_errors import measurement_errors
from lunarnav.core import imu, tracks
from lunarnav.core.constants import DEG

sys.path.insert(0, str(Path(__file__).parent))
from test_aiding_gains import _distant_source  # noqa: E402
from test_rover_montecarlo import _cf_report  # noqa: E402

PAPER = imu.resolve_imu("paper-best-case")
DIRECTIONS = ((0, 30), (90, 45), (180, 60), (270, 35), (45, 70), (225, 20))  # azimuth, elevation [deg]
N_HIST = 100
STEP_T0 = 600.0  # s


@lru_cache(maxsize=1)
def _case():
    tr = tracks.make_track(tracks.preset("circle", duration=1800.0), tracks.time_grid(1800.0, 1.0))
    srcs = [
        _distant_source(tr, 6.0e6, a * DEG, e * DEG, f"relay{i + 1}") for i, (a, e) in enumerate(DIRECTIONS)
    ]
    cov = covariance.covariance(tr, PAPER, srcs, links=_links(), store_gains=True, decimate_s=20.0)
    return tr, srcs, cov


def _links():
    """Two-way ranges of 1 m every 10 s, no bias, no range rate."""
    links = dict(M.DEFAULT_LINKS)
    links["earth"] = dataclasses.replace(links["earth"], range_rate_sigma=0.0, bias_sigma=0.0, interval=10.0)
    return links


def _mc(gains="own", n=N_HIST, **kw):
    tr, srcs, cov = _case()
    return mc_.montecarlo(cov, tr, PAPER, srcs, 7, np.arange(n), gains=gains, n_threads=1, **kw)


def _binomial_band(n, p, k=4.0):
    s = np.sqrt(n * p * (1.0 - p))
    return n * p - k * s, n * p + k * s


def test_threshold_is_the_chi_square_quantile():
    for p in (0.1, 0.01, 1e-3, 1e-6):
        assert G.threshold(p) == pytest.approx(stats.chi2.ppf(1.0 - p, 1), rel=1e-12)
    assert G.threshold(0.0) == 0.0
    with pytest.raises(ValueError, match="p_false"):
        G.threshold(1.0)


@pytest.mark.parametrize("gains", ["own", "covariance"])
def test_no_fault_and_a_gate_that_never_fires_change_nothing_bit_for_bit(gains):
    # a fault that never hits (rate 0) still draws from its own stream, and a gate whose
    # threshold no innovation reaches still runs its test: neither may move any other number
    base = _mc(gains, n=4)
    idle = _mc(gains, n=4, faults=[F.Fault("outlier", "relay2", rate=0.0, size=50.0)], gate=1e-300)
    for f in ("position_error", "velocity_error", "attitude_error", "nees", "gyro_bias_estimate"):
        np.testing.assert_array_equal(getattr(base, f), getattr(idle, f), err_msg=f)
    assert base.gate_groups == tuple(f"relay{i + 1}" for i in range(6))
    assert base.gate_rejected.sum() == 0 and idle.gate_rejected.sum() == 0
    np.testing.assert_array_equal(base.gate_accepted, idle.gate_accepted)
    _tr, _srcs, cov = _case()
    assert base.gate_accepted.sum() == 4 * cov.schedule.step.size  # every row processed


@pytest.mark.parametrize("gains", ["own", "covariance"])
def test_clean_rows_are_rejected_at_the_false_alarm_probability(gains):
    p = 0.01
    mc = _mc(gains, gate=p)
    n = int(mc.gate_accepted.sum() + mc.gate_rejected.sum())
    lo, hi = _binomial_band(n, p)
    assert lo <= mc.gate_rejected.sum() <= hi, (mc.gate_rejected.sum(), n * p)
    # the covariance analysis' expectation on the same rows
    _tr, _srcs, cov = _case()
    (rows, expected), *_ = G.expected_rejections(cov.schedule, p).values()
    assert rows * N_HIST == n and expected * N_HIST == pytest.approx(n * p)


def test_outliers_at_one_percent_of_rows_are_rejected_at_the_predicted_rate():
    # outliers of 30 sigma on 1 % of every source's rows: each is rejected (P(chi2(1) > 10.8)
    # at 30 sigma is 1 - 1e-100), the clean rows at p_false, so the rate is
    # 0.01 + 0.99 p_false; and the outliers leave the gated filter consistent
    p, rate = 1e-3, 0.01
    _tr, srcs, _cov = _case()
    faults = [F.Fault("outlier", s.name, rate=rate, size=30.0) for s in srcs]
    mc = _mc(gate=p, faults=faults)
    n = int(mc.gate_accepted.sum() + mc.gate_rejected.sum())
    q = rate + (1.0 - rate) * p
    lo, hi = _binomial_band(n, q)
    assert lo <= mc.gate_rejected.sum() <= hi, (mc.gate_rejected.sum() / n, q)
    lo, hi = mc_.nees_band(N_HIST)
    inside = (np.nanmean(mc.nees[:, 1:], axis=0) >= lo) & (np.nanmean(mc.nees[:, 1:], axis=0) <= hi)
    assert inside.mean() >= 0.9


def _sigma(cov):
    """The covariance analysis' east and north 1-sigma (n_dec, 2)."""
    P = cov.C_ni @ cov.P[:, :3, :3] @ np.swapaxes(cov.C_ni, 1, 2)
    return np.sqrt(np.stack([P[:, 0, 0], P[:, 1, 1]], -1))


def test_a_50_m_relay_step_is_rejected_by_the_gate_and_corrupts_the_ungated_filter():
    # a 50-m range step on relay1 from t0 = 600 s (its ephemeris broadcast wrong from then on):
    # the gated extended filter rejects the relay's rows, stays within its 3 sigma and its mean
    # NEES in the chi-square band; the ungated one takes the step into its position
    _tr, _srcs, cov = _case()
    faults = [F.Fault("step", "relay1", start=STEP_T0, size=50.0)]
    gated = _mc(gate=0.01, faults=faults)
    plain = _mc(faults=faults)
    after = cov.t_cov > STEP_T0
    # relay1's rows after t0 rejected (their count per history is the schedule's)
    rows_after = np.count_nonzero((cov.schedule.source == 0) & (cov.schedule.step >= STEP_T0))
    assert (gated.gate_rejected[:, 0] >= rows_after).all()
    # its 3 sigma: the covariance analysis without relay1 after t0 (the rows the gate refuses)
    tr, srcs, _ = _case()
    cut = dataclasses.replace(srcs[0], visible=srcs[0].visible & (tr.t <= STEP_T0))
    own = covariance.covariance(tr, PAPER, [cut, *srcs[1:]], links=_links(), decimate_s=20.0)
    frac_gated = (np.abs(gated.position_error[:, 1:, :2]) <= 3 * _sigma(own)[None, 1:]).mean()
    assert frac_gated > 0.99
    sig = _sigma(cov)
    lo, hi = mc_.nees_band(N_HIST)
    mean = np.full(after.size, np.nan)
    mean[1:] = gated.nees[:, 1:].mean(axis=0)  # the known start: no NEES at t = 0
    out = np.flatnonzero(after & ((mean < lo) | (mean > hi)))
    # the time back inside the band: the gate never lets the step in, so the gated NEES does
    # not leave it beyond the 5 % of the samples a 95 % band leaves by chance
    assert out.size <= 0.05 * after.sum() + 1, cov.t_cov[out]
    frac_plain = (np.abs(plain.position_error[:, after, :2]) <= 3 * sig[None, after]).mean()
    assert frac_plain < 0.2
    assert np.nanmean(plain.nees[:, after]) > 10 * hi


def test_a_dropout_window_removes_exactly_its_rows():
    _tr, srcs, cov = _case()
    faults = [F.Fault("dropout", s.name, start=300.0, end=600.0) for s in srcs]
    mc = _mc(n=2, faults=faults)
    t = cov.schedule.step * 1.0
    lost = np.count_nonzero((t >= 300.0) & (t < 600.0))
    assert (mc.gate_accepted.sum(axis=1) == cov.schedule.step.size - lost).all()
    obs = mc_.observables(cov, _tr, PAPER, srcs, 7, 0, faults=faults)
    assert np.count_nonzero(~obs.usable) == lost


def test_the_fault_tolerance_table_of_the_relay_step():
    # the table's numbers against the same runs as the test above: the gated error within a few
    # times the covariance analysis' horizontal sigma, the ungated one the step's size class,
    # relay1's rejection rate its share of rows after t0, the gated NEES never out of band
    from lunarnav.aiding.montecarlo import fault_tolerance as FT

    tr, srcs, cov = _case()
    f = F.Fault("step", "relay1", start=STEP_T0, size=50.0)
    tab = FT.fault_tolerance(cov, tr, PAPER, srcs, 7, np.arange(N_HIST), [f], 0.01, n_threads=1)
    sig_h = np.sqrt((_sigma(cov)[cov.t_cov >= STEP_T0] ** 2).sum(-1).mean())
    assert tab.error_gated[0] < 2 * sig_h < 0.2 * tab.error_ungated[0]
    rows = cov.schedule.source == 0
    share = np.count_nonzero(rows & (cov.schedule.step >= STEP_T0)) / np.count_nonzero(rows)
    # every faulty row rejected, the clean ones (1 - share) at p_false: a binomial band on those
    n_clean = N_HIST * rows.sum() * (1.0 - share)
    expected = share + 0.01 * (1.0 - share)
    band = 4 * np.sqrt(n_clean * 0.01 * 0.99) / (N_HIST * rows.sum())
    assert abs(tab.rejection_rate[0] - expected) <= band, (tab.rejection_rate[0], expected, band)
    assert tab.time_back_gated[0] == 0.0 and tab.time_back_ungated[0] == np.inf
    assert tab.lockout_share[0] == 0.0  # no recovery (recover_after 0): no lock-out to count


def test_zaru_and_iterated_odometer_rows_are_gated():
    # the rover's own rows through the extended filter's two special paths: ZARU rows at a 60-s
    # stop (zaru_update) and odometer rows (iterated_update, Gauss-Newton, the first iterate's
    # innovation tested). An idle gate moves no number; clean ZARU and NHC rows are rejected at
    # p_false (binomial band); 30-sigma outliers on 5 % of the ZARU rows are rejected with
    # the clean ones at p_false; 30-sigma outliers on 1 % of the odometer rows corrupt the
    # ungated filter (mean NEES out of its band) and not the gated one. The track is fast
    # (157.5 m/s): the scale factor's sigma_s v = 1.6 m/s dwarfs the 0.05-m/s noise, so a history
    # with (s / sigma_s)^2 above the threshold (p_false of them) rejects its first odometer row and
    # stays locked out until the ramp into the stop (lunarnav.aiding.filter.gate, lock-out): the
    # odometer rows of the other histories are rejected at p_false (binomial band), the locked
    # ones above their band (measured 2026-12-24: 5.2 % pooled against 19-37 %; 7.1 % overall)
    nav = imu.resolve_imu("navigation-grade")
    spec = tracks.preset("circle", duration=600.0, stop_times=(200.0,), stop_length=60.0, stop_ramp=20.0)
    tr = tracks.make_track(spec, tracks.time_grid(600.0, 1.0))
    sens = R.RoverSensors(sensors=("odometry", "nhc", "zaru"))
    cov = covariance.covariance(tr, nav, (), rover=sens, decimate_s=30.0)
    n = 40

    def run(**kw):
        return mc_.montecarlo(cov, tr, nav, (), 5, np.arange(n), n_threads=1, **kw)

    base, idle = run(), run(gate=1e-300)
    for f in ("position_error", "velocity_error", "attitude_error", "nees", "gyro_bias_estimate"):
        np.testing.assert_array_equal(getattr(base, f), getattr(idle, f), err_msg=f)
    assert base.gate_groups == ("odometry", "nhc", "zaru")
    p = 0.05
    mc = run(gate=p)
    rows = mc.gate_accepted.sum(0) + mc.gate_rejected.sum(0)
    for g in (1, 2):  # nhc, zaru
        lo, hi = _binomial_band(rows[g], p)
        k = mc.gate_rejected[:, g].sum()
        assert lo <= k <= hi, (mc.gate_groups[g], k / rows[g])
    sched = cov.schedule
    isf = sched.states.index("odometer_scale_factor")
    moving = np.flatnonzero((sched.idx[:, 0] == isf) & (np.abs(sched.val[:, 0]) > 1.0))  # moving rows
    # each history's drawn scale factor in prior sigmas, from the truth's errors (s v_bx)
    err = [measurement_errors(sched, 0, M.DEFAULT_CLOCK, 5, h, tr.dt).source[moving] for h in range(n)]
    u = np.median(np.array(err) / sched.val[moving, 0], axis=1) / sched.states.prior_sigma[isf]
    locked = u**2 > G.threshold(p)
    n_odo, k_odo = mc.gate_accepted[:, 0] + mc.gate_rejected[:, 0], mc.gate_rejected[:, 0]
    assert 0 < locked.sum() < n / 4, u
    lo, hi = _binomial_band(n_odo[~locked].sum(), p)
    assert lo <= k_odo[~locked].sum() <= hi, k_odo[~locked].sum() / n_odo[~locked].sum()
    assert np.all(k_odo[locked] > _binomial_band(n_odo[locked], p)[1]), k_odo[locked] / n_odo[locked]
    p, rate = 1e-3, 0.05
    mc = run(gate=p, faults=[F.Fault("outlier", "zaru", rate=rate, size=30.0)])
    lo, hi = _binomial_band(rows[2], rate + (1.0 - rate) * p)
    assert lo <= mc.gate_rejected[:, 2].sum() <= hi, mc.gate_rejected[:, 2].sum() / rows[2]
    odo = [F.Fault("outlier", "odometry", rate=0.01, size=30.0)]
    lo, hi = mc_.nees_band(n)
    for gate, bounds in ((1e-3, (0.9, 1.0)), (0.0, (0.0, 0.1))):
        mean = np.nanmean(run(gate=gate, faults=odo).nees[:, 1:], axis=0)
        inside = ((mean >= lo) & (mean <= hi)).mean()
        assert bounds[0] <= inside <= bounds[1], (gate, inside)


def test_fault_and_gate_keys_resolve_from_the_schema_and_bad_ones_are_one_line():
    from lunarnav.core.errors import ConfigError
    from lunarnav.study import aiding_config as acfg

    def case(**kw):
        cfg = {
            "scenarios": {"s": {"tracks": ["circle"], "duration_h": 0.1}},
            "aiding": {"cases": {"c": {"scenario": "s", **kw}}},
        }
        return acfg.resolve_cases(cfg)["c"]

    step = {"kind": "step", "target": "relay1", "start_s": 600, "size": 50}
    p = case(gate={"p_false": 0.01}, faults=[step])
    assert acfg.case_gate(p) == 0.01
    (f,) = acfg.case_faults(p)
    assert f == F.Fault("step", "relay1", start=600.0, size=50.0)  # end, rate: the schema's defaults
    bad = {
        "gate.p_false": dict(gate={"p_false": 0.7}),
        "faults[0].kind": dict(faults=[{"kind": "spike", "target": "relay1"}]),
        "faults[0].rate": dict(faults=[{"kind": "outlier", "target": "relay1", "rate": 2}]),
        "faults[0].end_s": dict(faults=[{"kind": "dropout", "target": "relay1", "start_s": 50, "end_s": 10}]),
        "faults[0]": dict(faults=[{"kind": "step", "target": "relay1", "sise": 1}]),
        "faults[0].target": dict(faults=[{"kind": "scale", "target": "relay1"}]),
    }
    for key, kw in bad.items():
        with pytest.raises(ConfigError) as exc:
            case(**kw)
        msg = str(exc.value)
        assert key in msg and "\n" not in msg, msg
    with pytest.raises(ConfigError, match="faults\\[0\\].target"):
        acfg.case_faults(case(faults=[{"kind": "step", "target": "relay9"}]), _case()[1])


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_workflow_case_with_faults_archives_the_counts_and_reports_the_table(tmp_path):
    from conftest import make_workdir, snakemake

    from lunarnav.io import netcdf
    from lunarnav.io.products.aiding_faults import FAULT_VARIABLES

    config = {
        "seed": 3,
        "epoch": "2006-05-01T00:00:00Z",
        "maxima_histories": 0,
        "scenarios": {
            "s": {"tracks": ["circle"], "duration_h": 0.25, "histories": 20, "histories_per_job": 20}
        },
        "aiding": {
            "cases": {
                "c": {
                    "scenario": "s",
                    "architectures": ["imu", "imu+all"],
                    "montecarlo": {"histories": 20, "architectures": ["imu+all"], "tracks": ["circle"]},
                    "gate": {"p_false": 0.01},
                    "faults": [
                        {"kind": "step", "target": "beacon", "start_s": 300, "size": 50},
                        {"kind": "bias_jump", "target": "gyro_z", "start_s": 450, "size": 10},
                    ],
                }
            }
        },
    }
    work = make_workdir(tmp_path, config)
    snakemake(work, "--cores", "2", "results/aiding/REPORT.md", "results/aiding/c/circle-observables.nc")
    ds = netcdf.open_product(work / "results/aiding/c/circle.nc")
    for v in FAULT_VARIABLES:
        assert v in ds and ds[v].attrs["units"] and ds[v].attrs["long_name"], v
    i = list(ds["architecture"].values).index("imu+all")
    b = list(ds["mc_source"].values).index("beacon")
    rej = ds["mc_gate_rejected"].values[i, :, b]
    assert (rej > 0).all()  # every history's gate caught the beacon's step
    # no recovery in this case: none of the rejections is a lock-out's
    assert (ds["fault_lockout_share"].values[i][np.isfinite(ds["fault_lockout_share"].values[i])] == 0).all()
    assert ds["fault_error_gated"].values[i, 0] < ds["fault_error_ungated"].values[i, 0]
    # the covariance analysis' expectation: p_false of every row type's rows
    np.testing.assert_allclose(ds["gate_expected_rejections"].values[i], 0.01 * ds["gate_rows"].values[i])
    errors, cf = _cf_report(work / "results/aiding/c/circle.nc", tmp_path)
    assert not errors and cf["high_count"] == 0 and cf["medium_count"] == 0
    text = (work / "results/aiding/REPORT.md").read_text()
    assert "### Fault tolerance" in text and "| circle | imu+all | step | beacon | 300 | 50 |" in text
    # the IMU bias jump: archived in SI (10 deg/h in rad/s), its row in the table
    assert list(ds["fault_kind"].values.astype(str)) == ["step", "bias_jump"]
    assert ds["fault_size"].values[1] == pytest.approx(10.0 * DEG / 3600.0, rel=1e-12)
    assert f"| circle | imu+all | bias_jump | gyro_z | 450 | {ds['fault_size'].values[1]:g} |" in text
    # the observables file holds what the filter got: the beacon's ranges from 300 s on carry the
    # 50-m step in their source-side part (its range bias of 0.2 m 1-sigma aside)
    obs = netcdf.open_product(work / "results/aiding/c/circle-observables.nc", decode_times=False)
    on = (obs["range_source"].values.astype(str) == "beacon") & (
        obs["range_architecture"].values.astype(str) == "imu+all"
    )
    t = obs["range_time"].values
    err = obs["range_source_error"].values[:, on]
    assert np.all(np.abs(err[:, t[on] >= 300] - 50.0) < 5 * 0.2)
    assert np.all(np.abs(err[:, t[on] < 300]) < 5 * 0.2)

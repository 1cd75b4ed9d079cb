"""The rover's own sensors in the closed-loop Monte Carlo (lunarnav.aiding.montecarlo):
measurement functions against the covariance analysis' rows (numerical Jacobians at the
truth), NEES in its chi-square band, a Sun heading update against the posterior sigma,
odometry against scale factor x distance, the odometer's slip bursts (truth only) and the
ZARU on the history's own gyro output against the closed-form bias posterior."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.stats import chi2

from lunarnav.aiding.filter import covariance
from lunarnav.aiding.models import _observation_kernels as K
from lunarnav.aiding.models import rover as R
from lunarnav.aiding.montecarlo import measurement_errors as me
from lunarnav.aiding.montecarlo import runner as mc_
from lunarnav.core import imu, tracks
from lunarnav.core.constants import DEG, HOUR, OMEGA_MOON
from lunarnav.core.frames import rotvec_to_dcm
from lunarnav.sky import geometry as sky

NAV = imu.resolve_imu("navigation-grade")


def _track(kind, duration, **kw):
    return tracks.make_track(tracks.preset(kind, duration=duration, **kw), tracks.time_grid(duration, 1.0))


def _chi2_band(n, level=0.99):
    """Two-sided band of the sample variance / true variance over ``n`` draws (mean known 0 or not)."""
    a = (1 - level) / 2
    return chi2.ppf(a, n - 1) / (n - 1), chi2.ppf(1 - a, n - 1) / (n - 1)


def _numerical_jacobian(ty, r, v, C, rs, vs):
    """Central differences of the measurement over ``[dr, dv, psi]`` (C_nav = exp(-[psi x]) C)."""
    none = np.empty(0)
    out = np.zeros(9)
    for j in range(9):
        h = 1.0 if j < 3 else (1e-3 if j < 6 else 1e-6)
        vals = []
        for sgn in (1.0, -1.0):
            d = np.zeros(9)
            d[j] = sgn * h
            Cp = rotvec_to_dcm(-d[6:9]) @ C
            vals.append(K.evaluate(ty, r + d[0:3], v + d[3:6], Cp, rs, vs, none))
        dv = vals[0] - vals[1]
        if ty == R.TYPE_CODES["sun_heading"]:
            dv = (dv + math.pi) % (2 * math.pi) - math.pi
        out[j] = dv / (2 * h)
    return out


@pytest.mark.parametrize(
    "sensors, track_kw",
    [
        (("odometry", "nhc", "sun", "star"), {}),
        (("odometry", "zupt"), {"stop_every": 300.0, "stop_length": 60.0, "stop_ramp": 20.0}),
    ],
)
def test_measurement_functions_agree_with_the_covariance_rows_at_the_truth(sensors, track_kw):
    tr = _track("circle", 900.0, **track_kw)
    el = np.full(tr.t.size, 30 * DEG)  # Sun 60 deg off the star tracker's zenith boresight
    sens = R.RoverSensors(sensors=sensors, sun_elevation=el, sun_interval=60.0, vo_interval=30.0)
    cov = covariance.covariance(tr, NAV, (), rover=sens, decimate_s=300.0)
    sc = cov.schedule
    rs, vs = mc_.row_parameters(sc, [], tr)
    seen = set()
    rng = np.random.default_rng(1)
    first = [np.flatnonzero(sc.mtype == t)[0] for t in np.unique(sc.mtype)]  # every type at least once
    for i in np.r_[first, rng.choice(sc.step.size, size=min(400, sc.step.size), replace=False)]:
        k, ty = sc.step[i], int(sc.mtype[i])
        seen.add(ty)
        r, v, C = tr.r_i[k], tr.v_i[k], tr.C_ib[k]
        hn = np.zeros(9)
        value = K.evaluate(ty, r, v, C, rs[i], vs[i], hn)
        num = _numerical_jacobian(ty, r, v, C, rs[i], vs[i])
        scale = max(1.0, np.abs(sc.h_nav[i]).max())
        np.testing.assert_allclose(num, sc.h_nav[i], atol=1e-6 * scale, err_msg=f"type {ty} row {i}")
        np.testing.assert_allclose(hn, sc.h_nav[i], atol=1e-9 * scale, err_msg=f"type {ty} row {i}")
        # the value at the truth, from the track's own kinematics
        fwd = tr.speed[k]
        if ty == R.TYPE_CODES["odometer_speed"]:
            assert value == pytest.approx(fwd, abs=1e-9)
            assert sc.val[i, 0] == pytest.approx(value, abs=1e-12)  # the scale factor's entry v_bx
        elif ty in (R.TYPE_CODES["nhc_lateral"], R.TYPE_CODES["nhc_vertical"], R.TYPE_CODES["zupt"]):
            assert abs(value) < 1e-9  # no side slip, no climb; parked at a ZUPT
        elif ty == R.TYPE_CODES["sun_heading"]:
            b = tr.C_nb[k][:, 0]  # forward axis in east, north, up
            assert value == pytest.approx(math.atan2(b[0], b[1]), abs=1e-12)
        elif ty == R.TYPE_CODES["star_attitude"]:
            assert abs(value) < 1e-15
    assert seen == {
        R.TYPE_CODES[t] for s in sensors for t in R.TYPE_CODES if R.SENSOR_OF_CODE[R.TYPE_CODES[t]] == s
    }


def test_heading_innovation_wraps_to_minus_pi_pi():
    sun, rng_code = R.TYPE_CODES["sun_heading"], 0
    for y, w in [
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (3 * math.pi - 0.1, math.pi - 0.1),
        (-7.0, -7.0 + 2 * math.pi),
    ]:
        assert K.wrap(sun, y) == pytest.approx(w, abs=1e-12)
    assert K.wrap(rng_code, 7.0) == 7.0  # a range is not an angle


def _nees_inside(mc, n):
    lo, hi = mc_.nees_band(n)
    mean = np.mean(mc.nees[:, 1:], axis=0)
    return ((mean >= lo) & (mean <= hi)).mean(), mean


def test_odometry_and_nhc_monte_carlo_nees_in_band():
    tr = _track("circle", 1800.0)
    sens = R.RoverSensors(sensors=("odometry", "nhc"))
    cov = covariance.covariance(tr, NAV, (), rover=sens, decimate_s=60.0)
    n = 60
    mc = mc_.montecarlo(cov, tr, NAV, (), 17, np.arange(n))
    inside, mean = _nees_inside(mc, n)
    assert inside >= 0.8, mean
    # the filter's east/north sigma against the sample std (chi-square band at 99 %)
    lo, hi = _chi2_band(n)
    sig = cov.position_sigma[::60][1:, :2]
    ratio2 = np.mean(mc.position_error[:, 1:, :2] ** 2, axis=0) / sig**2
    assert lo * 0.8 < np.median(ratio2) < hi * 1.2


@pytest.mark.parametrize("gains", mc_.GAIN_MODES)
def test_odometry_nhc_sun_monte_carlo_at_a_daytime_epoch(gains):
    # the paper's circle at 2026-01-08T00:00Z: the Sun is 37 deg up (ephemeris); a 2-deg initial
    # heading error that only the Sun heading removes; both filters of the Monte Carlo (its own
    # extended filter, and the covariance analysis' gains shared by every history)
    tr = _track("circle", 1800.0)
    spec = sky.SourceSpec(name="sun", kind="sun", mask=-0.5 * math.pi)
    el = sky.sky_geometry(tr, "2026-01-08T00:00:00Z", [spec])["sun"].elevation
    assert el.min() > 30 * DEG
    sens = R.RoverSensors(sensors=("odometry", "nhc", "sun"), sun_elevation=el, sun_interval=120.0)
    cov = covariance.covariance(
        tr, NAV, (), rover=sens, decimate_s=60.0, initial_heading_sigma=2 * DEG, store_gains=True
    )
    assert np.any(cov.schedule.mtype == R.TYPE_CODES["sun_heading"])
    n = 60
    mc = mc_.montecarlo(cov, tr, NAV, (), 23, np.arange(n), gains=gains)
    inside, mean = _nees_inside(mc, n)
    assert inside >= 0.8, mean
    # heading error against the filter's heading sigma
    lo, hi = _chi2_band(n)
    ratio2 = np.mean(mc.attitude_error[:, 1:, 2] ** 2, axis=0) / cov.attitude_sigma[::60][1:, 2] ** 2
    assert lo * 0.8 < np.median(ratio2) < hi * 1.2


@pytest.mark.parametrize(
    "elevation_deg, sigma_deg, kind, kw",
    [
        (30.0, 0.5, "static", {}),
        (60.0, 0.1, "static", {}),
        # heading south, 180 deg: the measured headings straddle +-pi (wrapped innovations)
        (30.0, 0.5, "straight", {"azimuth": math.pi}),
    ],
)
@pytest.mark.parametrize("gains", mc_.GAIN_MODES)
def test_sun_heading_update_collapses_the_monte_carlo_heading_error(
    elevation_deg, sigma_deg, kind, kw, gains
):
    # a 1-deg initial attitude error, one Sun heading at t = 0: the heading error across
    # histories has the posterior 1 / sqrt(1/prior^2 + cos(el)^2 / sigma^2) as its std
    tr = _track(kind, 120.0, **kw)
    model = imu.ImuModel(initial_attitude=1.0 * DEG)
    el = np.full(tr.t.size, elevation_deg * DEG)
    sens = R.RoverSensors(sensors=("sun",), sun_sigma=sigma_deg * DEG, sun_elevation=el, sun_interval=120.0)
    cov = covariance.covariance(tr, model, (), rover=sens, decimate_s=60.0, store_gains=True)
    s_eff = sigma_deg / math.cos(elevation_deg * DEG)
    post = 1.0 / math.sqrt(1.0 + 1.0 / s_eff**2) * DEG
    assert cov.attitude_sigma[0, 2] == pytest.approx(post, rel=1e-9)
    n = 400
    mc = mc_.montecarlo(cov, tr, model, (), 5, np.arange(n), gains=gains)
    e = mc.attitude_error[:, 0, 2]
    lo, hi = _chi2_band(n)
    assert lo < np.mean(e**2) / post**2 < hi
    assert abs(e.mean()) < 4 * post / math.sqrt(n)
    # tilt untouched: still the 1-deg prior
    assert lo < np.mean(mc.attitude_error[:, 0, :2] ** 2) / DEG**2 < hi


def test_monte_carlo_odometry_with_perfect_gyros_matches_the_covariance_along_track():
    # perfect gyros, a navigation-class accelerometer noise (VRW 0.1 m/s/sqrt(h)) and the
    # odometer: the along-track (east, outbound) error of the closed loop has the covariance
    # analysis' sigma (chi-square band) and no mean, and that sigma lies below the odometer-only
    # dead reckoning hypot(sigma_s d, sigma_odo sqrt(t)) (the closed form of
    # tests/test_rover_sensors.py): the IMU sees part of the scale factor on the ramp. (With an
    # accelerometer too noisy to see it the EKF of the bilinear (1 + s) v is biased: the
    # module docstring of lunarnav.aiding.montecarlo.)
    T = 1200.0
    tr = tracks.make_track(
        tracks.preset("straight", duration=6 * HOUR, speed_profile="trapezoid", ramp_time=60.0),
        tracks.time_grid(T, 1.0),
    )
    model = imu.ImuModel(accel_vrw=0.1 / 60.0)
    sens = R.RoverSensors(sensors=("odometry",), odometer_scale_factor=0.02)
    cov = covariance.covariance(tr, model, (), rover=sens, decimate_s=300.0)
    n = 200
    mc = mc_.montecarlo(cov, tr, model, (), 9, np.arange(n))
    d = np.concatenate([[0.0], np.cumsum(0.5 * (tr.speed[1:] + tr.speed[:-1]))])
    lo, hi = _chi2_band(n)
    for j, t in enumerate(cov.t_cov[1:], start=1):
        k = int(t)
        sig = cov.position_sigma[k, 0]
        dead_reckoning = math.hypot(sens.odometer_scale_factor * d[k], sens.odometer_sigma * math.sqrt(k))
        assert sig < dead_reckoning
        e = mc.position_error[:, j, 0]
        assert lo < np.mean(e**2) / sig**2 < hi, (t, sig)
        assert abs(e.mean()) < 3 * sig / math.sqrt(n)


def test_odometer_update_is_unbiased_where_the_scale_factor_is_unobservable():
    # perfect gyros, an accelerometer far too noisy to see the odometer's scale factor (VRW
    # 10 m/s/sqrt(h): 0.17 m/s per 1-s step against the odometer's 0.05 m/s) on the 2.8 m/s
    # straight track, 20 min, 200 histories. The plain EKF takes the scale-factor entry at the
    # prior speed, whose IMU error also sits in the innovation, and drifts its scale factor
    # (mean along-track error > 50 standard errors); the iterated update (Gauss-Newton at the
    # posterior, Bell & Cathey 1993) brings the spread to the covariance analysis' sigma and
    # the mean down by an order of magnitude but keeps a bias (the posterior's Jacobian holds
    # the odometer's own noise); the entry at the nominal speed (the reference trajectory,
    # independent of the noise; the default) with the iterated update: mean within 3 standard
    # errors of zero and the spread the sigma (chi-square band), at every output epoch
    T = 1200.0
    tr = tracks.make_track(
        tracks.preset("straight", duration=6 * HOUR, speed_profile="trapezoid", ramp_time=60.0),
        tracks.time_grid(T, 1.0),
    )
    model = imu.ImuModel(accel_vrw=10.0 / 60.0)
    sens = R.RoverSensors(sensors=("odometry",), odometer_scale_factor=0.02)
    cov = covariance.covariance(tr, model, (), rover=sens, decimate_s=300.0)
    n = 200
    sig = cov.position_sigma[::300][1:, 0]
    lo, hi = _chi2_band(n)
    runs = {
        "plain": dict(iterations=0, entries="navigated"),
        "iterated": dict(entries="navigated"),
        "default": {},
    }
    e = {
        k: mc_.montecarlo(cov, tr, model, (), 9, np.arange(n), **kw).position_error[:, 1:, 0]
        for k, kw in runs.items()
    }
    mean = {k: x.mean(axis=0) for k, x in e.items()}
    se = {k: x.std(axis=0, ddof=1) / math.sqrt(n) for k, x in e.items()}
    ratio = {k: x.var(axis=0, ddof=1) / sig**2 for k, x in e.items()}
    assert np.all(mean["plain"] > 50 * se["plain"]) and ratio["plain"][-1] > hi
    assert np.all(np.abs(mean["iterated"]) < 0.1 * mean["plain"])
    assert np.all(np.abs(mean["iterated"][1:]) > 3 * se["iterated"][1:])  # still biased
    for k in ("iterated", "default"):
        assert np.all((ratio[k] > lo) & (ratio[k] < hi)), (k, ratio[k])
    assert np.all(np.abs(mean["default"]) < 3 * se["default"]), mean["default"] / se["default"]


def test_iterations_relinearise_only_the_odometer_rows_and_keys_are_checked():
    tr, sens, cov = _odometer_case()
    a = mc_.montecarlo(cov, tr, NAV, (), 3, [0, 1], iterations=0)
    b = mc_.montecarlo(cov, tr, NAV, (), 3, [0, 1], iterations=2)
    assert not np.array_equal(a.position_error, b.position_error)  # the odometer rows relinearised
    nhc = covariance.covariance(tr, NAV, (), rover=R.RoverSensors(sensors=("nhc",)), decimate_s=60.0)
    a = mc_.montecarlo(nhc, tr, NAV, (), 3, [0, 1], iterations=0, entries="navigated")
    b = mc_.montecarlo(nhc, tr, NAV, (), 3, [0, 1])
    assert np.array_equal(a.position_error, b.position_error)
    assert np.array_equal(a.nees, b.nees, equal_nan=True)
    with pytest.raises(ValueError, match="montecarlo: entries must be one of nominal, navigated"):
        mc_.montecarlo(cov, tr, NAV, (), 3, [0], entries="truth")
    for bad in (-1, 21, 1.5, True):
        with pytest.raises(ValueError, match=r"montecarlo: iterations must be an integer in \[0, 20\]"):
            mc_.montecarlo(cov, tr, NAV, (), 3, [0], iterations=bad)
    from lunarnav.study import config as _config

    prop = _config.load_schema()["$defs"]["aiding_keys"]["montecarlo"]["properties"]["iterations"]
    assert prop["default"] == mc_.ITERATIONS and (prop["minimum"], prop["maximum"]) == (0, 20)


def _odometer_case(**kw):
    tr = _track("circle", 1800.0)
    sens = R.RoverSensors(sensors=("odometry", "nhc"), **kw)
    return tr, sens, covariance.covariance(tr, NAV, (), rover=sens, decimate_s=60.0)


def test_slip_bursts_are_truth_only_and_off_by_default():
    tr, plain, cov = _odometer_case()
    bursts = R.RoverSensors(
        sensors=plain.sensors,
        odometer_slip_rate=6.0 / HOUR,
        odometer_slip_duration=60.0,
        odometer_slip_fraction=0.3,
    )
    sc = cov.schedule
    odo = sc.mtype == R.TYPE_CODES["odometer_speed"]
    a = mc_.observables(cov, tr, NAV, (), 4, 2)
    assert all(
        np.array_equal(getattr(a, f), getattr(mc_.observables(cov, tr, NAV, (), 4, 2, rover=plain), f))
        for f in ("value", "noise", "source_error")
    )  # no bursts configured: the same draws as no options at all
    b = mc_.observables(cov, tr, NAV, (), 4, 2, rover=bursts)
    assert np.array_equal(a.noise, b.noise) and np.array_equal(a.value[~odo], b.value[~odo])
    extra = b.source_error[odo] - a.source_error[odo]
    on = extra != 0
    assert on.any() and not on.all()
    np.testing.assert_allclose(extra[on], 0.3 * sc.val[odo, 0][on], rtol=1e-12)  # fraction x speed
    # burst time: the share of rows inside one averages 1 - exp(-rate duration) over histories
    shares = [
        np.mean(
            mc_.observables(cov, tr, NAV, (), 4, h, rover=bursts).source_error[odo] != a_h.source_error[odo]
        )
        for h, a_h in ((h, mc_.observables(cov, tr, NAV, (), 4, h)) for h in range(40))
    ]
    p = bursts.slip_active_fraction
    assert p == pytest.approx(-math.expm1(-6.0 * 60.0 / 3600.0))
    assert np.mean(shares) == pytest.approx(p, abs=4 * np.std(shares) / math.sqrt(40) + 0.01)
    # the filter does not know them (same rows) unless asked: then R gains the white noise of
    # the bursts' power at zero frequency, S_0 / dt_odo per unit (f v)^2
    assert np.array_equal(covariance.covariance(tr, NAV, (), rover=bursts, decimate_s=60.0).schedule.R, sc.R)
    told = dataclasses.replace(bursts, odometer_slip_in_filter=True)
    R_told = covariance.covariance(tr, NAV, (), rover=told, decimate_s=60.0).schedule.R
    white = bursts.slip_psd0 / bursts.odometer_interval
    np.testing.assert_allclose(R_told[odo], sc.R[odo] + (0.3 * sc.val[odo, 0]) ** 2 * white, rtol=1e-12)
    assert np.array_equal(R_told[~odo], sc.R[~odo])


def test_slip_psd0_matches_the_integrated_over_read_of_simulated_bursts():
    """The filter's white stand-in has the bursts' variance of the over-read integrated over a
    window: Var(int x dt) = int (L - |tau|) C(tau) dtau with C(tau) = q (exp(-lam |tau|) - q) for
    |tau| < d (q = exp(-lam d)), here by quadrature, against 2,000 simulated truths; and S_0, the
    integral of C, is ``slip_psd0``. Frequent bursts (lam d = 1/3), where overlaps matter and
    S_0 = 11.5 s lies well below the compound-Poisson lam d^2 = 20 s, so both are tested."""
    rv = R.RoverSensors(
        sensors=("odometry",),
        odometer_slip_rate=20.0 / HOUR,
        odometer_slip_duration=60.0,
        odometer_slip_fraction=1.0,
    )
    lam, d = rv.odometer_slip_rate, rv.odometer_slip_duration
    q = math.exp(-lam * d)

    def cov(tau):
        return q * (math.exp(-lam * abs(tau)) - q)

    s0 = 2.0 * quad(cov, 0.0, d)[0]
    assert rv.slip_psd0 == pytest.approx(s0, rel=1e-9)
    assert rv.slip_psd0 == pytest.approx(11.52, abs=0.01) and lam * d * d == pytest.approx(20.0)
    T, n = 2.0 * HOUR, 2000
    t = np.arange(0.0, T, 1.0)
    window = t >= d  # stationary from one burst length on (starts are drawn on [0, T))
    L = float(window.sum())
    expected = 2.0 * quad(lambda tau: (L - tau) * cov(tau), 0.0, d)[0]
    gen = np.random.default_rng(20261225)
    sums = np.array([me.slip_bursts(rv, t, T, gen)[window].sum() for _ in range(n)])
    sd = expected * math.sqrt(2.0 / (n - 1))  # the sample variance's spread, near-Gaussian sums
    assert abs(np.var(sums, ddof=1) - expected) < 5 * sd
    assert expected == pytest.approx(s0 * L, rel=2 * d / L)  # long windows: Var = S_0 L
    # the mean square at a random time (the earlier stand-in) integrates to p L, far below
    assert np.var(sums, ddof=1) > 20 * rv.slip_active_fraction * L


def test_unknown_slip_bursts_make_the_filter_overconfident():
    tr, _plain, cov = _odometer_case()
    bursts = R.RoverSensors(
        sensors=("odometry", "nhc"),
        odometer_slip_rate=20.0 / HOUR,
        odometer_slip_duration=60.0,
        odometer_slip_fraction=0.5,
    )
    n = 40
    good = mc_.montecarlo(cov, tr, NAV, (), 3, np.arange(n))
    bad = mc_.montecarlo(cov, tr, NAV, (), 3, np.arange(n), rover=bursts)
    _lo, hi = mc_.nees_band(n)
    assert np.mean(bad.nees[:, -1]) > 3 * hi > 3 * np.mean(good.nees[:, -1])


def test_slip_burst_keys_reach_the_monte_carlo_of_a_case():
    from lunarnav.study import aiding_config as acfg

    rover = {"odometer_slip_bursts_per_h": 4, "odometer_slip_burst_s": 20, "odometer_slip_fraction": 0.1}
    config = {
        "scenarios": {"s": {"tracks": ["circle"], "duration_h": 0.25, "histories": 2}},
        "aiding": {
            "cases": {"r": {"scenario": "s", "architectures": ["imu", "imu+odometry"], "rover": rover}}
        },
    }
    p = acfg.resolve_cases(config)["r"]
    tr = _track("circle", 60.0)
    rv = acfg.architecture_rover(p, "imu+odometry", tr)
    assert rv.slip_bursts and not rv.odometer_slip_in_filter
    assert (rv.odometer_slip_rate, rv.odometer_slip_duration, rv.odometer_slip_fraction) == (
        4 / HOUR,
        20.0,
        0.1,
    )
    assert not acfg.case_rover(
        acfg.resolve_cases({**config, "aiding": {"cases": {"r": {"scenario": "s"}}}})["r"], tr
    ).slip_bursts
    bad = {**config["aiding"]["cases"]["r"], "rover": {"odometer_slip_fraction": -1}}
    with pytest.raises(
        ValueError, match=r"rover.odometer_slip_fraction: must be a number in \[0, 10\]"
    ) as exc:
        acfg.resolve_cases({**config, "aiding": {"cases": {"r": bad}}})
    assert "\n" not in str(exc.value)


def _stop_track(T=600.0, stop=200.0, length=60.0):
    spec = tracks.preset("circle", duration=T, stop_times=(stop,), stop_length=length, stop_ramp=20.0)
    return tracks.make_track(spec, tracks.time_grid(T, 1.0))


def test_zaru_innovation_is_zero_for_a_perfect_gyro_and_has_the_covariance_row_as_jacobian():
    # a gyro at rest without errors reads the Moon's rate in body axes: the ZARU innovation
    # (measured minus predicted) is zero at the truth; its numerical derivatives on psi
    # (C_nav = exp(-[psi x]) C) and on the filter's bias estimate (error = true - estimate:
    # d/d b^ = -h) are the covariance analysis' row
    from lunarnav.aiding.montecarlo import _closed_loop as L
    from lunarnav.core import lincov

    tr = _stop_track()
    model = imu.ImuModel(gyro_bias=1e-5, gyro_scale_factor=1e-3)
    cov = covariance.covariance(tr, model, (), rover=R.RoverSensors(sensors=("zaru",)))
    sch = cov.schedule
    rows = np.flatnonzero(sch.mtype == R.TYPE_CODES["zaru"])
    assert rows.size == 3 * 61
    rs, vs = mc_.row_parameters(sch, (), tr)
    Mg = np.ascontiguousarray(lincov.param_matrices()[0])
    gm_off = sch.states.gm_offsets
    d = sch.states.n_state
    dth = np.ascontiguousarray(tr.dtheta_b)
    hn = np.empty(9)
    for mi in rows[::7]:
        k, a = sch.step[mi], sch.axis[mi]
        kz = int(vs[mi, 0])
        assert tr.speed[kz] == 0.0 and tr.speed[kz + 1] == 0.0  # the interval lies in the stop
        C = tr.C_ib[k]

        def f(C_nav, est, z=dth[kz, a], r=tr.r_i[k], v=tr.v_i[k], p=rs[mi], q=vs[mi]):
            return L.zaru_innovation(z, dth, est, Mg, gm_off, r, v, C_nav, p, q, 1.0, hn)

        est0 = np.zeros(d)
        assert abs(f(C, est0)) < 1e-9 * OMEGA_MOON  # the increments' rounding
        np.testing.assert_allclose(hn, sch.h_nav[mi], rtol=1e-9, atol=1e-20)
        eps = 1e-3
        num = [
            (f(rotvec_to_dcm(-eps * e) @ C, est0) - f(rotvec_to_dcm(eps * e) @ C, est0)) / (2 * eps)
            for e in np.eye(3)
        ]
        np.testing.assert_allclose(num, sch.h_nav[mi, 6:9], rtol=1e-6, atol=1e-16)
        for j, v in zip(sch.idx[mi], sch.val[mi]):
            if j < 0:
                continue
            est = est0.copy()
            est[j] = 1e-6
            # the bias and Gauss-Markov entries exactly; the scale factor's on the measured
            # increment (the Moon's rate at rest): the row's w_b
            assert (f(C, est) - f(C, est0)) / 1e-6 == pytest.approx(-v, rel=1e-6, abs=1e-15)


@pytest.mark.parametrize("gains", mc_.GAIN_MODES)
@pytest.mark.parametrize(
    "sensors, arw",
    [(("zaru",), 0.0), (("zaru",), 2.9e-6), (("zupt", "zaru"), 2.9e-6)],
    ids=["zaru-gyro-bias-only", "zaru-bias+paper-ARW", "zupt+zaru-bias+paper-ARW"],
)
def test_zaru_stop_collapses_the_gyro_bias_to_the_closed_form(gains, sensors, arw):
    # one 60-s stop of N = 61 ZARU epochs of noise sigma. imu+zaru: the z-bias posterior is
    # 1 / sqrt(1 / prior^2 + N / (sigma^2 + ARW^2 / dt)) in the covariance analysis (the ARW
    # of the paper IMU: R = 12.9 ARW^2 / dt). imu+zupt+zaru: the ZUPT sees the heading the
    # z-bias drove while driving, so the covariance analysis' sigma is below that closed form.
    # In both the Monte Carlo's bias estimation error (true - estimate) has the covariance
    # analysis' sigma (chi-square band), no mean, and the horizontal NEES is in its 95 % band
    tr = _stop_track()
    prior, sig = 1e-5, 1e-5
    model = imu.ImuModel(gyro_bias=prior, gyro_arw=arw)
    sens = R.RoverSensors(sensors=sensors, zaru_sigma=(sig, sig, sig))
    cov = covariance.covariance(tr, model, (), rover=sens, decimate_s=30.0, store_gains=True)
    sch = cov.schedule
    N = int(np.sum((sch.mtype == R.TYPE_CODES["zaru"]) & (sch.axis == 2)))
    assert N == 61
    post = 1.0 / math.sqrt(1.0 / prior**2 + N / (sig**2 + arw**2 / 1.0))
    st = sch.states
    ib = [st.index(f"gyro_bias_{a}") for a in "xyz"]
    sb = np.sqrt(np.stack([cov.P[:, i, i] for i in ib], -1))
    before, after = cov.t_cov < 200.0, cov.t_cov > 260.0
    np.testing.assert_allclose(sb[before], prior, rtol=1e-12)
    if "zupt" in sensors:
        assert np.all(sb[after, 2] < post)
    else:
        np.testing.assert_allclose(sb[after, 2], post, rtol=1e-5)
    assert post < 0.2 * prior
    n = 200
    mc = mc_.montecarlo(cov, tr, model, (), 21, np.arange(n), gains=gains)
    true = imu.sample_errors(model, 21, np.arange(n)).gyro_bias
    e = true[:, None, :] - mc.gyro_bias_estimate
    lo, hi = _chi2_band(n)
    for j in np.flatnonzero(after):
        for a in range(3):
            assert lo < np.mean(e[:, j, a] ** 2) / sb[j, a] ** 2 < hi, (cov.t_cov[j], a)
            assert abs(e[:, j, a].mean()) < 3 * sb[j, a] / math.sqrt(n)
    # horizontal NEES after the stop (99 % band of the mean over n histories). Before the stop
    # the errors of a gyro-bias-only IMU are three random numbers per history, so every epoch
    # is the same draw (this seed's x/y biases have mean squares 1.09 and 1.18 sigma^2: the
    # IMU-only NEES 2.45); the one epoch at the restart (t = 270 s) is over the band with the
    # ZUPT alone as well (a pre-existing feature of the ZUPT on this IMU, not the ZARU's)
    lo, hi = mc_.nees_band(n, level=0.99)
    mean = np.mean(mc.nees[:, after], axis=0)
    assert np.mean((mean >= lo) & (mean <= hi)) >= 0.8, mean


def test_rover_observables_replay_the_monte_carlo_bit_for_bit():
    from lunarnav.core import strapdown

    tr = _track("circle", 600.0)
    el = np.full(tr.t.size, 20 * DEG)
    sens = R.RoverSensors(
        sensors=("odometry", "nhc", "sun", "star", "vo"), sun_elevation=el, sun_interval=60.0
    )
    cov = covariance.covariance(tr, NAV, (), rover=sens, decimate_s=60.0)
    hs = [0, 5]
    mc = mc_.montecarlo(cov, tr, NAV, (), 8, hs, keep_observables=True)
    errors, dth, dvm = mc_._sample_increments(tr, NAV, 8, np.asarray(hs))
    C0 = strapdown.initial_attitude(tr, errors)
    for b, obs in enumerate(mc.observables):
        sol = mc_.filter_history(cov, tr, NAV, (), dth[b], dvm[b], obs, C0[b])
        assert np.array_equal(sol.position_error, mc.position_error[b])
        assert np.array_equal(sol.attitude_error, mc.attitude_error[b])
        # value - noise - sensor error = the measurement function at the truth
        odo = obs.mtype == R.TYPE_CODES["odometer_speed"]
        np.testing.assert_allclose(
            (obs.value - obs.noise - obs.source_error)[odo], tr.speed[obs.step[odo]], atol=1e-9
        )
        assert np.all(obs.source[odo] == -1) and not np.any(obs.clock_error)


@pytest.mark.parametrize("gains", mc_.GAIN_MODES)
def test_zaru_observables_replay_the_monte_carlo_bit_for_bit(gains):
    # the ZARU's value is the history's gyro output plus the ZARU's own noise: the replay
    # (filter_history on the same increments) reproduces the Monte Carlo, observables() draws
    # the same values, and value - noise - gyro error = the Moon's rate in true body axes
    from lunarnav.core import strapdown

    tr = _stop_track()
    model = imu.ImuModel(gyro_bias=1e-5, gyro_arw=2.9e-6)
    sens = R.RoverSensors(sensors=("zupt", "zaru"), zaru_sigma=(1e-5, 1e-5, 1e-5))
    cov = covariance.covariance(tr, model, (), rover=sens, decimate_s=60.0, store_gains=True)
    hs = [0, 3]
    mc = mc_.montecarlo(cov, tr, model, (), 8, hs, keep_observables=True, gains=gains)
    errors, dth, dvm = mc_._sample_increments(tr, model, 8, np.asarray(hs))
    C0 = strapdown.initial_attitude(tr, errors)
    w = np.array([0.0, 0.0, OMEGA_MOON])
    for b, obs in enumerate(mc.observables):
        sol = mc_.filter_history(cov, tr, model, (), dth[b], dvm[b], obs, C0[b], gains=gains)
        assert np.array_equal(sol.position_error, mc.position_error[b])
        assert np.array_equal(sol.attitude_error, mc.attitude_error[b])
        again = mc_.observables(cov, tr, model, (), 8, hs[b])
        assert np.array_equal(again.value, obs.value)
        z = obs.mtype == R.TYPE_CODES["zaru"]
        ax = cov.schedule.axis[z]
        moon = np.einsum("nji,j->ni", tr.C_ib[obs.step[z]], w)[np.arange(ax.size), ax]
        np.testing.assert_allclose((obs.value - obs.noise - obs.source_error)[z], moon, rtol=0, atol=1e-15)
        # the gyro error part: the history's bias on that axis plus the white ARW of the interval
        resid = obs.source_error[z] - errors.gyro_bias[b, ax]
        assert abs(resid.std() / (2.9e-6) - 1.0) < 0.15
        assert abs(obs.noise[z].std() / 1e-5 - 1.0) < 0.15


def _cf_report(path, tmp_path):
    import json

    from compliance_checker.runner import CheckSuite, ComplianceChecker

    CheckSuite.load_all_available_checkers()
    out = tmp_path / f"{path.stem}.json"
    _passed, errors = ComplianceChecker.run_checker(
        str(path), ["cf:1.11"], 0, "normal", output_filename=str(out), output_format="json"
    )
    return errors, json.loads(out.read_text())["cf:1.11"]


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.parametrize("arch", ["imu+odometry+nhc+sun", "imu+vo+sun"])
def test_rover_monte_carlo_case_products_are_cf_clean_and_hold_the_attitude_check(tmp_path, arch):
    import xarray as xr

    from lunarnav.aiding.trades import trades
    from lunarnav.io import netcdf, products
    from lunarnav.study import aiding_config as acfg
    from lunarnav.study import observables_product as sobs

    config = {
        "epoch": "2026-01-08T00:00:00Z",  # daytime on the paper's circle (Sun 37 deg up)
        "scenarios": {"s": {"tracks": ["circle"], "duration_h": 0.25, "histories": 2}},
        "aiding": {
            "cases": {
                "c": {
                    "scenario": "s",
                    "architectures": ["imu", arch],
                    "initial": "known",  # the configured 2-deg heading, not an honest start
                    "initial_heading_sigma_deg": 2.0,
                    "rover": {"sun_interval_s": 60},
                    "montecarlo": {"histories": 30, "architectures": [arch], "tracks": ["circle"]},
                }
            }
        },
    }
    p = acfg.resolve_cases(config)["c"]
    sc = acfg.case_scenario(p)
    tr = tracks.make_track(sc.track("circle"), sc.time_grid())
    links, clock = acfg.case_objects(p)
    res = trades.run(
        tr,
        sc.imu,
        acfg.case_sources(p, tr),
        links,
        clock,
        p["architectures"],
        vertical=sc.vertical,
        output_interval_s=p["output_interval_s"],
        **acfg.initial_knowledge(p),
        rover=acfg.case_rover(p, tr),
    )
    assert np.any(res[arch].covariance.schedule.mtype == R.TYPE_CODES["sun_heading"])
    mc = {
        arch: mc_.montecarlo(
            res[arch].covariance,
            tr,
            sc.imu,
            res[arch].sources,
            p["seed"],
            np.arange(30),
            clock=clock,
            vertical=sc.vertical,
            rover=acfg.architecture_rover(p, arch, tr),
        )
    }
    path = tmp_path / "circle.nc"
    netcdf.write_netcdf(products.aiding_dataset(res, tr, p, mc), path)
    errors, report = _cf_report(path, tmp_path)
    assert not errors and report["high_count"] == 0 and report["medium_count"] == 0
    ds = xr.open_dataset(path)
    rms = ds["mc_attitude_error_rms"].sel(architecture=arch, enu="up").values[1:]
    sig = ds["mc_attitude_sigma"].sel(architecture=arch, enu="up").values[1:]
    assert ds["mc_attitude_error_rms"].attrs["units"] == "rad"
    lo, hi = _chi2_band(30)
    assert lo < np.median(rms**2 / sig**2) < hi
    assert np.all(np.isnan(ds["mc_attitude_error_rms"].sel(architecture="imu").values))
    ds.close()
    # the observables product carries the rover rows (sensor as source) and reads back exactly
    odsp = tmp_path / "circle-observables.nc"
    netcdf.write_netcdf(sobs.case_observables(p, "circle"), odsp)
    errors, report = _cf_report(odsp, tmp_path)
    assert not errors and report["high_count"] == 0 and report["medium_count"] == 0
    ods = xr.open_dataset(odsp, decode_times=False)
    if "odometry" in arch:
        assert set(ods["odometer_speed_source"].values.astype(str)) == {"odometry"}
    else:  # the cloned relative pose: a displacement [m] per start body axis
        assert set(ods["vo_displacement_source"].values.astype(str)) == {"vo"}
        assert ods["vo_displacement_value"].attrs["units"] == "m"
    assert ods["sun_heading_value"].attrs["units"] == "rad"
    back = sobs.read_observables(ods, arch, 3, tr.dt)
    want = mc_.observables(
        res[arch].covariance, tr, sc.imu, (), p["seed"], 3, clock=clock, vertical=sc.vertical
    )
    for f in ("step", "source", "mtype", "value", "noise", "source_error", "sigma"):
        assert np.array_equal(getattr(back, f), getattr(want, f)), f
    ods.close()


@pytest.mark.slow
def test_workflow_rover_case_with_a_monte_carlo(tmp_path):
    # a stopping rover, the Monte Carlo of imu+odometry+nhc+zupt replayed from the cube: the
    # NEES band is shown as for the radio cases
    import pandas as pd
    from conftest import make_workdir, snakemake

    from lunarnav.io import netcdf

    arch = "imu+odometry+nhc+zupt"
    config = {
        "seed": 3,
        "maxima_histories": 0,
        "tracks": {"halting": {"preset": "circle", "stops": {"every_s": 300, "for_s": 60}}},
        "scenarios": {
            "s": {"tracks": ["halting"], "duration_h": 0.25, "histories": 2, "histories_per_job": 2}
        },
        "aiding": {
            "cases": {
                "r": {
                    "scenario": "s",
                    "architectures": ["imu", arch],
                    "montecarlo": {"histories": 60, "architectures": [arch], "tracks": ["halting"]},
                }
            },
        },
    }
    work = make_workdir(tmp_path, config)
    snakemake(work, "--cores", "2", "results/aiding/REPORT.md", "results/aiding/r/halting-observables.nc")
    df = pd.read_csv(work / "results/aiding/r/summary.csv").set_index("architecture")
    assert df.loc[arch, "montecarlo_histories"] == 60
    assert df.loc[arch, "nees_in_band_fraction"] >= 0.7
    assert df.loc[arch, "within_3sigma_fraction"] >= 0.97
    ds = netcdf.open_product(work / "results/aiding/r/halting.nc")
    assert "mc_attitude_error_rms" in ds and "mc_nees_mean" in ds
    obs = netcdf.open_product(work / "results/aiding/r/halting-observables.nc")
    assert set(obs["zupt_source"].values.astype(str)) == {"zupt"}

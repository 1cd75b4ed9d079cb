"""Tilt from an inclinometer at rest (lunarnav.aiding.models.sensors.tilt; docs/physics.md,
measurement models): the level-frame east and north components of the attitude error, each
measured with white noise ``s``; the sensor added through the registry (docs/aiding.md, adding
a sensor) with no compiled code of its own (the star tracker's family).

Closed forms: one update of a tilt prior ``P0`` leaves ``P0 s^2 / (P0 + s^2)`` per axis, the
heading and the position untouched at that instant (no prior correlation); with a perfect IMU
on a static rover the tilt is a random constant, so ``N`` updates leave ``1 / (1/P0 + N/s^2)``.
The Monte Carlo's measurement function against the covariance analysis' row (numerical
Jacobian at the truth on a tilted body, zero at the truth), and both Monte Carlo filters'
attitude errors in their chi-square band against the analysis' sigma.
"""

import math

import numpy as np
import pytest
from plane_terrain import Plane
from scipy.stats import chi2

from lunarnav.aiding.filter import covariance
from lunarnav.aiding.models import _observation_kernels as K
from lunarnav.aiding.models import rover as R
from lunarnav.aiding.montecarlo import runner as mc_
from lunarnav.core import frames, imu, tracks
from lunarnav.core.constants import DEG
from lunarnav.study import aiding_config as acfg
from lunarnav.terrain import drape as D

LAT, LON = -85.4 * DEG, 31.0 * DEG
TILT = R.TYPE_CODES["tilt"]
NAV = imu.resolve_imu("navigation-grade")


def _static(duration=60.0):
    spec = tracks.preset("static", center_lat=LAT, center_lon=LON, duration=duration)
    return tracks.make_track(spec, tracks.time_grid(duration, 1.0))


def test_one_update_is_the_scalar_kalman_update_per_tilt_axis():
    tr = _static()
    s, p0 = 0.05 * DEG, 1.0 * DEG
    kw = dict(initial_attitude_sigma=p0, initial_heading_sigma=2.0 * DEG, initial_position_sigma=10.0)
    none = covariance.covariance(tr, imu.ImuModel(), (), **kw)
    sens = R.RoverSensors(sensors=("tilt",), tilt_sigma=s)
    ac = covariance.covariance(tr, imu.ImuModel(), (), rover=sens, **kw)
    assert ac.schedule.step[0] == 0 and np.all(ac.schedule.mtype == TILT)
    assert ac.schedule.step.size == 2 * 7  # east and north at t = 0, 10, ..., 60 s
    P0 = none.attitude_sigma[0] ** 2  # the prior in east, north, up
    np.testing.assert_allclose(ac.attitude_sigma[0, 0:2] ** 2, P0[0:2] * s**2 / (P0[0:2] + s**2), rtol=1e-9)
    assert ac.attitude_sigma[0, 2] == pytest.approx(none.attitude_sigma[0, 2], rel=1e-12)  # heading
    np.testing.assert_allclose(ac.position_sigma[0], none.position_sigma[0], rtol=1e-12)
    # a random constant seen 7 times (perfect IMU, static): the information adds
    want = 1.0 / (1.0 / P0[0:2] + 7.0 / s**2)
    np.testing.assert_allclose(ac.attitude_sigma[-1, 0:2] ** 2, want, rtol=1e-6)


def test_no_rows_while_moving_and_a_bad_sigma_is_refused_in_one_line():
    spec = tracks.preset("circle", duration=600.0, stop_every=300.0, stop_length=60.0, stop_ramp=10.0)
    tr = tracks.make_track(spec, tracks.time_grid(600.0, 1.0))
    sc = covariance.covariance(tr, NAV, (), rover=R.RoverSensors(sensors=("tilt",))).schedule
    assert sc.step.size > 0 and np.all(tr.speed[sc.step] <= R.AT_REST)
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match=r"^rover tilt_sigma: must be a finite number > 0 rad"):
            R.RoverSensors(sensors=("tilt",), tilt_sigma=bad)


def _numerical_jacobian(r, v, C, rs, vs):
    """Central differences on psi of ``C_nav = (I - [psi x]) C`` (the value is linear in psi)."""
    none, out = np.empty(0), np.zeros(9)
    for j in range(3):
        d = np.zeros(3)
        d[j] = 1e-6
        vals = []
        for sg in (1.0, -1.0):
            X = frames.skew(sg * d)
            vals.append(K.evaluate(TILT, r, v, (np.eye(3) - X) @ C, rs, vs, none))
        out[6 + j] = (vals[0] - vals[1]) / 2e-6
    return out


def test_measurement_function_agrees_with_the_covariance_row_on_a_tilted_rover():
    # parked on a 20-deg plane rising to azimuth 130 deg: the body is tilted, its axes are not
    # the level frame's, and the row is still the level-frame east / north component of psi
    spec = tracks.preset("static", center_lat=LAT, center_lon=LON, duration=60.0)
    tr, _ = D.draped_track(
        spec,
        Plane(LAT, LON, math.tan(20 * DEG), 130 * DEG),
        tracks.time_grid(60.0, 1.0),
        sigma=40.0,
        max_slope=math.inf,
    )
    sc = covariance.covariance(tr, NAV, (), rover=R.RoverSensors(sensors=("tilt",))).schedule
    rs, vs = mc_.row_parameters(sc, [], tr)
    tilt = np.einsum("ij,j->i", tr.C_nb[0] @ np.swapaxes(tr.C_ib[0], 0, 1), tr.C_ib[0][:, 2])  # body z in ENU
    assert math.degrees(math.acos(tilt[2])) == pytest.approx(20.0, abs=0.5)
    for i in range(sc.step.size):
        k = sc.step[i]
        r, v, C = tr.r_i[k], tr.v_i[k], tr.C_ib[k]
        hn = np.zeros(9)
        assert abs(K.evaluate(TILT, r, v, C, rs[i], vs[i], hn)) < 1e-15  # zero at the truth
        np.testing.assert_allclose(_numerical_jacobian(r, v, C, rs[i], vs[i]), sc.h_nav[i], atol=1e-9)
        np.testing.assert_allclose(hn, sc.h_nav[i], atol=1e-15)


@pytest.mark.parametrize("gains", mc_.GAIN_MODES)
def test_tilt_monte_carlo_attitude_errors_in_band(gains):
    # 10 min parked, navigation-grade IMU, 0.5-deg tilt prior, ZUPT + tilt (0.05 deg every 10 s):
    # each tilt axis' mean square error over n histories against the analysis' variance, its
    # median over the epochs in the 99 % chi-square band of the mean (widened by 20 %, as the Sun
    # heading's test, tests/test_rover_montecarlo.py). At rest the tilt error is nearly a random
    # constant, so the epochs of one run are few independent samples: a per-epoch band count
    # would be one draw repeated. The tilt ends near its floor: 61 readings of 0.05 deg
    T, n = 600.0, 100
    tr = _static(T)
    sens = R.RoverSensors(sensors=("zupt", "tilt"), tilt_sigma=0.05 * DEG)
    cov = covariance.covariance(
        tr,
        NAV,
        (),
        rover=sens,
        decimate_s=10.0,
        store_gains=True,
        initial_attitude_sigma=0.5 * DEG,
        initial_position_sigma=1.0,
    )
    mc = mc_.montecarlo(cov, tr, NAV, (), 31, np.arange(n), gains=gains, initial_position_sigma=1.0)
    lo, hi = chi2.ppf(0.005, n) / n, chi2.ppf(0.995, n) / n
    ratio = np.mean(mc.attitude_error[:, 1:, 0:2] ** 2, axis=0) / cov.attitude_sigma[::10][1:, 0:2] ** 2
    median = np.median(ratio, axis=0)
    assert np.all((lo * 0.8 < median) & (median < hi * 1.2)), ratio
    np.testing.assert_allclose(cov.attitude_sigma[-1, 0:2], 0.05 * DEG / math.sqrt(61), rtol=0.1)


def test_the_tilt_key_reaches_the_rover_sensors_of_a_case_and_bad_values_are_refused_in_one_line():
    config = {
        "scenarios": {"s": {"tracks": ["circle"], "duration_h": 0.25, "histories": 2}},
        "aiding": {
            "cases": {
                "r": {
                    "scenario": "s",
                    "architectures": ["imu+zupt+tilt"],
                    "rover": {"tilt_sigma_deg": 0.1},
                }
            }
        },
    }
    p = acfg.resolve_cases(config)["r"]
    rv = acfg.case_rover(p, _static())
    assert (rv.tilt_sigma, rv.tilt_interval) == (0.1 * DEG, 10.0)
    bad = {**config["aiding"]["cases"]["r"], "rover": {"tilt_sigma_deg": 0}}
    with pytest.raises(ValueError, match=r"rover.tilt_sigma_deg: must be a number in \(0, 10\]") as exc:
        acfg.resolve_cases({**config, "aiding": {"cases": {"r": bad}}})
    assert "\n" not in str(exc.value)
    # its interval has no key: checked at planning where the tilt flies (the star tracker's and
    # the VO's rule, tests/test_config_front_door.py) and by the engine
    assert acfg._FIXED_ROVER_INTERVALS["tilt"] == 10.0
    with pytest.raises(ValueError, match=r"^rover tilt interval: must be a multiple of the IMU step"):
        covariance.covariance(_static(), NAV, (), rover=R.RoverSensors(sensors=("tilt",), tilt_interval=2.5))

"""DEM height as a measurement (lunarnav.aiding.models.rover, sensor ``dem``; docs/physics.md,
measurement models): the rover stands on the ground, so its navigated height above the DEM is a
measurement of zero with the DEM's own error as noise.

Closed forms: on a plane of slope ``s`` with the vertical held (the surface mode), one update of
a large horizontal prior leaves ``sigma_h / s`` along the gradient and the prior across it; with
the vertical free the posterior is the 3 x 3 Kalman update ``P - P N N^T P / (N^T P N + sigma_h^2)``,
``N = (-s, 0, 1)`` in east, north, up; on a flat floor only the vertical is constrained (to
``sigma_h`` for a large prior) and the surface-held filter gains nothing. The Monte Carlo's
measurement function against the covariance analysis' row (numerical Jacobian at the truth), and
both Monte Carlo filters' NEES in their chi-square band on a draped traverse.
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
from lunarnav.core.constants import DEG, R_MOON
from lunarnav.terrain import drape as D

LAT, LON = -89.5 * DEG, 200.0 * DEG
NAV = imu.resolve_imu("navigation-grade")
DEM = R.TYPE_CODES["dem_height"]


def _static_on(plane, duration=60.0):
    spec = tracks.preset("static", center_lat=LAT, center_lon=LON, duration=duration)
    tr, _ = D.draped_track(spec, plane, tracks.time_grid(duration, 1.0), sigma=40.0, max_slope=math.inf)
    return tr


def _first_update(tr, sens, vertical, prior):
    ac = covariance.covariance(
        tr, imu.ImuModel(), (), rover=sens, vertical=vertical, initial_position_sigma=prior
    )
    assert ac.schedule.step[0] == 0 and ac.schedule.mtype[0] == DEM
    return ac.position_sigma[0]  # east, north, up after the update at t = 0


@pytest.mark.parametrize("slope_deg", [5.0, 15.0, 30.0])
def test_on_a_plane_with_the_vertical_held_the_update_constrains_only_along_the_gradient(slope_deg):
    # the plane rises to the east (beta 90 deg): gradient (s, 0); the surface mode holds the
    # vertical; prior 10 km horizontal. One update: 1/sigma_E^2 = 1/p^2 + s^2/sigma_h^2, north
    # untouched; for p -> inf sigma_E -> sigma_h / tan(slope)
    s = math.tan(slope_deg * DEG)
    tr = _static_on(Plane(LAT, LON, s, 90.0 * DEG))
    sigma_h, p = 10.0, 1e4
    sens = R.RoverSensors(sensors=("dem",), dem_sigma=sigma_h)
    e, n, u = _first_update(tr, sens, "surface", p)
    assert e == pytest.approx(1.0 / math.sqrt(1.0 / p**2 + s**2 / sigma_h**2), rel=1e-6)
    assert e == pytest.approx(sigma_h / s, rel=5e-5 / s**2)  # the limit, to (sigma_h / (s p))^2 / 2
    assert n == pytest.approx(p, rel=1e-9)  # nothing across the gradient
    assert u == 0.0


def test_on_a_plane_with_the_vertical_free_the_update_is_the_closed_form_kalman_update():
    s, beta = math.tan(20.0 * DEG), 30.0 * DEG  # gradient s (sin beta, cos beta) east, north
    tr = _static_on(Plane(LAT, LON, s, beta))
    sigma_h, p = 10.0, 300.0
    sens = R.RoverSensors(sensors=("dem",), dem_sigma=sigma_h)
    got = _first_update(tr, sens, "free", p)
    N = np.array([-s * math.sin(beta), -s * math.cos(beta), 1.0])
    P = p**2 * np.eye(3)
    Pn = P - np.outer(P @ N, N @ P) / (N @ P @ N + sigma_h**2)
    np.testing.assert_allclose(got, np.sqrt(np.diag(Pn)), rtol=1e-6)
    # the cell's part of the noise: a 40-m cell adds (s * 40)^2 / 12 to sigma_h^2
    cell = R.RoverSensors(sensors=("dem",), dem_sigma=sigma_h, dem_cell=40.0)
    sc = covariance.covariance(tr, imu.ImuModel(), (), rover=cell, vertical="free").schedule
    assert math.sqrt(sc.R[0]) == pytest.approx(math.sqrt(sigma_h**2 + (s * 40.0) ** 2 / 12.0), rel=1e-6)


def test_on_a_flat_floor_only_the_vertical_is_constrained():
    tr = tracks.make_track(tracks.preset("static", duration=60.0), tracks.time_grid(60.0, 1.0))
    sigma_h, p = 10.0, 1e4
    sens = R.RoverSensors(sensors=("dem",), dem_sigma=sigma_h)
    e, n, u = _first_update(tr, sens, "free", p)
    assert (e, n) == (pytest.approx(p, rel=1e-12), pytest.approx(p, rel=1e-12))
    assert u == pytest.approx(1.0 / math.sqrt(1.0 / p**2 + 1.0 / sigma_h**2), rel=1e-9)
    # surface-held: the vertical is already known, the DEM adds nothing at all
    held = covariance.covariance(tr, NAV, (), rover=sens, initial_position_sigma=100.0)
    none = covariance.covariance(tr, NAV, (), initial_position_sigma=100.0)
    np.testing.assert_allclose(held.position_sigma, none.position_sigma, rtol=1e-12, atol=1e-12)


def test_bad_dem_values_are_refused_in_one_line():
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match=r"^rover dem_sigma: must be a finite number > 0 m"):
            R.RoverSensors(sensors=("dem",), dem_sigma=bad)
    with pytest.raises(ValueError, match=r"^rover dem_cell: must be a finite number >= 0"):
        R.RoverSensors(sensors=("dem",), dem_cell=-40.0)
    tr = tracks.make_track(tracks.preset("static", duration=60.0), tracks.time_grid(60.0, 1.0))
    with pytest.raises(ValueError, match=r"^rover dem interval: must be a multiple of the IMU step"):
        covariance.covariance(tr, NAV, (), rover=R.RoverSensors(sensors=("dem",), dem_interval=2.5))


def _numerical_jacobian(r, v, C, rs, vs):
    none, out = np.empty(0), np.zeros(9)
    for j in range(3):
        d = np.zeros(3)
        d[j] = 1.0
        up, down = (K.evaluate(DEM, r + sg * d, v, C, rs, vs, none) for sg in (1.0, -1.0))
        out[j] = (up - down) / 2.0
    return out


def test_measurement_function_agrees_with_the_covariance_row_and_is_zero_on_the_ground():
    # a circle on a 15-deg plane rising to azimuth 200 deg: the ground's normal changes round it
    s = math.tan(15.0 * DEG)
    plane = Plane(LAT, LON, s, 200.0 * DEG)
    spec = tracks.preset("circle", center_lat=LAT, center_lon=LON, duration=900.0, radius=500.0 / R_MOON)
    tr, _ = D.draped_track(spec, plane, tracks.time_grid(900.0, 1.0), sigma=40.0)
    sens = R.RoverSensors(sensors=("odometry", "dem"), dem_interval=30.0)
    sc = covariance.covariance(tr, NAV, (), rover=sens, decimate_s=300.0).schedule
    rs, vs = mc_.row_parameters(sc, [], tr)
    rows = np.flatnonzero(sc.mtype == DEM)
    assert rows.size == 31  # t = 0, 30, ..., 900 s
    C_mi = np.swapaxes(frames.C_im(tr.t), -1, -2)
    for i in rows:
        k = sc.step[i]
        r, v, C = tr.r_i[k], tr.v_i[k], tr.C_ib[k]
        hn = np.zeros(9)
        assert K.evaluate(DEM, r, v, C, rs[i], vs[i], hn) == 0.0  # zero clearance at the truth
        np.testing.assert_allclose(_numerical_jacobian(r, v, C, rs[i], vs[i]), sc.h_nav[i], atol=1e-12)
        np.testing.assert_allclose(hn, sc.h_nav[i], atol=0)
        # the row's gradient is the driven ground's: N in Moon-fixed axes is u - f grad R/(R + h)
        # with grad the plane's, f the drape's Gaussian (sigma 40 m) passing the circle's
        # sinusoidal height, wavelength 2 pi 500 m: f = exp(-2 pi^2 sigma^2 / lambda^2) = 0.9968
        u = tr.r_m[k] / np.linalg.norm(tr.r_m[k])
        _, h, grad = plane.evaluate(u)
        f = math.exp(-2.0 * math.pi**2 * 40.0**2 / (2.0 * math.pi * R_MOON * math.sin(500.0 / R_MOON)) ** 2)
        expected = u - f * grad[0] * R_MOON / (R_MOON + h[0])
        np.testing.assert_allclose(C_mi[k] @ sc.h_nav[i, 0:3], expected, atol=2e-5 * s)


def _chi2_band(n, level=0.99):
    a = (1 - level) / 2
    return chi2.ppf(a, n) / n, chi2.ppf(1 - a, n) / n


@pytest.mark.parametrize("gains", mc_.GAIN_MODES)
def test_dem_monte_carlo_nees_in_band_on_the_draped_traverse(gains):
    # the first 30 min of the traverse near Connecting Ridge (slopes to ~10 deg) with the vertical
    # channel free: odometry + NHC + DEM heights every 10 s (the DEM holds the vertical); both
    # filters' horizontal NEES in the 95 % band of the mean over n histories most of the time,
    # and the vertical error against the filter's sigma in its chi-square band
    T = 1800.0
    tr, d = D.traverse(t=tracks.time_grid(T, 1.0))
    sens = R.RoverSensors(sensors=("odometry", "nhc", "dem"), dem_interval=10.0, dem_cell=d.sigma)
    cov = covariance.covariance(
        tr,
        NAV,
        (),
        rover=sens,
        vertical="free",
        initial_position_sigma=30.0,
        decimate_s=60.0,
        store_gains=True,
    )
    n = 60
    mc = mc_.montecarlo(
        cov, tr, NAV, (), 29, np.arange(n), vertical="free", initial_position_sigma=30.0, gains=gains
    )
    lo, hi = mc_.nees_band(n)
    mean = np.mean(mc.nees[:, 1:], axis=0)
    inside = ((mean >= lo) & (mean <= hi)).mean()
    assert inside >= 0.8, mean
    vlo, vhi = _chi2_band(n)
    ratio2 = np.mean(mc.position_error[:, 1:, 2] ** 2, axis=0) / cov.position_sigma[::60][1:, 2] ** 2
    assert vlo * 0.8 < np.median(ratio2) < vhi * 1.2, ratio2
    # the DEM holds the vertical: below the DEM's own sigma, where the free channel would run off
    assert cov.position_sigma[-1, 2] < sens.dem_sigma


def test_dem_observables_replay_and_leave_the_other_sensors_draws_unchanged():
    # on a 10-deg plane: the simulated DEM height is its noise alone (the truth on the ground),
    # the filter replays from the observables bit for bit, and flying the DEM beside the
    # odometer leaves the odometer's draws as they were (the DEM's stream is its own)
    from lunarnav.core import strapdown

    plane = Plane(LAT, LON, math.tan(10.0 * DEG), 60.0 * DEG)
    spec = tracks.preset("circle", center_lat=LAT, center_lon=LON, duration=600.0, radius=300.0 / R_MOON)
    tr, _ = D.draped_track(spec, plane, tracks.time_grid(600.0, 1.0), sigma=40.0)
    hs = [0, 3]
    runs = {}
    for sensors in (("odometry",), ("odometry", "dem")):
        sens = R.RoverSensors(sensors=sensors, dem_interval=10.0)
        cov = covariance.covariance(tr, NAV, (), rover=sens, vertical="free", initial_position_sigma=10.0)
        runs[sensors] = mc = mc_.montecarlo(
            cov, tr, NAV, (), 8, hs, vertical="free", initial_position_sigma=10.0, keep_observables=True
        )
    mc = runs[("odometry", "dem")]
    errors, dth, dvm = mc_._sample_increments(tr, NAV, 8, np.asarray(hs))
    C0 = strapdown.initial_attitude(tr, errors)
    for b, obs in enumerate(mc.observables):
        sol = mc_.filter_history(cov, tr, NAV, (), dth[b], dvm[b], obs, C0[b], vertical="free")
        assert np.array_equal(sol.position_error, mc.position_error[b])
        dem = obs.mtype == DEM
        assert dem.sum() == 61 and np.all(obs.source[dem] == -1)
        np.testing.assert_allclose(obs.value[dem], obs.noise[dem], atol=1e-9)
        assert not np.any(obs.source_error[dem])
        odo = obs.mtype == R.TYPE_CODES["odometer_speed"]
        alone = runs[("odometry",)].observables[b]
        assert np.array_equal(obs.noise[odo], alone.noise[alone.mtype == R.TYPE_CODES["odometer_speed"]])


def test_dem_keys_and_the_cell_reach_the_rover_sensors_of_a_case():
    from lunarnav.study import aiding_config as acfg
    from lunarnav.study import scenario as S

    config = {
        "tracks": {"trav": {**S.track_to_config(D.TRAVERSE), "drape": {"dem": "south-pole"}}},
        "scenarios": {
            "s": {"tracks": ["trav", "circle"], "duration_h": 0.25, "vertical": "free", "histories": 2}
        },
        "aiding": {
            "cases": {
                "r": {
                    "scenario": "s",
                    "architectures": ["imu+odometry+nhc+dem"],
                    "rover": {"dem_sigma_m": 5, "dem_interval_s": 30},
                }
            }
        },
    }
    p = acfg.resolve_cases(config)["r"]
    sc = acfg.case_scenario(p)
    # the traverse lies on the shipped 40-m grid (its README), the circle on the smooth sphere
    rv = acfg.architecture_rover(p, "imu+odometry+nhc+dem", S.scenario_track(sc, "trav"))
    assert (rv.sensors, rv.dem_sigma, rv.dem_interval, rv.dem_cell) == (
        ("odometry", "nhc", "dem"),
        5.0,
        30.0,
        40.0,
    )
    assert acfg.architecture_rover(p, "imu+odometry+nhc+dem", S.scenario_track(sc, "circle")).dem_cell == 0.0
    for rover, msg in (
        ({"dem_sigma_m": 0}, r"rover.dem_sigma_m: must be a number in \(0, 10000\]"),
        ({"dem_interval_s": 2.5}, r"rover.dem_interval_s: must be a multiple of the IMU step 1 s"),
    ):
        bad = {**config["aiding"]["cases"]["r"], "rover": rover}
        with pytest.raises(ValueError, match=msg) as exc:
            acfg.resolve_cases({**config, "aiding": {"cases": {"r": bad}}})
        assert "\n" not in str(exc.value)


def _sky_source(tr, azimuth_deg, elevation_deg, kind, dist=50e3):
    """A source at an azimuth and elevation in the track's local level (east, north, up)."""
    from lunarnav.aiding.models import measurements as M
    from lunarnav.core.navigation_errors import C_ni_along

    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    d = np.array([math.sin(az) * math.cos(el), math.cos(az) * math.cos(el), math.sin(el)])
    r = tr.r_i + dist * np.einsum("nji,j->ni", C_ni_along(tr), d)
    return M.Source(f"{kind}{azimuth_deg}", kind, r, np.zeros_like(r), np.ones(tr.t.size, bool))


def _links(sigma):
    from lunarnav.aiding.models import measurements as M

    lk = M.LinkModel(
        range_sigma=sigma, range_rate_sigma=0.0, bias_sigma=0.0, interval=1.0, elevation_mask=-np.pi / 2
    )
    return {k: lk for k in ("beacon", "relay")}


def test_radio_fix_held_to_the_dem_between_the_known_height_and_the_3d_fix():
    # flat floor, four relays: a DEM height of vanishing noise is the height-known fix, one of
    # huge noise the unconstrained 3-D + clock fix (independent code paths of radiofix)
    from lunarnav.aiding.models import radiofix

    tr = tracks.make_track(tracks.preset("static", duration=4.0), tracks.time_grid(4.0, 1.0))
    srcs = [_sky_source(tr, a, e, "relay") for a, e in ((10, 20), (100, 35), (200, 50), (300, 65))]
    links = _links(2.0)
    known = radiofix.radio_fix(tr, srcs, links)
    tight = radiofix.radio_fix(tr, srcs, links, dem=R.RoverSensors(dem_sigma=1e-4))
    np.testing.assert_allclose(tight.position_sigma[:, :2], known.position_sigma[:, :2], rtol=1e-6)
    np.testing.assert_allclose(tight.clock_sigma, known.clock_sigma, rtol=1e-6)
    assert np.all(tight.position_sigma[:, 2] <= 1e-4)
    loose = radiofix.radio_fix(tr, srcs, links, dem=R.RoverSensors(dem_sigma=1e6))
    free = radiofix.radio_fix_3d(tr, srcs, links)
    np.testing.assert_allclose(loose.position_sigma, free.position_sigma, rtol=1e-6)


def test_radio_fix_on_a_slope_trades_the_height_against_the_horizontal_along_the_gradient():
    # a plane rising east (slope s), two beacons on the horizon to the north and east (ranges of
    # sigma S observe east and north only): the DEM height is the only vertical information and
    # its row (-s, 0, 1) couples up to east: P_ee = P_nn = S^2, P_uu = sigma_h^2 + s^2 S^2
    from lunarnav.aiding.models import radiofix

    s, S, sigma_h = math.tan(20.0 * DEG), 3.0, 10.0
    tr = _static_on(Plane(LAT, LON, s, 90.0 * DEG), duration=4.0)
    srcs = [_sky_source(tr, a, 0.0, "beacon") for a in (0.0, 90.0)]
    fix = radiofix.radio_fix(tr, srcs, _links(S), dem=R.RoverSensors(dem_sigma=sigma_h))
    assert fix.fix.all()
    np.testing.assert_allclose(fix.position_sigma[:, 0:2], S, rtol=1e-6)
    np.testing.assert_allclose(fix.position_sigma[:, 2], math.sqrt(sigma_h**2 + s**2 * S**2), rtol=1e-6)
    # held to the surface (the height known) the same geometry gives S, S and 0
    np.testing.assert_allclose(
        radiofix.radio_fix(tr, srcs, _links(S)).position_sigma, [[S, S, 0.0]] * 5, rtol=1e-6
    )


def test_the_scorecard_names_the_dem_a_draped_track_drives_on():
    import pandas as pd

    from lunarnav.report import aiding_tables as T

    params = {
        "scenario": {"tracks": {"trav": {"drape": {"dem": "south-pole"}}, "circle": {"kind": "circle"}}}
    }
    both = T.ground_text(pd.DataFrame({"track": ["trav", "circle"]}), params)
    assert (
        both.startswith("- Terrain: trav draped on the DEM (south-pole;")
        and "the others on the smooth" in both
    )
    assert "others" not in T.ground_text(pd.DataFrame({"track": ["trav"]}), params)
    assert T.ground_text(pd.DataFrame({"track": ["circle"]}), params).startswith("- A smooth Moon")

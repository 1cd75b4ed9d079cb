"""The mission presets (issue 29; docs/aiding.md, mission presets): each track drives what its
comment in the configuration says, from the preset's own parameters.

Physics, not the configuration read back: the distance driven is the integral of the track's
speed (its closed-form kinematics sampled at the scenario's rate, trapezoid rule), the stops are
where the rover is at rest, each move is the integral between two stops; these are compared
with what the preset's parameters give in closed form (one way ``L = 2 radius R_MOON``, out
and back ``2 L``; the cruise speed ``L / (T_d - r)`` with ``T_d = T - sum(stop + ramp)``, the
trapezoid on motion time) and with the published figures each preset cites. The viper-like
preset is the default run's (config/config.yaml); the others are opt-in (config/extras.yaml).
"""

import numpy as np
import pytest
import yaml
from conftest import ROOT
from snakemake.utils import update_config

from lunarnav.core import tracks
from lunarnav.core.constants import R_MOON
from lunarnav.study import aiding_config as acfg
from lunarnav.study import check

HOUR = 3600.0


def _config(extras=True):
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    if extras:
        update_config(cfg, yaml.safe_load((ROOT / "config" / "extras.yaml").read_text()))
    return cfg


@pytest.fixture(scope="module")
def cases():
    cfg = _config()
    for c in cfg["aiding"]["cases"].values():
        c.pop("montecarlo", None)  # the Monte Carlo needs the scenario cube, not these tests
    return acfg.resolve_cases(cfg)


#: Published figures each preset cites (V: its source in the configuration's comment), and
#: those we chose (U), beside the tolerance the preset meets them with.
#: name -> (one way / out and back, distance [m] and its tolerance, cruise speed [m/s] and its
#: tolerance, stops, longest move allowed [m] or None)
PRESETS = {
    # 0.2 m/s (VIPER's planned <= 0.2 m/s), 2.75 km in one 6-h shift (the radius quoted to
    # 5 digits), 26 stops
    "viper-like": ("leg", 2752.4, 1e-4, 0.2, 1e-4, 26, None),
    # 1 cm/s, 101.4 m in all, moves of at most 5 m (the ground's DEM)
    "pragyan-like": ("leg", 101.4, 1e-6, 0.01, 1e-6, 20, 5.0),
    # 200 m/h designed maximum (never above it), 1,613 m / 71 lunar days in one lunar day
    "yutu2-like": ("leg", 1613.0 / 71.0, 1e-3, 200.0 / 3600.0, 2e-3, 4, None),
    # 15 km/h, 20 km out and back, 4 stations
    "ltv-sortie": ("straight", 20000.0, 1e-6, 15.0 / 3.6, 1e-6, 4, None),
    # viper-like's 0.2 m/s on three Earth days: 8,156 m (our choice, 0.2 m/s x its motion
    # time), 78 stops and 2 overnight parks
    "viper-multiday": ("leg", 8156.0, 1e-6, 0.2, 1e-6, 80, None),
}


def _drive(case):
    sc = acfg.case_scenario(case)
    (name,) = case["tracks"]
    spec = sc.track(name)
    tr = tracks.make_track(spec, sc.time_grid())
    t = np.asarray(tr.t, float)
    s = np.asarray(tr.speed, float)
    d = np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(t))])
    return spec, sc, t, s, d


@pytest.mark.parametrize("name", PRESETS)
def test_preset_drives_what_it_documents(cases, name):
    shape, published_m, dist_tol, speed, tol, n_stops, longest = PRESETS[name]
    spec, sc, t, s, d = _drive(cases[name])
    assert spec.kind == shape
    # duration: the scenario's and the track's, on the scenario's grid
    assert t[-1] == pytest.approx(spec.duration) and sc.duration_s == pytest.approx(spec.duration)
    # distance driven = integral of the speed = the preset's geometry
    legs = 2 if shape == "straight" else 1
    geometric = legs * 2.0 * spec.radius * R_MOON
    assert d[-1] == pytest.approx(geometric, rel=1e-6)
    # ... and what the preset cites (22.7 m for Yutu-2: 1,613 m / 71 to 0.1 %)
    assert d[-1] == pytest.approx(published_m, rel=dist_tol)
    # stops: the rest windows, and the rover at rest inside each
    windows = spec.rest_windows
    assert len(windows) == n_stops
    for a, b in windows:
        inside = (t >= a) & (t <= b)
        assert inside.any() and np.max(s[inside]) < 1e-12
    # cruise speed in closed form from the preset's parameters: T_d the motion time, r the
    # trapezoid's real-time ramp (ramp_time runs on motion time)
    lost = sum(b - a + spec.stop_ramp for a, b in windows)
    T_d = spec.duration - lost
    r = spec.ramp_time * T_d / spec.duration
    v_closed = legs * 2.0 * spec.radius * R_MOON / (T_d - legs * r)
    assert np.max(s) == pytest.approx(v_closed, rel=1e-6)
    assert np.max(s) == pytest.approx(speed, rel=tol)
    if name == "yutu2-like":
        assert np.max(s) <= speed  # a designed maximum: never above it
    if longest is not None:
        # each move between two parked instants (the middle of each rest window)
        cuts = [0.0, *[(a + b) / 2 for a, b in windows], spec.duration]
        moves = np.diff(np.interp(cuts, t, d))
        assert len(moves) == n_stops + 1 and sum(moves) == pytest.approx(d[-1], rel=1e-9)
        assert max(moves) <= longest


def test_ltv_sortie_returns_to_its_base_and_the_others_end_away(cases):
    # the end's distance from the start (Moon-fixed chord): 0 out and back, the whole leg one way
    for name, (shape, *_rest) in PRESETS.items():
        spec, sc, *_ = _drive(cases[name])
        tr = tracks.make_track(spec, np.array([0.0, spec.duration]))
        gap = float(np.linalg.norm(tr.r_m[-1] - tr.r_m[0]))
        expected = 0.0 if shape == "straight" else 2.0 * R_MOON * np.sin(spec.radius)
        assert gap == pytest.approx(expected, abs=1e-6), name


def test_presets_resolve_as_rover_cases_with_honest_starts(cases):
    """Config validity (tests/test_config_valid.py style): the merged configuration checks as a
    study, every preset is an aiding case of its own scenario and starts honestly."""
    study = check.check_study(_config())
    for name in PRESETS:
        assert name in study.aiding and name in study.scenarios
        case = cases[name]
        assert case["scenario_name"] == name and case["tracks"] == [name]
        assert case["initial"] == "honest"
        assert case["geometry"] == "sky"
    # the default run carries viper-like alone, with its sensitivity table
    default = check.check_study(_config(extras=False))
    assert "viper-like" in default.aiding and default.aiding["viper-like"]["sensitivity"]
    assert not default.aiding["viper-like"]["montecarlo"]["architectures"]
    assert not {"pragyan-like", "yutu2-like", "ltv-sortie"} & set(default.aiding)
    # the Monte Carlo of viper-like (100 histories) is the extras', on a cube of 100 histories
    extras = check.check_study(_config())
    assert extras.aiding["viper-like"]["montecarlo"]["histories"] == 100
    assert extras.scenarios["viper-like"].histories == 100


def test_multiday_traverse_drives_three_shifts_and_parks_between_them(cases):
    """viper-multiday (config/extras.yaml): three 6-h driving shifts a day apart at viper-like's
    cadence, parked for 18 h 5 min between them, each shift's distance the closed form of its
    schedule: 0.2 m/s x (the shift's length - 26 stops x (280 s + 20 s) - half a 20-s ramp at
    each end), every ramp losing half its time at the cruise speed."""
    spec, sc, t, s, d = _drive(cases["viper-multiday"])
    day, shift, stop, ramp, v = 86400.0, 6 * HOUR, 280.0, 20.0, 0.2
    assert spec.duration == pytest.approx(2 * day + shift)  # 54 h: the third shift's end
    assert t.size - 1 == 194_400  # the 1-Hz covariance analysis' steps
    parks = [(a, b) for a, b in spec.rest_windows if b - a > stop]
    # each park from the end of a shift to the end of the first stop slot of the next day
    assert parks == [(k * day + shift, (k + 1) * day + stop) for k in range(2)]
    # the rover at rest over every park, the 18 h the IMU runs through
    for a, b in parks:
        inside = (t >= a) & (t <= b)
        assert np.max(s[inside]) < 1e-12 and b - a == pytest.approx(18 * HOUR + stop)
    # the shifts: [start, end] of driving, 26 short stops in each (viper-like's)
    shifts = [(0.0, shift), (day + stop, day + shift), (2 * day + stop, 2 * day + shift)]
    short = [(a, b) for a, b in spec.rest_windows if b - a == stop]
    assert len(short) == 78
    for a0, a1 in shifts:
        n = sum(a0 < a < a1 for a, _ in short)
        assert n == 26
        # the shift's distance: drive time at cruise = length - n (stop + ramp) - ramp / 2 x 2
        closed = v * ((a1 - a0) - n * (stop + ramp) - ramp)
        driven = np.interp(a1, t, d) - np.interp(a0, t, d)
        assert driven == pytest.approx(closed, rel=1e-6)
        assert np.max(s[(t >= a0) & (t <= a1)]) == pytest.approx(v, rel=1e-6)
    # 2,756 m on the first day (its first leg starts the traverse), 2,700 m on the others
    assert np.interp(shift, t, d) == pytest.approx(2756.0, rel=1e-6)
    assert d[-1] == pytest.approx(2756.0 + 2 * 2700.0, rel=1e-6)

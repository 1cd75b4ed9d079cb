"""The rover's own sensors as scalar measurement rows of the aided filter (covariance analysis).

Each sensor adds rows to the :class:`lunarnav.aiding.filter.schedule.Schedule` (Jacobian ``h_nav``
on ``[dr_i, dv_i, psi_i]`` at the true state, sparse extra entries, noise ``R``), with the
error-state conventions of :mod:`lunarnav.core.lincov` (``dr = r_nav - r``, ``dv = v_nav -
v`` inertial, ``C_ib,nav = (I - [psi x]) C_ib``). Ground velocity in body axes is
``v_b = C_bi (v_i - w x r_i)``; its navigated value errs by::

    d v_b = C_bi (dv - [w x] dr) - C_bi [v_rel x] psi,      v_rel = v_i - w x r_i

Sensors (:data:`SENSORS`; every noise default cited and tagged V = read in the source named,
U = not verified, a placeholder):

``odometry``
    forward body speed ``(1 + s) v_bx + n`` with an odometer scale-factor error ``s`` (an
    augmented random constant, ``odometer_scale_factor``; its row entry is ``v_bx``), noise
    0.05 m/s (V: the wheel-speed sensor of a NAVIGATION journal rover paper, rover-anchors
    sec. 2), scale factor 1 % (U: wheel-only dead reckoning of MER is quoted at ~10 % of
    distance, with slip; 1 % is a calibrated wheel on firm ground). Optional slip bursts
    (``odometer_slip_rate`` > 0, off by default): bursts start as a Poisson process of that
    rate, last ``odometer_slip_duration`` each, and while one (or more) is active the odometer
    over-reads by ``odometer_slip_fraction`` x the true speed (the wheels turn more than the
    ground goes by). They are part of the Monte Carlo's *truth* only
    (:func:`lunarnav.aiding.montecarlo.measurement_errors.measurement_errors`): the covariance
    analysis and the filter assume white noise, a mis-modelled case, unless ``odometer_slip_in_filter``
    inflates the odometer variance by the white noise of the same power at zero frequency:
    ``(f v_bx)^2 S_0 / dt_odo``, with ``S_0`` the bursts' autocovariance integrated over all
    lags (:attr:`RoverSensors.slip_psd0`; about ``rate duration^2``). Matching the spectrum at
    zero frequency is what makes the integrated error -- the distance over-read over a leg,
    the part that grows into position -- as large in the filter as in the truth (the
    equivalent white noise of a correlated process, Maybeck 1979, Stochastic Models,
    Estimation and Control vol. 1, sec. 4.11). The per-row variance is then larger than any
    single row's error (the bursts are rare and long), and the bursts' mean ``f v p`` acts
    as a scale factor the filter's ``odometer_scale_factor`` takes up (U: modelling choices,
    no published burst statistics used).
``nhc``
    non-holonomic constraint: lateral and vertical body velocity zero while driving,
    0.05 m/s (V: WVU ``corenav``, Kilic et al., nonHolonomic.m, R = 0.05 as coded; whether
    that is a variance or a sigma there is U).
``zupt``
    zero velocity while stopped, three inertial axes, 0.02 m/s (V: ``corenav`` zeroUpd.m).
``zaru``
    zero angular rate while stopped: the gyro output minus the Moon's rate in body axes
    observes the gyro biases (and the attitude through the Moon's rate), 0.01 rad/s on x, y
    and 0.0025 rad/s on z (V: ``corenav`` parameters.yaml), plus the gyro's own white
    noise ``ARW^2 / dt``. The row is written as *measured minus predicted*: the gyro output
    over one IMU interval ``dtheta~ / dt`` compensated with the estimated gyro errors, less
    the Moon's rate ``w`` in the navigated body axes, errs by
    ``d + m_g + s_g w_b + (c x w) . psi + w_g / dt`` (``c`` the body axis in frame ``i``;
    ``C_bi,nav w = C_bi w - C_bi [w x] psi``), so its entries are ``+1`` on the gyro bias and
    Gauss-Markov bias, ``w_b`` on the scale factor (sensor errors are true minus estimated)
    and ``C_bi [w x]`` on ``psi``. The ARW sample ``w_g`` of that interval also drove the
    attitude (``psi' = psi - C e_g``, cross-covariance ``-C ARW^2`` with the row's noise):
    the covariance analysis ignores that correlation. Using it would remove at most the
    fraction ``(ARW^2 / dt) / R`` of one step's attitude noise ``ARW^2 dt`` per update, and
    it biases the filter's own covariance only through the ``psi`` entries (``OMEGA_MOON``
    class), so it is negligible wherever ``R = zaru_sigma^2 + ARW^2 / dt >> ARW^2 / dt``
    (``docs/physics.md#aided-monte-carlo``).
``sun``
    Sun-sensor heading while the Sun is above ``sun_mask`` (and below ``sun_max_elevation``:
    at the zenith the Sun's azimuth fixes no heading; with terrain, ``sun_visible`` -- the
    Sun above the terrain's skyline plus ``sun_mask``, :func:`sun_usable` -- replaces the
    smooth sphere's ``elevation >= sun_mask``: the Sun behind a ridge gives no fix); heading
    error ``= (C_ni psi)_up``,
    noise ``sigma_sun / cos(elevation)`` (U: the Sun's azimuth error grows as the Sun
    climbs); 1.5 deg (V: MER Pancam Sun heading, Maimone, Cheng & Matthies 2007), down to
    0.1 deg for a dedicated Sun sensor.
``star``
    star-tracker attitude, three inertial axes of ``psi``, 5 arcsec (U: "arcsecond class"
    trackers quote 1-10 arcsec cross-boresight), every 10 s, boresight at the zenith, not
    used while the Sun is within ``star_sun_exclusion`` (30 deg, U) of the boresight.
``vo``
    visual odometry as a relative pose between cloned states (stochastic cloning,
    Roumeliotis & Burdick 2002, ICRA; Mourikis & Roumeliotis 2007, ICRA): over each baseline
    of ``vo_interval`` (10 s) from ``t0`` to ``t1`` the ground-fixed displacement in the
    start's body axes, ``C_bi(t0) (Rz(-w (t1 - t0)) r_i(t1) - r_i(t0))`` (the Moon carries
    the ground ~46 m in 10 s at the equator in inertial axes), one row per body axis. Its
    Jacobian: ``Rz(w dt)^T``-turned start axis on ``dr(t1)``, minus the start axis on the
    cloned ``dr(t0)`` and ``D x c`` on the cloned ``psi(t0)`` -- six augmented clone states
    (:data:`VO_CLONE_STATES`) copied from ``dr, psi`` at the end of every baseline start
    (:mod:`lunarnav.aiding.models.states`). Error per axis ``vo_fraction`` x the baseline's distance
    (1 %, the 1-2 % class of MER and Yutu, rover-anchors sec. 1: U as a per-baseline white
    error), floored at :data:`VO_FLOOR` x the baseline (1 mm/s, as the velocity rows before);
    a baseline in which the rover does not move gives no row; ``vo_dropout`` (0-1) of the
    others none (every ``1 / vo_dropout``-th, a deterministic pattern, so the covariance
    analysis stays reproducible); a dropped baseline does not stretch the next one (the
    pose is re-cloned at every start: :func:`vo_baselines`). The VO cannot see the heading:
    a heading error turns the track (cross-track ``psi_0`` x distance from the start). A white
    per-baseline error integrates to ``p sqrt(d L)`` for baselines of length ``L``, below the
    ``p d`` a systematic VO scale error would give: still optimistic there, said so (U).
    See ``docs/physics.md#visual-odometry-a-relative-pose-between-cloned-states``.
``zdu``
    zero-displacement update at rest: a rover that has not moved knows it, so over each rest
    (a stop or a park, ``speed <= AT_REST``) of at least ``zdu_min_rest`` its ground-fixed
    displacement is measured as zero, a relative-position row as the visual odometry's
    (the same clone states :data:`VO_CLONE_STATES`, copied at the rest's first sample; the
    same measurement function, :func:`lunarnav.aiding.models._observation_kernels.relative_position_value`,
    one row per body axis of the clone). One set of rows at the rest's last sample, not a row
    every second: what the rover does not know is one displacement (the wheels settling in
    the regolith, the suspension and the mast flexing thermally over a night), so rows through
    the rest against the same clone would count that one error as many independent ones.
    Noise ``zdu_sigma`` 1 cm per axis (U: settling of the order of mm-cm, no published value
    used). With visual odometry the clone is shared: the rest's clone waits for the end of a
    VO baseline still measured across the rest's start, and its row comes before the start of
    the VO baseline that drives off (:func:`clone_plan`). Between the clone and the row the
    filter's position sigma grows as without the update (at most ``dt^2 (R_zupt + q)`` per
    step under a ZUPT, ``tests/test_rover_stops.py``); at the row, a position variance ``P0``
    at the clone comes back to at most ``P0 + sigma^2`` per axis, and to ``P0 + G sigma^2 /
    (G + sigma^2)`` (``G`` the growth over the rest) where nothing else the rest observes tells
    about the start. See ``docs/physics.md#zero-displacement-update-at-rest``.
``dem``
    DEM height (terrain-referenced, zero clearance): the rover stands on the ground, so its
    navigated height against the DEM's height under the navigated position is a measurement
    of zero. The truth is the ground the track drives (its case's ``z`` axis is the surface
    normal ``n``: :func:`lunarnav.core.tracks.make_track`, a draped track's relief or the
    smooth sphere); the filter's DEM near the true position is the tangent plane there, so
    the row is ``N . dr`` with ``N = n / (n . u)`` (:func:`dem_normal`), in east, north, up
    ``(-g_E, -g_N, +1)`` for the gradient ``g`` (``dr = r_nav - r``: a navigated position above
    the ground reads high). It constrains the vertical and, through the gradient, the
    horizontal along the gradient only: with the vertical held, ``sigma = sigma_h / tan(slope)``
    along it and nothing across it; on a flat floor the vertical only (the surface-held
    case). The DEM's own error is the noise, ``sigma_h^2 = dem_sigma^2 + (tan(slope) dem_cell)^2
    / 12``: the product's stated vertical accuracy and the height change over a uniform
    position error within one cell (U: a modelling choice). ``dem_sigma`` 10 m (U: the LOLA
    radial accuracy issue 27 quotes, Smith et al. 2010 GRL 37 L18204 and 2017 Icarus 283 not
    read here; the shipped grids' README states no vertical accuracy and warns that the
    derived 40-m/200-m grids are offset by up to 140 m and registered to +-200 m, a bias this
    white model does not hold); ``dem_cell`` the cell of the finest DEM under a draped track
    (0 on the smooth sphere); every ``dem_interval`` 60 s (U: a DEM error is correlated over
    its cells and a rover at 0.35 m/s crosses a 40-m cell in about two minutes, so updates
    closer than a cell average one cell's error as if independent -- optimistic, said so).
    The curvature of the DEM over the navigation error is neglected (exact on a plane).

The closed-loop Monte Carlo (:mod:`lunarnav.aiding.montecarlo`) flies every sensor from
the same measurement functions (:mod:`lunarnav.aiding.models._observation_kernels`; the VO against
each history's clone of its navigated pose); the ZARU's truth is the IMU's own gyro output,
taken from the history's increments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lunarnav.aiding.models import states as _states
from lunarnav.aiding.models.measurements import MEASUREMENT_KINDS as _KINDS
from lunarnav.aiding.models.measurements import TYPE_CODES as _TYPES
from lunarnav.core import lincov as _lincov
from lunarnav.core.constants import DEG, OMEGA_MOON

__all__ = [
    "AT_REST",
    "SENSORS",
    "SENSOR_OF_CODE",
    "TYPE_CODES",
    "VO_CLONE_STATES",
    "RoverSensors",
    "clone_plan",
    "dem_noise",
    "dem_normal",
    "rest_windows",
    "rover_rows",
    "vo_baselines",
    "vo_starts",
]

#: The rover sensors, in the order of their rows.
SENSORS = ("odometry", "nhc", "zupt", "zaru", "sun", "star", "vo", "dem", "zdu")
#: Type codes of the rover rows: those of the ONE registry,
#: :data:`lunarnav.aiding.models.measurements.TYPE_CODES`, of the types each sensor delivers
#: (:data:`lunarnav.aiding.models.measurements.MEASUREMENT_KINDS`).
TYPE_CODES = {ty: _TYPES[ty] for s in SENSORS for ty in _KINDS[s]}
#: The sensor each rover type code belongs to (its Monte Carlo stream, :mod:`lunarnav.aiding.montecarlo`).
SENSOR_OF_CODE = {_TYPES[ty]: s for s in SENSORS for ty in _KINDS[s]}
#: Speed below which the rover counts as stopped [m/s] (tracks park exactly: 0).
AT_REST = 1e-6
#: The clone of the pose, position then attitude error, that the relative-position rows measure
#: against: the visual odometry's at each baseline start, the zero-displacement update's at the
#: start of each rest (one set of states for both: :func:`clone_plan`).
VO_CLONE_STATES = tuple(f"vo_clone_{q}_{a}" for q in ("dr", "psi") for a in "xyz")
#: Floor of the visual odometry's per-axis error rate [m/s]: ``sigma >= VO_FLOOR * baseline``.
VO_FLOOR = 1e-3


@dataclass(frozen=True)
class RoverSensors:
    """Which rover sensors fly and their noise (SI; defaults cited in the module docstring).

    Attributes
    ----------
    sensors : tuple of str
        Names of :data:`SENSORS`.
    odometer_sigma : float [m/s]
    odometer_scale_factor : float [-]
    odometer_interval, nhc_interval, zupt_interval, sun_interval : float [s]
    nhc_sigma : float [m/s]
    zupt_sigma : float [m/s]
    zaru_sigma : (3,) [rad/s]
    sun_sigma : float [rad]
    sun_mask : float [rad]
    sun_max_elevation : float [rad]
    sun_elevation : (n_time,) [rad] or None
        The Sun's elevation at the rover along the track (e.g. from
        :func:`lunarnav.sky.geometry.body_states`); None: no Sun sensor updates.
    sun_visible : (n_time,) bool or None
        Where the terrain does not hide the Sun, its skyline plus ``sun_mask``
        (:func:`lunarnav.sky.terrain_masks.blocked`); None: the smooth sphere (the Sun is
        usable above ``sun_mask``).
    star_sigma : float [rad]
    star_interval : float [s]
    star_sun_exclusion : float [rad]
    vo_fraction : float [-]
    vo_interval : float [s]
    vo_dropout : float [-], in [0, 1)
    odometer_slip_rate : float [1/s]
        Slip bursts per second (0: none; module docstring).
    odometer_slip_duration : float [s]
    odometer_slip_fraction : float [-]
        Extra odometer speed error during a burst, as a fraction of the true speed.
    odometer_slip_in_filter : bool
        The filter's odometer variance gains the white noise of the bursts' power at zero
        frequency (module docstring; else it does not know them).
    dem_sigma : float [m]
        The DEM's stated vertical accuracy (module docstring).
    dem_interval : float [s]
    dem_cell : float [m]
        Cell of the DEM under the track (0: none, the smooth sphere).
    zdu_sigma : float [m]
        The zero-displacement update's noise per axis (module docstring).
    zdu_min_rest : float [s]
        The shortest rest that gets a zero-displacement update (0: every stop and park).
    """

    sensors: tuple = ()
    odometer_sigma: float = 0.05
    odometer_scale_factor: float = 0.01
    odometer_interval: float = 1.0
    nhc_sigma: float = 0.05
    nhc_interval: float = 1.0
    zupt_sigma: float = 0.02
    zupt_interval: float = 1.0
    zaru_sigma: tuple = (0.01, 0.01, 0.0025)
    sun_sigma: float = 1.5 * DEG
    sun_interval: float = 600.0
    sun_mask: float = 0.0
    sun_max_elevation: float = 85.0 * DEG
    sun_elevation: np.ndarray = None
    sun_visible: np.ndarray = None
    star_sigma: float = 5.0 * DEG / 3600.0
    star_interval: float = 10.0
    star_sun_exclusion: float = 30.0 * DEG
    vo_fraction: float = 0.01
    vo_interval: float = 10.0
    vo_dropout: float = 0.0
    odometer_slip_rate: float = 0.0
    odometer_slip_duration: float = 30.0
    odometer_slip_fraction: float = 0.2
    odometer_slip_in_filter: bool = False
    dem_sigma: float = 10.0
    dem_interval: float = 60.0
    dem_cell: float = 0.0
    zdu_sigma: float = 0.01
    zdu_min_rest: float = 0.0

    def __post_init__(self):
        bad = [s for s in self.sensors if s not in SENSORS]
        if bad:
            raise ValueError(f"rover sensors: unknown {bad[0]!r}; allowed: {', '.join(SENSORS)}")
        if not 0.0 <= self.vo_dropout < 1.0:
            raise ValueError(f"rover vo_dropout: must be in [0, 1), got {self.vo_dropout!r}")
        if not (np.isfinite(self.zdu_sigma) and self.zdu_sigma > 0):
            raise ValueError(f"rover zdu_sigma: must be a finite number > 0 m, got {self.zdu_sigma!r}")
        if not (np.isfinite(self.dem_sigma) and self.dem_sigma > 0):
            raise ValueError(f"rover dem_sigma: must be a finite number > 0 m, got {self.dem_sigma!r}")
        for key in (
            "odometer_slip_rate",
            "odometer_slip_duration",
            "odometer_slip_fraction",
            "dem_cell",
            "zdu_min_rest",
        ):
            v = getattr(self, key)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"rover {key}: must be a finite number >= 0, got {v!r}")

    @property
    def slip_bursts(self):
        """Whether the odometer's truth has slip bursts."""
        return (
            "odometry" in self.sensors
            and self.odometer_slip_rate > 0
            and self.odometer_slip_duration > 0
            and self.odometer_slip_fraction > 0
        )

    @property
    def slip_active_fraction(self):
        """Share of the time at least one slip burst is active, ``1 - exp(-rate duration)``."""
        if not self.slip_bursts:
            return 0.0
        return -math.expm1(-self.odometer_slip_rate * self.odometer_slip_duration)

    @property
    def slip_psd0(self):
        """Two-sided spectral density at zero frequency of the slip indicator [s].

        The indicator is 1 while at least one burst (Poisson starts of rate ``lam``, each
        ``d`` long) is active. With ``q = exp(-lam d)`` the probability of no burst at a time,
        its autocovariance at lag ``|tau| < d`` is ``q (exp(-lam |tau|) - q)`` and 0 beyond,
        so the integral over all lags is ``2 q ((1 - q) / lam - d q)``; for rare bursts
        (``lam d << 1``) it is ``lam d^2``, the compound-Poisson value.
        """
        if not self.slip_bursts:
            return 0.0
        lam, d = self.odometer_slip_rate, self.odometer_slip_duration
        q = math.exp(-lam * d)
        return 2.0 * q * (-math.expm1(-lam * d) / lam - d * q)


def augmented_states(sensors, track=None):
    """The augmented states the sensors need: the odometer scale factor; the clone of the pose
    at each visual-odometry baseline start and each zero-displacement rest's start
    (:func:`clone_plan`, ``track`` needed), six states :data:`VO_CLONE_STATES` copying ``dr_i``
    and ``psi_i`` (:mod:`lunarnav.aiding.models.states`)."""
    out = []
    if "odometry" in sensors.sensors:
        out.append(_states.AugmentedState("odometer_scale_factor", "1", sensors.odometer_scale_factor))
    if "vo" in sensors.sensors or "zdu" in sensors.sensors:
        if track is None:
            name = "vo" if "vo" in sensors.sensors else "zdu"
            raise ValueError(f"rover {name}: its clone states need the track (the baseline starts)")
        starts = tuple(int(x) for x in clone_plan(track, sensors)[0])
        for name, src in zip(VO_CLONE_STATES, _lincov.NAV_NAMES[0:3] + _lincov.NAV_NAMES[6:9]):
            units = "m" if "dr" in name else "rad"
            out.append(_states.AugmentedState(name, units, 0.0, copies=src, copy_steps=starts))
    return out


def vo_starts(track, sensors):
    """IMU steps where a visual-odometry baseline starts (the pose is cloned): every
    ``vo_interval``, those whose baseline ends within the run (int64)."""
    n = track.t.size
    every = _every(sensors.vo_interval, float(track.dt), "vo")
    return np.arange(0, n - every, every, dtype=np.int64)


def vo_baselines(track, sensors):
    """The visual-odometry baselines that give a measurement: start and end steps ``k0, k1``
    (int64) and the distance driven over each [m] (trapezoid of the speed).

    Every baseline between :func:`vo_starts` and the next start; one in which the rover
    does not move gives none (as the velocity rows did at rest), and ``vo_dropout`` of the
    others none either (every ``1 / vo_dropout``-th, deterministic). A dropped baseline does
    not stretch the next one: the pose is re-cloned at every start, so the next measurement
    spans only its own baseline (the convention of a frame-to-frame VO that lost track).
    """
    k0 = vo_starts(track, sensors)
    every = _every(sensors.vo_interval, float(track.dt), "vo")
    k1 = k0 + every
    sp = np.asarray(track.speed, float)
    cum = np.r_[0.0, np.cumsum(0.5 * (sp[1:] + sp[:-1]) * float(track.dt))]
    dist = cum[k1] - cum[k0]
    keep = dist > AT_REST * every * float(track.dt)
    k0, k1, dist = k0[keep], k1[keep], dist[keep]
    if sensors.vo_dropout > 0.0:
        j = np.arange(k1.size)
        keep = np.floor(j * sensors.vo_dropout) == np.floor((j + 1) * sensors.vo_dropout)
        k0, k1, dist = k0[keep], k1[keep], dist[keep]
    return k0, k1, dist


def rest_windows(track):
    """The rests of ``track``: first and last IMU step of each run of samples at rest
    (``speed <= AT_REST``), (n_rest, 2) int64, in time order."""
    rest = np.asarray(track.speed) <= AT_REST
    edge = np.diff(rest.astype(np.int8))
    first = np.flatnonzero(edge == 1) + 1
    last = np.flatnonzero(edge == -1)
    if rest.size and rest[0]:
        first = np.r_[0, first]
    if rest.size and rest[-1]:
        last = np.r_[last, rest.size - 1]
    return np.stack([first, last], axis=1).astype(np.int64)


def clone_plan(track, sensors):
    """The steps the pose is cloned at and the zero-displacement rows: ``(copies, k0, k1)``.

    ``copies`` (int64, sorted): the IMU steps at whose end :data:`VO_CLONE_STATES` copy the
    pose (:mod:`lunarnav.aiding.models.states`); a row at step ``k`` measures against the
    copy of the latest of them before ``k``. Without ``zdu``: :func:`vo_starts` (unchanged).
    With it, for each rest ``[a, b]`` (:func:`rest_windows`) of at least ``zdu_min_rest``:
    the clone ``k0`` at ``a`` or, when a visual-odometry baseline with a row
    (:func:`vo_baselines`) spans ``a``, at that baseline's end (which is also a VO start); the
    row ``k1`` at ``b`` or, when a measured VO baseline starts inside the rest (the one that
    drives off), at its start; the VO starts in between dropped (their baselines do not move
    and give no row). Every VO row still sees its own baseline's clone.
    """
    vo, zdu = "vo" in sensors.sensors, "zdu" in sensors.sensors
    none = np.zeros(0, np.int64)
    starts = vo_starts(track, sensors) if vo else none
    if not zdu:
        return starts, none, none
    v0, v1 = vo_baselines(track, sensors)[0:2] if vo else (none, none)
    dt = float(track.dt)
    drop = np.zeros(starts.size, bool)
    k0, k1 = [], []
    for a, b in rest_windows(track):
        if b <= a or (b - a) * dt < sensors.zdu_min_rest * (1.0 - 1e-12):
            continue
        spans = (v0 < a) & (v1 > a)
        c = int(v1[spans].max()) if spans.any() else int(a)
        inside = v0[(v0 > c) & (v0 < b)]
        r = int(inside.min()) if inside.size else int(b)
        if r <= c:
            continue
        drop |= (starts > c) & (starts < r)
        k0.append(c)
        k1.append(r)
    k0, k1 = np.array(k0, np.int64), np.array(k1, np.int64)
    return np.union1d(starts[~drop], k0).astype(np.int64), k0, k1


def dem_normal(track):
    """``N = n / (n . u)`` (n, 3), inertial: the ground's normal ``n`` (the case's ``z`` axis,
    :func:`lunarnav.core.tracks.make_track`) scaled to unit vertical, ``u = r / |r|``; in east,
    north, up ``(-g_E, -g_N, 1)`` with ``g`` the ground's gradient [m/m] (module docstring)."""
    z = track.C_ib[:, :, 2]
    u = track.r_i / np.linalg.norm(track.r_i, axis=1, keepdims=True)
    return z / np.sum(z * u, axis=1, keepdims=True)


def dem_noise(sensors, N):
    """1-sigma [m] of a DEM height where the DEM's normal is ``N`` (..., 3) (:func:`dem_normal`,
    any frame): ``sqrt(dem_sigma^2 + tan(slope)^2 dem_cell^2 / 12)``, ``|N|^2 = 1 + tan(slope)^2``
    (module docstring)."""
    tan2 = np.maximum(np.sum(N * N, axis=-1) - 1.0, 0.0)
    return np.sqrt(sensors.dem_sigma**2 + tan2 * sensors.dem_cell**2 / 12.0)


def _every(interval, dt, name):
    n = int(round(interval / dt))
    if n < 1 or abs(n * dt - interval) > 1e-6 * interval:
        raise ValueError(
            f"rover {name} interval: must be a multiple of the IMU step {dt:g} s, got {interval:g}"
        )
    return n


def sun_usable(sensors, k):
    """Where a Sun fix is possible at samples ``k``: bool (len(k),).

    The Sun below ``sun_max_elevation`` and, on the smooth sphere (``sun_visible`` None),
    above ``sun_mask``; with terrain, not hidden by it (``sun_visible``: the skyline plus
    ``sun_mask``). Needs ``sun_elevation``.
    """
    el = np.asarray(sensors.sun_elevation, float)[k]
    if sensors.sun_visible is None:
        up = el >= sensors.sun_mask
    else:
        vis = np.asarray(sensors.sun_visible, bool)
        if vis.shape != np.shape(sensors.sun_elevation):
            shape = np.shape(sensors.sun_elevation)
            raise ValueError(f"rover sun_visible: must have shape {shape}, got {vis.shape}")
        up = vis[k]
    return up & (el <= sensors.sun_max_elevation)


def rover_rows(track, model, layout_names, sensors, K):
    """Rows ``(step, source, mtype, h_nav, idx, val, sigma, axis)`` of the rover sensors.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    model : lunarnav.core.imu.ImuModel (resolved)
    layout_names : sequence of str
        State names of the layout (to find the gyro biases and the scale factor).
    sensors : RoverSensors
    K : int
        Extra Jacobian entries per row.

    Returns
    -------
    list of tuples of arrays, as :func:`lunarnav.aiding.filter.schedule.schedule` concatenates them
    (source -1: no radio source; ``axis`` the body axis of a body-velocity row, the inertial
    axis of a ZUPT, ZARU or star-tracker row, 0 otherwise).
    """
    dt = float(track.dt)
    n = track.t.size
    names = list(layout_names)
    C_bi = np.swapaxes(track.C_ib, -1, -2)
    w = np.array([0.0, 0.0, OMEGA_MOON])
    W = np.array([[0.0, -w[2], 0.0], [w[2], 0.0, 0.0], [0.0, 0.0, 0.0]])
    v_rel = track.v_i - np.cross(w, track.r_i)
    at_rest = track.speed <= AT_REST
    rows = []

    def add(k, ty, hn, idx, val, sig, axis=0):
        rows.append(
            (
                k,
                np.full(k.size, -1),
                np.full(k.size, TYPE_CODES[ty]),
                hn,
                idx,
                val,
                np.broadcast_to(sig, k.size).copy(),
                np.full(k.size, axis, np.int64),
            )
        )

    def body_velocity_rows(k, axis):
        """``h_nav`` of body-axis ``axis`` of the ground velocity, (k.size, 9)."""
        c = C_bi[k, axis, :]  # row of C_bi
        hn = np.zeros((k.size, 9))
        hn[:, 0:3] = -c @ W
        hn[:, 3:6] = c
        # -c^T [v_rel x] psi = (v_rel x c) . psi
        hn[:, 6:9] = np.cross(v_rel[k], c)
        return hn

    s = sensors.sensors
    if "odometry" in s:
        every = _every(sensors.odometer_interval, dt, "odometry")
        k = np.arange(0, n, every)
        idx = np.full((k.size, K), -1, np.int64)
        val = np.zeros((k.size, K))
        idx[:, 0] = names.index("odometer_scale_factor")
        val[:, 0] = np.einsum("nj,nj->n", C_bi[k, 0, :], v_rel[k])  # v_bx
        sig = sensors.odometer_sigma
        if sensors.odometer_slip_in_filter and sensors.slip_bursts:
            burst = sensors.odometer_slip_fraction * val[:, 0]
            sig = np.sqrt(sig**2 + burst**2 * sensors.slip_psd0 / (every * dt))
        add(k, "odometer_speed", body_velocity_rows(k, 0), idx, val, sig)
    if "nhc" in s:
        k = np.arange(0, n, _every(sensors.nhc_interval, dt, "nhc"))
        k = k[~at_rest[k]]
        for axis, ty in ((1, "nhc_lateral"), (2, "nhc_vertical")):
            add(k, ty, body_velocity_rows(k, axis), *_no_extra(k.size, K), sensors.nhc_sigma, axis)
    if "zupt" in s:
        k = np.arange(0, n, _every(sensors.zupt_interval, dt, "zupt"))
        k = k[at_rest[k]]
        for axis in range(3):
            hn = np.zeros((k.size, 9))
            hn[:, 0:3] = -W[axis]
            hn[:, 3 + axis] = 1.0
            add(k, "zupt", hn, *_no_extra(k.size, K), sensors.zupt_sigma, axis)
    if "zaru" in s:
        k = np.arange(0, n, _every(sensors.zupt_interval, dt, "zaru"))
        k = k[at_rest[k]]
        w_b = np.einsum("nij,j->ni", C_bi[k], w)
        for axis, a in enumerate("xyz"):
            hn = np.zeros((k.size, 9))
            # measured minus predicted: the predicted Moon rate in body axes C_bi,nav w =
            # C_bi (I + [psi x]) w errs by -C_bi [w x] psi, so the row's entry is +C_bi [w x]
            hn[:, 6:9] = C_bi[k, axis, :] @ W
            idx, val = _no_extra(k.size, K)
            idx[:, 0], val[:, 0] = names.index(f"gyro_bias_{a}"), 1.0
            if f"gyro_gm_{a}" in names:
                idx[:, 1], val[:, 1] = names.index(f"gyro_gm_{a}"), 1.0
            idx[:, 2], val[:, 2] = names.index(f"gyro_scale_factor_{a}"), w_b[:, axis]
            sig = math.sqrt(sensors.zaru_sigma[axis] ** 2 + model.gyro_arw**2 / dt)
            add(k, "zaru", hn, idx, val, sig, axis)
    if "sun" in s and sensors.sun_elevation is not None:
        el = np.asarray(sensors.sun_elevation, float)
        if el.shape != (n,):
            raise ValueError(f"rover sun_elevation: must have shape ({n},), got {el.shape}")
        k = np.arange(0, n, _every(sensors.sun_interval, dt, "sun"))
        k = k[sun_usable(sensors, k)]
        C_ni = track.C_nb[k] @ C_bi[k]  # true local level (east, north, up) <- inertial
        hn = np.zeros((k.size, 9))
        hn[:, 6:9] = C_ni[:, 2, :]  # heading error = up component of the attitude error
        add(k, "sun_heading", hn, *_no_extra(k.size, K), sensors.sun_sigma / np.cos(el[k]))
    if "star" in s:
        k = np.arange(0, n, _every(sensors.star_interval, dt, "star"))
        if sensors.sun_elevation is not None:
            el = np.asarray(sensors.sun_elevation, float)
            k = k[(0.5 * math.pi - el[k]) > sensors.star_sun_exclusion]  # Sun off the boresight
        for axis in range(3):
            hn = np.zeros((k.size, 9))
            hn[:, 6 + axis] = 1.0
            add(k, "star_attitude", hn, *_no_extra(k.size, K), sensors.star_sigma, axis)

    def relative_rows(k0, k1, sig, ty):
        """Rows of the ground-fixed displacement from the clone at ``k0`` to ``k1`` in the
        clone's body axes (the visual odometry's and the zero-displacement update's)."""
        clone = [names.index(c) for c in VO_CLONE_STATES]
        ang = -OMEGA_MOON * (k1 - k0) * dt
        ca, sa = np.cos(ang), np.sin(ang)
        rot = np.zeros((k1.size, 3, 3))  # Rz(-w (t1 - t0))
        rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1], rot[:, 2, 2] = ca, -sa, sa, ca, 1.0
        D = np.einsum("nij,nj->ni", rot, track.r_i[k1]) - track.r_i[k0]
        for axis in range(3):
            c = C_bi[k0, axis, :]  # start body axis, inertial components
            hn = np.zeros((k1.size, 9))
            hn[:, 0:3] = np.einsum("nj,nji->ni", c, rot)  # c^T Rz on dr(t1)
            idx, val = _no_extra(k1.size, K)
            idx[:, 0:6] = clone
            val[:, 0:3] = -c  # on the cloned dr(t0)
            val[:, 3:6] = np.cross(D, c)  # on the cloned psi(t0): c_nav = c + c x psi
            add(k1, ty, hn, idx, val, sig, axis)

    if "vo" in s:
        k0, k1, dist = vo_baselines(track, sensors)
        # ground-fixed displacement in the start's body axes (module docstring)
        sig = np.maximum(sensors.vo_fraction * dist, VO_FLOOR * (k1 - k0) * dt)
        relative_rows(k0, k1, sig, "vo_displacement")
    if "dem" in s:
        k = np.arange(0, n, _every(sensors.dem_interval, dt, "dem"))
        N = dem_normal(track)[k]
        hn = np.zeros((k.size, 9))
        hn[:, 0:3] = N
        add(k, "dem_height", hn, *_no_extra(k.size, K), dem_noise(sensors, N))
    if "zdu" in s:
        _, k0, k1 = clone_plan(track, sensors)
        relative_rows(k0, k1, sensors.zdu_sigma, "zero_displacement")
    return rows


def _no_extra(m, K):
    return np.full((m, K), -1, np.int64), np.zeros((m, K))

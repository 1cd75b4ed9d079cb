"""Radiometric measurement models and their Jacobians w.r.t. the LinCov error state.

Measurement kinds (one per source kind)
---------------------------------------
``earth`` / ``dsn``
    Two-way range ``rho = |r_s - r|`` and two-way range-rate ``rho_dot = u . (v_s - v)``
    between the rover (``r, v``) and a source (``r_s, v_s``), all inertial (frame ``i``),
    ``u = (r_s - r) / rho`` the unit line of sight from the rover to the source.
``relay``
    One-way pseudorange ``rho + b`` and pseudorange-rate ``rho_dot + d`` with the
    rover's clock bias ``b`` [m] and drift ``d`` [m/s] (clock states of the filter);
    the satellite ephemeris error enters as a per-satellite range bias (the signal-in-
    space part of the user range error), the receiver noise as white noise.
``beacon``
    Two-way range to a surface beacon, only within the two-ended radio horizon.

Jacobians (error state ``x = [dr_i, dv_i, psi_i, ...]``, ``dr = r_nav - r_true``)
-------------------------------------------------------------------------------------
With the predicted measurement ``h(x_nav)`` and the innovation ``y = h(x_nav) - z``::

    d rho / d dr       = -u^T
    d rho_dot / d dr   = -(v_s - v)^T (I - u u^T) / rho
    d rho_dot / d dv   = -u^T

(``d u / d r = -(I - u u^T) / rho``); pseudoranges add ``+1`` on the clock bias (range)
or drift (rate) and ``+1`` on their bias state. The attitude and sensor states do not
enter directly: they are observed only through the dynamics.

Light time
----------
The geometry is instantaneous (no light time). Over the one-way light time
``tau = rho / c`` the source moves by ``|v_s,perp| tau`` across the line of sight, so the
line of sight used in the Jacobian turns by about ``dtheta = |v_s,perp| tau / rho =
|v_s,perp| / c`` (:func:`light_time_los_change`), whatever the distance. For the Earth
seen from the Moon (``tau`` = 1.28 s, the Earth-Moon relative speed ~1.0 km/s plus the
stations' 0.46 km/s spin) ``dtheta`` ~ 5e-6 rad: the sensitivity ``-u`` changes by 5 ppm,
and even a 5-km position error maps into less than 3 cm of range through it (far below
the 1-m range noise). For a relay satellite (speed <= 2 km/s) ``dtheta`` <= 7e-6 rad
(< 4 cm from a 5-km error) and for a beacon it is zero. The effect on the sensitivities is
therefore negligible;
``tests/test_measurements.py`` computes it for these cases. (Light time matters for the
measured *value* in real processing, not for the covariance analysis here, in which the
simulated measurements use the same instantaneous model.)

Defaults and their sources (V = read in the source, C = computed, U = unverified)
--------------------------------------------------------------------------------
* DSN two-way range 1 m white per 60 s point + 2 m bias redrawn at the start of each pass
  (``bias_model="pass"``) (U/V mix; the LRO
  requirement is 10 m, Morinelli et al. NTRS 20100017175, V; Lunar Prospector weights
  2 m, Lee et al. JASS 34(3) 2017, V); two-way Doppler 0.1 mm/s at 60 s (DSN 810-005, U);
  DSN/rover elevation mask 10 deg (U) -- rover-side geometric horizon 0 deg by default.
* Relay one-way pseudorange: a signal-in-space error per satellite that grows with the age
  of the navigation message as a random walk restarted at each upload,
  ``sigma(age)^2 = (1 m)^2 + (3.2 m)^2 age/h``: ATLAS (NAVIGATION 72(2), navi.701, V) bounds
  the SISE at 20 m after 10 h at the 95th percentile and after 6 h at the 99th -- 1-sigma
  10.2 m and 7.8 m, i.e. 3.23 and 3.17 m/sqrt(h): both percentiles fit a sqrt(age) growth
  (C); 1 m just after an upload (U); uploads every 3 h (the ~3-h navigation-message cycle
  of Iess et al., NAVIGATION navi.713, V; their 25 m at 99 % is 9.7 m 1-sigma at 3 h, a
  growth 1.7 times ATLAS's, kept as a sensitivity), satellite ``j`` of ``n`` uploaded at
  ``j/n`` of the cycle (U). Mean 1-sigma over the cycle 4.1 m, against the lunar UERE
  3.86 m of NAVIGATION 70(4), navi.613, 2023 (V). The satellite clock (time
  synchronisation) error is a second process of the same kinds, 0 by default (the SISE
  figures above include it). Receiver noise 1 m (U); pseudorange-rate 5 mm/s (U); mask
  5 deg (navi.613 uses 5 deg, V); update every 10 s (U). The random constant of 10 m
  (earlier default) is kept as ``bias_model="constant"``, the optimistic bound.
* Beacon two-way range 1 m (U), survey error 0.2 m as a random constant (DLCNS reference
  beacon class, Eng. Proc. 88(1):18, V), mast 10 m and rover antenna 2 m: line of sight
  8.5 km on a smooth sphere (C).
* Rover clock (relay only): two-state model driven by the oscillator's ``h_0`` (white
  frequency) and ``h_-2`` (random-walk frequency) coefficients; OCXO class
  ``h_0 = 8e-20``, ``h_-2 = 4e-23`` (Brown & Hwang, Introduction to Random Signals and
  Applied Kalman Filtering, table of typical Allan-variance coefficients; U).
"""

from dataclasses import dataclass

import numpy as np

from lunarnav.aiding.models import sensors as _sensors
from lunarnav.core.constants import C_LIGHT, DEG

__all__ = [
    "DEFAULT_CLOCK",
    "ERROR_MODELS",
    "DEFAULT_LINKS",
    "FAMILY_OF_CODE",
    "MEASUREMENT_KINDS",
    "RETIRED_CODES",
    "TYPE_CODES",
    "ClockModel",
    "LinkModel",
    "Source",
    "clock_process_noise",
    "elevation",
    "light_time_los_change",
    "line_of_sight",
    "range_jacobian",
    "range_rate_jacobian",
]

#: Measurement types delivered by each source kind (``range``/``range_rate`` two-way,
#: ``pseudorange``/``pseudorange_rate`` one-way with the rover clock) and by each rover sensor
#: (:data:`lunarnav.aiding.models.sensors.REGISTRY`: each a kind of its own, source -1 in a
#: schedule).
MEASUREMENT_KINDS = {
    "earth": ("range", "range_rate"),
    "dsn": ("range", "range_rate"),
    "relay": ("pseudorange", "pseudorange_rate"),
    "beacon": ("range",),
    **{s.name: s.types for s in _sensors.REGISTRY},
}
#: The radio types' codes and their compiled measurement function's family
#: (:data:`lunarnav.aiding.models.sensors.FAMILIES`).
_RADIO_TYPES = {
    "range": (0, "range"),
    "range_rate": (1, "range_rate"),
    "pseudorange": (2, "range"),
    "pseudorange_rate": (3, "range_rate"),
}
#: Type codes no type may take again (17: the visual odometry as a body velocity, before the
#: cloned relative pose).
RETIRED_CODES = (17,)
#: Integer codes of the measurement types (used in schedules and Monte Carlo streams): the
#: radio types, then the rover sensors' (:mod:`lunarnav.aiding.models.sensors`).
TYPE_CODES = {
    **{ty: code for ty, (code, _) in _RADIO_TYPES.items()},
    **{ty: kind.code for ty, kind in _sensors.KINDS.items()},
}
if len(set(TYPE_CODES.values())) != len(TYPE_CODES) or set(RETIRED_CODES) & set(TYPE_CODES.values()):
    raise ValueError("measurement types: a type code is taken twice or retired")
#: The family index (into :data:`lunarnav.aiding.models.sensors.FAMILIES`) of each type code,
#: int64 indexed by code (0, ``none``, where no type or a type :func:`evaluate
#: <lunarnav.aiding.models._observation_kernels.evaluate>` does not dispatch): what the compiled
#: kernels branch on.
FAMILY_OF_CODE = np.zeros(max(TYPE_CODES.values()) + 1, np.int64)
for _ty, (_code, _family) in _RADIO_TYPES.items():
    FAMILY_OF_CODE[_code] = _sensors.FAMILIES.index(_family)
for _kind in _sensors.KINDS.values():
    FAMILY_OF_CODE[_kind.code] = _sensors.FAMILIES.index(_kind.family)
FAMILY_OF_CODE.setflags(write=False)


@dataclass(frozen=True)
class Source:
    """A radio source along a track (the attributes of ``sky.SourceGeometry`` the filter uses).

    Attributes
    ----------
    name : str
    kind : str
        ``"earth"``, ``"dsn"``, ``"relay"`` or ``"beacon"``.
    r_i, v_i : array (n_time, 3) [m, m/s]
        Position and velocity of the source in the track's inertial frame ``i``.
    visible : bool array (n_time,)
        Both ends see each other (occultation, station masks, radio horizon); the
        rover-side elevation mask of the :class:`LinkModel` is applied on top.
    """

    name: str
    kind: str
    r_i: np.ndarray
    v_i: np.ndarray
    visible: np.ndarray


#: Time behaviour of a source-side range error (:class:`LinkModel`): a random constant over
#: the run, a first-order Gauss-Markov process, a random walk that restarts at every
#: navigation-message upload (the error grows with the message's age), or a random
#: constant redrawn at the start of every pass (a station's per-pass bias).
ERROR_MODELS = ("constant", "gauss-markov", "message-age", "pass")


@dataclass(frozen=True)
class LinkModel:
    """Noise, source-side errors, rate and mask of one source kind (SI).

    Attributes
    ----------
    range_sigma : float [m]
        White noise of one range (or pseudorange) point; <= 0 disables ranges.
    range_rate_sigma : float [m/s]
        White noise of one range-rate point; <= 0 disables range-rates.
    bias_sigma : float [m]
        1-sigma of the source-side range error per source (DSN station bias, relay
        signal-in-space error, beacon survey error); 0: none. For ``message-age`` the
        1-sigma just after an upload.
    interval : float [s]
        Time between measurement epochs (a multiple of the IMU step).
    elevation_mask : float [rad]
        Minimum elevation of the source above the rover's local horizontal.
    min_range : float [m]
        Measurements closer than this are not used (default 0). For the beacon: near the
        mast a range constrains mostly the (known) height and is so nonlinear that the
        filter linearised about the truth needs ``range >> position sigma``; the default
        200 m keeps it an order of magnitude above the priors used here (U: a modelling
        choice, not a hardware limit).
    bias_model : str
        One of :data:`ERROR_MODELS` (default ``"constant"``).
    bias_tau : float [s]
        Correlation time of the ``gauss-markov`` error.
    bias_growth : float [m/sqrt(s)]
        ``message-age``: the error is a random walk from the upload, ``sigma(age)^2 =
        bias_sigma^2 + bias_growth^2 age``.
    upload_interval : float [s]
        ``message-age``: time between navigation-message uploads of one satellite
        (satellite ``j`` of ``n`` is uploaded at ``(j/n + i) upload_interval``, i = 0, 1, ...).
    clock_sigma, clock_model, clock_tau, clock_growth : float [m], str, float [s], float [m/sqrt(s)]
        The satellite clock (time synchronisation) error, a second source-side process of
        the same kinds (reset at the same uploads); 0: none.
    """

    range_sigma: float
    range_rate_sigma: float
    bias_sigma: float
    interval: float
    elevation_mask: float
    min_range: float = 0.0
    bias_model: str = "constant"
    bias_tau: float = 3600.0
    bias_growth: float = 0.0
    upload_interval: float = 10800.0
    clock_sigma: float = 0.0
    clock_model: str = "constant"
    clock_tau: float = 3600.0
    clock_growth: float = 0.0

    def __post_init__(self):
        for name in (
            "range_sigma",
            "range_rate_sigma",
            "bias_sigma",
            "interval",
            "elevation_mask",
            "min_range",
            "bias_tau",
            "bias_growth",
            "upload_interval",
            "clock_sigma",
            "clock_tau",
            "clock_growth",
        ):
            v = float(getattr(self, name))
            if not np.isfinite(v):
                raise ValueError(f"aiding link {name}: must be a finite number, got {v!r}")
            object.__setattr__(self, name, v)
        if self.interval <= 0:
            raise ValueError(f"aiding link interval: must be > 0 s, got {self.interval!r}")
        if not -np.pi / 2 <= self.elevation_mask <= np.pi / 2:
            raise ValueError(
                f"aiding link elevation_mask: must be in [-90, 90] deg, got {self.elevation_mask!r}"
            )
        for name in ("bias_model", "clock_model"):
            if getattr(self, name) not in ERROR_MODELS:
                got = getattr(self, name)
                raise ValueError(f"aiding link {name}: must be one of {', '.join(ERROR_MODELS)}, got {got!r}")
        for name in ("bias_tau", "clock_tau", "upload_interval"):
            if getattr(self, name) <= 0:
                raise ValueError(f"aiding link {name}: must be > 0 s, got {getattr(self, name)!r}")

    def processes(self):
        """The source-side error processes: list of ``(part, model, sigma, tau, growth)``.

        ``part`` is ``"bias"`` (orbit / station / survey error) or ``"clock"`` (satellite
        clock); processes with zero sigma and zero growth are left out.
        """
        out = []
        for part, model, sigma, tau, growth in (
            ("bias", self.bias_model, self.bias_sigma, self.bias_tau, self.bias_growth),
            ("clock", self.clock_model, self.clock_sigma, self.clock_tau, self.clock_growth),
        ):
            if sigma > 0 or (model == "message-age" and growth > 0):
                out.append((part, model, sigma, tau, growth if model == "message-age" else 0.0))
        return out

    @property
    def source_error_variance(self):
        """Variance [m^2] of the source-side range error at a random epoch.

        ``sigma^2`` per process; for ``message-age`` its mean over the upload cycle,
        ``sigma^2 + growth^2 upload_interval / 2`` (what one epoch alone sees).
        """
        var = 0.0
        for _part, model, sigma, _tau, growth in self.processes():
            var += sigma**2 + (growth**2 * self.upload_interval / 2.0 if model == "message-age" else 0.0)
        return var


@dataclass(frozen=True)
class ClockModel:
    """Rover oscillator (two-state clock: bias [m], drift [m/s]).

    Attributes
    ----------
    h0, hm2 : float
        Allan-variance power-law coefficients (white and random-walk frequency noise).
    bias_sigma : float [m]
        Initial 1-sigma clock bias (times c).
    drift_sigma : float [m/s]
        Initial 1-sigma clock drift (fractional frequency times c).
    """

    h0: float = 8e-20
    hm2: float = 4e-23
    bias_sigma: float = 300.0
    drift_sigma: float = 3.0


#: The two-way link to an Earth station (kinds ``earth`` and ``dsn``: one link, two names).
_EARTH_LINK = LinkModel(
    range_sigma=1.0,
    range_rate_sigma=1e-4,
    bias_sigma=2.0,
    interval=60.0,
    elevation_mask=0.0,
    bias_model="pass",
)

#: Cited defaults per source kind (module docstring; engineering values in config).
DEFAULT_LINKS = {
    "dsn": _EARTH_LINK,
    "earth": _EARTH_LINK,
    "relay": LinkModel(
        range_sigma=1.0,
        range_rate_sigma=5e-3,
        bias_sigma=1.0,
        interval=10.0,
        elevation_mask=5.0 * DEG,
        bias_model="message-age",
        bias_growth=3.2 / np.sqrt(3600.0),
        upload_interval=3.0 * 3600.0,
    ),
    "beacon": LinkModel(
        range_sigma=1.0,
        range_rate_sigma=0.0,
        bias_sigma=0.2,
        interval=1.0,
        elevation_mask=-90.0 * DEG,
        min_range=200.0,
    ),
}
DEFAULT_CLOCK = ClockModel()


def line_of_sight(r, r_s):
    """Range and unit line of sight from the rover to a source.

    Parameters
    ----------
    r, r_s : array (..., 3) [m]
        Rover and source positions (same frame).

    Returns
    -------
    rho : array (...) [m]
    u : array (..., 3)
        ``(r_s - r) / rho``.
    """
    d = np.asarray(r_s, float) - np.asarray(r, float)
    rho = np.linalg.norm(d, axis=-1)
    return rho, d / rho[..., None]


def elevation(r, r_s):
    """Elevation [rad] of a source above the rover's local horizontal (spherical up ``r/|r|``).

    Parameters
    ----------
    r, r_s : array (..., 3) [m]
    """
    _, u = line_of_sight(r, r_s)
    up = np.asarray(r, float) / np.linalg.norm(r, axis=-1)[..., None]
    return np.arcsin(np.clip(np.sum(u * up, axis=-1), -1.0, 1.0))


def range_jacobian(r, r_s):
    """``d rho / d dr`` (..., 3) = ``-u``."""
    return -line_of_sight(r, r_s)[1]


def range_rate_jacobian(r, v, r_s, v_s):
    """Range-rate and its Jacobians.

    Parameters
    ----------
    r, v, r_s, v_s : array (..., 3) [m, m/s], inertial

    Returns
    -------
    rho_dot : array (...) [m/s]
    H_r : array (..., 3) [1/s]
        ``-(v_s - v)^T (I - u u^T) / rho``.
    H_v : array (..., 3)
        ``-u``.
    """
    rho, u = line_of_sight(r, r_s)
    dv = np.asarray(v_s, float) - np.asarray(v, float)
    rd = np.sum(u * dv, axis=-1)
    H_r = -(dv - rd[..., None] * u) / rho[..., None]
    return rd, H_r, -u


def light_time_los_change(r, r_s, v_s, v=None):
    """Angle [rad] the line of sight turns during the one-way light time.

    ``|v_rel,perp| tau / rho`` with ``tau = rho / c``: the change of the sensitivity
    ``-u`` that neglecting light time makes (module docstring).

    Parameters
    ----------
    r, r_s, v_s : array (..., 3) [m, m/s]; v : rover velocity (default 0)
    """
    rho, u = line_of_sight(r, r_s)
    vr = np.asarray(v_s, float) - (0.0 if v is None else np.asarray(v, float))
    vperp = vr - np.sum(vr * u, axis=-1)[..., None] * u
    return np.linalg.norm(vperp, axis=-1) * (rho / C_LIGHT) / rho


def clock_process_noise(clock, dt):
    """Discrete process noise of the two-state clock ``[b, d]`` [m, m/s] over ``dt`` [s].

    ``S_f = h0/2``, ``S_g = 2 pi^2 h_-2`` (fractional-frequency PSDs), times ``c^2``::

        Q = c^2 [[S_f dt + S_g dt^3/3, S_g dt^2/2], [S_g dt^2/2, S_g dt]]

    Returns
    -------
    q : array (3,)
        ``Q_bb, Q_bd, Q_dd``.
    """
    sf = 0.5 * clock.h0 * C_LIGHT**2
    sg = 2.0 * np.pi**2 * clock.hm2 * C_LIGHT**2
    return np.array([sf * dt + sg * dt**3 / 3.0, sg * dt**2 / 2.0, sg * dt])

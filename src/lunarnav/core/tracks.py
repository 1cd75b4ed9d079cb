"""Analytic truth tracks of a rover on the surface of a spherical, rotating Moon.

A track gives, on a time grid (1 Hz, 0..21600 s inclusive by default), the rover's
position, velocity and acceleration in the Moon-fixed and inertial frames, latitude,
longitude and height, speed, heading, the attitude of the IMU case, the true angular
rate and specific force in case axes, and the exact angle and velocity increments
over every sampling interval. Everything is closed form: there are no finite
differences anywhere in this module.

One formula serves all tracks
-----------------------------
Geometry. Every path is a circle on the sphere with pole unit vector ``c``
(Moon-fixed), angular radius ``rho`` and orthonormal ``a, b`` perpendicular to ``c``::

    p(theta) = R_h [cos(rho) c + sin(rho) (cos(theta) a + sin(theta) b)],  R_h = R_MOON + height

so ``|p| = R_h`` and ``|dp/dtheta| = R_h sin(rho)``: arc length ``s = R_h sin(rho) theta``.

* ``circle``: ``c`` = up at the centre (``+x`` for (0 N, 0 E)), ``rho`` = ``radius``,
  ``a`` = local north at the centre (``theta = 0`` is the north point, (0.496 N, 0 E) for
  the preset), ``b = direction * east`` (``direction = +1`` starts heading east, i.e. the
  rover goes round clockwise seen from above).
* ``straight``: a great circle (``rho = pi/2``, ``cos(rho)`` set to 0 exactly). With
  ``u0`` = up at the centre and ``d0`` the unit vector of ``azimuth`` at the centre,
  ``a = cos(radius) u0 - sin(radius) d0`` is the start point and
  ``b = sin(radius) u0 + cos(radius) d0`` the outbound direction there; ``c = a x b``.
  ``theta`` is the arc angle from the start point; the segment ``theta in [0, 2 radius]``
  is centred on (center_lat, center_lon) and its azimuth there is ``azimuth``. The
  preset runs from (0 N, -0.496 E) east to (0 N, +0.496 E) and back.
* ``static``: a great circle through the centre with ``a`` = up there and ``b`` the
  unit vector of ``heading``; ``theta = 0`` for ever.
* ``leg``: the straight track's great-circle segment driven once, from the start point to
  the far end (``theta`` from 0 to ``2 radius``), one leg over the whole duration and no
  turn: an open (point-to-point) traverse.

Kinematics. ``theta(t) = s(t) / (R_h sin(rho))`` with a per-leg arc-length profile
``s(tau)`` of leg length ``L`` and leg duration ``T`` with analytic ``s, sdot, sddot``:

* ``constant``: ``sdot = L / T``;
* ``half-sine``: ``sdot = vmax sin(pi tau / T)``, ``vmax = pi L / (2 T)``,
  ``s = L (1 - cos(pi tau / T)) / 2``;
* ``trapezoid``: raised-cosine speed ramps of ``ramp_time`` at both ends of the leg,
  ``sdot = v_c (1 - cos(pi tau / ramp_time)) / 2`` on the first ramp, cruise ``v_c``,
  mirrored at the end; ``v_c = L / (T - ramp_time)``. Acceleration is continuous.

The circle has one leg of length ``2 pi R_h sin(radius)`` over the whole duration (one
lap); the straight track has two legs of ``duration / 2``, out and back, the second
retracing the first. Then ``r_m = p(theta)``, ``v_m = p'(theta) thetadot``,
``a_m = p''(theta) thetadot^2 + p'(theta) thetaddot`` and :func:`lunarnav.core.frames.m_to_i`
gives the inertial position, velocity and acceleration.

Stops. Any moving track may stop: rest windows ``[t_a, t_b]`` every ``stop_every``
seconds and/or at explicit ``stop_times`` (each ``stop_length`` long), and parks of their own
length (``parks``: ``(start, length)`` pairs, e.g. a rover parked overnight between the
driving shifts of a multi-day traverse; a periodic stop that would overlap a park is not
made, the rover being parked already), each entered and left over a raised-cosine
ramp of ``stop_ramp`` (finite jerk). The kinematics above are evaluated at the motion
time ``u(t)`` of :func:`motion_clock` (``u = t`` without stops, so the paper's tracks are
untouched, bit for bit): the rover drives the same path in the same duration, faster
between stops, parks exactly (zero Moon-fixed velocity and acceleration) inside each
window, and a turn that falls in a stop pauses with the rover. Increments stay exact.

Attitude. The IMU case (body) is FLU (x forward, y left, z up) and level. The path
frame in Moon-fixed axes has ``x`` = unit tangent ``dp/dtheta / |dp/dtheta|`` (direction
of increasing ``theta``, defined even at zero speed), ``z`` = up = ``p / |p|``,
``y = z x x``. On the circle and the static track the body is the path frame (on the
circle the heading follows the course). On the straight track the body is the path
frame rotated about up by a raised-cosine yaw
``alpha(t) = +/- pi (1 - cos(pi (t - t0) / turn_duration)) / 2`` on
``[t0, t0 + turn_duration]``, ``t0 = duration/2 - turn_duration/2`` (0 before, ``+/- pi``
after; ``+`` for ``turn_direction = +1`` = turn left), so the return leg faces back
along the track (west for the preset). ``C_ib = C_im(t) C_mb``;
``w_ib_b = C_bi w_im_i + w_mb_b`` with ``[w_mb_b x] = C_mb^T dC_mb/dt`` from the analytic
derivatives of tangent, up and ``alpha``; ``f_b = C_bi (a_i - g(r_i))``.

Increments. ``dtheta_b[k]`` is the rotation vector of ``C_ib[k]^T C_ib[k+1]`` (exact);
``dv_b[k] = C_ib[k]^T (v_i[k+1] - v_i[k] - int g(r_i(t)) dt)`` over ``[t_k, t_{k+1}]``,
the gravity integral by a 4-point Gauss-Legendre rule on the analytic track (its error
is far below 1e-15 m/s at 1 Hz).

Draped on terrain. With a :class:`Relief` (the ground's height ``h(theta)`` above the
sphere, C2, and its cross slope ``q(theta)``, C1: built from a DEM by
:mod:`lunarnav.terrain.drape`) the path keeps its horizontal course and timing
``theta(t)`` and rides ``height`` above the ground: ``p = (R_h + h) up``, velocity and
acceleration from ``dp/dtheta`` and ``d2p/dtheta2`` in closed form; the case's ``x`` is the
3-D tangent (pitch ``atan(h' / ((R_h + h) sin(rho)))``), its ``z`` the local surface normal,
so on a plane of slope ``(g_d, g_l)`` along and across the heading pitch = ``atan(g_d)``,
roll = ``atan(g_l cos(pitch))``; the straight track's turn yaws the case about that normal.
See ``docs/physics.md`` (tracks on terrain).

The paper's tracks (NASA/TM-2006-214354) and what we keep
---------------------------------------------------------
Circle: angular radius 0.496 deg (15.04 km of arc; radius of the small circle
``R sin(0.496 deg)`` = 15.04 km) about (0 N, 0 E), one lap in 6 h:
``2 pi R sin(0.496 deg) / 6 h = 94.50 km / 21600 s = 4.375 m/s``, as the paper (4.375).

Straight: the end points are 0.496 deg of arc either side of the centre (15.04 km each
side on R = 1737.4 km), so one leg is ``L = 2 x 0.496 deg x R = 30.08 km`` and the
half-sine peak is ``vmax = pi L / (2 T) = 4.375 m/s`` with the average ``L / T = 2.785 m/s``
(``T`` = 3 h). The paper quotes 4.3771 m/s maximum and 2.7778 m/s average (= 30.000 km /
3 h exactly). Those figures are not mutually consistent (a half-sine profile over
30.000 km peaks at 4.363 m/s; 4.3771 m/s implies 30.09 km) and neither matches its own
0.496 deg end points. We keep the geometry (0.496 deg) and do not fudge the speeds.

The 180-deg yaw turn (default 60 s) is centred on the far end, where the half-sine rover
has not quite stopped: within +/- 30 s of the leg end ``|v| <= vmax sin(pi 30 / 10800)
~ 0.04 m/s``. The rover therefore creeps up to, and back from, the end point while it
turns, and the heading (of the case x axis) differs from the course during the turn.

Why one module (about 1,040 lines)
----------------------------------
It is one concept: the closed-form motion of a rover along one circle on the sphere. The
presets and their specification (``TrackSpec``), the speed profiles and the stops (the
motion clock ``u(t)``), the geometry ``p(theta)``, its draping over a relief and the exact
increments all feed one formula; split apart, each piece would only be read through the others.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from types import MappingProxyType

import numpy as np

from lunarnav.core import frames, gravity
from lunarnav.core.constants import DEG, R_MOON
from lunarnav.core.errors import must
from lunarnav.core.paper import CIRCLE_START_LAT_DEG

__all__ = [
    "KINDS",
    "SPEED_PROFILES",
    "ERROR_FRAMES",
    "POLAR_DISTANCE",
    "TrackSpec",
    "SITES",
    "PRESETS",
    "preset",
    "time_grid",
    "make_track",
    "motion_clock",
    "Track",
    "Relief",
    "path_span",
    "path_vectors",
    "path_sine",
    "ground_normal",
]

#: Allowed values of :attr:`TrackSpec.kind`.
KINDS = ("circle", "straight", "static", "leg")
#: Allowed values of :attr:`TrackSpec.speed_profile`.
SPEED_PROFILES = ("constant", "half-sine", "trapezoid")
#: Allowed values of :attr:`TrackSpec.error_frame`: ``auto`` (``grid`` if the track comes
#: within :attr:`TrackSpec.polar_distance` of a pole, else ``enu``), ``enu`` (true local
#: east/north/up), ``grid`` (the track-centre ENU frame transported along the great circle
#: to the true position; see :mod:`lunarnav.core.navigation_errors`).
ERROR_FRAMES = ("auto", "enu", "grid")
#: Default of :attr:`TrackSpec.polar_distance` [m]: 300 km (9.9 deg of the pole). There a
#: 15-km track sees true north turn by up to 15/300 rad = 2.9 deg across it.
POLAR_DISTANCE = 300_000.0

#: Number of Gauss-Legendre nodes per interval for the gravity integral in ``dv_b``.
_GAUSS_POINTS = 4
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(_GAUSS_POINTS)

_FLOAT_FIELDS = (
    "center_lat",
    "center_lon",
    "radius",
    "duration",
    "azimuth",
    "ramp_time",
    "turn_duration",
    "heading",
    "height",
    "polar_distance",
    "stop_every",
    "stop_length",
    "stop_ramp",
)


# --------------------------------------------------------------------------- spec
@dataclass(frozen=True)
class TrackSpec:
    """Parameters of an analytic track (all SI: rad, s, m). Validated on creation.

    Parameters
    ----------
    name : str
        ``"circle"``, ``"straight"``, ``"static"`` or a user name.
    kind : str
        ``"circle"`` | ``"straight"`` | ``"static"`` | ``"leg"`` (one way along the straight
        track's segment).
    center_lat, center_lon : float [rad]
        Centre of the track: circle centre, mid-point of the straight segment, or the
        parking spot of the static rover. ``center_lat`` in [-pi/2, pi/2],
        ``center_lon`` in [-2 pi, 2 pi].
    radius : float [rad]
        Circle: angular radius. Straight and leg: half length (arc angle from the centre to
        either end). In (0, pi/2]. Default 0.496 deg. Unused for ``static``.
    duration : float [s]
        Length of the track in time, > 0. Default 21600 s (6 h).
    direction : int
        Circle: +1 starts at the north point heading east (clockwise seen from above),
        -1 heading west (counter-clockwise).
    azimuth : float [rad]
        Straight and leg: azimuth (from north, clockwise) of the outbound leg at the centre.
        Default pi/2 (east).
    speed_profile : str
        Per leg: ``"constant"`` | ``"half-sine"`` | ``"trapezoid"``.
    ramp_time : float [s]
        Trapezoid: duration of the raised-cosine speed ramp at each end of each leg,
        in (0, leg duration / 2] (leg duration = ``duration`` for the circle,
        ``duration / 2`` for the straight track). Default 600 s.
    turn_duration : float [s]
        Straight: duration of the 180-deg yaw turn in place centred on the leg end
        (t = duration / 2), in (0, duration]. Default 60 s.
    turn_direction : int
        Straight: +1 turn left (counter-clockwise seen from above), -1 right.
    heading : float [rad]
        Static: heading of the case x axis from north, clockwise. Default pi/2 (east),
        so the body axes are east/north/up.
    height : float [m]
        Height above the sphere, > -R_MOON. Default 0.
    error_frame : str
        Local-level frame of the navigation errors along this track, one of
        :data:`ERROR_FRAMES` (default ``auto``).
    polar_distance : float [m]
        ``auto`` uses the ``grid`` frame if the track comes within this distance of a pole
        (>= 0; default :data:`POLAR_DISTANCE`).
    stop_every : float [s]
        A stop (rest window of ``stop_length``) begins every ``stop_every`` seconds of track
        time, at ``k stop_every`` for k = 1, 2, ... while the window and its start-up ramp
        end by ``duration``. 0 (default): no periodic stops.
    stop_times : tuple of float [s]
        Explicit start times of rest windows (in addition to the periodic ones); each
        window with its ramps must lie in [0, duration] and windows must not overlap.
    stop_length : float [s]
        Time at rest of each stop, > 0. Default 300 s.
    stop_ramp : float [s]
        Duration of the raised-cosine slow-down before and start-up after each rest
        window, > 0. Default 30 s. See :func:`motion_clock`.
    parks : tuple of (float, float) [s]
        Rest windows of their own length, ``((start, length), ...)``: the rover parked for
        ``length`` from ``start`` (overnight, a communications pass), with the same ramps;
        each within ``[stop_ramp, duration - stop_ramp]``. A periodic stop (``stop_every``)
        whose window and ramps would overlap a park's is dropped; explicit ``stop_times``
        must not overlap one. Default ``()``: none.
    """

    name: str
    kind: str
    center_lat: float = 0.0
    center_lon: float = 0.0
    radius: float = CIRCLE_START_LAT_DEG * DEG  # the paper's start points, 0.496 deg from the centre
    duration: float = 21600.0
    direction: int = +1
    azimuth: float = math.pi / 2
    speed_profile: str = "constant"
    ramp_time: float = 600.0
    turn_duration: float = 60.0
    turn_direction: int = +1
    heading: float = math.pi / 2
    height: float = 0.0
    error_frame: str = "auto"
    polar_distance: float = POLAR_DISTANCE
    stop_every: float = 0.0
    stop_times: tuple = ()
    stop_length: float = 300.0
    stop_ramp: float = 30.0
    parks: tuple = ()

    def __post_init__(self):
        _validate(self)

    @property
    def rest_windows(self) -> tuple:
        """Rest windows ``((t_a, t_b), ...)`` [s], sorted: the rover is at rest on ``[t_a, t_b]``.

        Empty for a track without stops and for the static track (always at rest).
        """
        return _rest_windows(self)

    @property
    def leg_duration(self) -> float:
        """Duration of one leg [s]: ``duration`` (circle, static) or ``duration / 2`` (straight)."""
        return self.duration / 2.0 if self.kind == "straight" else self.duration


def _validate(spec):
    """Check and normalise the fields of ``spec`` (floats to float, signs to int)."""
    if not isinstance(spec.name, str) or not spec.name:
        must("track.name", "a non-empty string", spec.name)
    if spec.kind not in KINDS:
        must("track.kind", f"one of {', '.join(KINDS)}", spec.kind)
    if spec.error_frame not in ERROR_FRAMES:
        must("track.error_frame", f"one of {', '.join(ERROR_FRAMES)}", spec.error_frame)
    if spec.speed_profile not in SPEED_PROFILES:
        must("track.speed_profile", f"one of {', '.join(SPEED_PROFILES)}", spec.speed_profile)
    for name in _FLOAT_FIELDS:
        value = getattr(spec, name)
        try:
            x = float(value)
        except (TypeError, ValueError):
            must(f"track.{name}", "a finite number", value)
        if isinstance(value, bool) or not math.isfinite(x):
            must(f"track.{name}", "a finite number", value)
        object.__setattr__(spec, name, x)
    for name in ("direction", "turn_direction"):
        value = getattr(spec, name)
        if isinstance(value, bool) or value not in (1, -1):
            must(f"track.{name}", "+1 or -1", value)
        object.__setattr__(spec, name, int(value))
    if not -math.pi / 2 <= spec.center_lat <= math.pi / 2:
        must("track.center_lat", "in [-pi/2, pi/2] rad", spec.center_lat)
    if not -2 * math.pi <= spec.center_lon <= 2 * math.pi:
        must("track.center_lon", "in [-2 pi, 2 pi] rad", spec.center_lon)
    if not 0.0 < spec.radius <= math.pi / 2:
        must("track.radius", "in (0, pi/2] rad", spec.radius)
    if not spec.duration > 0.0:
        must("track.duration", "> 0 s", spec.duration)
    if not spec.height > -R_MOON:
        must("track.height", f"> -R_MOON = {-R_MOON} m", spec.height)
    if not spec.polar_distance >= 0.0:
        must("track.polar_distance", ">= 0 m", spec.polar_distance)
    if not spec.ramp_time >= 0.0:
        must("track.ramp_time", ">= 0 s", spec.ramp_time)
    if spec.kind != "static" and spec.speed_profile == "trapezoid":
        half_leg = spec.leg_duration / 2.0
        if not 0.0 < spec.ramp_time <= half_leg:
            must("track.ramp_time", f"in (0, {half_leg:g}] s (half a leg) for a trapezoid", spec.ramp_time)
    if not spec.turn_duration > 0.0:
        must("track.turn_duration", "> 0 s", spec.turn_duration)
    if spec.kind == "straight" and spec.turn_duration > spec.duration:
        must("track.turn_duration", f"in (0, {spec.duration:g}] s (the duration)", spec.turn_duration)
    if not spec.stop_every >= 0.0:
        must("track.stop_every", ">= 0 s (0: no periodic stops)", spec.stop_every)
    if not spec.stop_length > 0.0:
        must("track.stop_length", "> 0 s", spec.stop_length)
    if not spec.stop_ramp > 0.0:
        must("track.stop_ramp", "> 0 s", spec.stop_ramp)
    times = spec.stop_times
    if isinstance(times, (str, bytes)) or not hasattr(times, "__iter__"):
        must("track.stop_times", "a list of times [s]", times)
    try:
        times = tuple(float(x) for x in times)
    except (TypeError, ValueError):
        must("track.stop_times", "a list of finite times [s]", spec.stop_times)
    if not all(math.isfinite(x) for x in times):
        must("track.stop_times", "a list of finite times [s]", spec.stop_times)
    object.__setattr__(spec, "stop_times", times)
    r, length, D = spec.stop_ramp, spec.stop_length, spec.duration
    object.__setattr__(spec, "parks", _parks(spec.parks, r, D))
    for x in times:
        if not (x - r >= 0.0 and x + length + r <= D):
            must(
                "track.stop_times",
                f"times in [{r:g}, {D - length - r:g}] s "
                "(stop_ramp <= t, t + stop_length + stop_ramp <= duration)",
                x,
            )
    if 0.0 < spec.stop_every < length + 2 * r:
        must("track.stop_every", f"0 or >= stop_length + 2 stop_ramp = {length + 2 * r:g} s", spec.stop_every)
    windows = _rest_windows(spec)
    parked = set(_park_windows(spec))
    for (a0, b0), (a1, b1) in zip(windows[:-1], windows[1:]):
        if a1 - r < b0 + r:
            if (a0, b0) in parked or (a1, b1) in parked:
                must(
                    "track.parks",
                    f"parks at least 2 stop_ramp = {2 * r:g} s from any other rest window (no overlap)",
                    (a1, b1 - a1) if (a1, b1) in parked else (a0, b0 - a0),
                )
            must(
                "track.stop_times",
                f"stops at least stop_length + 2 stop_ramp = {length + 2 * r:g} s apart (no overlap)",
                a1,
            )


def _parks(value, r, D):
    """``TrackSpec.parks`` checked and normalised: a sorted tuple of ``(start, length)`` floats."""
    what = "a list of (start, length) pairs [s]"
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        must("track.parks", what, value)
    out = []
    for item in value:
        try:
            a, length = (float(x) for x in item)
        except (TypeError, ValueError):
            must("track.parks", what, value)
        if not (math.isfinite(a) and math.isfinite(length) and length > 0.0):
            must("track.parks", f"{what}, finite, each length > 0", item)
        if not (a - r >= 0.0 and a + length + r <= D):
            must(
                "track.parks",
                f"parks in [{r:g}, {D - r:g}] s with their ramps (stop_ramp <= start, "
                "start + length + stop_ramp <= duration)",
                (a, length),
            )
        out.append((a, length))
    return tuple(sorted(out))


def _park_windows(spec):
    """The parks' rest windows ``((t_a, t_b), ...)`` [s], sorted."""
    return tuple((a, a + length) for a, length in spec.parks)


def _rest_windows(spec):
    """Sorted rest windows of ``spec`` (see :attr:`TrackSpec.rest_windows`)."""
    if spec.kind == "static":
        return ()
    parks = _park_windows(spec)
    r, length = spec.stop_ramp, spec.stop_length
    starts = list(spec.stop_times)
    if spec.stop_every > 0.0:
        k = 1
        while k * spec.stop_every + length + r <= spec.duration:
            a = k * spec.stop_every
            # a periodic stop that would overlap a park (windows and ramps) is not made
            if not any(a - r < b_p + r and a + length + r > a_p - r for a_p, b_p in parks):
                starts.append(a)
            k += 1
    stops = {(a, a + length) for a in starts}
    return tuple(sorted(stops | set(parks)))


#: Named sites: name -> (latitude [deg], east longitude [deg], source). The paper's tracks
#: are centred at (0 N, 0 E).
SITES = MappingProxyType(
    {
        "south-pole": (-90.0, 0.0, "the lunar south pole itself (IAU mean-Earth/polar-axis frame)"),
        "connecting-ridge": (
            -89.4632,
            -137.49,
            "Artemis III candidate region 'Connecting Ridge' (NASA, Aug. 2022), centre of the "
            "candidate-region polygon Site01: NASA Lunar Surface Data Book, M2M-30044 (baseline "
            "2025-03-18), table A2.1-1 (as compiled in a public site catalogue; the Data Book "
            "itself not read here)",
        ),
        "far-side": (0.0, 180.0, "the centre of the lunar far side, the anti-Earth point"),
    }
)

_BASE_PRESETS = {
    "circle": TrackSpec(name="circle", kind="circle", speed_profile="constant"),
    "straight": TrackSpec(name="straight", kind="straight", speed_profile="half-sine"),
    "static": TrackSpec(name="static", kind="static", speed_profile="constant"),
    "leg": TrackSpec(name="leg", kind="leg", speed_profile="trapezoid"),
}

#: The paper's two tracks and a parked rover. ``circle``: 0.496 deg about (0 N, 0 E),
#: constant speed, one lap in 6 h. ``straight``: (0 N, -0.496 E) to (0 N, +0.496 E) in 3 h
#: with a half-sine speed profile, a 60-s left turn, then back. ``static``: parked at
#: (0 N, 0 E) facing east for 6 h. See the module docstring for the paper's speeds. ``leg``
#: (not the paper's): the straight track's path driven one way, (0 N, -0.496 E) to
#: (0 N, +0.496 E) in 6 h with 600-s raised-cosine ramps (at rest at both ends, acceleration
#: continuous), an open traverse whose end is its farthest point.
#: The same three centred at every site of :data:`SITES` are ``<track>-<site>``, e.g.
#: ``circle-south-pole`` (a circle round the pole), ``straight-south-pole`` (out along
#: 270 E, through the pole, on along 90 E, and back: the outbound azimuth at the centre is
#: east of the centre frame, i.e. towards 90 E), ``straight-far-side`` (along the equator
#: across 180 E).
PRESETS = MappingProxyType(
    {
        **_BASE_PRESETS,
        **{
            f"{base}-{site}": replace(spec, name=f"{base}-{site}", center_lat=lat * DEG, center_lon=lon * DEG)
            for site, (lat, lon, _) in SITES.items()
            for base, spec in _BASE_PRESETS.items()
        },
    }
)


def preset(name: str, **overrides) -> TrackSpec:
    """A preset :class:`TrackSpec` with fields overridden.

    Parameters
    ----------
    name : str
        Key of :data:`PRESETS` (``"circle"``, ``"straight"``, ``"static"``).
    **overrides
        Field values of :class:`TrackSpec` (SI units), e.g. ``duration=3600.0``.

    Returns
    -------
    TrackSpec
        Validated; a bad value raises a one-line ``ValueError`` naming the field.
    """
    if name not in PRESETS:
        raise ValueError(f"track preset: must be one of {', '.join(PRESETS)}, got {name!r}")
    allowed = {f.name for f in fields(TrackSpec)}
    for key in overrides:
        if key not in allowed:
            raise ValueError(f"track.{key}: unknown field; allowed: {', '.join(sorted(allowed))}")
    return replace(PRESETS[name], **overrides)


def time_grid(duration: float, rate_hz: float) -> np.ndarray:
    """Uniform time grid ``0, 1/rate_hz, ..., duration`` [s], inclusive at both ends.

    Parameters
    ----------
    duration : float [s]
        > 0; ``duration * rate_hz`` must be an integer (to 1e-9), so the grid ends
        exactly at ``duration``.
    rate_hz : float [Hz]
        Sample rate, > 0.

    Returns
    -------
    t : array (n,) [s], ``n = duration * rate_hz + 1``
    """
    duration = float(duration)
    rate_hz = float(rate_hz)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"time_grid.duration: must be > 0 s and finite, got {duration!r}")
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"time_grid.rate_hz: must be > 0 Hz and finite, got {rate_hz!r}")
    steps = duration * rate_hz
    n_steps = round(steps)
    if n_steps < 1 or abs(steps - n_steps) > 1e-9 * max(1.0, steps):
        raise ValueError(
            f"time_grid: duration * rate_hz must be a positive integer, got {duration!r} * {rate_hz!r}"
        )
    t = np.arange(n_steps + 1, dtype=float) / rate_hz
    t[-1] = duration
    return t


# --------------------------------------------------------------------------- relief
@dataclass(frozen=True)
class Relief:
    """The ground under a track's path, as smooth functions of the path angle ``theta``.

    The hook by which a track is draped on terrain without this layer knowing any DEM:
    :mod:`lunarnav.terrain.drape` samples a terrain stack along the path
    (:func:`path_vectors`), smooths it along the track and hands the result here.

    Attributes
    ----------
    name : str
        What the ground is (e.g. the DEM stack and smoothing), for messages and files.
    height : callable ``(theta, nu) -> array``
        The ground's height [m] above the sphere ``R_MOON`` at path angles ``theta`` (n,)
        [rad] (``nu = 0``) and its ``nu``-th derivative in ``theta`` (``nu = 1, 2``;
        m/rad^nu). Continuous through ``nu = 2`` for finite accelerations (a C2 height).
    cross_slope : callable ``(theta, nu) -> array``
        The ground's slope across the path [m/m], positive rising to the left of the
        direction of increasing ``theta`` (``nu = 0``), and its derivative in ``theta``
        (``nu = 1``, 1/rad). Continuous through ``nu = 1`` for finite angular rates.
    """

    name: str
    height: object
    cross_slope: object


def path_span(spec: TrackSpec) -> tuple:
    """``(theta_0, theta_1)`` [rad] of the path angle the track covers.

    ``(0, 2 pi)`` for the circle (periodic), ``(0, 2 radius)`` for the straight track (out
    and back over the same segment) and the leg (once), ``(0, 0)`` for the static track.
    """
    if spec.kind == "circle":
        return 0.0, 2.0 * math.pi
    if spec.kind in ("straight", "leg"):
        return 0.0, 2.0 * spec.radius
    return 0.0, 0.0


def path_vectors(spec: TrackSpec, theta) -> tuple:
    """Unit vectors ``(up, forward, left)`` (n, 3) of the path at angles ``theta`` (n,) [rad].

    ``up`` is the point of the path on the unit sphere, ``forward`` the horizontal unit
    tangent in the direction of increasing ``theta``, ``left = up x forward``. Metres of
    path on the sphere of radius ``R`` per radian of ``theta``: ``R * path_sine(spec)``.
    """
    geo = _geometry(spec)
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    e1, e2 = _circle_vectors(geo, theta)
    up = geo.cr * geo.c + geo.sr * e1
    return up, e2, np.cross(up, e2)


def path_sine(spec: TrackSpec) -> float:
    """``sin(rho)`` of the path's circle: its length per radian of ``theta`` on a unit sphere."""
    return _geometry(spec).sr


def ground_normal(track) -> np.ndarray | None:
    """Unit normal of the ground under a draped track's truth, inertial frame, (n, 3); ``None``
    on the smooth sphere (no :class:`Relief`).

    The case's ``z`` axis of a draped track is the normal of the surface the truth drives on
    (:func:`_draped_path`; the straight track's turn yaws the case about it), so this is the
    third column of ``C_ib``. The truth's Moon-relative velocity is perpendicular to it.
    """
    if track.relief is None:
        return None
    return track.C_ib[:, :, 2]


# --------------------------------------------------------------------------- track
@dataclass(frozen=True, eq=False, repr=False)
class Track:
    """Truth of a rover on an analytic track, on a time grid (arrays read-only, SI).

    Attributes
    ----------
    spec : TrackSpec
    t : (n,) [s] since the epoch (``i`` and ``m`` coincide at t = 0)
    r_m, v_m, a_m : (n, 3) [m, m/s, m/s^2]
        Moon-fixed position, velocity and acceleration (rotating-frame derivatives).
    r_i, v_i, a_i : (n, 3) [m, m/s, m/s^2]
        Inertial position, velocity and acceleration, resolved in ``i``.
    lat, lon, h : (n,) [rad, rad, m]
    speed : (n,) [m/s], ``|v_m|``
    heading : (n,) [rad] in [0, 2 pi), of the case x axis, from north clockwise
    C_ib : (n, 3, 3) body (FLU case) to inertial
    C_nb : (n, 3, 3) body to local east/north/up
    w_ib_b : (n, 3) [rad/s]
        True angular rate of the case w.r.t. inertial in case axes (Moon rotation,
        transport rate and turning).
    f_b : (n, 3) [m/s^2]
        True specific force in case axes (about (0, 0, 1.62) at rest).
    dtheta_b : (n-1, 3) [rad]
        Rotation vector of ``C_ib[k].T @ C_ib[k+1]`` (exact angle increments).
    dv_b : (n-1, 3) [m/s]
        ``C_ib[k].T @ (v_i[k+1] - v_i[k] - int_{t_k}^{t_k+1} g(r_i) dt)``, the gravity
        integral by Gauss-Legendre on the analytic track.
    dt : float [s]
        Grid step if ``t`` is uniform (to 1 ppm), otherwise ``nan`` (also for n = 1).
    relief : Relief or None
        The ground the track is draped on (``None``: the smooth sphere).
    """

    spec: TrackSpec
    t: np.ndarray
    r_m: np.ndarray
    v_m: np.ndarray
    a_m: np.ndarray
    r_i: np.ndarray
    v_i: np.ndarray
    a_i: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    h: np.ndarray
    speed: np.ndarray
    heading: np.ndarray
    C_ib: np.ndarray
    C_nb: np.ndarray
    w_ib_b: np.ndarray
    f_b: np.ndarray
    dtheta_b: np.ndarray
    dv_b: np.ndarray
    dt: float
    relief: Relief | None = None

    def __repr__(self):
        return (
            f"Track(name={self.spec.name!r}, kind={self.spec.kind!r}, n={self.t.size}, "
            f"t=[{self.t[0]:g}, {self.t[-1]:g}] s, dt={self.dt:g} s)"
        )


@dataclass(frozen=True)
class _Geometry:
    """The circle ``p(theta) = R [cr c + sr (cos(theta) a + sin(theta) b)]``; vectors (3,) in ``m``."""

    R: float
    cr: float
    sr: float
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray


def _geometry(spec: TrackSpec) -> _Geometry:
    """Pole ``c``, basis ``a, b`` and angular radius (cos, sin) of the track's circle."""
    R = R_MOON + spec.height
    C = frames.C_mn(spec.center_lat, spec.center_lon)
    east, north, up = C[:, 0], C[:, 1], C[:, 2]
    if spec.kind == "circle":
        c, a, b = up, north, spec.direction * east
        cr, sr = math.cos(spec.radius), math.sin(spec.radius)
    else:
        if spec.kind in ("straight", "leg"):
            d0 = math.sin(spec.azimuth) * east + math.cos(spec.azimuth) * north
            cq, sq = math.cos(spec.radius), math.sin(spec.radius)
            a = cq * up - sq * d0
            b = sq * up + cq * d0
        else:  # static: great circle through the spot along the heading, theta = 0
            a = up
            b = math.sin(spec.heading) * east + math.cos(spec.heading) * north
        c = np.cross(a, b)
        cr, sr = 0.0, 1.0
    return _Geometry(R=R, cr=cr, sr=sr, a=a, b=b, c=c)


def _leg(profile: str, L: float, T: float, ramp: float, tau: np.ndarray):
    """Arc length, speed and acceleration of one leg of length ``L`` [m] over ``T`` [s].

    Parameters
    ----------
    profile : str, one of :data:`SPEED_PROFILES`
    L, T, ramp : float [m, s, s]
    tau : array (n,) [s], time since the leg start (clipped to [0, T])

    Returns
    -------
    s, sdot, sddot : arrays (n,) [m, m/s, m/s^2]
    """
    tau = np.clip(tau, 0.0, T)
    if profile == "constant":
        v = L / T
        return v * tau, np.full_like(tau, v), np.zeros_like(tau)
    if profile == "half-sine":
        w = math.pi / T
        x = w * tau
        return 0.5 * L * (1.0 - np.cos(x)), 0.5 * L * w * np.sin(x), 0.5 * L * w * w * np.cos(x)
    # trapezoid: raised-cosine ramps of `ramp` at both ends, cruise v_c in between
    vc = L / (T - ramp)
    k = math.pi / ramp
    up = tau < ramp
    down = tau > T - ramp
    u = np.where(down, T - tau, tau)  # time from the nearer end inside a ramp
    ku = k * np.minimum(u, ramp)
    s_ramp = 0.5 * vc * (u - np.sin(ku) / k)
    v_ramp = 0.5 * vc * (1.0 - np.cos(ku))
    a_ramp = 0.5 * vc * k * np.sin(ku)
    s = np.where(up, s_ramp, np.where(down, L - s_ramp, vc * (tau - 0.5 * ramp)))
    v = np.where(up | down, v_ramp, vc)
    a = np.where(up, a_ramp, np.where(down, -a_ramp, 0.0))
    return s, v, a


def motion_clock(spec: TrackSpec, t):
    """Motion time ``u(t)`` of a track with stops and its first two derivatives.

    Without stops ``u = t``. With rest windows ``[t_a, t_b]`` (:attr:`TrackSpec.rest_windows`)
    and ramp ``r`` the rover's motion factor is ``m(t) = 1`` while driving, 0 at rest,
    ``(1 + cos(pi tau / r)) / 2`` over the slow-down ``tau = t - (t_a - r) in [0, r]`` and
    ``(1 - cos(pi tau / r)) / 2`` over the start-up ``tau = t - t_b in [0, r]``; ``m`` and
    ``m'`` are continuous, so acceleration and jerk stay finite (the jerk jumps at the
    ramp ends, by at most ``v (pi / r)^2 / 2``). ``u = c int_0^t m dt'`` with
    ``c = D / (D - sum (t_b - t_a + r))``: the rover covers the same path in the same
    duration ``D`` as without stops, driving ``c`` times faster between them. Every
    kinematic quantity of the track (arc length, the straight track's turn) is the
    stop-free profile evaluated at ``u(t)``, differentiated by the chain rule
    (``sdot = s'(u) u'``, ``sddot = s''(u) u'^2 + s'(u) u''``), so the track stays closed form.

    Parameters
    ----------
    spec : TrackSpec
    t : array (n,) [s]

    Returns
    -------
    u, du, ddu : arrays (n,) [s, 1, 1/s]
    """
    t = np.asarray(t, dtype=float)
    windows = spec.rest_windows
    if not windows:
        return t, np.ones_like(t), np.zeros_like(t)
    r = spec.stop_ramp
    a = np.array([w[0] for w in windows])
    b = np.array([w[1] for w in windows])
    full = b - a + r  # time lost per stop
    before = np.concatenate([[0.0], np.cumsum(full)])  # lost by the stops before window j
    j = np.searchsorted(a - r, t, side="right") - 1
    inside = j >= 0
    jj = np.maximum(j, 0)
    aj, bj = a[jj], b[jj]
    k = math.pi / r
    tau_d = t - (aj - r)
    tau_u = t - bj
    decel = inside & (tau_d <= r)
    rest = inside & (t > aj) & (t <= bj)
    accel = inside & (t > bj) & (tau_u <= r)
    after = inside & (tau_u > r)
    lost = np.where(decel, 0.5 * tau_d - np.sin(k * tau_d) / (2 * k), 0.0)
    lost = np.where(rest, 0.5 * r + (t - aj), lost)
    lost = np.where(accel, 0.5 * r + (bj - aj) + 0.5 * tau_u + np.sin(k * tau_u) / (2 * k), lost)
    lost = np.where(after, full[jj], lost)
    lost = lost + np.where(inside, before[jj], 0.0)
    m = np.where(decel, 0.5 * (1.0 + np.cos(k * tau_d)), 1.0)
    m = np.where(rest, 0.0, m)
    m = np.where(accel, 0.5 * (1.0 - np.cos(k * tau_u)), m)
    dm = np.where(decel, -0.5 * k * np.sin(k * tau_d), 0.0)
    dm = np.where(accel, 0.5 * k * np.sin(k * tau_u), dm)
    D = spec.duration
    c = D / (D - before[-1])
    return c * (t - lost), c * m, c * dm


def _theta(spec: TrackSpec, geo: _Geometry, t: np.ndarray):
    """Track angle ``theta(t)`` [rad] and its first two time derivatives, arrays (n,)."""
    if spec.kind == "static":
        z = np.zeros_like(t)
        return z, z.copy(), z.copy()
    if spec.rest_windows:
        u, du, ddu = motion_clock(spec, t)
        th, thd, thdd = _theta(replace(spec, stop_every=0.0, stop_times=(), parks=()), geo, u)
        return th, thd * du, thdd * du * du + thd * ddu
    if spec.kind == "circle":
        L = 2.0 * math.pi * geo.R * geo.sr
        s, v, a = _leg(spec.speed_profile, L, spec.duration, spec.ramp_time, t)
    elif spec.kind == "leg":  # one way, from the start point to the far end
        s, v, a = _leg(spec.speed_profile, 2.0 * spec.radius * geo.R, spec.duration, spec.ramp_time, t)
    else:  # straight, out and back
        L = 2.0 * spec.radius * geo.R
        T = spec.leg_duration
        out = t < T
        s1, v1, a1 = _leg(spec.speed_profile, L, T, spec.ramp_time, np.where(out, t, t - T))
        s = np.where(out, s1, L - s1)
        v = np.where(out, v1, -v1)
        a = np.where(out, a1, -a1)
    k = 1.0 / (geo.R * geo.sr)
    return s * k, v * k, a * k


def _yaw(spec: TrackSpec, t: np.ndarray):
    """Yaw of the body relative to the path frame about up, ``alpha, alphadot`` (n,) [rad, rad/s]."""
    if spec.kind != "straight":
        z = np.zeros_like(t)
        return z, z.copy()
    if spec.rest_windows:
        u, du, _ = motion_clock(spec, t)
        alpha, alphadot = _yaw(replace(spec, stop_every=0.0, stop_times=(), parks=()), u)
        return alpha, alphadot * du
    Tt = spec.turn_duration
    t0 = 0.5 * (spec.duration - Tt)
    x = np.clip((t - t0) / Tt, 0.0, 1.0)
    inside = (x > 0.0) & (x < 1.0)
    sgn = float(spec.turn_direction)
    alpha = sgn * 0.5 * math.pi * (1.0 - np.cos(math.pi * x))
    alphadot = np.where(inside, sgn * 0.5 * math.pi**2 / Tt * np.sin(math.pi * x), 0.0)
    return alpha, alphadot


def _circle_vectors(geo: _Geometry, theta: np.ndarray):
    """``e1 = cos(theta) a + sin(theta) b`` and ``e2 = de1/dtheta``, arrays (n, 3)."""
    ct, st = np.cos(theta)[:, None], np.sin(theta)[:, None]
    e1 = ct * geo.a + st * geo.b
    e2 = ct * geo.b - st * geo.a
    return e1, e2


def _position_i(spec: TrackSpec, geo: _Geometry, t: np.ndarray, relief=None) -> np.ndarray:
    """Inertial position ``r_i(t)`` (n, 3) [m] at arbitrary times ``t`` (n,) [s] in the track."""
    theta = _theta(spec, geo, t)[0]
    e1, _ = _circle_vectors(geo, theta)
    up = geo.cr * geo.c + geo.sr * e1
    R = geo.R if relief is None else (geo.R + relief.height(theta, 0))[:, None]
    r_m = R * up
    return frames.m_to_i(t, r_m)[0]


def _unit(v, dv):
    """Unit vector ``v / |v|`` (n, 3) and its derivative from ``dv`` = d v (n, 3)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    x = v / n
    return x, (dv - x * np.sum(x * dv, axis=-1, keepdims=True)) / n


def _draped_path(geo: _Geometry, relief: Relief, theta, thd, thdd, e1, e2, up):
    """Position, velocity, acceleration and the surface frame of a draped track, Moon-fixed.

    With ``h(theta)`` the ground's height (:class:`Relief`), ``R_h = R_MOON + height`` and
    ``k = (R_h + h) sin(rho)`` (metres of horizontal path per radian): ``p = (R_h + h) up``,
    ``T = dp/dtheta = h' up + k e2``, ``dT/dtheta = h'' up + 2 h' sin(rho) e2 - k e1``. Body
    ``x = T / |T|`` (pitch ``atan(h' / k)``, the 3-D path's own climb); ``z`` = the unit normal
    of the local surface ``N = up - (h' / k) e2 - q l`` (``q`` the cross slope, ``l = up x e2`` left),
    which is perpendicular to ``x``; ``y = z x x``. On a plane of slope components
    ``(g_d, g_l)`` along and across the heading: pitch ``atan(g_d)``, roll
    ``atan(g_l cos(pitch))`` (FLU, left side up for ground rising to the left).

    Returns ``r_m, v_m, a_m, C_mp, dC_mp`` (time derivative of the frame), arrays (n, 3) and (n, 3, 3).
    """
    h, h1, h2 = (relief.height(theta, k) for k in range(3))
    q, q1 = relief.cross_slope(theta, 0), relief.cross_slope(theta, 1)
    sr = geo.sr
    Rh = geo.R + h
    k = Rh * sr
    T = h1[:, None] * up + k[:, None] * e2
    dT = h2[:, None] * up + (2.0 * h1 * sr)[:, None] * e2 - k[:, None] * e1
    r_m = Rh[:, None] * up
    v_m = thd[:, None] * T
    a_m = (thd * thd)[:, None] * dT + thdd[:, None] * T
    # frame vectors as functions of theta (derivatives d/dtheta), then times thetadot
    left = np.cross(up, e2)
    d_up = sr * e2
    d_e2 = -e1
    d_left = np.cross(d_up, e2) + np.cross(up, d_e2)
    x, dx = _unit(T, dT)
    gd = h1 / k
    dgd = h2 / k - h1 * h1 * sr / (k * k)
    N = up - gd[:, None] * e2 - q[:, None] * left
    dN = d_up - dgd[:, None] * e2 - gd[:, None] * d_e2 - q1[:, None] * left - q[:, None] * d_left
    z, dz = _unit(N, dN)
    y = np.cross(z, x)
    dy = np.cross(dz, x) + np.cross(z, dx)
    C_mp = np.stack([x, y, z], axis=-1)
    dC_mp = np.stack([dx, dy, dz], axis=-1) * thd[:, None, None]
    return r_m, v_m, a_m, C_mp, dC_mp


def _check_times(spec: TrackSpec, t) -> np.ndarray:
    t = np.array(t, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"t: must be a non-empty 1-D array of times [s], got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("t: must be finite")
    tol = 1e-9 * max(1.0, spec.duration)
    if t.min() < -tol or t.max() > spec.duration + tol:
        raise ValueError(
            f"t: must lie in [0, {spec.duration:g}] s (the track duration), got [{t.min():g}, {t.max():g}]"
        )
    if t.size > 1 and np.any(np.diff(t) <= 0.0):
        raise ValueError("t: must be strictly increasing")
    return t


def _uniform_step(t: np.ndarray) -> float:
    if t.size < 2:
        return float("nan")
    d = np.diff(t)
    dt = (t[-1] - t[0]) / (t.size - 1)
    return float(dt) if np.max(np.abs(d - dt)) <= 1e-6 * dt else float("nan")


def make_track(spec: TrackSpec, t: np.ndarray, relief: Relief | None = None) -> Track:
    """Evaluate the analytic track ``spec`` on the times ``t``.

    Parameters
    ----------
    spec : TrackSpec
    t : array (n,) [s]
        Strictly increasing times in ``[0, spec.duration]``, usually
        ``time_grid(spec.duration, rate_hz)``. Any spacing works (increments are per
        interval); ``Track.dt`` is set only for a uniform grid.
    relief : Relief, optional
        The ground under the path (a track draped on terrain, built by
        :func:`lunarnav.terrain.drape.drape`): the horizontal path and its timing
        ``theta(t)`` are the spec's, the height is ``spec.height`` above the ground
        ``relief.height(theta)``, and the case is pitched and rolled with the local slope
        (:func:`_draped_path`). ``None`` (default): the smooth sphere, bit for bit as before.

    Returns
    -------
    Track
        All quantities closed form (see the module docstring); vectorised over all
        samples and intervals at once.
    """
    if not isinstance(spec, TrackSpec):
        raise TypeError(f"make_track: spec must be a TrackSpec, got {type(spec).__name__}")
    t = _check_times(spec, t)
    geo = _geometry(spec)

    # --- position, velocity, acceleration (Moon-fixed, then inertial)
    theta, thd, thdd = _theta(spec, geo, t)
    e1, e2 = _circle_vectors(geo, theta)
    up = geo.cr * geo.c + geo.sr * e1  # p / |p|
    if relief is None:
        k = geo.R * geo.sr  # |dp/dtheta|
        r_m = geo.R * up
        v_m = (k * thd)[:, None] * e2
        a_m = (-k * thd * thd)[:, None] * e1 + (k * thdd)[:, None] * e2
        # --- attitude: path frame (tangent, left, up), yawed by alpha about up
        tangent = e2
        left = np.cross(up, tangent)
        d_tangent = -thd[:, None] * e1
        d_up = (geo.sr * thd)[:, None] * e2
        d_left = np.cross(d_up, tangent) + np.cross(up, d_tangent)
        C_mp = np.stack([tangent, left, up], axis=-1)
        dC_mp = np.stack([d_tangent, d_left, d_up], axis=-1)
    else:  # draped: the surface frame (forward along the 3-D path, normal to the ground)
        r_m, v_m, a_m, C_mp, dC_mp = _draped_path(geo, relief, theta, thd, thdd, e1, e2, up)
    r_i, v_i, a_i = frames.m_to_i(t, r_m, v_m, a_m)

    alpha, alphadot = _yaw(spec, t)
    Rz = frames.rotz(alpha)
    dRz = (Rz @ frames.skew(np.array([0.0, 0.0, 1.0]))) * alphadot[:, None, None]
    C_mb = C_mp @ Rz
    dC_mb = dC_mp @ Rz + C_mp @ dRz
    w_mb_b = frames.unskew(np.swapaxes(C_mb, -1, -2) @ dC_mb)

    C_ib = frames.C_im(t) @ C_mb
    C_bi = np.swapaxes(C_ib, -1, -2)
    w_ib_b = np.einsum("nij,j->ni", C_bi, frames.w_im_i()) + w_mb_b
    f_b = np.einsum("nij,nj->ni", C_bi, a_i - gravity.gravity_i(r_i))

    lat, lon, h = frames.m_to_llh(r_m)
    speed = np.linalg.norm(v_m, axis=-1)
    C_nb = np.swapaxes(frames.C_mn(lat, lon), -1, -2) @ C_mb
    heading = np.mod(np.arctan2(C_nb[:, 0, 0], C_nb[:, 1, 0]), 2.0 * math.pi)
    heading[heading >= 2.0 * math.pi] = 0.0

    # --- increments over each interval
    dtheta_b = frames.dcm_to_rotvec(C_bi[:-1] @ C_ib[1:])
    dtk = np.diff(t)
    nodes = t[:-1, None] + 0.5 * dtk[:, None] * (_GAUSS_X + 1.0)
    g_nodes = gravity.gravity_i(_position_i(spec, geo, nodes.ravel(), relief)).reshape(nodes.shape + (3,))
    int_g = 0.5 * dtk[:, None] * np.einsum("j,kjc->kc", _GAUSS_W, g_nodes)
    dv_b = np.einsum("nij,nj->ni", C_bi[:-1], v_i[1:] - v_i[:-1] - int_g)

    arrays = dict(
        t=t,
        r_m=r_m,
        v_m=v_m,
        a_m=a_m,
        r_i=r_i,
        v_i=v_i,
        a_i=a_i,
        lat=lat,
        lon=lon,
        h=h,
        speed=speed,
        heading=heading,
        C_ib=C_ib,
        C_nb=C_nb,
        w_ib_b=w_ib_b,
        f_b=f_b,
        dtheta_b=dtheta_b,
        dv_b=dv_b,
    )
    for name, arr in arrays.items():
        arr = np.ascontiguousarray(arr, dtype=float)
        arr.setflags(write=False)
        arrays[name] = arr
    return Track(spec=spec, dt=_uniform_step(t), relief=relief, **arrays)

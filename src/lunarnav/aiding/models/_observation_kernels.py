"""Compiled measurement functions of the closed-loop filter, one per measurement type (numba).

Each kind ``f`` evaluates a scalar measurement at a state (position ``r``, velocity ``v``
inertial [m, m/s], attitude ``C`` = ``C_ib``) from the row's parameters ``rs, vs`` (3,)
and, with ``hn`` of size 9, writes the Jacobian on ``[dr_i, dv_i, psi_i]`` at that state
(:mod:`lunarnav.aiding.models.measurements`, :mod:`lunarnav.aiding.models.rover`; error conventions
``dr = r_nav - r``, ``dv = v_nav - v``, ``C_nav = (I - [psi x]) C``). :func:`evaluate`
dispatches on the type code of :data:`lunarnav.aiding.models.measurements.TYPE_CODES`; the Monte
Carlo calls it at the true state (the simulated measurement) and at the navigated state
(the prediction and the EKF Jacobian). Terms on augmented states (clock, biases, the
odometer scale factor) enter linearly through the row's ``idx, val`` entries and are added
by the caller; :func:`augmented_entries` re-evaluates the state-dependent ones at the
navigated state.

Row parameters ``rs, vs``:

* radio rows: the source's position and velocity (inertial);
* body-velocity rows (``odometer_speed``, ``nhc_lateral``, ``nhc_vertical``): ``rs`` the body
  axis (unit vector, body frame), the value is the ground
  velocity ``v - w x r`` along it, ``rs . C^T (v - w x r)`` (``w`` the Moon's rate);
* ``zupt``: ``rs`` the inertial axis, the value ``rs . (v - w x r)``;
* ``sun_heading``: ``rs, vs`` the north and up of the local level frame the heading is
  reckoned in (from the ephemeris: the Sun sensor measures the body's rotation about the
  vertical relative to the Sun's known direction); the value is the azimuth of the body's
  forward axis ``b = C e_x``, ``atan2(b . e, b . n)``, ``e = n x u``, clockwise from north
  [rad]. The caller wraps its innovation to ``(-pi, pi]`` (:func:`wrap`);
* ``vo_displacement``: ``rs`` the body axis at the baseline start (unit vector, body frame);
  the value is measured against the filter's clone of the pose at the start
  (:func:`relative_position_value`), not at one state; ``zero_displacement`` (the
  zero-displacement update at rest) the same function, its clone at the rest's start;
* ``zaru``: ``rs`` the body axis (unit vector, body frame), the value the Moon's rate
  along it, ``w . (C rs)`` [rad/s] (what a gyro at rest reads without errors); ``vs[0]``
  the IMU interval whose gyro output the row uses, ``vs[1]`` the axis index (the caller
  compensates that output with its gyro-error estimates: the row is measured minus
  predicted, :mod:`lunarnav.aiding.models.rover`);
* ``dem_height``: ``rs`` a point of the ground (the DEM's surface at the true position,
  inertial) and ``vs`` the DEM's normal scaled to unit vertical, ``N = n / (n . u)`` (``n`` the
  unit surface normal, ``u`` the local up; in east, north, up ``N = (-g_E, -g_N, 1)`` with
  ``g`` the DEM's gradient): the value ``N . (r - rs)`` is the height of ``r`` above the DEM's
  tangent plane there, measured vertically (zero on the ground: zero clearance);
* ``star_attitude``: ``rs`` a star direction in body axes and ``vs`` an inertial unit
  vector perpendicular to its catalogue direction ``p`` with ``p x vs`` the attitude axis
  observed: the value ``-(C rs) . vs`` is zero at the true attitude and, to first order,
  the component of ``psi`` along ``p x vs`` (the attitude error component of the row).

Adding a measurement type of an existing family: nothing here (its sensor's module declares
the family, :mod:`lunarnav.aiding.models.sensors`). Adding a family: its name in
:data:`lunarnav.aiding.models.sensors.FAMILIES`, a function here with this signature and a
branch in :func:`evaluate` (``docs/aiding.md#adding-a-sensor``).
"""

import math

from lunarnav.aiding.models.measurements import FAMILY_OF_CODE, TYPE_CODES
from lunarnav.aiding.models.sensors import FAMILIES
from lunarnav.core.constants import OMEGA_MOON
from lunarnav.core.jit import njit

__all__ = [
    "augmented_entries",
    "body_velocity_value",
    "dem_height_value",
    "evaluate",
    "ground_velocity_value",
    "is_relative",
    "relative_position_value",
    "relative_reference_jacobian",
    "is_range",
    "range_rate_value",
    "range_second_order",
    "range_value",
    "star_attitude_value",
    "state_dependent_entries",
    "sun_heading_value",
    "wrap",
    "zaru_value",
]

_RANGE = TYPE_CODES["range"]
_PSEUDORANGE = TYPE_CODES["pseudorange"]
_ODOMETER = TYPE_CODES["odometer_speed"]
_SUN = TYPE_CODES["sun_heading"]
_OMEGA = OMEGA_MOON
#: The family of each type code (:data:`lunarnav.aiding.models.measurements.FAMILY_OF_CODE`):
#: :func:`evaluate` branches once per family, so a sensor of an existing family needs no code here.
_FAMILY = FAMILY_OF_CODE
_F_RANGE = FAMILIES.index("range")
_F_RANGE_RATE = FAMILIES.index("range_rate")
_F_BODY_VELOCITY = FAMILIES.index("body_velocity")
_F_GROUND_VELOCITY = FAMILIES.index("ground_velocity")
_F_LEVEL_HEADING = FAMILIES.index("level_heading")
_F_ATTITUDE = FAMILIES.index("attitude_component")
_F_TERRAIN = FAMILIES.index("terrain_height")
_F_RELATIVE = FAMILIES.index("relative_position")


@njit(cache=True, inline="always")
def range_value(r, v, C, rs, vs, hn):
    """``rho = |rs - r|`` [m]; ``d rho / d dr = -u``."""
    s0, s1, s2 = rs[0] - r[0], rs[1] - r[1], rs[2] - r[2]
    rho = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    if hn.shape[0] > 0:
        hn[0], hn[1], hn[2] = -s0 / rho, -s1 / rho, -s2 / rho
        for a in range(3, 9):
            hn[a] = 0.0
    return rho


@njit(cache=True, inline="always")
def is_range(ty):
    """Whether rows of type ``ty`` are a range to a point (``range``, ``pseudorange``: beacon,
    relay, DSN), the rows :func:`range_second_order` corrects."""
    return ty == _RANGE or ty == _PSEUDORANGE


@njit(cache=True, inline="always")
def range_second_order(r, rs, P):
    """The modified truncated second-order filter's terms of a range row (Gelb 1974, *Applied
    Optimal Estimation*, sec. 6.1): the range's Hessian on the position error,
    ``H_xx = (I - u u^T) / rho`` (``u = (rs - r) / rho``, :func:`range_value`), against the
    position block ``P_rr = P[0:3, 0:3]`` [m^2] of the covariance.

    Returns ``b = tr(H_xx P_rr) / 2`` [m], the mean the linearised row misses
    (``E rho(r - dr) = rho(r) + b`` to second order: the error across the line of sight
    lengthens the range by ``|e_perp|^2 / 2 rho``), and ``c = tr(H_xx P_rr H_xx P_rr) / 2``
    [m^2], its variance added to the innovation's ``S`` (for a Gaussian ``dr``).
    """
    s0, s1, s2 = rs[0] - r[0], rs[1] - r[1], rs[2] - r[2]
    rho = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    u0, u1, u2 = s0 / rho, s1 / rho, s2 / rho
    # with M = I - u u^T (a projector) and w = P_rr u: tr(M P) = tr P - u . w and
    # tr(M P M P) = tr(P^2) - 2 |w|^2 + (u . w)^2
    w0 = P[0, 0] * u0 + P[0, 1] * u1 + P[0, 2] * u2
    w1 = P[1, 0] * u0 + P[1, 1] * u1 + P[1, 2] * u2
    w2 = P[2, 0] * u0 + P[2, 1] * u1 + P[2, 2] * u2
    uw = u0 * w0 + u1 * w1 + u2 * w2
    pp = 0.0
    for i in range(3):
        for j in range(3):
            pp += P[i, j] * P[j, i]
    b = (P[0, 0] + P[1, 1] + P[2, 2] - uw) / rho
    c = (pp - 2.0 * (w0 * w0 + w1 * w1 + w2 * w2) + uw * uw) / (rho * rho)
    return 0.5 * b, 0.5 * c


@njit(cache=True, inline="always")
def range_rate_value(r, v, C, rs, vs, hn):
    """``rho_dot = u . (vs - v)`` [m/s]; ``d/d dr = -(vs - v - rho_dot u)/rho``, ``d/d dv = -u``."""
    s0, s1, s2 = rs[0] - r[0], rs[1] - r[1], rs[2] - r[2]
    rho = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    u0, u1, u2 = s0 / rho, s1 / rho, s2 / rho
    w0, w1, w2 = vs[0] - v[0], vs[1] - v[1], vs[2] - v[2]
    rd = w0 * u0 + w1 * u1 + w2 * u2
    if hn.shape[0] > 0:
        hn[0] = -(w0 - rd * u0) / rho
        hn[1] = -(w1 - rd * u1) / rho
        hn[2] = -(w2 - rd * u2) / rho
        hn[3], hn[4], hn[5] = -u0, -u1, -u2
        hn[6], hn[7], hn[8] = 0.0, 0.0, 0.0
    return rd


@njit(cache=True, inline="always")
def body_velocity_value(r, v, C, rs, vs, hn):
    """Ground velocity along the body axis ``rs``: ``c . q``, ``c = C rs``, ``q = v - w x r`` [m/s].

    Jacobian: ``d/d dr = -c^T [w x]``, ``d/d dv = c``, ``d/d psi = q x c``
    (``C_nav^T = C^T (I + [psi x])``).
    """
    q0, q1, q2 = v[0] + _OMEGA * r[1], v[1] - _OMEGA * r[0], v[2]
    c0 = C[0, 0] * rs[0] + C[0, 1] * rs[1] + C[0, 2] * rs[2]
    c1 = C[1, 0] * rs[0] + C[1, 1] * rs[1] + C[1, 2] * rs[2]
    c2 = C[2, 0] * rs[0] + C[2, 1] * rs[1] + C[2, 2] * rs[2]
    if hn.shape[0] > 0:
        hn[0], hn[1], hn[2] = -_OMEGA * c1, _OMEGA * c0, 0.0
        hn[3], hn[4], hn[5] = c0, c1, c2
        hn[6] = q1 * c2 - q2 * c1
        hn[7] = q2 * c0 - q0 * c2
        hn[8] = q0 * c1 - q1 * c0
    return c0 * q0 + c1 * q1 + c2 * q2


@njit(cache=True, inline="always")
def ground_velocity_value(r, v, C, rs, vs, hn):
    """Ground velocity along the inertial axis ``rs``: ``rs . (v - w x r)`` [m/s] (ZUPT)."""
    if hn.shape[0] > 0:
        hn[0], hn[1], hn[2] = -_OMEGA * rs[1], _OMEGA * rs[0], 0.0
        hn[3], hn[4], hn[5] = rs[0], rs[1], rs[2]
        for a in range(6, 9):
            hn[a] = 0.0
    return rs[0] * (v[0] + _OMEGA * r[1]) + rs[1] * (v[1] - _OMEGA * r[0]) + rs[2] * v[2]


@njit(cache=True, inline="always")
def zaru_value(r, v, C, rs, vs, hn):
    """The Moon's rate along the body axis ``rs``: ``w . c``, ``c = C rs`` [rad/s] (ZARU).

    Jacobian on ``psi`` of this value: ``w x c`` (``c_nav = c + c x psi``), none on position
    and velocity.
    """
    c0 = C[0, 0] * rs[0] + C[0, 1] * rs[1] + C[0, 2] * rs[2]
    c1 = C[1, 0] * rs[0] + C[1, 1] * rs[1] + C[1, 2] * rs[2]
    c2 = C[2, 0] * rs[0] + C[2, 1] * rs[1] + C[2, 2] * rs[2]
    if hn.shape[0] > 0:
        for a in range(6):
            hn[a] = 0.0
        hn[6], hn[7], hn[8] = -_OMEGA * c1, _OMEGA * c0, 0.0
    return _OMEGA * c2


@njit(cache=True, inline="always")
def sun_heading_value(r, v, C, rs, vs, hn):
    """Heading [rad] of the body's forward axis in the level frame of north ``rs``, up ``vs``.

    ``atan2(b . e, b . n)``, ``b = C e_x``, ``e = n x u``; Jacobian on ``psi``:
    ``(b.n (e x b) - b.e (n x b)) / ((b.e)^2 + (b.n)^2)`` (``u`` for a level body), none on
    position and velocity.
    """
    n0, n1, n2 = rs[0], rs[1], rs[2]
    u0, u1, u2 = vs[0], vs[1], vs[2]
    e0, e1, e2 = n1 * u2 - n2 * u1, n2 * u0 - n0 * u2, n0 * u1 - n1 * u0
    b0, b1, b2 = C[0, 0], C[1, 0], C[2, 0]
    be = b0 * e0 + b1 * e1 + b2 * e2
    bn = b0 * n0 + b1 * n1 + b2 * n2
    if hn.shape[0] > 0:
        for a in range(6):
            hn[a] = 0.0
        s2 = be * be + bn * bn
        # d(b.x)/d psi = x x b  (db = b x psi)
        hn[6] = (bn * (e1 * b2 - e2 * b1) - be * (n1 * b2 - n2 * b1)) / s2
        hn[7] = (bn * (e2 * b0 - e0 * b2) - be * (n2 * b0 - n0 * b2)) / s2
        hn[8] = (bn * (e0 * b1 - e1 * b0) - be * (n0 * b1 - n1 * b0)) / s2
    return math.atan2(be, bn)


@njit(cache=True, inline="always")
def star_attitude_value(r, v, C, rs, vs, hn):
    """``-(C rs) . vs`` [rad]: zero at the true attitude, ``psi . (p x vs)`` to first order."""
    p0 = C[0, 0] * rs[0] + C[0, 1] * rs[1] + C[0, 2] * rs[2]
    p1 = C[1, 0] * rs[0] + C[1, 1] * rs[1] + C[1, 2] * rs[2]
    p2 = C[2, 0] * rs[0] + C[2, 1] * rs[1] + C[2, 2] * rs[2]
    if hn.shape[0] > 0:
        for a in range(6):
            hn[a] = 0.0
        # C_nav rs = p - psi x p: d value = (psi x p) . vs = psi . (p x vs)
        hn[6] = p1 * vs[2] - p2 * vs[1]
        hn[7] = p2 * vs[0] - p0 * vs[2]
        hn[8] = p0 * vs[1] - p1 * vs[0]
    return -(p0 * vs[0] + p1 * vs[1] + p2 * vs[2])


@njit(cache=True, inline="always")
def dem_height_value(r, v, C, rs, vs, hn):
    """Height [m] of ``r`` above the DEM's tangent plane through ``rs``, ``N . (r - rs)``, ``N = vs``.

    ``N = n / (n . u)``: ``(-g_E, -g_N, 1)`` in east, north, up (``g`` the DEM's gradient), so a
    vertical step of the position changes the value by its length and a step along the ground
    not at all. Jacobian ``N`` on ``dr`` (``dr = r_nav - r``), none on velocity and attitude.
    The tangent plane stands for the DEM near the true position: exact on a plane, its
    curvature over the navigation error neglected (:mod:`lunarnav.aiding.models.rover`).
    """
    if hn.shape[0] > 0:
        hn[0], hn[1], hn[2] = vs[0], vs[1], vs[2]
        for a in range(3, 9):
            hn[a] = 0.0
    return vs[0] * (r[0] - rs[0]) + vs[1] * (r[1] - rs[1]) + vs[2] * (r[2] - rs[2])


@njit(cache=True, inline="always")
def relative_position_value(r, pr, pC, rs, dtb, hn, val):
    """Visual odometry: the ground-fixed displacement since the clone along its body axis [m].

    ``c . (Rz(-w dtb) r - pr)`` with ``c = pC rs`` the clone's body axis ``rs`` in inertial
    axes, ``pr, pC`` the cloned position and ``C_ib`` at the baseline start, ``dtb`` the
    baseline [s] (a ground-fixed point at ``r`` now was at ``Rz(-w dtb) r`` then). With
    ``hn`` of size 9: the Jacobian on the current ``[dr, dv, psi]``, ``Rz(w dtb) c`` on ``dr``,
    and into ``val`` (6,) the entries on the clone's ``dr`` (``-c``) and ``psi`` (``D x c``,
    ``D = Rz r - pr``; ``c_nav = c + c x psi``), as :func:`lunarnav.aiding.models.rover.rover_rows`.
    """
    a = -_OMEGA * dtb
    ca, sa = math.cos(a), math.sin(a)
    c0 = pC[0, 0] * rs[0] + pC[0, 1] * rs[1] + pC[0, 2] * rs[2]
    c1 = pC[1, 0] * rs[0] + pC[1, 1] * rs[1] + pC[1, 2] * rs[2]
    c2 = pC[2, 0] * rs[0] + pC[2, 1] * rs[1] + pC[2, 2] * rs[2]
    d0 = ca * r[0] - sa * r[1] - pr[0]
    d1 = sa * r[0] + ca * r[1] - pr[1]
    d2 = r[2] - pr[2]
    if hn.shape[0] > 0:
        hn[0], hn[1], hn[2] = ca * c0 + sa * c1, -sa * c0 + ca * c1, c2
        for i in range(3, 9):
            hn[i] = 0.0
        val[0], val[1], val[2] = -c0, -c1, -c2
        val[3] = d1 * c2 - d2 * c1
        val[4] = d2 * c0 - d0 * c2
        val[5] = d0 * c1 - d1 * c0
    return c0 * d0 + c1 * d1 + c2 * d2


@njit(cache=True, inline="always")
def relative_reference_jacobian(val, dtb, hn):
    """The visual odometry's Jacobian on the current ``[dr, dv, psi]`` from its row's entries
    on the clone (``val[0:3] = -c`` at the reference trajectory): ``hn = Rz(w dtb) c``.

    The extended filter uses the row as scheduled (linearised about the reference
    trajectory, where its propagation is linearised too) rather than at its navigated
    state: evaluated at the navigated pose, whose heading error the VO cannot see, the
    relative-pose Jacobian and the propagation's disagree by that error, and the filter
    gains heading information that is not there -- the EKF inconsistency of unobservable
    directions (Huang, Mourikis & Roumeliotis 2010, Int. J. Robotics Research 29(5); Li &
    Mourikis 2013, IJRR 32(6), MSCKF 2.0). Measured in ``docs/physics.md#aided-monte-carlo``.
    """
    a = _OMEGA * dtb
    ca, sa = math.cos(a), math.sin(a)
    c0, c1, c2 = -val[0], -val[1], -val[2]
    hn[0], hn[1], hn[2] = ca * c0 - sa * c1, sa * c0 + ca * c1, c2
    for i in range(3, 9):
        hn[i] = 0.0


@njit(cache=True, inline="always")
def is_relative(ty):
    """Whether rows of type ``ty`` measure against a cloned pose (:func:`relative_position_value`):
    the family ``relative_position`` (the visual odometry's and the zero-displacement update's)."""
    return 0 <= ty < _FAMILY.size and _FAMILY[ty] == _F_RELATIVE


@njit(cache=True, inline="always")
def evaluate(ty, r, v, C, rs, vs, hn):
    """The measurement of type code ``ty`` at the state ``(r, v, C)`` (Jacobian into ``hn``).

    Branches on the code's family (:data:`lunarnav.aiding.models.sensors.FAMILIES`, one
    function each: a star tracker's and a tilt's attitude components are one family). Unknown
    codes and ``vo_displacement``, ``zero_displacement`` (measured against the cloned pose:
    :func:`relative_position_value`, which the caller dispatches to with :func:`is_relative`)
    return NaN (the caller's schedule holds only registered codes). ``zaru`` is not dispatched
    here: its innovation also needs the IMU's increment and compensation
    (:func:`lunarnav.aiding.montecarlo._closed_loop.zaru_innovation`; its value at a state is
    :func:`zaru_value`), and the kernels' other rows keep their compiled code unchanged.
    """
    f = _FAMILY[ty] if 0 <= ty < _FAMILY.size else 0
    if f == _F_RANGE:
        return range_value(r, v, C, rs, vs, hn)
    if f == _F_RANGE_RATE:
        return range_rate_value(r, v, C, rs, vs, hn)
    if f == _F_BODY_VELOCITY:
        return body_velocity_value(r, v, C, rs, vs, hn)
    if f == _F_GROUND_VELOCITY:
        return ground_velocity_value(r, v, C, rs, vs, hn)
    if f == _F_LEVEL_HEADING:
        return sun_heading_value(r, v, C, rs, vs, hn)
    if f == _F_ATTITUDE:
        return star_attitude_value(r, v, C, rs, vs, hn)
    if f == _F_TERRAIN:
        return dem_height_value(r, v, C, rs, vs, hn)
    return math.nan


@njit(cache=True, inline="always")
def state_dependent_entries(ty):
    """Whether rows of type ``ty`` have augmented entries that depend on the state (odometer)."""
    return ty == _ODOMETER


@njit(cache=True, inline="always")
def augmented_entries(ty, value, idx, val, est, hn, nominal):
    """Re-evaluate a row's state-dependent Jacobian entries at the navigated state.

    The odometer's scale factor ``s`` multiplies the forward speed, ``h = (1 + s) v_bx``: the
    navigation part ``hn`` (9,) is scaled by ``1 + s^`` (``est`` the current estimates) and,
    unless ``nominal``, its entry ``val[0]`` (state ``idx[0]``) becomes ``v_bx`` at the state
    (``value``, the row's function there); with ``nominal`` it keeps the schedule's entry,
    ``v_bx`` of the reference trajectory (the drive's nominal speed: independent of the
    measurement noise, :mod:`lunarnav.aiding.montecarlo`). At ``s^ = 0`` and the truth these
    are the covariance analysis' row. Other kinds' entries are constants (1 on clocks and
    biases) and stay.
    """
    if ty == _ODOMETER:
        if not nominal:
            val[0] = value
        f = 1.0 + est[idx[0]]
        for a in range(hn.shape[0]):
            hn[a] *= f


@njit(cache=True, inline="always")
def wrap(ty, y):
    """An innovation of type ``ty``: angles (``sun_heading``) wrapped to ``(-pi, pi]``."""
    if ty == _SUN:
        return y - 2.0 * math.pi * math.ceil((y - math.pi) / (2.0 * math.pi))
    return y

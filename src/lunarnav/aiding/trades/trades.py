"""Navigation architecture trades: IMU only, radio only, IMU + radio, and their summary numbers.

An *architecture* is a set of source kinds plus whether the IMU is in the loop:

============================  ======  ===========================================
name                          IMU     sources
============================  ======  ===========================================
``imu``                       yes     none (the paper's result, the LinCov)
``radio-earth``               no      Earth / DSN two-way ranges (epoch fixes)
``radio-constellation``       no      relay pseudoranges (epoch fixes, clock)
``radio-beacon``              no      surface beacon ranges (epoch fixes)
``imu+earth``                 yes     Earth / DSN range and Doppler (filter)
``imu+constellation``         yes     relay pseudorange and rate (filter, clock)
``imu+beacon``                yes     beacon range (filter)
``imu+all``                   yes     all of the above (filter)
============================  ======  ===========================================

Any ``+`` combination of ``imu``, the radio groups ``earth``, ``constellation``, ``beacon``,
``all`` and the rover's own sensors (:data:`lunarnav.aiding.models.rover.SENSORS`: ``odometry``,
``nhc``, ``zupt``, ``zaru``, ``sun``, ``star``, ``vo``, ``dem``) is an architecture too, e.g.
``imu+odometry``, ``imu+odometry+nhc+zupt``, ``imu+odometry+sun``,
``imu+vo+sun+constellation`` (:func:`parse_architecture`; rover sensors need ``imu``).

IMU architectures run the aided error-state filter's covariance analysis
(:func:`lunarnav.aiding.filter.covariance.covariance`); radio-only ones the epoch-by-epoch surface WLS
(:func:`lunarnav.aiding.models.radiofix.radio_fix`). Both give the 1-sigma east/north/up position
error along time; the summary (:func:`lunarnav.aiding.trades.summary.summary_row`, its own light
module for the summary and report jobs, re-exported here) reads the horizontal 3-sigma
``3 sqrt(sigma_e^2 + sigma_n^2)`` at fixed times, its peak, the share of time with a fix
and the time to converge.
"""

import dataclasses
from typing import NamedTuple

import numpy as np

from lunarnav.aiding.filter import covariance as _covariance
from lunarnav.aiding.models import radiofix as _radiofix
from lunarnav.aiding.models import rover as _rover
from lunarnav.aiding.models.measurements import elevation, line_of_sight
from lunarnav.aiding.trades.summary import (
    CLOSED_LOOP_FRACTION,
    MIN_DISTANCE_M,
    SUMMARY_COLUMNS,
    SUMMARY_TIMES_S,
    ArchitectureResult,
    displacement_from_start,
    distance_figures,
    summary_row,
)

__all__ = [
    "ARCHITECTURES",
    "ARCHITECTURE_KINDS",
    "Architecture",
    "CLOSED_LOOP_FRACTION",
    "MIN_DISTANCE_M",
    "SUMMARY_COLUMNS",
    "SUMMARY_TIMES_S",
    "ArchitectureResult",
    "architecture_sources",
    "displacement_from_start",
    "distance_driven",
    "distance_figures",
    "output_index",
    "relay_fix_3d",
    "parse_architecture",
    "run",
    "summary_row",
]

#: Source kinds of each group.
_GROUPS = {"earth": ("earth", "dsn"), "constellation": ("relay",), "beacon": ("beacon",)}
#: Architecture name -> (IMU in the loop, source kinds).
ARCHITECTURE_KINDS = {
    "imu": (True, ()),
    "radio-earth": (False, _GROUPS["earth"]),
    "radio-constellation": (False, _GROUPS["constellation"]),
    "radio-beacon": (False, _GROUPS["beacon"]),
    "imu+earth": (True, _GROUPS["earth"]),
    "imu+constellation": (True, _GROUPS["constellation"]),
    "imu+beacon": (True, _GROUPS["beacon"]),
    "imu+all": (True, _GROUPS["earth"] + _GROUPS["constellation"] + _GROUPS["beacon"]),
}
ARCHITECTURES = tuple(ARCHITECTURE_KINDS)


def distance_driven(track):
    """Arc length of the true path since the start, (n,) [m] (trapezoid rule on the speed)."""
    s = np.asarray(track.speed, float)
    return np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(track.t))])


class Architecture(NamedTuple):
    """What an architecture name flies (:func:`parse_architecture`)."""

    #: Whether the IMU is in the loop (the aided filter) or not (radio fixes only).
    with_imu: bool
    #: Radio source kinds it measures (``dsn``, ``relay``, ``beacon``, ...).
    kinds: tuple
    #: Rover sensors it flies, in the order of :data:`lunarnav.aiding.models.rover.SENSORS`.
    sensors: tuple


def parse_architecture(name):
    """The :class:`Architecture` (``with_imu``, source ``kinds``, rover ``sensors``) of a name.

    A name of :data:`ARCHITECTURE_KINDS`, or a ``+`` combination of ``imu``, radio groups
    (``earth``, ``constellation``, ``beacon``, ``all``) and rover sensors
    (:data:`lunarnav.aiding.models.rover.SENSORS`); rover sensors need the IMU. A bad name raises a
    one-line ``ValueError``.
    """
    if name in ARCHITECTURE_KINDS:
        with_imu, kinds = ARCHITECTURE_KINDS[name]
        return Architecture(with_imu, kinds, ())
    parts = str(name).split("+")
    allowed = ["imu", *_GROUPS, "all", *_rover.SENSORS]
    bad = [p for p in parts if p not in allowed]
    if bad or len(set(parts)) != len(parts) or "imu" not in parts:
        raise ValueError(
            f"aiding architectures: unknown {name!r}; allowed: {', '.join(ARCHITECTURES)} or imu+ any of "
            f"{', '.join(allowed[1:])} joined by '+'"
        )
    kinds = ()
    for p in parts:
        if p in _GROUPS:
            kinds += _GROUPS[p]
        elif p == "all":
            kinds += ARCHITECTURE_KINDS["imu+all"][1]
    rover = tuple(s for s in _rover.SENSORS if s in parts)
    return Architecture(True, tuple(dict.fromkeys(kinds)), rover)


def architecture_sources(name, sources):
    """The sources of ``sources`` that architecture ``name`` uses."""
    kinds = parse_architecture(name).kinds
    return [s for s in sources if s.kind in kinds]


def output_index(track, output_interval_s):
    """Track samples (n_out,) of the outputs: every ``output_interval_s`` [s] from the start."""
    step = max(1, int(round(output_interval_s / track.dt)))
    return np.arange(0, track.t.size, step)


def relay_fix_3d(track, sources, links, output_interval_s=60.0):
    """The 3-D + clock fix and DOP of the relay satellites among ``sources`` at the output epochs.

    GNSS practice's view of the constellation beside the surface-held fix of the
    ``radio-constellation`` architecture (:func:`lunarnav.aiding.models.radiofix.radio_fix_3d`).

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    sources : sequence of lunarnav.aiding.models.measurements.Source
    links : mapping kind -> LinkModel
    output_interval_s : float [s]

    Returns
    -------
    lunarnav.aiding.models.radiofix.RadioFix3D or None
        None if no source is a relay.
    """
    relays = [s for s in sources if s.kind == "relay"]
    if not relays:
        return None
    return _radiofix.radio_fix_3d(track, relays, links, index=output_index(track, output_interval_s))


def run(
    track,
    model,
    sources,
    links,
    clock,
    architectures,
    vertical="surface",
    initial_position_sigma=0.0,
    output_interval_s=60.0,
    store_gains=(),
    initial_velocity_sigma=0.0,
    initial_attitude_sigma=0.0,
    initial_heading_sigma=0.0,
    smooth=False,
    rover=None,
):
    """Run the architectures along one track.

    Parameters
    ----------
    track : lunarnav.core.tracks.Track
    model : lunarnav.core.imu.ImuModel
    sources : sequence of lunarnav.aiding.models.measurements.Source
    links : mapping kind -> LinkModel
    clock : lunarnav.aiding.models.measurements.ClockModel
    architectures : sequence of str
    vertical : str
    initial_position_sigma, initial_velocity_sigma : float [m, m/s]
    initial_attitude_sigma, initial_heading_sigma : float [rad]
        The initial knowledge of the IMU architectures
        (:func:`lunarnav.aiding.filter.covariance.covariance`).
    output_interval_s : float [s]
        Spacing of the outputs (and of the stored covariance).
    store_gains : collection of str
        Architectures whose gains are kept for a Monte Carlo.
    smooth : bool
        Also the RTS-smoothed covariance of the IMU architectures
        (:mod:`lunarnav.aiding.filter.smoother`).
    rover : lunarnav.aiding.models.rover.RoverSensors or None
        Noise settings (and the Sun's elevation) of the rover sensors; each architecture
        flies the sensors its name lists. Default: the cited defaults, no Sun elevation.

    Returns
    -------
    dict name -> ArchitectureResult
    """
    idx = output_index(track, output_interval_s)
    dist = distance_driven(track)[idx]
    out = {}
    for name in architectures:
        with_imu, _kinds, sensors = parse_architecture(name)
        srcs = architecture_sources(name, sources)
        rs = None
        if sensors:
            rs = dataclasses.replace(rover if rover is not None else _rover.RoverSensors(), sensors=sensors)
        if with_imu:
            cov = _covariance.covariance(
                track,
                model,
                srcs,
                links=links,
                clock=clock,
                vertical=vertical,
                initial_position_sigma=initial_position_sigma,
                initial_velocity_sigma=initial_velocity_sigma,
                initial_attitude_sigma=initial_attitude_sigma,
                initial_heading_sigma=initial_heading_sigma,
                decimate_s=output_interval_s,
                store_gains=name in store_gains,
                smooth=smooth,
                rover=rs,
            )
            sig = cov.position_sigma[idx]
            fix = np.zeros(idx.size, bool)
            for s in srcs:
                lk = links[s.kind]
                from_el = elevation(track.r_i[idx], s.r_i[idx]) >= lk.elevation_mask
                rho = line_of_sight(track.r_i[idx], s.r_i[idx])[0]
                fix |= np.asarray(s.visible, bool)[idx] & from_el & (rho >= lk.min_range)
            smoothed = cov.smoothed_position_sigma[idx] if smooth else None
            out[name] = ArchitectureResult(name, track.t[idx], sig, fix, cov, srcs, smoothed, dist)
        else:
            # on a draped track the height is held to the DEM with its error, not known
            dem = None if track.relief is None else (rover if rover is not None else _rover.RoverSensors())
            rf = _radiofix.radio_fix(track, srcs, links, index=idx, dem=dem)
            out[name] = ArchitectureResult(name, rf.t, rf.position_sigma, rf.fix, None, srcs, None, dist)
    return out

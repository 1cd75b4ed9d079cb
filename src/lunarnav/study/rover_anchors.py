"""Rover anchor cases: what real rovers achieved beside what this model gives for a like set-up.

Each :class:`Anchor` is a published figure ("theirs") and a set-up of ours -- a track, an IMU
(a preset with stated overrides), rover sensors and an epoch for the Sun -- run through the
aided covariance analysis (:func:`lunarnav.aiding.filter.covariance.covariance`). Nothing is tuned
to hit their number: every choice not in the source is named in ``assumptions`` (U).
:func:`lunarnav.study.rover_anchor_runs.anchor_rows` gives one "theirs vs ours" row per anchor
and architecture (``benchmarks/rover.py`` prints them with their cost); apart, so the report
jobs drawing :data:`SCORECARD_LINES` load neither the aided filter nor the sky. The same
set-ups are opt-in aiding cases of ``config/extras.yaml`` (``lrv-apollo16``, ``yutu``).
"""

from __future__ import annotations

from dataclasses import dataclass

from lunarnav.core import tracks as _tracks
from lunarnav.core.constants import DEG, R_MOON

__all__ = ["ANCHORS", "SCORECARD_LINES", "Anchor", "ScorecardLine"]


@dataclass(frozen=True)
class ScorecardLine:
    """A published bound drawn on a mission scorecard: ``share`` x the distance driven, or a
    constant ``metres`` (exactly one of them), with its label and source."""

    label: str
    source: str
    share: float = None
    metres: float = None


@dataclass(frozen=True)
class Anchor:
    """A published rover navigation result and our set-up for it (SI inside)."""

    name: str
    theirs: str
    source: str
    track: _tracks.TrackSpec
    imu: object
    epoch: str
    architectures: tuple
    metric: str  # "end_3sigma_m" or "end_percent"
    assumptions: str


ANCHORS = (
    Anchor(
        name="lrv-apollo16",
        theirs="position error <= 600 m per traverse (design, 5 deg/h gyro drift)",
        source="V: NASA MSFC (1972), LRV Navigation System Alignment Plan for the Apollo 16 Traverses",
        # Descartes (8.97 S, 15.50 E), 4.5 km out along south (the A16 maximum range from the LM)
        # and back in 1.5 h; EVA-2 start 1972-04-22 16:47 UTC for the Sun (34 deg elevation)
        track=_tracks.preset(
            "straight",
            center_lat=-8.97 * DEG,
            center_lon=15.50 * DEG,
            radius=2250.0 / R_MOON,
            azimuth=180.0 * DEG,
            duration=5400.0,
            speed_profile="trapezoid",
            ramp_time=60.0,
        ),
        imu={
            "preset": "lrv-directional-gyro",
            "accel_vrw_m_per_s_per_sqrt_h": 10.0,
            "initial_attitude_arcsec": 3600.0,
        },
        epoch="1972-04-22T16:47:00Z",
        architectures=("imu+odometry", "imu+odometry+nhc", "imu+odometry+nhc+sun"),
        metric="end_3sigma_m",
        assumptions="U: no accelerometers (VRW 10 m/s/sqrt(h): the odometers carry the speed), "
        "1 deg initial heading and tilt (Sun-shadow alignment), odometer 1 % scale factor, "
        "Sun heading 1.5 deg every 10 min, 4.5 km out and back in 1.5 h",
    ),
    Anchor(
        name="yutu",
        theirs="about 1 % of the distance travelled (INS + vision)",
        source="V: Liu et al., Sci. China Phys. Mech. Astron. 58 (2015)",
        # Yutu's 114 m: 57 m out and back at 0.05 m/s near the Chang'e-3 site (44.12 N, 19.51 W)
        track=_tracks.preset(
            "straight",
            center_lat=44.12 * DEG,
            center_lon=-19.51 * DEG,
            radius=28.5 / R_MOON,
            duration=2280.0,
            speed_profile="trapezoid",
            ramp_time=60.0,
        ),
        imu="stim300",
        epoch="2013-12-20T00:00:00Z",
        architectures=("imu", "imu+vo", "imu+vo+nhc"),
        metric="end_percent",
        assumptions="U: a STIM300-class IMU, VO 1 % of each 10-s baseline's distance per axis "
        "(white), floored at 1 cm (1 mm/s, which rules at 0.05 m/s), 114 m at 0.05 m/s as one "
        "out-and-back",
    ),
)


_SOURCE = {a.name: a.source for a in ANCHORS}
#: The anchors' lines of the mission scorecard (horizontal 3-sigma against distance driven); the
#: Yutu and LRV lines cite their :data:`ANCHORS` entry (one home for each source).
SCORECARD_LINES = (
    ScorecardLine("1 % of distance (Yutu INS + vision)", _SOURCE["yutu"], share=0.01),
    ScorecardLine(
        "2 % of distance (ExoMars VO, < 2 m per 100 m)", "V: Maurette, Rastel, Souvannavong", share=0.02
    ),
    ScorecardLine(
        "21 % of distance (MER slip and azimuth drift corrected)", "V: Li et al. (abstract)", share=0.21
    ),
    ScorecardLine("600 m per traverse (Apollo 16 LRV plan)", _SOURCE["lrv-apollo16"], metres=600.0),
    ScorecardLine("5 m (JPL LunarNav goal, 3 sigma)", "V: JPL LunarNav", metres=5.0),
)

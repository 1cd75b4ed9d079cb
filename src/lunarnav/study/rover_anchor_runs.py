"""The rover anchor cases run: what real rovers achieved beside what this model gives (theirs vs ours).

Each anchor of :data:`lunarnav.study.rover_anchors.ANCHORS` (the published figures and our
set-ups, kept apart as data) through the aided covariance analysis
(:func:`lunarnav.aiding.filter.covariance.covariance`), with the Sun of its epoch for the sun
sensor (:func:`lunarnav.sky.geometry.sky_geometry`).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from lunarnav.aiding.filter import covariance as _covariance
from lunarnav.aiding.models import rover as _rover
from lunarnav.aiding.trades import trades as _trades
from lunarnav.core import imu as _imu
from lunarnav.core import tracks as _tracks
from lunarnav.sky import geometry as _sky
from lunarnav.study.rover_anchors import ANCHORS

__all__ = ["anchor_rows"]


def anchor_rows(anchors=ANCHORS):
    """One "theirs vs ours" row per anchor and architecture.

    Returns
    -------
    list of dict
        ``anchor, architecture, theirs, source, distance_km, ours_3sigma_end_m,
        ours_percent_of_distance, assumptions, seconds`` (wall time of the covariance run).
    """
    rows = []
    for a in anchors:
        t = _tracks.time_grid(a.track.duration, 1.0)
        track = _tracks.make_track(a.track, t)
        model = _imu.resolve_imu(a.imu)
        spec = _sky.SourceSpec(name="sun", kind="sun", mask=-0.5 * np.pi)
        el = _sky.sky_geometry(track, a.epoch, [spec])["sun"].elevation
        d = _trades.distance_driven(track)[-1]
        for arch in a.architectures:
            sensors = _trades.parse_architecture(arch).sensors
            rv = dataclasses.replace(_rover.RoverSensors(), sensors=sensors, sun_elevation=el)
            t0 = time.perf_counter()
            cov = _covariance.covariance(track, model, (), rover=rv)
            secs = time.perf_counter() - t0
            h3 = 3.0 * float(np.hypot(*cov.position_sigma[-1, :2]))
            rows.append(
                {
                    "anchor": a.name,
                    "architecture": arch,
                    "theirs": a.theirs,
                    "source": a.source,
                    "distance_km": d / 1000.0,
                    "ours_3sigma_end_m": h3,
                    "ours_percent_of_distance": 100.0 * h3 / d,
                    "assumptions": a.assumptions,
                    "seconds": secs,
                }
            )
    return rows

"""Sensitivity of an aiding case's number to its assumptions (one table per case).

A case's ``sensitivity`` key (``config/config.yaml``, ``aiding.cases.<case>``) names
variants of the case, each with some keys changed (:func:`lunarnav.study.aiding_config.sensitivity_cases`).
:func:`sensitivity_table` runs the covariance analysis of one IMU architecture for each
variant on the case's first track and reads its horizontal sigma at one time: which
assumption moves the number, and by how much. A rover that drives also gets the mission
scorecard's figure of merit per variant: the worst horizontal 3-sigma against the distance
driven up to that time (:func:`lunarnav.aiding.trades.trades.distance_figures`, after the first
:data:`~lunarnav.aiding.trades.trades.MIN_DISTANCE_M`), so that the scorecard can name the single
change that takes a sensor set past its share (``docs/aiding.md``, mission presets). Its
Markdown is :func:`lunarnav.report.aiding_tables.sensitivity_markdown`.
"""

import numpy as np
import pandas as pd

from lunarnav.aiding.trades import trades as _trades
from lunarnav.study import aiding_config as _acfg
from lunarnav.study import scenario as _scenario
from lunarnav.study.case_labels import changes_label

__all__ = ["SENSITIVITY_COLUMNS", "changes_label", "sensitivity_table"]

#: Columns of the table: the variant, its changed keys (:func:`~lunarnav.study.case_labels.changes_label`),
#: what was run, the horizontal 1-sigma and 3-sigma (sqrt(sigma_e^2 + sigma_n^2)) and its east/north parts
#: at ``at_s`` [m], the ratio of the horizontal sigma to the first variant's ("as configured"), and the
#: worst horizontal 3-sigma against the distance driven up to ``at_s`` [%] with the distance driven there
#: [m] (NaN where the rover drives less than MIN_DISTANCE_M or has no distance).
SENSITIVITY_COLUMNS = (
    "variant",
    "changes",
    "architecture",
    "track",
    "at_s",
    "horizontal_1sigma_m",
    "horizontal_3sigma_m",
    "east_1sigma_m",
    "north_1sigma_m",
    "ratio_to_configured",
    "worst_percent_of_distance",
    "worst_distance_m",
)


def _sigma_at(params, architecture, track_name, at_s):
    sc = _acfg.case_scenario(params)
    track = _scenario.scenario_track(sc, track_name)
    links, clock = _acfg.case_objects(params)
    srcs = _acfg.case_sources(params, track)
    # the case's rover sensors (their noise and the Sun along the track), as the aiding rule's
    rover = _acfg.case_rover(params, track, [architecture])
    res = _acfg.run_architectures(
        params,
        track,
        sc.imu,
        srcs,
        links,
        clock,
        [architecture],
        rover,
        vertical=sc.vertical,
        output_interval_s=params["output_interval_s"],
    )[0][architecture]
    i = int(np.argmin(np.abs(res.t - at_s)))
    worst = (np.nan, np.nan)
    if res.distance is not None:
        h3 = 3.0 * np.hypot(res.position_sigma[: i + 1, 0], res.position_sigma[: i + 1, 1])
        fig = _trades.distance_figures(h3, np.asarray(res.distance, float)[: i + 1], None)
        worst = fig["horizontal_3sigma_worst_percent_of_distance"], 1000.0 * fig["worst_percent_distance_km"]
    return res.position_sigma[i], worst


def sensitivity_table(variants, architecture, at_s, track=None, changes=None):
    """Horizontal sigma of ``architecture`` at ``at_s`` for every variant of a case.

    Parameters
    ----------
    variants : dict label -> params
        :func:`lunarnav.study.aiding_config.sensitivity_cases` (the first one is the reference).
    architecture : str
        An IMU architecture (``imu+...``).
    at_s : float [s]
        Time of the reported sigma (a multiple of the case's ``output_interval_s``).
    track : str or None
        Track name; default the case's first track.
    changes : dict label -> dict or None
        The overrides of each variant (the case's ``sensitivity.variants``), for the
        ``changes`` column.

    Returns
    -------
    pandas.DataFrame with :data:`SENSITIVITY_COLUMNS`
    """
    rows = []
    ref = None
    for label, p in variants.items():
        tname = track or p["tracks"][0]
        s, (worst, worst_at) = _sigma_at(p, architecture, tname, float(at_s))
        h = float(np.hypot(s[0], s[1]))
        ref = h if ref is None else ref
        rows.append(
            {
                "variant": label,
                "changes": changes_label((changes or {}).get(label, {})),
                "architecture": architecture,
                "track": tname,
                "at_s": float(at_s),
                "horizontal_1sigma_m": h,
                "horizontal_3sigma_m": 3.0 * h,
                "east_1sigma_m": float(s[0]),
                "north_1sigma_m": float(s[1]),
                "ratio_to_configured": h / ref if ref > 0 else np.nan,
                "worst_percent_of_distance": float(worst),
                "worst_distance_m": float(worst_at),
            }
        )
    return pd.DataFrame(rows, columns=list(SENSITIVITY_COLUMNS))

"""The published-results table: theirs beside ours, with the tolerance each publication's precision allows.

``results/aiding/published.csv`` (+ ``.md``) has the columns of :data:`COLUMNS`. Each row is
one number of a publication (:mod:`lunarnav.aiding.trades.published`; the Chelmins number is
:data:`lunarnav.report.markdown.AIDING_LITERATURE`'s) beside the same quantity of our case.
The tolerance comes from how the publication states the number, never from the fit:

* an RMSE read off a table or text to 0.1 m (or 0.1 km): +-15 %;
* an availability in %: +-3 points;
* a bound ("less than 10 m"): ours must be below it;
* a number stated to one significant digit ("1 m"): its rounding interval (0.5-1.5 m);
* a stated absence ("no fix"): ours must be 0.

Where the publication gives no number the row says so (``theirs`` empty, ``within``
"n/a"). A row not within gets one sentence in the Markdown saying why (:data:`WHY_NOT`).

navi.613's rows compare the per-point time mean of UERE x DOP (what Systems Tool Kit
averages), at the step where it has converged, with the RMS over time beside it
(``ours_rms``, not compared). Case B (:data:`lunarnav.aiding.trades.published.NAVI613_NOT_AS_PRINTED`)
keeps its printed rows, marked ``within`` = "not reproducible as printed", each followed by
its labelled sensitivity rows (``kind`` "sensitivity": the same number with an inter-plane
phase offset). :func:`within_share` counts the published rows within their tolerance.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from lunarnav.aiding.trades import published as pub
from lunarnav.io.atomic import atomic_path
from lunarnav.report.markdown import AIDING_LITERATURE
from lunarnav.report.tables import to_markdown

__all__ = [
    "COLUMNS",
    "WHY_NOT",
    "NOT_AS_PRINTED",
    "published_table",
    "published_markdown",
    "write_published",
    "within_share",
    "case_frame",
    "read_navi",
    "printed_stats",
    "sensitivity_stats",
    "melman_series",
    "terrain_rows",
]

#: ``within`` of a printed row whose published set-up does not give the printed number.
NOT_AS_PRINTED = "not reproducible as printed"

#: Columns of the table and their meaning.
COLUMNS = {
    "source": "the publication",
    "quantity": "what is compared (their words, and our set-up where it differs)",
    "theirs": "their number (empty: not stated in what we could read)",
    "ours": "this study's number for the same quantity",
    "unit": "unit of theirs and ours",
    "tolerance": "how far ours may be from theirs, from the precision of their statement",
    "within": f"yes / no / n/a (no number to compare) / {NOT_AS_PRINTED!r} (case B, kept and marked)",
    "ours_rms": "navi.613 rows: our RMS over time, UERE sqrt(mean DOP^2) (labelled, not compared)",
    "kind": "published (a number of the publication) / sensitivity (ours with a stated change, beside it)",
}

_NAVI = "navi.613 (Bhamidipati, Mina, Gao 2023, NAVIGATION 70(4))"
_MELMAN = "Melman et al. 2022 (Remote Sens. 14(16):3942)"
_CHELMINS = "Chelmins et al. 2009 (NASA/TM-2009-215593)"
_WELCH = "Welch 2008 (NASA/TP-2008-214950; IJNO 2008 art. 435961)"
_QUANTITY = {
    "availability": "availability of a 3-D + clock fix",
    "horizontal_rmse_mean": "horizontal RMSE, mean over the grid and time",
    "horizontal_rmse_worst": "horizontal RMSE at the worst grid point",
    "vertical_rmse_mean": "vertical RMSE, mean over the grid and time",
}

#: One sentence per row key that may fall outside its tolerance: why it does. The keys are
#: ``(constellation, mask_deg, quantity)`` for navi.613 and a name for the others.
WHY_NOT = {
    "navi613-rms": (
        "our figure is the per-point time mean of UERE x DOP at a step where it has converged, "
        "the near-singular epochs (geometry-matrix condition number above the cut) flagged and "
        "left out; where the in-phase constellation's singular instants remain, the mean depends "
        "on that cut (near them the DOP grows as 1 / |t - t0|; the table of the cut), and navi.613 "
        "states neither its step nor how STK treated them."
    ),
    "navi613-availability": (
        "we count an epoch available with any four satellites above the mask and a geometry not "
        "flagged near-singular; navi.613 does not state its rule, and its 77.5 % for 8 satellites "
        "at 20 deg (where we see four or more almost always) implies a DOP or accuracy threshold "
        "we do not guess."
    ),
    "navi613-worst": (
        "the worst grid point is the single most sensitive number of the study: ours lies on the "
        "grid's outer ring, so it grows with the grid's extent (navi.613 does not state its grid), "
        "and for the in-phase 8-satellite set it is the time mean of a DOP that has no limit near "
        "the singular instants without a cut (the table of the cut: it grows several-fold from a "
        "cut of 100 to 1e6)."
    ),
    "navi613-b": (
        "case B read literally (table 1: four planes, the same mean anomalies 0/120/240 deg in "
        "each) keeps the satellites in view near one cone of the sky, a weak 3-D + clock geometry "
        "over long stretches (its share of PDOP > 6 in the spread table) that turns singular at "
        "regular instants (the flagged epochs in the step-convergence table, condition numbers "
        "past 1e6), and its figures follow the cut rather than the sky; so its printed numbers are "
        "not reproducible as printed. Any inter-plane phase offset removes the singular instants "
        "(the sensitivity rows beside it), and which phasing navi.613's STK run used is not stated."
    ),
    "navi613-b-sensitivity": (
        "a sensitivity row (not their table 1): the inter-plane phase offset is not stated, and "
        "no single offset is claimed as theirs."
    ),
    "melman-3sigma": (
        "their abstract does not say over which part of the traverse the bound holds; we compare "
        "after the filter has converged from its landing-site prior (the time and the prior in "
        "the row), and our case is not their set-up: the study's relay constellation with its "
        "signal-in-space model, the paper's IMU and the rover held to the surface, not LCNS with "
        "a navigation-grade IMU and an OCXO."
    ),
    "chelmins": (
        "the TM's abstract does not say whether its 1 m is a 1-sigma, an RSS of axes or one run; "
        "our 3-sigma at 5 min is about three times our 1-sigma and brackets it."
    ),
    "terrain-earth": (
        "our share is one year on a 200-m median-blurred grid (LDEM_4 beyond it) at the highest "
        "cell we can name, not their site, span or DEM: the direct-to-Earth share moves by a few "
        "points from year to year with the 18.6-year cycle and with the site's near horizon."
    ),
    "terrain-sun": (
        "our grid (200 m, median-blurred upstream) smooths the rims and peaks that set the "
        "horizon toward the Sun in their 20-m DTM, and we count one year, they 19."
    ),
    "welch": (
        "the DSN stations see the rover from almost one direction (the Earth), so two-way ranges "
        "alone give a fix only where our geometry check is looser than Welch's DoP analysis."
    ),
}


def terrain_rows(shares):
    """Rows of the south-pole terrain anchors (:func:`lunarnav.study.terrain_anchors.terrain_shares`).

    An availability in %: +-3 points; "always in view": ours must be 100 %. Where the mask
    toward the body is set within two cells of the grid answering at the site the DEM cannot
    resolve the near horizon: the row says so, gives no number (``within`` n/a) and states
    what the grid gives and the far field alone.
    """
    rows = []
    for r in shares:
        body, theirs = r["body"], float(r["theirs"])
        what = "Earth visible" if body == "earth" else "sunlit"
        pct = {k: 100.0 * r[k] for k in ("smooth", "centre", "limb", "far_field")}
        setup = (
            f"ours: {r['site_text']}, {r['height_m']:g} m above the terrain, {r['stack']}, {r['span']}, the "
            f"{'Earth' if body == 'earth' else 'Sun'}'s centre; smooth sphere {pct['smooth']:.1f} %, limb "
            f"{pct['limb']:.1f} %"
        )
        always = theirs == 1.0
        row = {
            "source": r["source"],
            "theirs": 100.0 * theirs,
            "unit": "%",
            "tolerance": "100 % (always in view)" if always else "+-3 points",
            "ours_rms": math.nan,
            "kind": "published",
            "_why": f"terrain-{body}",
        }
        if r["resolved"]:
            ours = pct["centre"]
            within = (ours == 100.0) if always else abs(ours - 100.0 * theirs) <= 3.0
            row.update(quantity=f"{what}: {r['how']} ({setup})", ours=ours, within="yes" if within else "no")
        else:
            row.update(
                quantity=(
                    f"{what}: {r['how']} ({setup}; not resolved: the horizon toward the body is set "
                    f"{r['near_set_m'] / 1e3:.1f} km away, within two {r['cell_m']:.0f}-m cells of "
                    f"{r['dem']}: {pct['centre']:.1f} % against it, {pct['far_field']:.1f} % against the "
                    "far field alone)"
                ),
                ours=math.nan,
                within="n/a",
            )
        rows.append(row)
    return rows


def _within_rel(ours, theirs, rel):
    return "yes" if math.isfinite(ours) and abs(ours - theirs) <= rel * abs(theirs) else "no"


def _navi_compare(q, value, unit, stats):
    """(ours, ours_rms, tolerance, within, why) of one navi.613 number against ``stats``."""
    ours = float(stats[q])
    if unit == "%":
        within = "yes" if abs(ours - value) <= 3.0 else "no"
        return ours, math.nan, "+-3 points", within, "navi613-availability"
    rms = float(stats.get(q.replace("_rmse_", "_rms_"), math.nan))
    why = "navi613-worst" if q.endswith("worst") else "navi613-rms"
    return ours, rms, "+-15 %", _within_rel(ours, value, 0.15), why


def _how(stats):
    flagged = int(stats.get("near_singular_epochs", 0))
    step = stats.get("step_s", math.nan)
    conv = "converged" if stats.get("converged", True) else "not converged"
    return f"time mean over {step:g}-s epochs ({conv}); {flagged} near-singular point-epochs flagged"


def _navi_rows(navi, sensitivity=None):
    sensitivity = sensitivity or {}
    rows = []
    for (name, mask, q), (value, unit, how) in pub.NAVI613.items():
        stats = navi.get(name, {}).get(mask)
        if stats is None:
            continue
        ours, rms, tol, within, why = _navi_compare(q, value, unit, stats)
        printed = name in pub.NAVI613_NOT_AS_PRINTED
        rows.append(
            {
                "source": _NAVI,
                "quantity": (
                    f"{name}, {mask:g} deg mask: {_QUANTITY[q]} (UERE {pub.NAVI613_UERE_M} m; {how}; "
                    f"ours: {_how(stats)}{'; table 1 as printed, planes in phase' if printed else ''})"
                ),
                "theirs": value,
                "ours": ours,
                "unit": unit,
                "tolerance": tol,
                "within": NOT_AS_PRINTED if printed else within,
                "ours_rms": rms,
                "kind": "published",
                "_why": "navi613-b" if printed else why,
            }
        )
        if not printed:
            continue
        for offset, by_mask in sensitivity.items():
            st = by_mask.get(mask)
            if st is None:
                continue
            ours, rms, tol, within, _ = _navi_compare(q, value, unit, st)
            rows.append(
                {
                    "source": _NAVI,
                    "quantity": (
                        f"sensitivity, not their table 1: {name} with plane k shifted by k x {offset:g} deg "
                        f"in mean anomaly, {mask:g} deg mask: {_QUANTITY[q]} (ours: {_how(st)})"
                    ),
                    "theirs": value,
                    "ours": ours,
                    "unit": unit,
                    "tolerance": tol,
                    "within": within,
                    "ours_rms": rms,
                    "kind": "sensitivity",
                    "_why": "navi613-b-sensitivity",
                }
            )
    return rows


def within_share(df):
    """``(within, compared, within_or_marked)``: published rows within their tolerance.

    ``compared`` counts the published rows with a yes / no verdict (the case-B rows marked
    not reproducible as printed and the rows without a number of theirs are not in it);
    ``within_or_marked`` is the denominator with the marked rows counted as misses.
    """
    pubrows = df[df["kind"] == "published"]
    yes = int((pubrows["within"] == "yes").sum())
    compared = int(pubrows["within"].isin(["yes", "no"]).sum())
    marked = int((pubrows["within"] == NOT_AS_PRINTED).sum())
    return yes, compared, compared + marked


def melman_series(t, h3, prior_sigma_m, track, after_s):
    """The Melman row's numbers of one aided track: ``dict`` (peak after ``after_s``, ...).

    Parameters
    ----------
    t : array [s]; h3 : array [m]
        Output times and horizontal 3-sigma of the case's ``imu+constellation`` architecture.
    prior_sigma_m : float [m]
        The case's landing-site prior (1-sigma per axis).
    track : str
    after_s : float [s]
        Start of the compared part (``published.navi613.melman_after_s``).
    """
    t, h3 = np.asarray(t, float), np.asarray(h3, float)
    late = (t >= after_s) & np.isfinite(h3)
    return {
        "peak_after": float(h3[late].max()) if late.any() else math.nan,
        "peak": float(np.nanmax(h3)),
        "t_peak": float(t[np.nanargmax(h3)]),
        "final": float(h3[-1]),
        "after_s": float(after_s),
        "prior_sigma_m": float(prior_sigma_m),
        "track": str(track),
    }


def _summary_value(summaries, case, architecture, column):
    """The first track's value of ``column`` for ``architecture`` in ``case``'s summary, or NaN."""
    df = summaries.get(case)
    if df is None:
        return math.nan, ""
    g = df[df["architecture"] == architecture]
    if g.empty or column not in g:
        return math.nan, ""
    return float(g.iloc[0][column]), str(g.iloc[0]["track"])


def published_table(
    navi,
    summaries,
    melman_constellation="navi613-8",
    melman_mask_deg=20.0,
    *,
    sensitivity=None,
    melman=None,
    terrain=None,
):
    """Every published row, theirs beside ours.

    Parameters
    ----------
    navi : dict constellation -> dict mask_deg -> dict
        The navi.613 statistics of each constellation at its chosen step
        (:func:`printed_stats`; :func:`lunarnav.aiding.trades.published.epoch_statistics`, with
        ``step_s`` and ``converged``).
    sensitivity : dict offset_deg -> dict mask_deg -> dict, or None
        Case B with each inter-plane phase offset (:func:`sensitivity_stats`).
    melman : dict or None
        :func:`melman_series` of the south-pole aided case; None: the summaries' peak.
    summaries : dict case -> pandas.DataFrame
        Aiding summaries (``results/aiding/<case>/summary.csv``) of the cases
        ``south-pole-earth-up`` and ``chelmins-2009`` (rows are skipped where absent).
    melman_constellation : str; melman_mask_deg : float [deg]
        The navi.613 grid on which the height aid's availability gain is shown.
    terrain : list of dict or None
        :func:`lunarnav.study.terrain_anchors.terrain_shares` (rows :func:`terrain_rows`);
        None: no terrain rows (the table as before).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS` plus ``_why`` (the :data:`WHY_NOT` key of the row).
    """
    rows = _navi_rows(navi, sensitivity)
    m = navi.get(melman_constellation, {}).get(melman_mask_deg)
    if m is not None:
        rows.append(
            {
                "source": _MELMAN,
                "quantity": (
                    "availability gain of the DEM-height (surface-held) fix, which needs 3 satellites, "
                    f"over the 3-D fix (ours: {melman_constellation} on the navi.613 grid, "
                    f"{melman_mask_deg:g} deg mask; theirs: 'substantially improved', no number)"
                ),
                "theirs": math.nan,
                "ours": m["surface_availability"] - m["availability"],
                "unit": "points",
                "tolerance": "",
                "within": "n/a",
                "_why": "",
            }
        )
    bound = pub.MELMAN_2022["position_3sigma_below_m"]
    if melman is not None and math.isfinite(melman["peak_after"]):
        mm = melman
        rows.append(
            {
                "source": _MELMAN,
                "quantity": (
                    "3-sigma position accuracy with LCNS ranging, a DEM height, a navigation-grade IMU "
                    f"and an OCXO (ours: case south-pole-earth-up, imu+constellation, {mm['track']}, peak "
                    f"horizontal 3-sigma after convergence, from {mm['after_s']:g} s to the end; the "
                    f"landing-site prior {mm['prior_sigma_m']:g} m 1-sigma per axis gives the run's peak, "
                    f"{mm['peak']:.3g} m at {mm['t_peak']:g} s; {mm['final']:.3g} m at its end)"
                ),
                "theirs": bound,
                "ours": mm["peak_after"],
                "unit": "m",
                "tolerance": f"below {bound:g} m (their bound)",
                "within": "yes" if mm["peak_after"] < bound else "no",
                "ours_rms": math.nan,
                "kind": "published",
                "_why": "melman-3sigma",
            }
        )
    v3, track = _summary_value(
        summaries, "south-pole-earth-up", "imu+constellation", "horizontal_3sigma_peak_m"
    )
    v_end, _ = _summary_value(
        summaries, "south-pole-earth-up", "imu+constellation", "horizontal_3sigma_final_m"
    )
    if melman is None and math.isfinite(v3):
        rows.append(
            {
                "source": _MELMAN,
                "quantity": (
                    "3-sigma position accuracy with LCNS ranging, a DEM height, a navigation-grade IMU "
                    f"and an OCXO (ours: case south-pole-earth-up, imu+constellation, {track}, peak "
                    f"horizontal 3-sigma over the run; {v_end:.3g} m at its end)"
                ),
                "theirs": bound,
                "ours": v3,
                "unit": "m",
                "tolerance": f"below {bound:g} m (their bound)",
                "within": "yes" if v3 < bound else "no",
                "ours_rms": math.nan,
                "kind": "published",
                "_why": "melman-3sigma",
            }
        )
    lit = AIDING_LITERATURE["chelmins-2009"]
    col = {300.0: "horizontal_3sigma_5min_m"}.get(lit["at_s"])
    v, track = _summary_value(summaries, "chelmins-2009", "imu+all", col) if col else (math.nan, "")
    if math.isfinite(v):
        rows.append(
            {
                "source": _CHELMINS,
                "quantity": (
                    f"position error after {lit['at_s'] / 60:g} min from a 100-m a-priori (ours: case "
                    f"chelmins-2009, imu+all, {track}, horizontal 1-sigma; 3-sigma {v:.3g} m)"
                ),
                "theirs": lit["value_m"],
                "ours": v / 3.0,
                "unit": "m",
                "tolerance": "0.5-1.5 m (stated to one digit)",
                "within": "yes" if 0.5 * lit["value_m"] <= v / 3.0 < 1.5 * lit["value_m"] else "no",
                "_why": "chelmins",
            }
        )
    ff, track = _summary_value(summaries, "south-pole-earth-up", "radio-earth", "fix_fraction")
    if math.isfinite(ff):
        theirs = pub.WELCH_2008["dsn_only_kinematic_fix_fraction"]
        rows.append(
            {
                "source": _WELCH,
                "quantity": (
                    "share of epochs with a DSN-only kinematic fix at the south pole (ours: case "
                    f"south-pole-earth-up, the Earth in view, radio-earth, {track}); its DoP tables "
                    "could not be read"
                ),
                "theirs": theirs,
                "ours": ff,
                "unit": "fraction",
                "tolerance": "0 (they find none)",
                "within": "yes" if ff == theirs else "no",
                "_why": "welch",
            }
        )
    w = navi.get(melman_constellation, {}).get(5.0)
    if w is not None and "surface_horizontal_rmse_mean" in w:
        rows.append(
            {
                "source": _WELCH,
                "quantity": (
                    "a one-way system needs local terrain information (no number): horizontal RMSE of the "
                    f"surface-held fix, mean over the navi.613 grid ({melman_constellation}, 5 deg mask; the "
                    f"3-D + clock fix: {w['horizontal_rmse_mean']:.3g} m)"
                ),
                "theirs": math.nan,
                "ours": float(w["surface_horizontal_rmse_mean"]),
                "unit": "m",
                "tolerance": "",
                "within": "n/a",
                "_why": "",
            }
        )
    if terrain is not None:
        rows += terrain_rows(terrain)
    df = pd.DataFrame(rows, columns=[*COLUMNS, "_why"])
    df["kind"] = df["kind"].fillna("published")
    return df


#: Headers of the navi.613 statistics in the Markdown tables.
_LABELS = {
    "constellation": "constellation",
    "phase_offset_deg": "phase offset [deg]",
    "mask_deg": "mask [deg]",
    "step_s": "step [s]",
    "chosen": "used",
    "cond_max": "cut (condition number)",
    "availability": "availability [%]",
    "horizontal_rmse_mean": "horizontal mean [m]",
    "horizontal_rmse_worst": "horizontal worst [m]",
    "vertical_rmse_mean": "vertical mean [m]",
    "horizontal_rms_mean": "horizontal RMS mean [m]",
    "near_singular_epochs": "flagged point-epochs",
    "near_singular_share": "flagged [%]",
}


def _convergence_markdown(frame):
    """The step-convergence table of every constellation (and phase offset) and mask."""
    if frame is None or frame.empty:
        return []
    frame = frame[frame["series"] == "ladder"]
    cols = ["constellation", "phase_offset_deg", "mask_deg", "step_s", "chosen"]
    cols += ["availability", "horizontal_rmse_mean", "horizontal_rmse_worst", "vertical_rmse_mean"]
    cols += ["horizontal_rms_mean", "near_singular_epochs", "near_singular_share"]
    df = frame[cols].copy()
    used = np.where(frame["converged"], "chosen", "finest (not converged)")
    df["chosen"] = np.where(df["chosen"], used, "")
    return [
        "## navi.613: step convergence",
        "",
        "Each statistic at every step of the ladder (epochs 0, s, 2 s, ...); the chosen step is the "
        "coarsest from which every finer one changes the availability and the compared horizontal / "
        "vertical figures by less than the convergence tolerance. Mean and worst: the per-point time "
        "mean of UERE x DOP; RMS: UERE sqrt(mean DOP^2). Flagged: point-epochs with four or more "
        "satellites in view whose geometry-matrix condition number exceeds the cut (no fix).",
        "",
        to_markdown(df, cols, [_LABELS[c] for c in cols]),
        "",
    ]


def _cut_markdown(frame, cond_max):
    """The flagged sets' statistics at the chosen step against the condition-number cut."""
    if frame is None or frame.empty or "series" not in frame:
        return []
    chosen = frame[(frame["series"] == "ladder") & frame["chosen"]]
    flagged = chosen[chosen["near_singular_epochs"] > 0][["constellation", "phase_offset_deg", "mask_deg"]]
    if flagged.empty:
        return []
    keys = ["constellation", "phase_offset_deg", "mask_deg"]
    rows = pd.concat([chosen, frame[frame["series"] == "cut"]]).merge(flagged, on=keys)
    rows = rows.sort_values([*keys, "cond_max"])
    cols = [*keys, "step_s", "cond_max", "availability", "horizontal_rmse_mean", "horizontal_rmse_worst"]
    cols += ["vertical_rmse_mean", "near_singular_epochs"]
    return [
        "## navi.613: dependence on the near-singular cut",
        "",
        "Where epochs are flagged, the figures at the chosen step with other condition-number cuts "
        f"(the configured one is {cond_max:g}): near a singular instant the DOP grows as 1 / |t - t0|, so "
        "the time mean grows with the cut (about logarithmically) and has no limit without one.",
        "",
        to_markdown(rows, cols, [_LABELS[c] for c in cols]),
        "",
    ]


def _sensitivity_markdown(frame):
    """Case B's statistics over the inter-plane phase offset, at each one's chosen step."""
    if frame is None or frame.empty:
        return []
    b = frame[frame["constellation"].isin(pub.NAVI613_NOT_AS_PRINTED) & frame["chosen"]]
    b = b[b["series"] == "ladder"] if "series" in b else b
    if b.empty:
        return []
    cols = ["constellation", "phase_offset_deg", "mask_deg", "step_s", "availability"]
    cols += ["horizontal_rmse_mean", "horizontal_rmse_worst", "vertical_rmse_mean", "horizontal_rms_mean"]
    cols += ["near_singular_epochs"]
    theirs = {(m, q): v for (c, m, q), (v, _u, _h) in pub.NAVI613.items() if c in pub.NAVI613_NOT_AS_PRINTED}
    stated = "; ".join(f"{q.replace('_', ' ')} at {m:g} deg: {v:g}" for (m, q), v in theirs.items())
    return [
        "## navi.613 case B: sensitivity to the inter-plane phase offset",
        "",
        f"Labelled sensitivity, not their table 1: plane k (RAAN 0, 90, 180, 270 deg) shifted by k "
        f"times the offset in mean anomaly; offset 0 is table 1 as printed ({NOT_AS_PRINTED}). "
        f"Theirs: {stated} m.",
        "",
        to_markdown(b.sort_values(["mask_deg", "phase_offset_deg"]), cols, [_LABELS[c] for c in cols]),
        "",
    ]


def published_markdown(df, setup, navi=None, frame=None):
    """The table in Markdown with our set-up and one sentence per row not within.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`published_table`.
    setup : dict
        The filled ``published.navi613`` block (:func:`lunarnav.study.published_config.published_config`).
    navi : dict or None
        The navi.613 statistics (:func:`published_table`'s ``navi``) for the spread section.
    frame : pandas.DataFrame or None
        Every navi.613 statistic at every step (:func:`read_navi`): the step-convergence and
        the case-B sensitivity tables.
    """
    s = setup
    yes, compared, with_marked = within_share(df)
    share = f"{100.0 * yes / compared:.0f} %" if compared else "n/a"
    out = [
        "# Published results reproduced",
        "",
        "Each row: a number of a publication beside ours for the same quantity; the tolerance "
        "follows the precision of their statement (an RMSE read to 0.1 m: +-15 %; an availability: "
        "+-3 points; a bound: below it; one digit: its rounding interval). navi.613 rows: ours is the "
        "per-point time mean of UERE x DOP (what Systems Tool Kit averages), the RMS over time beside "
        "it (ours_rms, not compared); sensitivity rows are ours with a stated change, beside the "
        "printed row they vary.",
        "",
        f"**{yes} of {compared} published rows with a verdict are within their tolerance ({share})**; "
        f"counting case B's rows marked {NOT_AS_PRINTED!r} as misses, {yes} of {with_marked}.",
        "",
        to_markdown(df, list(COLUMNS)),
        "",
        "## Our set-up where the publications state none",
        "",
        f"- navi.613: their table-1 elements at {s['epoch']} in the Earth-Moon orbit-plane frame, "
        f"propagated {s['propagator']} over {s['span_h']:g} h; steps "
        f"{', '.join(f'{x:g}' for x in s['steps_s'])} s, the statistics at the coarsest converged "
        f"to {100 * s['convergence_rel']:g} %; grid rings from {s['lat_min_deg']:g} deg to the pole "
        f"every {s['lat_step_deg']:g} deg, {s['lon_step_deg']:g} deg apart on each ring, and the pole; "
        "an epoch is available with four satellites above the mask and a geometry-matrix condition "
        f"number at most {s['cond_max']:g} (above it the epoch is flagged near-singular and counted); "
        "per point the time mean of UERE x HDOP (VDOP) over its available epochs, the RMS beside it.",
        f"- navi.613 case B ({', '.join(pub.NAVI613_NOT_AS_PRINTED)}): {WHY_NOT['navi613-b']}",
        "- Melman et al. 2022 and Chelmins et al. 2009: only the abstracts could be read; the "
        "comparison uses the project's aiding cases named in each row. Melman's bound is compared "
        f"after {s['melman_after_s']:g} s (the filter converged from its landing-site prior; 5 min is "
        "the convergence time Chelmins et al. 2009 state from a 100-m prior).",
        "- Welch 2008: only the abstract could be read; no number of its DoP tables is used.",
        "",
    ]
    out += _sensitivity_markdown(frame)
    out += _convergence_markdown(frame)
    out += _cut_markdown(frame, s["cond_max"])
    if navi:
        diag = navi_frame(navi)
        out += [
            "## Spread of our navi.613 statistics",
            "",
            "UERE times the median HDOP / VDOP over every available point and epoch, and the share "
            "of them with PDOP > 6 (diagnostics: not compared).",
            "",
            to_markdown(
                diag,
                [
                    "constellation",
                    "mask_deg",
                    "horizontal_median",
                    "vertical_median",
                    "pdop_over_6",
                    "mean_in_view",
                ],
                [
                    "constellation",
                    "mask [deg]",
                    "horizontal median [m]",
                    "vertical median [m]",
                    "PDOP > 6 [%]",
                    "satellites in view (mean)",
                ],
            ),
            "",
        ]
    bad = df[df["within"].isin(["no", NOT_AS_PRINTED])]
    if not bad.empty:
        out += ["## Rows not within their tolerance", ""]
        for why, g in bad.groupby("_why", sort=False):
            what = "; ".join(g["quantity"].str.split(" \\(", n=1).str[0])
            out.append(f"- {what}: {WHY_NOT[why]}")
        out.append("")
    return "\n".join(out)


def write_published(df, setup, csv_path, md_path, navi=None, frame=None):
    """Write the table as CSV (the :data:`COLUMNS`) and Markdown, atomically."""
    with atomic_path(csv_path) as tmp:
        df[list(COLUMNS)].to_csv(tmp, index=False, float_format="%.6g")
    with atomic_path(md_path) as tmp:
        tmp.write_text(published_markdown(df, setup, navi, frame))


def navi_frame(navi):
    """The navi.613 statistics as one table (constellation, mask_deg, every statistic)."""
    rows = [{"constellation": c, "mask_deg": m, **st} for c, d in navi.items() for m, st in d.items()]
    return pd.DataFrame(rows)


def case_frame(name, phase_offset_deg, case, cond_max):
    """One constellation's :func:`lunarnav.aiding.trades.published.navi613_case` as a long table.

    One row per mask and step of the ladder (``series`` "ladder") and per other cut at the
    chosen step (``series`` "cut"): ``constellation``, ``phase_offset_deg``, ``mask_deg``,
    ``step_s``, ``cond_max``, ``chosen`` (the ladder row the comparison uses), ``converged``
    and every statistic.
    """
    rows = []
    for m, r in case.items():
        head = {"constellation": name, "phase_offset_deg": float(phase_offset_deg), "mask_deg": float(m)}
        for step, st in r["ladder"]:
            rows.append(
                {
                    **head,
                    "series": "ladder",
                    "step_s": float(step),
                    "cond_max": float(cond_max),
                    "chosen": step == r["step_s"],
                    "converged": bool(r["converged"]),
                    **st,
                }
            )
        for cut, st in r.get("cuts", []):
            rows.append(
                {
                    **head,
                    "series": "cut",
                    "step_s": float(r["step_s"]),
                    "cond_max": float(cut),
                    "chosen": False,
                    "converged": bool(r["converged"]),
                    **st,
                }
            )
    return pd.DataFrame(rows)


def read_navi(paths):
    """:func:`case_frame` CSVs back to one table."""
    return pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)


def _stats_of(frame):
    out = {}
    for _, r in frame.iterrows():
        out[float(r["mask_deg"])] = {
            k: (float(v) if isinstance(v, (float, np.floating, int, np.integer)) else v) for k, v in r.items()
        }
        out[float(r["mask_deg"])]["converged"] = bool(r["converged"])
    return out


def printed_stats(frame):
    """``{constellation: {mask_deg: stats}}``: table 1 as printed, each at its chosen step."""
    f = frame[(frame["phase_offset_deg"] == 0.0) & frame["chosen"]]
    return {c: _stats_of(g) for c, g in f.groupby("constellation", sort=False)}


def sensitivity_stats(frame):
    """``{phase_offset_deg: {mask_deg: stats}}`` of case B with an inter-plane offset, chosen steps."""
    b = frame["constellation"].isin(pub.NAVI613_NOT_AS_PRINTED)
    f = frame[b & (frame["phase_offset_deg"] != 0.0) & frame["chosen"]]
    return {float(o): _stats_of(g) for o, g in f.groupby("phase_offset_deg")}

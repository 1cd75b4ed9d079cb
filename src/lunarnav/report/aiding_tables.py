"""Tables of the aided-navigation study: the aiding summary of a case and its sensitivity table.

Apart from :mod:`lunarnav.report.tables` (the IMU-only tables) so that the IMU-only table,
budget and maxima jobs do not depend on the aided filter's code (``docs/architecture.md``:
a job reruns only when the code it imports changes).
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from lunarnav.aiding.filter.consistency import nees_band
from lunarnav.aiding.trades.summary import (
    CLOSED_LOOP_FRACTION,
    MIN_DISTANCE_M,
    SUMMARY_COLUMNS,
    SUMMARY_TIMES_S,
    ArchitectureResult,
    displacement_from_start,
    summary_row,
)
from lunarnav.io.netcdf import elapsed_seconds
from lunarnav.report.sky_availability import terrain_label
from lunarnav.report.table_writer import to_markdown
from lunarnav.report.tables import checkpoint_label
from lunarnav.study.case_labels import start_label
from lunarnav.study.rover_anchors import SCORECARD_LINES

__all__ = [
    "SENSITIVITY_METRE_COLUMNS",
    "aiding_markdown",
    "aiding_summary_table",
    "fault_tolerance_markdown",
    "fault_tolerance_table",
    "SCORECARD_COLUMNS",
    "scorecard_markdown",
    "scorecard_sensitivity_sentence",
    "scorecard_sentence",
    "scorecard_table",
    "sensitivity_markdown",
]

#: Metre columns of the aiding sensitivity table, in the order of its Markdown.
SENSITIVITY_METRE_COLUMNS = ("horizontal_1sigma_m", "horizontal_3sigma_m", "east_1sigma_m", "north_1sigma_m")


def aiding_summary_table(datasets, converge_threshold_m):
    """Summary rows (:data:`lunarnav.aiding.trades.summary.SUMMARY_COLUMNS`) of one case's aiding products.

    Parameters
    ----------
    datasets : sequence of xarray.Dataset
        ``results/aiding/{case}/{track}.nc`` (:func:`lunarnav.io.products.aiding_dataset`).
    converge_threshold_m : float [m]

    Returns
    -------
    pandas.DataFrame
    """
    rows = []
    for ds in datasets:
        t = elapsed_seconds(ds)
        disp = None
        if "latitude" in ds and "longitude" in ds:
            disp = displacement_from_start(
                np.radians(ds["latitude"].values), np.radians(ds["longitude"].values)
            )
        params = json.loads(ds.attrs.get("lunarnav_aiding", "{}"))
        for i, name in enumerate(ds["architecture"].values):
            sig = ds["position_sigma"].values[i].T
            dist = ds["distance_driven"].values if "distance_driven" in ds else None
            res = ArchitectureResult(
                str(name), t, sig, ds["fix"].values[i].astype(bool), None, [], None, dist
            )
            mc = None
            if "mc_histories" in ds and int(ds["mc_histories"].values[i]) > 0:
                n = int(ds["mc_histories"].values[i])
                lo, hi = nees_band(n)
                nees = ds["mc_nees_mean"].values[i]
                ok = np.isfinite(nees)
                mc = {
                    "histories": n,
                    "nees_in_band_fraction": float(np.mean((nees[ok] >= lo) & (nees[ok] <= hi))),
                    "within_3sigma_fraction": float(np.nanmean(ds["mc_within_3sigma"].values[i][ok])),
                }
            row = summary_row(ds.attrs["lunarnav_track"], res, converge_threshold_m, mc, disp)
            rows.append({**row, "start": start_label(params, str(name))})
    return pd.DataFrame(rows, columns=[*SUMMARY_COLUMNS, "start"])


def aiding_markdown(df, title=None):
    """Markdown of an aiding summary table (numbers in m, hours).

    The 3-sigma columns are those of :data:`lunarnav.aiding.trades.summary.SUMMARY_TIMES_S` that lie
    within the run (a column empty on every row is left out) and the end of the run, whatever
    its length (left out only where it repeats the last time column, as in a 6-h run).
    """
    out = [f"# {title}", ""] if title else []
    times = [
        (f"horizontal_3sigma_{suffix}_m", checkpoint_label(t_s).replace("min", " min").replace("h", " h"))
        for t_s, suffix in SUMMARY_TIMES_S.items()
        if f"horizontal_3sigma_{suffix}_m" in df.columns and df[f"horizontal_3sigma_{suffix}_m"].notna().any()
    ]
    end = "horizontal_3sigma_final_m"
    if end in df.columns and not (
        times and np.array_equal(df[times[-1][0]].to_numpy(float), df[end].to_numpy(float), equal_nan=True)
    ):
        times.append((end, "end of run"))
    cols = ["track", "architecture", *[c for c, _ in times]]
    cols += ["horizontal_3sigma_peak_m", "fix_fraction", "time_to_converge_h"]
    heads = ["track", "architecture", *[f"3σ {label} [m]" for _, label in times]]
    heads += ["3σ peak [m]", "fix share", "converged at [h]"]
    pct = "horizontal_3sigma_final_percent_of_distance"
    worst = "horizontal_3sigma_worst_percent_of_distance"
    formats = {}
    closed = df["closed_loop"].astype(bool) if "closed_loop" in df.columns else pd.Series(False, df.index)
    if "max_displacement_km" in df.columns and df["max_displacement_km"].notna().any():
        cols += ["max_displacement_km", "horizontal_3sigma_max_displacement_m"]
        heads += ["max displacement [km]", "3σ there [m]"]
    if worst in df.columns and df[worst].notna().any():
        cols += ["distance_km", worst]
        heads += ["driven [km]", f"worst 3σ / distance driven [%] (after {MIN_DISTANCE_M:g} m)"]
    if pct in df.columns and df[pct].notna().any():
        text = [(f"{x:.3f}" + (" †" if c else "")) if np.isfinite(x) else "" for x, c in zip(df[pct], closed)]
        df = df.assign(**{pct: text})
        cols += [pct]
        heads += ["3σ end / distance [%]"]
        formats[pct] = str
    out += [to_markdown(df, cols, heads, formats=formats), ""]
    if closed.any():
        out += [
            f"† Closed loop: the track ends within {100 * CLOSED_LOOP_FRACTION:g} % of its maximum "
            "displacement from its start, so the errors proportional to the displacement (a constant "
            "heading error, the odometer scale factor) cancel at the end and the end-point share "
            "understates the drive; read the maximum-displacement and worst-point columns.",
            "",
        ]
    out += _start_lines(df)
    mc = df[df["montecarlo_histories"] > 0]
    if len(mc):
        out += [
            "Monte Carlo (closed-loop filter on replayed histories):",
            "",
            to_markdown(
                mc,
                [
                    "track",
                    "architecture",
                    "montecarlo_histories",
                    "nees_in_band_fraction",
                    "within_3sigma_fraction",
                ],
                [
                    "track",
                    "architecture",
                    "histories",
                    "NEES in 95 % band (share of epochs)",
                    "errors within ±3σ (share)",
                ],
            ),
            "",
        ]
    out += [
        "Horizontal 3σ = 3 sqrt(σ_east² + σ_north²). "
        + " ".join(
            f"*{k}*: {v}."
            for k, v in (
                (
                    "fix share",
                    "share of output epochs with a fix (radio-only: the epoch WLS "
                    "observes the horizontal position; IMU + radio: a source is in view)",
                ),
                ("converged at", "first time from which the 3σ stays below the case's threshold"),
            )
        ),
        "",
    ]
    return "\n".join(out)


def _start_lines(df):
    """Markdown lines: the start each track's architectures used (``initial:``), grouped."""
    if "start" not in df.columns or not len(df):
        return []
    out = ["Start of each drive (`initial:`):", ""]
    for r in df.drop_duplicates(["track", "start"]).itertuples():
        archs = df[(df["track"] == r.track) & (df["start"] == r.start)]["architecture"]
        out.append(f"- {r.track} ({', '.join(archs)}): {r.start}")
    return out + [""]


#: Columns of the mission scorecard (:func:`scorecard_table`) and their descriptions.
SCORECARD_COLUMNS = {
    "track": "track name",
    "shape": "open (ends away from its start) or closed (summary column closed_loop)",
    "architecture": "sensor set (navigation architecture)",
    "horizontal_3sigma_worst_percent_of_distance": "worst horizontal 3-sigma at a point against the "
    "distance driven to it [%] (the summary's column)",
    "worst_distance_m": "distance driven to that worst point [m]",
    "worst_3sigma_m": "horizontal 3-sigma at that worst point [m] (share x distance there)",
    "max_displacement_km": "largest distance from the start [km]",
    "horizontal_3sigma_max_displacement_m": "horizontal 3-sigma there [m]",
    "horizontal_3sigma_peak_m": "largest horizontal 3-sigma over the run [m]",
    "within": "whether the worst point stays within the scorecard's share of the distance driven",
    "start": "the start the sensor set used (initial:)",
}


def scorecard_table(df, share=0.01):
    """The mission scorecard of one case (:data:`SCORECARD_COLUMNS`): per track and sensor set
    the worst-point figures of merit, from its summary table.

    The figure of merit is the horizontal 3-sigma at a point against the distance driven to it,
    at its worst over the traverse after the first
    :data:`~lunarnav.aiding.trades.summary.MIN_DISTANCE_M` (the summary's worst-point column;
    never the end point, which a closed loop hides): its share, where it lies and its metres,
    beside the 3-sigma at the maximum displacement from the start and the peak. Rows without a
    worst point (a rover that drives less, a radio fix that never forms) are left out.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`aiding_summary_table` of the case.
    share : float [-]
        The bound of the question (default 1 % of the distance driven: the Yutu anchor).
    """
    worst = "horizontal_3sigma_worst_percent_of_distance"
    g = df[df[worst].notna()] if worst in df.columns else df.iloc[:0]
    at_km = g["worst_percent_distance_km"].to_numpy(float)
    pct = g[worst].to_numpy(float)
    g = g.assign(
        worst_distance_m=1000.0 * at_km,
        worst_3sigma_m=pct / 100.0 * 1000.0 * at_km,
        within=pct <= 100.0 * share,
        shape=np.where(g["closed_loop"].astype(bool), "closed", "open"),
    )
    return g[list(SCORECARD_COLUMNS)].reset_index(drop=True)


def scorecard_markdown(sc, params, title=None, share=0.01, sensitivity=None):
    """Markdown of :func:`scorecard_table`: the table, the answer in words
    (:func:`scorecard_sentence`; with the case's sensitivity table ``sensitivity``, also which
    single change breaks it: :func:`scorecard_sensitivity_sentence`) and what each row assumes --
    the start of each drive, whether
    the track is open or closed, and a smooth Moon (the track on the sphere of the Moon's
    radius, ``docs/physics.md``: no terrain, slopes or obstacles) or the DEM of a draped track
    (:func:`ground_text`); slip only as the odometer
    model of the case's ``rover`` block, ``params``; the Sun and the radio sources over the
    sphere's horizon, no terrain skyline)."""
    out = [f"# {title}", ""] if title else []
    if not len(sc):
        return "\n".join([*out, "No sensor set drives far enough for a worst point.", ""])
    worst = "horizontal_3sigma_worst_percent_of_distance"
    cols = ["track", "shape", "architecture", worst, "worst_distance_m", "worst_3sigma_m"]
    heads = ["track", "track shape", "sensor set", "worst 3σ / distance driven [%]", "driven there [m]"]
    heads += ["3σ there [m]"]
    cols += ["max_displacement_km", "horizontal_3sigma_max_displacement_m", "horizontal_3sigma_peak_m"]
    cols += ["within"]
    heads += ["max displacement [km]", "3σ there [m]", "3σ peak [m]", f"within {100 * share:g} %"]
    yes_no = {"within": lambda x: "yes" if x else "no", "shape": str}
    out += [to_markdown(sc, cols, heads, formats=yes_no), ""]
    out += [scorecard_sentence(sc, share), ""]
    said = scorecard_sensitivity_sentence(sensitivity, share) if sensitivity is not None else ""
    if said:
        out += [said, ""]
    r = params.get("rover", {})
    slip = float(r.get("odometer_slip_bursts_per_h", 0.0))
    slip_text = (
        f"slip bursts {slip:g} per hour of {float(r['odometer_slip_burst_s']):g} s, "
        f"{100 * float(r['odometer_slip_fraction']):g} % of the wheel speed"
        if slip > 0
        else "no slip bursts"
    )
    out += [
        "What each row assumes:",
        "",
        "- Track: *open* ends away from its start; *closed* returns within "
        f"{100 * CLOSED_LOOP_FRACTION:g} % of its maximum displacement (its end-point figures hide the "
        "displacement-proportional errors; the worst point and the maximum displacement do not).",
        ground_text(sc, params) + "the wheels slip only as the case's odometer model "
        f"(scale factor {float(r.get('odometer_scale_factor_ppm', 0.0)) / 1e4:g} %, {slip_text}); "
        + sky_text(params.get("terrain")),
        "",
    ]
    return "\n".join(out + _start_lines(sc))


def sky_text(terrain):
    """The scorecard's line on the horizon its sources rise over: the terrain's skyline of the
    case's filled terrain block (:func:`lunarnav.study.sky_config.filled_terrain`), or the sphere's."""
    if terrain is None:
        return (
            "the Sun and the radio sources rise over the sphere's horizon, not a terrain skyline "
            "(the case's scenario and the sky block set no `terrain:`)."
        )
    return (
        "the Sun and the radio sources are tested against the terrain's skyline "
        f"({terrain_label(terrain)}; docs/sites.md, terrain cases)."
    )


def ground_text(sc, params):
    """The scorecard's line on the ground its tracks drive: a smooth Moon, or the DEM of the
    tracks draped on it (their ``drape`` block in the case's ``scenario.tracks``; docs/physics.md,
    tracks on terrain), with no obstacles either way."""
    tracks = params.get("scenario", {}).get("tracks", {})
    draped = [
        t for t in dict.fromkeys(sc["track"]) if isinstance(tracks.get(t), dict) and tracks[t].get("drape")
    ]
    if not draped:
        return (
            "- A smooth Moon: the track lies on the sphere of the Moon's radius, with no terrain, slopes or "
            "obstacles; "
        )
    dems = {str(tracks[t]["drape"].get("dem")) for t in draped}
    others = ", the others on the smooth sphere" if len(draped) < len(set(sc["track"])) else ""
    return (
        f"- Terrain: {', '.join(draped)} draped on the DEM ({', '.join(sorted(dems))}; height and attitude "
        f"follow its slopes, smoothed over a cell){others}; no obstacles; "
    )


def scorecard_sentence(sc, share=0.01):
    """The scorecard's question answered in words, per track of :func:`scorecard_table` ``sc``:
    which sensor sets keep the horizontal 3-sigma within ``share`` of the distance driven at
    every point after :data:`~lunarnav.aiding.trades.summary.MIN_DISTANCE_M` (the worst-point
    column), else the best one and where its worst point lies; then the anchors' lines of the
    scorecard figure."""
    worst = "horizontal_3sigma_worst_percent_of_distance"
    parts = []
    for track, g in sc.groupby("track", sort=False):
        meets = g[g[worst] <= 100.0 * share]["architecture"].tolist()
        best = g.loc[g[worst].idxmin()]
        if meets:
            parts.append(f"{track}: {', '.join(meets)} within {100 * share:g} % (3σ, worst point)")
        else:
            parts.append(
                f"{track}: none within {100 * share:g} % (3σ, worst point); "
                f"the best, {best['architecture']}, reaches {best[worst]:.3g} % "
                f"at {best['worst_distance_m']:.0f} m driven"
            )
    lines = "; ".join(f"{x.label} ({x.source})" for x in SCORECARD_LINES)
    return "Scorecard: " + ". ".join(parts) + f". Lines of the scorecard figure: {lines}."


def scorecard_sensitivity_sentence(sens, share=0.01):
    """Which single change takes the sensitivity table's sensor set across ``share`` of the
    distance driven (3-sigma, worst point up to the table's time: the columns
    ``worst_percent_of_distance`` and ``worst_distance_m`` of
    :func:`lunarnav.study.aiding_sensitivity.sensitivity_table`), in words; ``""`` when the table
    has no worst point (a rover that drives less than
    :data:`~lunarnav.aiding.trades.summary.MIN_DISTANCE_M`, or a case without distance)."""
    col = "worst_percent_of_distance"
    if sens is None or not len(sens) or col not in sens.columns or not np.isfinite(sens[col].iloc[0]):
        return ""
    r0, rest = sens.iloc[0], sens.iloc[1:]
    bound = 100.0 * share

    def named(rows):
        return "; ".join(
            f"{r['variant']} ({r[col]:.3g} % at {r['worst_distance_m']:.0f} m)" for _, r in rows.iterrows()
        )

    head = (
        f"Single changes (the sensitivity table, {r0['architecture']} on {r0['track']} up to "
        f"{r0['at_s'] / 3600:g} h): as configured its worst point is {r0[col]:.3g} % "
        f"at {r0['worst_distance_m']:.0f} m driven"
    )
    if r0[col] <= bound:
        breaks, keeps = rest[~(rest[col] <= bound)], rest[rest[col] <= bound]
        none = "No single change of the table breaks it."
        said = f"What breaks it: {named(breaks)}." if len(breaks) else none
        text = head + f", within {bound:g} %. " + said
        return text + (f" Still within: {named(keeps)}." if len(keeps) else "")
    mends = rest[rest[col] <= bound]
    none = "No single change of the table brings it within."
    return (
        head
        + f", not within {bound:g} %. "
        + (f"Single changes that bring it within: {named(mends)}." if len(mends) else none)
    )


#: Columns of the fault-tolerance table (:func:`fault_tolerance_table`) -> product variable.
FAULT_COLUMNS = {
    "error_gated_m": "fault_error_gated",
    "error_ungated_m": "fault_error_ungated",
    "rejection_rate": "fault_rejection_rate",
    "lockout_share": "fault_lockout_share",
    "time_back_gated_s": "fault_time_back_gated",
    "time_back_ungated_s": "fault_time_back_ungated",
}


def fault_tolerance_table(datasets):
    """The fault-tolerance table of a case from its Monte Carlo products (one row per track,
    Monte Carlo architecture and fault; ``lunarnav.aiding.montecarlo.fault_tolerance``).

    Parameters
    ----------
    datasets : sequence of xarray.Dataset
        Aiding products with the fault variables (:mod:`lunarnav.io.products.aiding_faults`).

    Returns
    -------
    pandas.DataFrame
        Columns ``track, architecture, fault, kind, target, start_s, size, p_false``, then
        :data:`FAULT_COLUMNS` (SI: m, s, rate in 1).
    """
    rows = []
    for ds in datasets:
        if "fault_error_gated" not in ds:
            continue
        for i, arch in enumerate(ds["architecture"].values.astype(str)):
            if not np.isfinite(ds["fault_error_gated"].values[i]).any():
                continue
            for j in range(ds.sizes["fault"]):
                row = {
                    "track": ds.attrs["lunarnav_track"],
                    "architecture": arch,
                    "fault": j,
                    "kind": str(ds["fault_kind"].values[j]),
                    "target": str(ds["fault_target"].values[j]),
                    "start_s": float(ds["fault_start"].values[j]),
                    "size": float(ds["fault_size"].values[j]),
                    "p_false": float(ds["gate_p_false"].values),
                }
                # a product from before the lock-out count has no fault_lockout_share: NaN
                row.update(
                    {c: float(ds[v].values[i, j]) if v in ds else np.nan for c, v in FAULT_COLUMNS.items()}
                )
                rows.append(row)
    return pd.DataFrame(rows, columns=["track", "architecture", "fault", "kind", "target", "start_s", "size",
                                       "p_false", *FAULT_COLUMNS])  # fmt: skip


def fault_tolerance_markdown(df):
    """Markdown of :func:`fault_tolerance_table`: a sentence on what the columns mean, then the table."""
    if df.empty:
        return ""

    def secs(x):
        return "never" if not np.isfinite(x) else f"{x:.0f}"

    p = float(df["p_false"].iloc[0])
    return "\n".join(
        [
            "Each measurement fault alone in the Monte Carlo's truth (the filter not told), the same "
            f"histories with the chi-square innovation gate (false alarms p = {p:g} per row) and without: "
            "the horizontal RMS error from the fault's start on, the share of the target's rows the gate "
            "rejected (an IMU bias jump, which has no rows of its own: of every row) and, of those, "
            "the share rejected in a lock-out of the gate's recovery (the rest the chi-square test's "
            "own), and the time until the mean NEES is back inside its 99.9 % band for good. Sizes in "
            "SI: sigmas (outlier), m, m/s or rad (step; per s for a ramp), a fraction (scale), rad/s or "
            "m/s^2 (bias_jump).",
            "",
            to_markdown(
                df,
                ["track", "architecture", "kind", "target", "start_s", "size", *FAULT_COLUMNS],
                [
                    "track",
                    "architecture",
                    "fault",
                    "on",
                    "from (s)",
                    "size",
                    "error, gated (m)",
                    "error, ungated (m)",
                    "rejected",
                    "in lock-outs",
                    "NEES back, gated (s)",
                    "NEES back, ungated (s)",
                ],
                formats={
                    "start_s": lambda x: f"{x:.0f}",
                    "size": lambda x: f"{x:g}",
                    "error_gated_m": lambda x: f"{x:.3g}",
                    "error_ungated_m": lambda x: f"{x:.3g}",
                    "rejection_rate": lambda x: f"{100 * x:.1f} %",
                    "lockout_share": lambda x: f"{100 * x:.1f} %",
                    "time_back_gated_s": secs,
                    "time_back_ungated_s": secs,
                },
            ),
        ]
    )


def sensitivity_markdown(df):
    """Markdown of :func:`lunarnav.study.aiding_sensitivity.sensitivity_table` (metres).

    Parameters
    ----------
    df : pandas.DataFrame
        One row per variant: horizontal 1- and 3-sigma and east/north 1-sigma [m] at
        ``at_s`` [s], and the ratio to the first ("as configured") variant.

    Returns
    -------
    str
        A sentence naming the architecture, track and time, then the table (3 significant
        digits); ``""`` for an empty table.
    """
    if df.empty:
        return ""
    r0 = df.iloc[0]
    sig3 = {c: (lambda x: f"{x:.3g}") for c in SENSITIVITY_METRE_COLUMNS}
    cols = ["variant", *SENSITIVITY_METRE_COLUMNS, "ratio_to_configured"]
    heads = ["variant", "horizontal 1σ (m)", "horizontal 3σ (m)", "east 1σ (m)", "north 1σ (m)"]
    heads += ["× configured"]
    worst = "worst_percent_of_distance"
    if worst in df.columns and np.isfinite(df[worst].to_numpy(float)).any():
        # a rover that drives: the scorecard's figure of merit per variant
        cols += [worst, "worst_distance_m"]
        heads += ["worst 3σ / distance driven (%)", "driven there (m)"]
        sig3 |= {worst: lambda x: f"{x:.3g}", "worst_distance_m": lambda x: f"{x:.0f}"}
    return "\n".join(
        [
            f"{r0['architecture']} on {r0['track']}, horizontal sigma at {r0['at_s'] / 60:g} min "
            "(√(σ_e² + σ_n²)); each row changes one assumption of the first:",
            "",
            to_markdown(df, cols, heads, formats={**sig3, "ratio_to_configured": lambda x: f"{x:.2f}"}),
        ]
    )

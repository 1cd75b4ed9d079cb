"""The plain-language report of a scenario (``REPORT.md``): where the reproduction agrees
with the paper and where not, the LinCov section and the scatter of the paper's metric.

Built from the tables of :mod:`lunarnav.report.tables` and the paper's numbers of
:mod:`lunarnav.core.paper`; returns Markdown text (the workflow writes it).

Why one module (about 800 lines)
--------------------------------
It is one concept: the plain-language Markdown of the study's reports (the scenario report,
its LinCov and maxima sections, the aiding report and its literature rows). They share the
number formatting (:func:`_km`, :func:`_m`, :func:`_hours_text`), the wording that names
what each comparison assumes, and the paper's numbers of :mod:`lunarnav.core.paper`; split
apart, the same figure would be worded two ways in two reports.
"""

from __future__ import annotations

import math

import pandas as pd

from lunarnav.aiding.filter.consistency import chi2_quantile
from lunarnav.core.constants import HOUR, KM, R_MOON
from lunarnav.core.navigation_errors import axis_label
from lunarnav.core.paper import (
    PAPER_BOUNDS_KM,
    PAPER_DURATION_H,
    PAPER_FIGURES,
    PAPER_HISTORIES,
    PAPER_IMU_PRESET,
    PAPER_RATE_HZ,
)
from lunarnav.io.layout import REPORT_LABEL, SITES_REPORT, scenario_outputs
from lunarnav.io.netcdf import open_cube_index, open_product
from lunarnav.report.aiding_tables import fault_tolerance_markdown, sensitivity_markdown
from lunarnav.report.paper_scope import is_paper_track, paper_relation
from lunarnav.report.sites import REFERENCE_SCENARIO, sites_markdown, sites_table
from lunarnav.report.sky_availability import terrain_label
from lunarnav.report.table_writer import to_markdown
from lunarnav.report.tables import (
    axis_column,
    checkpoint_label,
    lincov_comparison,
    summary_markdown,
)
from lunarnav.study.case_labels import changes_label
from lunarnav.study.plausibility import speed_warnings
from lunarnav.study.scenario import scenario_from_resolved

__all__ = [
    "scenario_title",
    "scenario_report",
    "speed_markdown",
    "lincov_markdown",
    "maxima_markdown",
    "report_from_files",
]


def _km(x):
    """A length given in km, in a readable unit: ``4.12 km``, ``36.5 m``, ``2.8 mm``."""
    m = x * KM
    if m >= 100.0:
        return f"{x:.2f} km"
    if m >= 0.1:
        return f"{m:.1f} m"
    return f"{m * 1000:.2g} mm"


def _hours_text(h):
    """``"6 h"``, ``"1.5 h"``, ``"10 min"`` for a time in hours."""
    return f"{h:g} h" if h >= 1 else f"{h * 60:g} min"


def _list_text(items):
    """``"a"``, ``"a and b"``, ``"a, b and c"``."""
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def scenario_title(resolved):
    """The report's title: the paper's only on the paper's own scenario.

    ``# Scenario `paper`: reproduction of NASA/TM-2006-214354`` for a ``"reproduction"``
    (:func:`lunarnav.report.paper_scope.paper_relation`); otherwise what the scenario is:
    ``# Scenario `x`: IMU `y` on tracks `a`, `b`, 2 h``.
    """
    r = resolved
    if paper_relation(r) == "reproduction":
        return f"# Scenario `{r['name']}`: reproduction of NASA/TM-2006-214354"
    tracks = ", ".join(f"`{t}`" for t in r["tracks"])
    word = "track" if len(r["tracks"]) == 1 else "tracks"
    return f"# Scenario `{r['name']}`: IMU `{r['imu_label']}` on {word} {tracks}, {r['duration_h']:g} h"


def speed_markdown(warnings):
    """The report's warning section on implausible rover speeds (``""`` if none).

    Parameters
    ----------
    warnings : sequence of lunarnav.study.plausibility.SpeedWarning
    """
    if not warnings:
        return ""
    out = ["## Warning: not a rover's speed", ""]
    out += [
        f"- Track `{w.track}` reaches {w.speed_m_per_s:.1f} m/s ({3.6 * w.speed_m_per_s:.0f} km/h), above "
        f"{w.limit_m_per_s:g} m/s (config `implausible_speed_m_per_s`)."
        for w in warnings
    ]
    out += [
        "",
        "No rover has driven faster than 18 km/h = 5.0 m/s on the Moon (the Apollo 17 LRV, 1972). A "
        "preset circle or straight track covers its whole shape in the track's `duration_h`, so a shorter "
        "`duration_h` makes the rover faster. The errors below are computed exactly for this truth, but "
        "they describe a vehicle, not a rover.",
        "",
    ]
    return "\n".join(out)


def scenario_report(df, resolved, files=None, sections=None, warnings=()):
    """Plain-language Markdown report of a scenario, and where it reproduces the paper.

    What it says of the paper follows :func:`lunarnav.report.paper_scope.paper_relation`:
    the paper's title only on its own scenario; the differences from the paper and the
    comparison with its bounds for a ``"variant"``; nothing of the paper for a scenario of
    the user's own (``"own"``).

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`summary_table` of the scenario.
    resolved : Mapping
        Resolved scenario configuration (:func:`lunarnav.study.scenario.resolved_config`).
    files : Mapping[str, str] or None
        Label -> path of the outputs to list at the end.
    sections : sequence of str or None
        More Markdown sections (e.g. :func:`lincov_markdown`), placed before the files.
    warnings : sequence of lunarnav.study.plausibility.SpeedWarning
        Tracks too fast for a rover (:func:`speed_markdown`), placed after the set-up.

    Returns
    -------
    str
    """
    r = resolved
    tracks_cfg = r["tracks"]
    relation = paper_relation(r)
    lines = [scenario_title(r), ""]
    lines += [
        f"{r['histories']} Monte Carlo histories per track, IMU `{r['imu_label']}`, "
        f"{r['duration_h']:g} h at {r['rate_hz']:g} Hz, vertical channel `{r['vertical']}`, "
        f"master seed {r['seed']}. Tracks: {', '.join(f'`{t}`' for t in tracks_cfg)}.",
        "",
    ]
    paper_tracks = [t for t, c in tracks_cfg.items() if is_paper_track(t, c)]
    if relation != "own":
        # how the set-up differs from the paper's
        diffs = []
        if r["histories"] != PAPER_HISTORIES:
            diffs.append(f"{r['histories']} histories instead of the paper's {PAPER_HISTORIES}")
        if r["imu_label"] != PAPER_IMU_PRESET:
            diffs.append(f"IMU `{r['imu_label']}` instead of the paper's best case (tables 1-3)")
        if abs(r["duration_h"] - PAPER_DURATION_H) > 1e-9:
            diffs.append(
                f"{r['duration_h']:g} h instead of {PAPER_DURATION_H:g} h (the paper's bounds are for the "
                "whole 6-h run)"
            )
        if r["rate_hz"] != PAPER_RATE_HZ:
            diffs.append(f"{r['rate_hz']:g} Hz instead of {PAPER_RATE_HZ:g} Hz")
        if r["vertical"] != "surface":
            diffs.append(f"vertical channel `{r['vertical']}` (the paper holds the rover to the surface)")
        for t in tracks_cfg:
            if t not in paper_tracks:
                diffs.append(f"track `{t}` is not one of the paper's (no bounds to compare)")
        lines += [
            (
                "Set-up: the same as the paper's figures 3 and 4."
                if not diffs
                else "Set-up, where it differs from the paper: " + "; ".join(diffs) + "."
            ),
            "",
        ]
    warn = speed_markdown(warnings)
    if warn:
        lines += [warn]

    agree, disagree = [], []
    for _, row in df[df["paper_bound_km"].notna()].iterrows():
        fig = PAPER_FIGURES.get(row["track"])
        axis = axis_label(row["axis"], row.get("error_frame", "enu"))
        text = (
            f"{row['track']} (figure {fig}), {axis}: max |error| {_km(row['max_abs_km'])} "
            f"at {row['t_max_h']:.2f} h (history {row['history_max']}) against the paper's "
            f"< {row['paper_bound_km']:g} km (ratio {row['ratio_to_paper']:.2f})"
        )
        if row["axis"] == "up":
            continue
        (agree if row["verdict"] == "agrees" else disagree).append(
            text + ("" if row["verdict"] == "agrees" else f": {row['verdict']}")
        )

    comparable = bool(df["paper_bound_km"].notna().any())
    # the vertical-axis discussion holds for any run of the paper's own tracks
    ups = df[(df["axis"] == "up") & df["track"].isin(paper_tracks)]
    up_text = []
    if len(ups):
        quoted = ", ".join(
            f"{row['track']} < {PAPER_BOUNDS_KM[row['track']]['up']:g} km" for _, row in ups.iterrows()
        )
        ours = ", ".join(f"{row['track']} {_km(row['max_abs_km'])}" for _, row in ups.iterrows())
        if r["vertical"] == "surface":
            horiz = df[(df["axis"] == "horizontal")].set_index("track")["max_abs_km"]
            drop = ", ".join(
                f"{t} {_km((h * KM) ** 2 / (2 * R_MOON) / KM)}"
                for t, h in horiz.items()
                if t in set(ups["track"])
            )
            up_text = [
                f"Vertical axis (up, the paper's topocentric z): the paper quotes {quoted}; here the "
                f"maximum |up error| is {ours}. In `surface` mode the navigated height is held on the "
                "sphere, so the only up error is the geometric drop of a horizontally displaced point "
                f"below the true local level, about d^2 / (2 R) for a horizontal error d ({drop} for "
                "the largest horizontal errors here). A surface-held height cannot produce the "
                "paper's kilometre-level z errors: the paper's z must come from an unconstrained "
                "vertical channel or a different definition of its topocentric frame, which the "
                "report does not state. This axis does not reproduce, by construction.",
            ]
        else:
            up_text = [
                f"Vertical axis (up, the paper's topocentric z): the paper quotes {quoted}; here the "
                f"maximum |up error| is {ours}. In `free` mode the vertical channel is unstable "
                "(errors grow like cosh(sqrt(2 g / R) t), e-folding time about 12 min on the Moon), "
                "so after hours it is far beyond the paper's bounds, which therefore cannot come "
                "from a free inertial vertical channel either.",
            ]

    if comparable:
        lines += ["## Where the reproduction agrees with the paper", ""]
        lines += [f"- {x}." for x in agree] or ["- Nowhere on the horizontal axes (see below)."]
        lines += ["", "## Where it does not", ""]
        lines += [f"- {x}." for x in disagree]
        lines += [f"- {x}" for x in up_text]
        if not disagree and not up_text:
            lines += ["- Nothing: every compared axis agrees."]
        lines += [
            "",
            "The paper's bounds are single numbers read off 20 histories; with so few histories "
            "the maximum itself scatters by tens of percent between seeds (compare the 95th and "
            "99th percentiles below, and the section on how much the paper's metric scatters, "
            "where rule `maxima` has run).",
        ]
    elif relation == "variant":
        others = [t for t in tracks_cfg if t not in paper_tracks]
        why = []
        if others:
            verb = "is not one of" if len(others) == 1 else "are not"
            why.append(f"{', '.join(others)} {verb} the paper's tracks at its site")
        if abs(float(r["duration_h"]) - PAPER_DURATION_H) > 1e-9:
            why.append(f"this run lasts {r['duration_h']:g} h")
        lines += [
            "## Comparison with the paper",
            "",
            f"- Not comparable on the horizontal axes: the paper's bounds are the maxima of 20 "
            f"histories over the whole 6-h runs of its circle and straight tracks near (0 N, 0 E), "
            f"and {' and '.join(why) or 'no bound applies to ' + ', '.join(tracks_cfg)}.",
        ]
        lines += [f"- {x}" for x in up_text]
    lines += ["", summary_markdown(df).replace("## ", "### "), ""]
    for section in sections or ():
        lines += [section.rstrip("\n"), ""]
    if files:
        lines += ["## Files", ""] + [f"- {label}: `{path}`" for label, path in files.items()] + [""]
    return "\n".join(lines)


def _source_text(src):
    return src.replace("_", " ")


def lincov_markdown(comparison, budget, top=3):
    """The LinCov section of a scenario report.

    Parameters
    ----------
    comparison : pandas.DataFrame
        :func:`lincov_comparison`.
    budget : pandas.DataFrame
        :func:`budget_table` (or its CSV).
    top : int
        Number of leading sources listed per track and axis.

    Returns
    -------
    str
        Markdown: a table of LinCov 1-sigma, Monte Carlo sample std and their ratio at
        the checkpoints, and the leading budget sources at the last checkpoint.
    """
    frames = (
        dict(zip(comparison["track"], comparison["error_frame"]))
        if "error_frame" in comparison.columns
        else {}
    )
    grid = [t for t, f in frames.items() if f == "grid"]
    c = axis_column(comparison)
    c["time"] = [checkpoint_label(h * HOUR) for h in c["time_h"]]
    n = int(c["histories"].iloc[0]) if len(c) else 0
    se = float(c["ratio_se"].iloc[0]) if len(c) else math.nan
    times = _list_text([_hours_text(h) for h in dict.fromkeys(c["time_h"])]) if len(c) else "-"
    band = None
    if n > 1:
        band = tuple(math.sqrt(chi2_quantile(q, n - 1) / (n - 1)) for q in (0.025, 0.975))
        inside = (c["ratio"] >= band[0]) & (c["ratio"] <= band[1])
        c["in_band"] = ["yes" if ok else "**no**" for ok in inside]
    cols = ["track", "axis", "time", "lincov_sigma_m", "mc_std_m", "ratio"]
    heads = ["track", "axis", "at", "LinCov 1-sigma [m]", "MC sample std [m]", "MC / LinCov"]
    if band is not None:
        cols.append("in_band")
        heads.append(f"in its 95 % band {band[0]:.2f}-{band[1]:.2f}")
    out = [
        "## LinCov against the Monte Carlo",
        "",
        "1-sigma east and north position error of the linear covariance analysis (LinCov, "
        "`results/lincov/`) beside the sample standard deviation across the Monte Carlo "
        f"histories of the cube, at {times} (the checkpoint{'s' if ' and ' in times else ''} of this run)."
        + (
            f" On {', '.join(f'`{t}`' for t in grid)} (near a pole) both are in the grid frame "
            "(the files' `error_frame` attribute): grid east and grid north."
            if grid
            else ""
        ),
        "",
        to_markdown(c, cols, heads),
        "",
    ]
    if band is not None:
        lo, hi = band
        out += [
            f"With N = {n} histories the sample std of Gaussian errors scatters by about "
            f"1/sqrt(2 (N - 1)) = {100 * se:.0f}% (1-sigma) around the true sigma: if the LinCov is "
            f"right, each ratio lies within {lo:.2f} to {hi:.2f} with 95% probability "
            "((N - 1) s^2 / sigma^2 is chi-squared with N - 1 degrees of freedom).",
            "",
        ]
        outside = c[c["in_band"] != "yes"]
        if len(outside):
            names = _list_text(
                [f"{r.track} {r.axis} at {r.time} ({r.ratio:.3f})" for r in outside.itertuples()]
            )
            expected = 0.05 * len(c)
            # two binomial sigmas above the expected count of ratios outside by chance
            chance = max(1, math.floor(expected + 2 * math.sqrt(0.05 * 0.95 * len(c))))
            out += [
                f"**Outside the band: {len(outside)} of {len(c)} ratios**: {names}. If the LinCov is "
                f"right, about {expected:.1f} of {len(c)} fall outside by chance (5 % each; the ratios "
                "of a track share its histories, so they are not independent), and up to "
                f"{chance} is within two binomial standard deviations of that: "
                + (
                    "no evidence against the LinCov on its own."
                    if len(outside) <= chance
                    else "more than chance explains; the LinCov and the Monte Carlo disagree."
                ),
                "",
            ]
        else:
            out += [f"Every ratio lies inside its band ({len(c)} of {len(c)}).", ""]
    else:
        out += ["One history has no sample standard deviation.", ""]
    last = float(budget["time_h"].max()) if len(budget) else math.nan
    label = checkpoint_label(last * HOUR) if len(budget) else "-"
    out += [
        f"### Leading error sources at {label} (LinCov error budget, `results/budget/`)",
        "",
        "Share of the variance of the "
        + ("east and north" if not grid else "level-axis (east/north, grid east/north near a pole)")
        + f" position error, top {top} sources per track:",
        "",
    ]
    rows = []
    b = budget[
        (budget["time_h"] == last) & (budget["source"] != "TOTAL") & budget["axis"].isin(["east", "north"])
    ]
    for (track, axis), g in b.groupby(["track", "axis"], sort=False):
        g = g.dropna(subset=["share"]).sort_values("share", ascending=False).head(top)
        tot = budget[
            (budget["track"] == track)
            & (budget["axis"] == axis)
            & (budget["time_h"] == last)
            & (budget["source"] == "TOTAL")
        ]["sigma_m"].iloc[0]
        cells = [f"{_source_text(r['source'])} {100 * r['share']:.1f}%" for _, r in g.iterrows()]
        cells += ["-"] * (top - len(cells))
        rows.append(
            {
                "track": track,
                "axis": axis_label(axis, frames.get(track, "enu")),
                "total": float(tot),
                **{f"s{i}": x for i, x in enumerate(cells)},
            }
        )
    if rows:
        df = pd.DataFrame(rows)
        out += [
            to_markdown(
                df,
                ["track", "axis", "total"] + [f"s{i}" for i in range(top)],
                ["track", "axis", "LinCov 1-sigma [m]"] + [f"#{i + 1}" for i in range(top)],
            ),
            "",
        ]
    return "\n".join(out)


def maxima_markdown(df):
    """The report section on the sampling distribution of the study maximum (Markdown).

    Against the paper's bounds where some row has one; otherwise the spread alone, with no
    word of the paper.
    """
    paper = bool(len(df)) and bool(df["paper_bound_km"].notna().any())
    heading = "## How much the paper's metric scatters" if paper else "## How much a study's maximum scatters"
    if not len(df) or int(df["sets"].iloc[0]) < 2:
        return (
            f"{heading}\n\nToo few histories for two sets (`maxima_histories` < 2 x `histories`): skipped.\n"
        )
    n, k, sets = int(df["histories"].iloc[0]), int(df["set_size"].iloc[0]), int(df["sets"].iloc[0])
    d = df[df["axis"] != "up"] if paper else df
    cols = ["track", "axis", "set_max_p5_km", "set_max_p50_km", "set_max_p95_km", "own_max_km"]
    heads = ["track", "axis", "p5 [km]", "median [km]", "p95 [km]", "this run [km]"]
    if paper:
        cols += ["paper_bound_km", "fraction_below_bound"]
        heads += ["paper: less than [km]", f"share of {k}-history studies below the paper"]
    what = "The paper's metric is the largest" if paper else "The largest"
    out = [
        heading,
        "",
        f"{what} |error| of {k} histories, itself a random number. "
        f"{n} histories (the same seed; set 0 is this scenario's own histories) split into "
        f"{sets} studies of {k} give its distribution:",
        "",
        to_markdown(d, cols, heads),
        "",
    ]
    b = d.dropna(subset=["paper_bound_km"])
    if len(b):
        ok = b["fraction_below_bound"] >= 0.05
        own_in = (b["own_max_km"] >= b["set_max_p5_km"]) & (b["own_max_km"] <= b["set_max_p95_km"])
        out += [
            f"The paper's bound is consistent with this model (at least 5% of {k}-history studies stay "
            f"below it) for {int(ok.sum())} of {len(b)} track axes"
            + (
                ""
                if ok.all()
                else " (not for: " + ", ".join(f"{r.track} {r.axis}" for r in b[~ok].itertuples()) + ")"
            )
            + f"; this run's own maximum lies within the 5-95% range for {int(own_in.sum())} of {len(b)}. "
            "An *exceeds* above is therefore a statement about one draw of 20 histories, "
            "not about the model.",
            "",
        ]
    return "\n".join(out)


def _by_track(paths, cubes=False):
    """Track name (attribute ``lunarnav_track``) -> dataset of each file (of a cube: its index only)."""
    out = {}
    for path in paths:
        ds = open_cube_index(path) if cubes else open_product(path)
        out[ds.attrs["lunarnav_track"]] = ds
    return out


def report_from_files(
    resolved,
    table,
    cubes=(),
    lincov=(),
    budget=None,
    maxima=None,
    site=False,
    reference_cubes=(),
    reference_lincov=(),
    speed_limit_m_per_s=None,
):
    """The scenario report from the workflow's files (rule ``summary_report``).

    Parameters
    ----------
    resolved : Mapping
        Resolved scenario configuration (:func:`lunarnav.study.scenario.resolved_config`).
    table : str or Path
        The summary CSV (:func:`lunarnav.report.tables.summary_table`, written by
        :func:`lunarnav.report.table_writer.write_table`).
    cubes, lincov : sequence of str or Path
        The scenario's cubes and LinCov files (any order); with ``budget`` they add the
        LinCov section (:func:`lincov_markdown`).
    budget : str, Path or None
        The budget CSV (:func:`lunarnav.report.tables.budget_table`).
    maxima : str, Path or None
        The maxima CSV (:func:`lunarnav.report.tables.maxima_table`): adds
        :func:`maxima_markdown`.
    site : bool
        A site scenario (:func:`lunarnav.report.sites.is_site_scenario`): adds
        :func:`lunarnav.report.sites.sites_markdown` of its tracks beside those of the paper's
        site, built from ``cubes``, ``lincov`` and the reference scenario's files.
    reference_cubes, reference_lincov : sequence of str or Path
        The cubes and LinCov files of :data:`lunarnav.report.sites.REFERENCE_SCENARIO` (empty
        for the reference itself or when the study has none).
    speed_limit_m_per_s : float or None [m/s]
        Config ``implausible_speed_m_per_s``: tracks faster than it get a warning section
        (:func:`lunarnav.study.plausibility.speed_warnings`); None: no check.

    Returns
    -------
    str
        :func:`scenario_report` Markdown, listing the scenario's outputs
        (:func:`lunarnav.io.layout.scenario_outputs`).
    """
    df = pd.read_csv(table, keep_default_na=True)
    df["verdict"] = df["verdict"].astype(object).where(df["verdict"].notna(), "")
    sections = []
    if cubes and lincov and budget:
        by_track = _by_track(cubes, cubes=True)
        comparison = lincov_comparison({t: by_track[t] for t in resolved["tracks"]}, _by_track(lincov))
        sections.append(lincov_markdown(comparison, pd.read_csv(budget, keep_default_na=True)))
    if maxima:
        sections.append(maxima_markdown(pd.read_csv(maxima)))
    if site and cubes and lincov:
        st = sites_table(
            [*cubes, *reference_cubes],
            [*lincov, *reference_lincov],
            order=[REFERENCE_SCENARIO, resolved["name"]] if reference_cubes else [resolved["name"]],
        )
        sections.append(
            sites_markdown(
                st,
                title="This site beside the paper's (the paper's IMU)",
                link=SITES_REPORT,
                highlight=resolved["name"],
            )
        )
    files = scenario_outputs(resolved["name"], list(resolved["tracks"]))
    files.pop(REPORT_LABEL)
    warnings = (
        speed_warnings(scenario_from_resolved(resolved), speed_limit_m_per_s)
        if speed_limit_m_per_s is not None
        else []
    )
    return scenario_report(df, resolved, files=files, sections=sections or None, warnings=warnings)


# ---------------------------------------------------------------------- aiding
#: Published follow-on numbers the aiding cases compare with (anchors §0/§2, V).
#: Published results an aiding case reproduces: case -> reference, the time [s] and value [m]
#: of their number, what is known of their set-up (and where from), and what we chose where
#: it is not known. Only the abstract of NASA/TM-2009-215593 could be read (NTRS 20090027870
#: has no preview; the public copies found hold the front matter only).
AIDING_LITERATURE = {
    "chelmins-2009": {
        "ref": (
            'Chelmins, Welch, Sands, Nguyen, "A Kalman Approach to Lunar Surface Navigation using '
            'Radiometric and Inertial Measurements", NASA/TM-2009-215593 (2009)'
        ),
        "at_s": 300.0,
        "value_m": 1.0,
        "metric": (
            '"position error can be reduced to 1 m after 5 min" (the abstract; whether this is a '
            "1σ, an RSS of axes or one simulated run is not stated there)"
        ),
        "known": (
            "an extended Kalman filter on radiometric and inertial measurements, two satellites, one "
            "surface communication terminal, a 100-m a-priori position (abstract)"
        ),
        "chosen": (
            "the paper's IMU (Welch & Connolly 2006 best case); one-way pseudoranges with a receiver "
            "clock (bias and drift states) from two ELFO relays near aposelene over the pole; a two-way "
            "range to the terminal, on a 10-m mast 1 km north of the start; 1-m white range noise at "
            "1 Hz on every link; no signal-in-space (ephemeris) bias; every terminal range used "
            "(min_range_m 0); the terminal position known to 0.2 m; the Earth below the horizon"
        ),
    },
}


def _row(sens, **changes):
    """The sensitivity row whose changed keys are exactly ``changes`` (dots as ``__``), or None."""
    if sens is None:
        return None
    want = changes_label({k.replace("__", "."): v for k, v in changes.items()})
    g = sens[sens["changes"].fillna("") == want]
    return None if g.empty else g.iloc[0]


def _chelmins_physics(sens, df):
    """Why the Chelmins-case number is what it is, with the numbers of its sensitivity table."""
    ref = _row(sens)
    if ref is None:
        return []
    out = [
        "*Why the number is what it is.* Every second the filter has three ranges (two "
        "satellites, the terminal) for three unknowns (east, north, the receiver clock; the "
        "height is held to the surface). The two satellites stand about 44° up, one east and one "
        "west of the rover, so their pseudoranges fix the clock and the *east* position and say "
        "almost nothing about north; the terminal, north of the start, fixes the *north*. "
        f"White 1-m noise at 1 Hz averages down as 1/√N: over 300 s a range is known to "
        f"1/√300 = {1 / math.sqrt(300):.3f} m, and the difference of the two pseudoranges over "
        f"twice the east part of their lines of sight (2 × 0.71) gives "
        f"√2 × {1 / math.sqrt(300):.3f} / 1.43 = {math.sqrt(2 / 300) / 1.43:.3f} m in east; the clock "
        f"noise and the IMU between updates bring the east 1σ to {ref['east_1sigma_m']:.3f} m. "
        f"The north 1σ ({ref['north_1sigma_m']:.2f} m) is set by the terminal alone: its 0.2-m "
        "survey bias, its range noise through a line of sight that turns as the rover drives, "
        "and the IMU that carries the fix between ranges.",
    ]
    parts = []
    r = _row(sens, beacon__north_km=0)
    if r is not None:
        parts.append(
            "with the terminal at the rover's start (the study default) all three lines of sight lie "
            "in the east-up plane: north is left to the 100-m prior, shrunk only as the track turns, "
            f"and the horizontal 1σ at 5 min is {r['horizontal_1sigma_m']:.1f} m "
            f"(north {r['north_1sigma_m']:.1f} m): geometry, not noise, made most of our earlier 45-m 3σ"
        )
    r = _row(sens, links__relay__bias_m=10)
    if r is not None:
        parts.append(
            "a constant 10-m signal-in-space bias per satellite is not observable from two satellites "
            "and a clock (the common part goes into the clock, the difference shifts the east fix by "
            "(b₁ − b₂)/(2 × 0.71)); only the terminal's turning line of sight pins part of it, and the "
            f"5-min horizontal 1σ becomes {r['horizontal_1sigma_m']:.2f} m "
            f"(east {r['east_1sigma_m']:.2f} m)"
        )
    r = _row(sens, links__relay__interval_s=10)
    if r is not None:
        parts.append(
            f"pseudoranges every 10 s instead of every second average √10 less: east "
            f"{r['east_1sigma_m']:.2f} m"
        )
    if parts:
        out += ["", "Put back one at a time: " + "; ".join(parts) + "."]
    r = _row(
        sens,
        beacon__north_km=0,
        links__relay__bias_m=10,
        links__relay__interval_s=10,
        links__beacon__min_range_m=200,
    )
    if r is not None:
        out += [
            "",
            "All the study defaults together (the last row) give back our earlier number: 3σ "
            f"{_m(r['horizontal_3sigma_m'])} after 5 min.",
        ]
    r = _row(sens, initial_position_sigma_m=10)
    if r is not None:
        out += [
            "",
            f"The 100-m prior no longer matters at 5 min: with a 10-m prior the 1σ is "
            f"{r['horizontal_1sigma_m']:.2f} m, the same.",
        ]
    g = df[df["architecture"] == "imu+all"]
    if len(g) and g["horizontal_3sigma_1h_m"].notna().any():
        worst = g.loc[g["horizontal_3sigma_1h_m"].idxmax()]
        out += [
            "",
            "Later in the hour the rover leaves the terminal's radio horizon (8.5 km for a 10-m mast and "
            "a 2-m rover antenna): the two satellites alone observe east, not north, and on "
            f"{worst['track']} the 3σ grows back to {_m(worst['horizontal_3sigma_1h_m'])} at 1 h.",
        ]
    return out


#: Extra explanation of a literature case: case -> function(sensitivity table or None, summary).
_LITERATURE_PHYSICS = {"chelmins-2009": _chelmins_physics}


def _literature_section(name, df, sens):
    lit = AIDING_LITERATURE[name]
    g = df[df["architecture"] == "imu+all"]
    if not len(g):
        return []
    v3 = float(g["horizontal_3sigma_5min_m"].iloc[0])
    track = g["track"].iloc[0]
    out = [
        f"**Against the published result.** {lit['ref']}: {lit['metric']}. Known of their set-up: "
        f"{lit['known']}. Not known, so chosen here: {lit['chosen']}.",
        "",
        f"Ours (imu+all on {track}, horizontal = both axes in the local level, the height held to the "
        f"surface): **1σ {_m(v3 / 3)}, 3σ {_m(v3)} after {lit['at_s'] / 60:g} min**, against their "
        f"about {lit['value_m']:g} m: the same size (our 1σ below it, our 3σ "
        f"{'above' if v3 > lit['value_m'] else 'below'} it). What we cannot match is what the TM's "
        "abstract does not say (their geometry, noises, rates and IMU): the sensitivity table below "
        "shows how far each of our choices moves the number.",
    ]
    mc = g[g["montecarlo_histories"].fillna(0) > 0]
    if len(mc):
        r = mc.iloc[0]
        out += [
            "",
            f"The Monte Carlo ({int(r['montecarlo_histories'])} histories of the case's own cube, the "
            "filter closed loop) agrees with the covariance: the mean NEES lies in its χ² 95 % band for "
            f"{100 * r['nees_in_band_fraction']:.1f} % of the epochs and "
            f"{100 * r['within_3sigma_fraction']:.1f} % of the east/north errors lie within ±3σ.",
        ]
    explain = _LITERATURE_PHYSICS.get(name)
    if explain is not None:
        out += [""] + explain(sens, df)
    if sens is not None:
        out += ["", sensitivity_markdown(sens)]
    return out + [""]


def _m(x):
    if x is None or not math.isfinite(x):
        return "no fix"
    return f"{x:,.0f} m" if x >= 100 else f"{x:.2g} m" if x < 10 else f"{x:.0f} m"


def aiding_report(summaries, cases, sensitivity=None, faults=None, terrain=None):
    """Plain-language REPORT section: what radiometric data buys where.

    Parameters
    ----------
    summaries : dict case -> pandas.DataFrame
        :func:`lunarnav.report.aiding_tables.aiding_summary_table` of each case.
    cases : dict case -> dict
        The case params (:func:`lunarnav.study.aiding_config.resolve_cases`).
    sensitivity : dict case -> pandas.DataFrame or None
        :func:`lunarnav.study.aiding_sensitivity.sensitivity_table` of the cases that have one.
    faults : dict case -> pandas.DataFrame or None
        :func:`lunarnav.report.aiding_tables.fault_tolerance_table` of the cases with measurement
        faults (a "Fault tolerance" paragraph each; none: the report as before).
    terrain : str or None
        The terrain-beside-smooth section (:func:`lunarnav.report.sky_availability.pairs_markdown`),
        appended at the end; None: the report as before.

    Returns
    -------
    str (Markdown)
    """
    out = [
        "# Radiometric aiding: what it buys where",
        "",
        "Covariance analysis of an error-state Kalman filter on the LinCov error state (IMU architectures) "
        "and epoch-by-epoch surface-constrained least-squares fixes (radio-only architectures). Horizontal "
        "3σ = 3 √(σ_e² + σ_n²). Radio-only fixes use ranges/pseudoranges only (no velocity state), so a "
        "single line of sight (the Earth, one beacon) never fixes a surface rover on its own.",
        "",
    ]
    for name, df in summaries.items():
        p = cases[name]
        tr0 = next(iter(p["scenario"]["tracks"].values()))
        if p["geometry"] == "sky":
            geo = (
                f"ephemeris geometry (`lunarnav.sky.geometry`) of the sky block's DSN stations, relays and "
                f"beacon at "
                f"{p['scenario']['epoch']}"
            )
            if p.get("terrain"):
                geo += (
                    f", tested against the terrain's horizon masks along the track "
                    f"({terrain_label(p['terrain'])}; the Sun heading too)"
                )
        else:
            geo = (
                f"synthetic geometry (`lunarnav.aiding.models.sources`): Earth at sub-Earth latitude "
                f"{p['earth']['sub_earth_lat_deg']:g}°, {p['relay']['satellites']} Keplerian relay "
                "satellites, a beacon "
                + (
                    f"{p['beacon']['north_km']:g} km north and {p['beacon']['east_km']:g} km east of the "
                    "track start"
                    if p["beacon"]["north_km"] or p["beacon"]["east_km"]
                    else "at the track start"
                )
            )
        out += [f"## {name}: {tr0['center_lat_deg']:g}° N, {tr0['center_lon_deg']:g}° E", "", geo + ".", ""]
        for track, g in df.groupby("track", sort=False):
            row = {r["architecture"]: r for _, r in g.iterrows()}
            # the end of the run, whatever its length
            end = "horizontal_3sigma_final_m"
            dur = p.get("scenario", {}).get("duration_h")
            when = f"the end ({_hours_text(float(dur))})" if dur else "the end"
            words = []
            if "imu" in row:
                words.append(f"the IMU alone drifts to {_m(row['imu'][end])} (3σ) at {when}")
            for arch in ("radio-earth", "radio-constellation", "radio-beacon"):
                if arch in row:
                    r = row[arch]
                    if r["fix_fraction"] == 0:
                        words.append(f"{arch} gives no fix at all")
                    else:
                        words.append(
                            f"{arch} fixes {100 * r['fix_fraction']:.0f} % of the time "
                            f"(3σ peak {_m(r['horizontal_3sigma_peak_m'])})"
                        )
            aided = {a: r for a, r in row.items() if a.startswith("imu+")}
            if aided:
                best = min(aided, key=lambda a: aided[a][end] if math.isfinite(aided[a][end]) else math.inf)
                parts = [f"{a} {_m(r[end])}" for a, r in aided.items()]
                words.append(
                    f"with the IMU in the loop the 3σ at {when} is " + ", ".join(parts) + f"; best: {best}"
                )
            out += [f"- **{track}**: " + "; ".join(words) + ".", ""]
        if name in AIDING_LITERATURE:
            out += _literature_section(name, df, (sensitivity or {}).get(name))
        if (faults or {}).get(name) is not None and not faults[name].empty:
            out += ["### Fault tolerance", "", fault_tolerance_markdown(faults[name]), ""]
    if terrain:
        out += [terrain]
    return "\n".join(out)

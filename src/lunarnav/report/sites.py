"""The sites comparison: the paper's IMU on its tracks at every site, side by side, and
why the latitude hardly matters.

A *site scenario* (:func:`is_site_scenario`) runs the paper's IMU on the paper's track
shapes (``circle``/``straight``) wherever they are centred: the paper's own (0 N, 0 E),
the south pole, Connecting Ridge, the far side. :func:`site_rows` reduces one scenario's
files (Monte Carlo cube index and LinCov file of each track) to one row per track;
:func:`sites_table` reads them from disk; :func:`sites_markdown` is the section that the
scenario reports (:mod:`lunarnav.report.markdown`) and ``results/sites/REPORT.md`` show.
:func:`latitude_rows` and :func:`latitude_markdown` turn a LinCov sweep over
``center_lat_deg`` (:mod:`lunarnav.study.sweeps`) into the latitude section, with the physics
(:func:`latitude_physics`) in numbers.

Every number comes from the files: the error frame from their ``error_frame``
attribute, the site and IMU from the cube's ``lunarnav_scenario`` JSON.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd

from lunarnav.core.constants import DEG, DEG_PER_H, HOUR, KM, MILLI_G, OMEGA_MOON, OMEGA_SCHULER
from lunarnav.core.navigation_errors import FRAME_DESCRIPTIONS
from lunarnav.core.paper import PAPER_IMU
from lunarnav.io.layout import SITES_TABLE
from lunarnav.io.netcdf import elapsed_seconds, open_cube_index, open_product
from lunarnav.report.table_writer import to_markdown
from lunarnav.report.tables import cube_statistics, lincov_position_sigma
from lunarnav.study.site_selection import (
    REFERENCE_SCENARIO,
    SITE_TRACK_KINDS,
    is_latitude_sweep,
    is_site_scenario,
)

__all__ = [
    "SITE_TRACK_KINDS",
    "REFERENCE_SCENARIO",
    "COMPARE_TIME_H",
    "SITE_COLUMNS",
    "is_site_scenario",
    "is_latitude_sweep",
    "site_rows",
    "sites_table",
    "sites_markdown",
    "latitude_rows",
    "latitude_physics",
    "latitude_markdown",
    "sites_report",
]

#: Time [h] of the comparison: the paper's run length (the end of the run if shorter).
COMPARE_TIME_H = 6.0
#: Columns of the sites table, in order (lengths in km, times in h, angles in deg).
SITE_COLUMNS = (
    "scenario",
    "track",
    "kind",
    "center_lat_deg",
    "center_lon_deg",
    "error_frame",
    "histories",
    "duration_h",
    "at_h",
    "mc_max_horizontal_at_km",
    "mc_max_horizontal_run_km",
    "lincov_horizontal_1sigma_km",
    "lincov_horizontal_3sigma_km",
    "lincov_heading_1sigma_deg",
    "lincov_relative_to_reference",
)

_FRAME_SHORT = {"enu": "east/north", "grid": "grid east/grid north"}


def _compare_index(times):
    """Index of the comparison time in ``times`` [s]: 6 h, or the last one if the run is shorter."""
    times = np.asarray(times, dtype=float)
    k = int(np.argmin(np.abs(times - COMPARE_TIME_H * HOUR)))
    return k if abs(times[k] - COMPARE_TIME_H * HOUR) < 1e-6 else int(np.argmax(times))


def site_rows(cubes, lincovs):
    """One row per track of a scenario: Monte Carlo and LinCov horizontal error at 6 h.

    Parameters
    ----------
    cubes : Mapping[str, xarray.Dataset]
        Track -> cube index (:func:`lunarnav.io.netcdf.open_cube_index`; its full-rate
        statistics are read, :func:`lunarnav.report.tables.cube_statistics`).
    lincovs : Mapping[str, xarray.Dataset]
        Track -> LinCov file of the same scenario (``position_sigma``,
        ``attitude_sigma``).

    Returns
    -------
    list of dict
        Keys of :data:`SITE_COLUMNS` but the last: the scenario and track (attributes
        ``lunarnav_scenario``, ``lunarnav_track``), the track's kind and centre, the
        ``error_frame`` attribute (cube and LinCov must agree), histories, duration,
        ``at_h`` (6 h, or the end of a shorter run), the largest horizontal error
        sqrt(e^2 + n^2) over the histories at ``at_h`` and over the whole run, the LinCov
        horizontal 1- and 3-sigma and the 1-sigma heading error (about up) at ``at_h``.

    Raises
    ------
    ValueError
        A track without a LinCov file, or cube and LinCov in different error frames.
    """
    rows = []
    for track, cube in cubes.items():
        if track not in lincovs:
            raise ValueError(f"sites: track {track!r} has a cube but no LinCov file")
        lc = lincovs[track]
        frame = str(cube.attrs["error_frame"])
        if str(lc.attrs["error_frame"]) != frame:
            raise ValueError(
                f"sites: {track}: the cube is in the {frame} frame, the LinCov in "
                f"{lc.attrs['error_frame']}; rerun both"
            )
        resolved = json.loads(cube.attrs["lunarnav_scenario"])
        tcfg = resolved["tracks"][track]
        st = cube_statistics(cube)
        c = _compare_index(st["checkpoints"])
        at_s = float(st["checkpoints"][c])
        at = st["at_checkpoint"][:, c, :2]  # (n_hist, 2) m, east and north
        t_lc, sig = lincov_position_sigma(lc)
        k = int(np.argmin(np.abs(t_lc - at_s)))
        if abs(t_lc[k] - at_s) > 1e-6:
            raise ValueError(f"sites: {track}: no LinCov sample at {at_s:g} s")
        heading = float(lc["attitude_sigma"].sel(enu="up").values[k])
        h1 = float(np.hypot(sig[k, 0], sig[k, 1]))
        rows.append(
            {
                "scenario": resolved["name"],
                "track": track,
                "kind": tcfg["kind"],
                "center_lat_deg": float(tcfg["center_lat_deg"]),
                "center_lon_deg": float(tcfg["center_lon_deg"]),
                "error_frame": frame,
                "histories": int(st["history"].size),
                "duration_h": float(elapsed_seconds(cube)[-1]) / HOUR,
                "at_h": at_s / HOUR,
                "mc_max_horizontal_at_km": float(np.hypot(at[:, 0], at[:, 1]).max()) / KM,
                "mc_max_horizontal_run_km": float(np.max(st["horizontal_max"])) / KM,
                "lincov_horizontal_1sigma_km": h1 / KM,
                "lincov_horizontal_3sigma_km": 3.0 * h1 / KM,
                "lincov_heading_1sigma_deg": heading / DEG,
            }
        )
    return rows


def _with_reference(df, reference):
    """Add ``lincov_relative_to_reference``: LinCov 1-sigma over that of the reference
    scenario's track of the same kind at the same time, minus 1 (NaN without one, or for a
    run of another length)."""
    ref = df[df["scenario"] == reference].drop_duplicates("kind").set_index("kind")
    if not len(ref):
        df["lincov_relative_to_reference"] = math.nan
        return df
    base = df["kind"].map(ref["lincov_horizontal_1sigma_km"])
    same_time = np.isclose(df["at_h"], df["kind"].map(ref["at_h"]), rtol=0, atol=1e-9)
    relative = df["lincov_horizontal_1sigma_km"] / base - 1.0
    df["lincov_relative_to_reference"] = np.where(same_time, relative, np.nan)
    return df


def _kind_rank(cube, track):
    kind = json.loads(cube.attrs["lunarnav_scenario"])["tracks"][track]["kind"]
    return SITE_TRACK_KINDS.index(kind) if kind in SITE_TRACK_KINDS else len(SITE_TRACK_KINDS)


def sites_table(cube_paths, lincov_paths, order=None, reference=REFERENCE_SCENARIO):
    """The sites table from the workflow's files (rule ``sites_table``).

    Parameters
    ----------
    cube_paths, lincov_paths : sequence of str or Path
        Cubes and LinCov files of the site scenarios, any order; each file names its
        scenario and track in its attributes.
    order : sequence of str or None
        Scenario order of the rows (default: as first met); the reference comes first.
    reference : str
        Scenario whose tracks the ``lincov_relative_to_reference`` column compares with
        (the paper's site).

    Returns
    -------
    pandas.DataFrame
        :data:`SITE_COLUMNS`, one row per scenario and track (circle before straight).
    """
    cubes, lincovs = {}, {}
    for path in cube_paths:
        ds = open_cube_index(path)
        name = json.loads(ds.attrs["lunarnav_scenario"])["name"]
        cubes.setdefault(name, {})[ds.attrs["lunarnav_track"]] = ds
    for path in lincov_paths:
        ds = open_product(path)
        name = json.loads(ds.attrs["lunarnav_scenario"])["name"]
        lincovs.setdefault(name, {})[ds.attrs["lunarnav_track"]] = ds
    names = list(order) if order is not None else list(cubes)
    names = [n for n in names if n == reference] + [n for n in names if n != reference]
    rows = []
    for name in names:
        if name not in cubes:
            raise ValueError(f"sites: no cube of scenario {name!r} among the inputs")
        # tracks in the paper's order (circle, then straight), then by name
        by_kind = sorted(cubes[name].items(), key=lambda kv: (_kind_rank(kv[1], kv[0]), kv[0]))
        rows += site_rows(dict(by_kind), lincovs.get(name, {}))
    df = pd.DataFrame(rows, columns=list(SITE_COLUMNS[:-1]))
    return _with_reference(df, reference)[list(SITE_COLUMNS)]


def _percent(x):
    """A fraction as a percentage: ``0.42 %``; below 0.01 % with its exponent (``1.2e-11 %``)."""
    return f"{100 * x:.2f} %" if abs(x) >= 1e-4 or x == 0 else f"{100 * x:.1e} %"


def _site_text(lat, lon):
    ns = "S" if lat < 0 else "N"
    lon = (lon + 180.0) % 360.0 - 180.0
    ew = "W" if lon < 0 else "E"
    if abs(lon) == 180.0:
        ew = "E"
    return f"{abs(lat):g} {ns}, {abs(lon):g} {ew}"


def sites_markdown(df, title=None, level=2, link=None, physics=True, highlight=None):
    """The sites section: Monte Carlo and LinCov horizontal error per site and track.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`sites_table` (or its CSV).
    title : str or None
        Heading (default "The paper's IMU at every site").
    level : int
        Heading level.
    link : str or None
        A path to the full sites report, named at the end.
    physics : bool
        Add the paragraph on latitude (:func:`latitude_physics`).
    highlight : str or None
        A scenario whose rows are set in bold (the report's own).

    Returns
    -------
    str (Markdown)
    """
    d = df.copy()
    d["site"] = [_site_text(a, b) for a, b in zip(d["center_lat_deg"], d["center_lon_deg"])]
    d["scenario"] = [f"**{s}**" if s == highlight else s for s in d["scenario"]]
    d["at"] = [f"{x:g}" for x in d["at_h"]]
    d["frame"] = [_FRAME_SHORT[f] for f in d["error_frame"]]
    d["relative"] = [
        "-" if not np.isfinite(x) else f"{100 * x:+.2f} %" for x in d["lincov_relative_to_reference"]
    ]
    at = sorted(set(np.round(d["at_h"], 9)))
    at_text = f"{at[0]:g} h" if len(at) == 1 else "the time in column 'at'"
    h = "#" * level
    out = [
        f"{h} {title or 'The paper' + chr(39) + 's IMU at every site'}",
        "",
        "The paper's IMU (tables 1-3) on its two tracks, centred at each site scenario's site: the "
        f"largest horizontal error sqrt(e^2 + n^2) over the Monte Carlo histories at {at_text} and over "
        "the whole run, and the LinCov horizontal 1- and 3-sigma at the same time. Built from the cubes "
        f"and LinCov files (the study-wide table: `{SITES_TABLE}`); the error frame is the files' "
        "`error_frame` attribute; near a pole it is "
        + FRAME_DESCRIPTIONS["grid"]
        + ". Horizontal magnitudes are the same in either frame; only the split between the two "
        "level axes differs.",
        "",
        to_markdown(
            d,
            [
                "scenario",
                "track",
                "site",
                "frame",
                "histories",
                "at",
                "mc_max_horizontal_at_km",
                "mc_max_horizontal_run_km",
                "lincov_horizontal_1sigma_km",
                "lincov_horizontal_3sigma_km",
                "relative",
            ],
            [
                "scenario",
                "track",
                "site",
                "error frame",
                "histories",
                "at [h]",
                "MC max horizontal at that time [km]",
                "MC max horizontal over the run [km]",
                "LinCov horizontal 1-sigma [km]",
                "LinCov horizontal 3-sigma [km]",
                "LinCov vs the paper's site",
            ],
        ),
        "",
    ]
    rel = df["lincov_relative_to_reference"]
    compared = df[np.isfinite(rel) & (rel != 0.0)]
    if len(compared):
        worst = compared.loc[compared["lincov_relative_to_reference"].abs().idxmax()]
        out += [
            f"The LinCov horizontal error at {worst['at_h']:g} h differs from the paper's site by at most "
            f"{_percent(abs(worst['lincov_relative_to_reference']))} ({worst['scenario']}, "
            f"{worst['track']}). The Monte Carlo histories share the paper scenario's seeds, so a site "
            "whose physics equals the paper's (the far side: the paper's site turned by 180 deg about the "
            "spin axis) repeats its maxima; elsewhere the maxima of 20 histories scatter by tens of "
            "percent between seeds (see each scenario's maxima section), far more than the sites differ.",
            "",
        ]
    if (~np.isfinite(rel)).any():
        out += [
            "A '-' in the last column: no run of the paper's site of the same length to compare with.",
            "",
        ]
    if physics:
        out += [latitude_physics(d), ""]
    if link:
        out += [f"The latitude sweep and the physics in full: `{link}`.", ""]
    return "\n".join(out)


# ---------------------------------------------------------------------- latitude
def latitude_rows(summary):
    """Latitude -> LinCov 6-h horizontal 1-sigma per track, from a latitude sweep summary.

    Parameters
    ----------
    summary : pandas.DataFrame
        The sweep's ``summary.csv`` (:func:`lunarnav.study.sweep_points.summary_rows`) of a sweep
        with :func:`is_latitude_sweep`.

    Returns
    -------
    pandas.DataFrame
        ``track, center_lat_deg, duration_h, horizontal_1sigma_final_km, relative_to_equator``
        (over the track's value at the latitude nearest 0), sorted by track, latitude.
    """
    d = summary[["track", "center_lat_deg", "duration_h", "horizontal_1sigma_final_m"]].copy()
    d["center_lat_deg"] = d["center_lat_deg"].astype(float)
    d["horizontal_1sigma_final_km"] = d.pop("horizontal_1sigma_final_m") / KM
    eq = {}
    for track, g in d.groupby("track", sort=False):
        eq[track] = float(g.loc[g["center_lat_deg"].abs().idxmin(), "horizontal_1sigma_final_km"])
    d["relative_to_equator"] = d["horizontal_1sigma_final_km"] / d["track"].map(eq) - 1.0
    order = list(dict.fromkeys(summary["track"]))
    d["_o"] = d["track"].map({t: i for i, t in enumerate(order)})
    return d.sort_values(["_o", "center_lat_deg"]).drop(columns="_o").reset_index(drop=True)


def latitude_physics(
    sites=None, latitude=None, gyro_bias_deg_per_h=None, accel_bias_mg=None, t_h=COMPARE_TIME_H
):
    """The paragraph on why the 6-h horizontal error hardly changes with latitude, in numbers.

    Parameters
    ----------
    sites : pandas.DataFrame or None
        :func:`sites_table` rows: the heading 1-sigma at the paper's site is read from them.
    latitude : pandas.DataFrame or None
        :func:`latitude_rows`: the measured spread over latitude.
    gyro_bias_deg_per_h, accel_bias_mg : float or None
        The IMU's biases (default the paper's, :data:`lunarnav.core.paper.PAPER_IMU`).
    t_h : float
        Run length [h].

    Returns
    -------
    str (Markdown paragraph)
    """
    bg = (
        PAPER_IMU["gyro_bias_deg_per_h"] if gyro_bias_deg_per_h is None else gyro_bias_deg_per_h
    ) * DEG_PER_H
    ba = (PAPER_IMU["accel_bias_mg"] if accel_bias_mg is None else accel_bias_mg) * MILLI_G
    t = t_h * HOUR
    ratio = OMEGA_MOON / bg
    foucault = OMEGA_MOON * t / DEG
    # the accelerometer-bias response b/ws^2 (1 - cos ws t) has nulls at ws t = 2 pi k; the
    # Foucault turn fills them by b/ws^2 * 2 sin(Omega t / 2): at the last null within the run
    k = math.floor(OMEGA_SCHULER * t / (2 * math.pi))
    t_null = 2 * math.pi * k / OMEGA_SCHULER
    fill = ba / OMEGA_SCHULER**2 * 2 * abs(math.sin(OMEGA_MOON * t_null / 2))
    psi = None
    if sites is not None and len(sites):
        eq = sites[sites["center_lat_deg"].abs() == sites["center_lat_deg"].abs().min()]
        where = eq.loc[eq["lincov_heading_1sigma_deg"].idxmax()]
        psi = float(where["lincov_heading_1sigma_deg"]) * DEG
    text = (
        "**Why latitude hardly matters.** The Schuler loop on a sphere has the frequency "
        f"sqrt(g/R) = {OMEGA_SCHULER:.3e} rad/s (period {2 * math.pi / OMEGA_SCHULER / 60:.1f} min) at "
        "every latitude; latitude enters the error dynamics only through the Moon's rotation "
        f"Omega = {OMEGA_MOON:.3g} rad/s, {ratio:.0f} times the {bg / DEG_PER_H:g} deg/h gyro bias. Its "
        f"vertical part Omega sin(lat) turns the Schuler oscillation (Foucault) by {foucault:.1f} deg in "
        f"{t_h:g} h at the pole: magnitudes stay, but the nulls of the accelerometer-bias response "
        f"(b/ws^2)(1 - cos ws t) fill in by (b/ws^2) 2 sin(Omega t/2) = {fill:.0f} m at the Schuler null at "
        f"{t_null / HOUR:.2f} h. Its horizontal part Omega cos(lat) turns a heading error psi into a "
        "level drift Omega psi, which equals the gyro bias only for "
        f"psi = 1/{ratio:.0f} rad = {1 / ratio / DEG:.2f} deg"
    )
    if psi is not None:
        text += (
            f", while the LinCov heading 1-sigma at {where['at_h']:g} h is {psi / DEG:.3f} deg "
            f"({where['scenario']}, {where['track']} at {where['center_lat_deg']:g} deg latitude, from the "
            f"LinCov file): a term {100 * psi * ratio:.0f} % of the gyro bias at the equator that "
            "vanishes at the pole"
        )
    text += (
        ". What matters besides is the rover's turn relative to inertial space: the circle, clockwise "
        "seen from above, turns against the Moon's rotation at the north pole and with it at the south "
        "pole, hence a small north/south asymmetry."
    )
    if latitude is not None and len(latitude):
        parts = []
        for track, g in latitude.groupby("track", sort=False):
            lo = g.loc[g["relative_to_equator"].idxmin()]
            hi = g.loc[g["relative_to_equator"].idxmax()]
            eq = g.loc[g["center_lat_deg"].abs().idxmin()]
            parts.append(
                f"{track} {eq['horizontal_1sigma_final_km']:.3f} km at {eq['center_lat_deg']:g} deg, from "
                f"{100 * lo['relative_to_equator']:+.2f} % ({lo['center_lat_deg']:g} deg) to "
                f"{100 * hi['relative_to_equator']:+.2f} % ({hi['center_lat_deg']:g} deg)"
            )
        text += (
            " Measured (LinCov latitude sweep, horizontal 1-sigma at the end of the run): "
            + "; ".join(parts)
            + "."
        )
    return text


def latitude_markdown(rows, sites=None, title=None):
    """The latitude sweep's report: the table of 6-h horizontal 1-sigma against latitude and the physics.

    Parameters
    ----------
    rows : pandas.DataFrame
        :func:`latitude_rows`.
    sites : pandas.DataFrame or None
        :func:`sites_table` rows (for the heading error at the paper's site), if at hand.
    title : str or None

    Returns
    -------
    str (Markdown)
    """
    wide = rows.pivot_table(
        index="center_lat_deg", columns="track", values="horizontal_1sigma_final_km", sort=False
    ).reset_index()
    tracks = [c for c in wide.columns if c != "center_lat_deg"]
    wide["latitude"] = [f"{x:g}" for x in wide["center_lat_deg"]]
    rel = rows.pivot_table(index="center_lat_deg", columns="track", values="relative_to_equator", sort=False)
    for tr in tracks:
        wide[f"{tr}_rel"] = [f"{100 * rel.loc[lat, tr]:+.2f} %" for lat in wide["center_lat_deg"]]
    dur = float(rows["duration_h"].max())
    out = [
        f"# {title or 'LinCov against site latitude'}",
        "",
        f"The paper's IMU and tracks centred at each latitude (0 E), LinCov horizontal 1-sigma "
        f"sqrt(sigma_e^2 + sigma_n^2) at the end of the {dur:g}-h run; near a pole the tracks use the grid "
        "error frame, which leaves the horizontal magnitude unchanged.",
        "",
        to_markdown(
            wide,
            ["latitude", *[c for tr in tracks for c in (tr, f"{tr}_rel")]],
            ["latitude [deg]", *[h for tr in tracks for h in (f"{tr} [km]", f"{tr} vs the equator")]],
        ),
        "",
        latitude_physics(sites, rows, t_h=dur),
        "",
    ]
    return "\n".join(out)


def sites_report(sites, latitude=None, files=None):
    """``results/sites/REPORT.md``: the sites table, the latitude sweep (if it ran) and the physics.

    Parameters
    ----------
    sites : pandas.DataFrame
        :func:`sites_table` (or its CSV).
    latitude : Mapping[str, pandas.DataFrame] or None
        Sweep name -> :func:`latitude_rows`.
    files : Mapping[str, str] or None
        Label -> path of the files to list.

    Returns
    -------
    str (Markdown)
    """
    out = [
        "# Anywhere on the Moon: the paper's IMU at every site",
        "",
        "Monte Carlo and LinCov of the paper's IMU (IMU only, no aiding) on its circle and straight "
        "track at the paper's site (0 N, 0 E) and at the new sites. Each scenario's own REPORT.md repeats "
        "this table.",
        "",
        sites_markdown(sites, title="Side by side", level=2, physics=False).rstrip(),
        "",
    ]
    for name, rows in (latitude or {}).items():
        text = latitude_markdown(rows, sites, title=f"Sweep `{name}`: LinCov against site latitude")
        out += [text.replace("# ", "## ", 1), ""]
    if not latitude:
        out += [
            "## Why latitude hardly matters",
            "",
            latitude_physics(sites),
            "",
            "The LinCov sweep over latitude (`latitude`, opt-in: `--configfile config/extras.yaml`) did not "
            "run here.",
            "",
        ]
    if files:
        out += ["## Files", ""] + [f"- {label}: `{path}`" for label, path in files.items()] + [""]
    return "\n".join(out)

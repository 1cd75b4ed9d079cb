"""The sky of a site: when each source is in view, the Earth over a month, the sky plot, DOP.

:func:`visibility_figure` draws the sky file of a track (one row per source, bars coloured
by elevation), :func:`earth_elevation_figure` the Earth's elevation over a month at several
sites, :func:`sky_plot_figure` the azimuth/elevation tracks of every source (polar), and
:func:`in_view_figure` the radio sources in view with the relays' DOP (:func:`relay_dop`).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import ListedColormap, Normalize

from lunarnav.aiding.models import dilution
from lunarnav.core.constants import HOUR
from lunarnav.io.netcdf import elapsed_seconds
from lunarnav.report.plots.style import GRID_ALPHA, caption_legend, cycle_color, suptitle, wrap_title

__all__ = [
    "DOP_VARIABLES",
    "ELEVATION_CMAP",
    "KIND_COLORS",
    "OUTAGE_GID",
    "RADIO_KINDS",
    "SKYLINE_GID",
    "earth_elevation_figure",
    "in_view_figure",
    "relay_dop",
    "sky_plot_figure",
    "skyline",
    "terrain_outages",
    "visibility_figure",
]

#: Colours of elevation 0-90 deg: viridis without its darkest and lightest ends (a bar stays
#: visible on white and on the grid).
ELEVATION_CMAP = ListedColormap(plt.get_cmap("viridis")(np.linspace(0.1, 0.95, 256)), name="elevation")
_ELEVATION_NORM = Normalize(0.0, 90.0)


def visibility_figure(sky, title=None):
    """Visibility timeline of a sky file: one row per source, a bar where it is visible.

    Each bar is coloured by the source's mean elevation over that pass (colour bar at the
    right, 0-90 deg); the share of the run in view is written at the end of the row. A sky
    file with ``blocked_by_terrain`` (``sky.terrain`` on) also shows the terrain outages
    (:func:`terrain_outages`): hatched grey bars, one collection per row (``gid``
    :data:`OUTAGE_GID`), with a legend entry; without it the figure is unchanged.

    Parameters
    ----------
    sky : xarray.Dataset
        :func:`lunarnav.io.products.sky_dataset` (``visible``, ``elevation`` (source, time)).
    title : str or None

    Returns
    -------
    matplotlib.figure.Figure
    """
    t_h = elapsed_seconds(sky) / HOUR
    names = [str(s) for s in sky["source"].values]
    vis = sky["visible"].transpose("source", "time").values.astype(bool)
    el = np.degrees(sky["elevation"].transpose("source", "time").values)
    width_in = 9.6
    fig, ax = plt.subplots(figsize=(width_in, 1.4 + 0.32 * len(names)), layout="constrained")
    for row in range(len(names)):
        on = vis[row]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            t1 = t_h[min(b, t_h.size - 1)]
            ax.broken_barh(
                [(t_h[a], max(t1 - t_h[a], 1e-3))],
                (row - 0.35, 0.7),
                color=ELEVATION_CMAP(_ELEVATION_NORM(np.nanmean(el[row, a:b]))),
            )
        ax.text(t_h[-1] * 1.005, row, f"{100 * on.mean():.0f} %", va="center", fontsize=7)
    if "blocked_by_terrain" in sky:
        outages = []
        for row, runs in enumerate(terrain_outages(sky)):
            bars = ax.broken_barh(
                [(t_h[a], max(t_h[min(b, t_h.size - 1)] - t_h[a], 1e-3)) for a, b in runs],
                (row - 0.35, 0.7),
                facecolor="0.85",
                edgecolor="0.35",
                hatch="////",
                lw=0.4,
                label="above 0 deg, hidden by the terrain" if not outages else None,
            )
            bars.set_gid(OUTAGE_GID)
            outages.append(bars)
        fig.legend(handles=outages[:1], loc="outside lower left", fontsize=7, frameon=False)
    ax.set_yticks(range(len(names)), names, fontsize=8)
    ax.set_ylim(len(names) - 0.5, -0.5)
    ax.set_xlim(t_h[0], t_h[-1])
    ax.set_xlabel("Time since the scenario epoch [h]; at the right: share of the run in view")
    ax.grid(True, axis="x", alpha=GRID_ALPHA)
    bar = fig.colorbar(ScalarMappable(_ELEVATION_NORM, ELEVATION_CMAP), ax=ax, pad=0.06, aspect=30)
    bar.set_label("mean elevation over the pass [deg]")
    bar.set_ticks(np.arange(0, 91, 15))
    title = title or f"Visibility along the {sky.attrs.get('lunarnav_track', '?')} track"
    ax.set_title(wrap_title(title, width_in, 10), fontsize=10)
    return fig


def terrain_outages(sky):
    """The terrain outages of a sky file: per source, the runs of samples it is up but the terrain hides it.

    Up means above the smooth sphere's horizon (elevation >= 0 deg, where the smooth sky
    could see it); hidden is the file's ``blocked_by_terrain``.

    Parameters
    ----------
    sky : xarray.Dataset
        ``elevation`` [rad] and ``blocked_by_terrain`` (source, time).

    Returns
    -------
    list (per source, in file order) of list of (start, stop)
        Half-open index ranges along ``time``.
    """
    el = sky["elevation"].transpose("source", "time").values
    hidden = sky["blocked_by_terrain"].transpose("source", "time").values.astype(bool) & (el >= 0.0)
    out = []
    for row in hidden:
        edges = np.flatnonzero(np.diff(np.concatenate([[0], row.astype(int), [0]])))
        out.append(list(zip(edges[::2].tolist(), edges[1::2].tolist())))
    return out


def earth_elevation_figure(t_s, elevations_deg, start, title=None):
    """The Earth's elevation over a month at several sites.

    Parameters
    ----------
    t_s : array (n,) [s] since ``start``
    elevations_deg : Mapping[str, array (n,)] [deg], site label -> elevation
    start : str, ISO UTC of t = 0
    title : str or None

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(9.0, 4.2), constrained_layout=True)
    for label, el in elevations_deg.items():
        el = np.asarray(el)
        ax.plot(
            np.asarray(t_s) / 86400.0,
            el,
            lw=1.2,
            label=f"{label}: {el.min():.1f} to {el.max():.1f} deg, above 0 for {100 * np.mean(el > 0):.0f} %",
        )
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel(f"Days since {start}")
    ax.set_ylabel("Elevation of the Earth's centre [deg]")
    ax.grid(True, alpha=GRID_ALPHA)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(
        title or "The Earth seen from the Moon over one month (DE421, IAU-2009 libration)", fontsize=10
    )
    return fig


#: Marker colour of each source kind in the sky plot (``source_kind`` of the sky files).
KIND_COLORS = {"earth": "tab:blue", "sun": "tab:orange", "dsn": "tab:green", "relay": "tab:purple"}
KIND_COLORS["beacon"] = "tab:red"
#: Source kinds that carry a radio signal (the Sun does not): counted as "in view".
RADIO_KINDS = ("earth", "dsn", "relay", "beacon")
#: Dilution-of-precision variables a sky file may hold (per time), drawn when present.
DOP_VARIABLES = ("gdop", "pdop", "hdop", "vdop", "tdop")


def _kinds(sky):
    if "source_kind" in sky.coords or "source_kind" in sky:
        return [str(k) for k in sky["source_kind"].values]
    return [str(s).split("-")[0] for s in sky["source"].values]


#: ``gid`` of the terrain skyline drawn in a sky plot panel (:func:`sky_plot_figure`).
SKYLINE_GID = "terrain-skyline"
#: ``gid`` of a row's terrain outages in the visibility timeline (:func:`visibility_figure`).
OUTAGE_GID = "terrain-outage"


def skyline(sky):
    """The terrain skyline a sky plot draws: the first cached mask of the sky file, or None.

    Parameters
    ----------
    sky : xarray.Dataset
        A sky file; with ``sky.terrain`` on it holds ``terrain_horizon`` (terrain_mask,
        horizon_azimuth) [rad] (:func:`lunarnav.io.products.sky_dataset`).

    Returns
    -------
    (azimuth, elevation) : arrays (n_bins,) [rad] or None
        The horizon of the mask at the track's first sample (the mask point
        ``terrain_mask_sample`` 0), in the track's error frame there (the sky's azimuth
        frame); None without ``terrain_horizon`` (``terrain: none``).
    """
    if "terrain_horizon" not in sky:
        return None
    h = sky["terrain_horizon"].transpose("terrain_mask", "horizon_azimuth")
    return np.asarray(sky["horizon_azimuth"].values, float), np.asarray(h.values[0], float)


def _draw_skyline(ax, sky):
    """Fill the terrain from -90 deg (zenith distance 180 deg) up to the skyline: (rim radius, artist)."""
    line = skyline(sky)
    if line is None:
        return 90.0, None
    az, h = line
    r = 90.0 - np.degrees(h)
    theta = np.concatenate([az, az[:1] + 2.0 * np.pi])  # closed around north
    top = np.concatenate([r, r[:1]])
    (poly,) = ax.fill(
        np.concatenate([theta, theta[::-1]]),
        np.concatenate([top, np.full(theta.size, 180.0)]),
        color="0.55",
        alpha=0.45,
        lw=0.8,
        zorder=0.5,
        label="terrain (horizon mask at the first point)",
    )
    poly.set_gid(SKYLINE_GID)
    return max(90.0, float(np.ceil(r.max() + 1.0))), poly


def sky_plot_figure(skies, title=None, step_s=60.0):
    """Sky plot: the azimuth/elevation track of every source over the run, one polar panel per track.

    Azimuth clockwise from north at the top, elevation 90 deg at the centre and 0 deg at the
    rim; a source is drawn where it is above the horizon, solid where it is usable (the sky
    file's ``visible``) and faint where it is up but not usable (mask, radio horizon); a
    marker at its first point above the horizon and its name at its last. A sky file with
    ``terrain_horizon`` (``sky.terrain`` on) also gets its terrain skyline (:func:`skyline`,
    the mask at the track's first point): a grey area from -90 deg up to the horizon's
    elevation at each azimuth (``gid`` :data:`SKYLINE_GID`), the rim moved below 0 deg when
    the skyline dips under it (a source is then drawn down to the rim: a high site sees the
    Sun or the Earth below 0 deg); without it the panel is unchanged.

    Parameters
    ----------
    skies : sequence of xarray.Dataset
        Sky files (:func:`lunarnav.io.products.sky_dataset`) of one scenario: ``azimuth``,
        ``elevation`` [rad] and ``visible`` (source, time).
    title : str or None
    step_s : float [s]
        Sampling of the drawn tracks.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(skies)
    width_in = 5.6 * n + 0.4
    fig, axes = plt.subplots(
        1, n, figsize=(width_in, 6.4), squeeze=False, subplot_kw={"projection": "polar"}, layout="constrained"
    )
    seen = {}
    for ax, sky in zip(axes[0], skies):
        rim, terrain = _draw_skyline(ax, sky)
        if terrain is not None:
            seen.setdefault("terrain skyline", terrain)
        t = elapsed_seconds(sky)
        stride = max(1, round(step_s / max(float(np.median(np.diff(t))) if t.size > 1 else step_s, 1e-9)))
        az = sky["azimuth"].transpose("source", "time").values[:, ::stride]
        el = np.degrees(sky["elevation"].transpose("source", "time").values[:, ::stride])
        vis = sky["visible"].transpose("source", "time").values[:, ::stride].astype(bool)
        for name, kind, a, e, v in zip(sky["source"].values, _kinds(sky), az, el, vis):
            up = e > 90.0 - rim  # inside the rim: 0 deg, or below it down to the terrain's skyline
            if not up.any():
                continue
            color = KIND_COLORS.get(kind, "0.3")
            r = 90.0 - e
            ax.plot(np.where(up, a, np.nan), np.where(up, r, np.nan), color=color, lw=0.8, alpha=0.3)
            (ln,) = ax.plot(np.where(v, a, np.nan), np.where(v, r, np.nan), color=color, lw=1.6)
            seen.setdefault(kind, ln)
            first, last = np.flatnonzero(up)[[0, -1]]
            ax.plot(a[first], r[first], "o", ms=3, color=color)
            ax.annotate(
                str(name),
                (a[last], r[last]),
                fontsize=6.5,
                color=color,
                xytext=(2, 2),
                textcoords="offset points",
            )
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)
        ax.set_rlim(0, rim)
        ax.set_rticks([0, 30, 60, 90], ["90°", "60°", "30°", "0°"], fontsize=7)
        ax.set_rlabel_position(135)
        ax.set_title(f"track {sky.attrs.get('lunarnav_track', '?')}", fontsize=10)
    frame = {str(s.attrs.get("error_frame", "enu")) for s in skies}
    north = (
        "grid north"
        if frame == {"grid"}
        else "north"
        if frame == {"enu"}
        else "north (grid north near a pole)"
    )
    caption = (
        f"azimuth from {north}, clockwise; solid: usable, faint: above the horizon but not usable; "
        "dot: first point above the horizon"
    )
    if "terrain skyline" in seen:
        caption += "; grey: the terrain up to its skyline (the horizon mask at the track's first point)"
    caption_legend(fig, seen.values(), seen, max(1, len(seen)), caption, width_in)
    suptitle(fig, title, width_in)
    return fig


def relay_dop(sky):
    """DOP of the usable relay pseudoranges of a sky file, from its lines of sight.

    Parameters
    ----------
    sky : xarray.Dataset
        ``azimuth`` (clockwise from north, or grid north) and ``elevation`` [rad], ``visible``
        (source, time) and ``source_kind``.

    Returns
    -------
    lunarnav.aiding.models.dilution.Dop
        3-D position + clock, unweighted (:func:`lunarnav.aiding.models.dilution.dop`), per time; NaN
        where fewer than 4 relays are usable. The line of sight is
        ``(cos el sin az, cos el cos az, sin el)`` in east/north/up.
    """
    relay = np.array(_kinds(sky)) == "relay"
    az = sky["azimuth"].transpose("time", "source").values[:, relay]
    el = sky["elevation"].transpose("time", "source").values[:, relay]
    los = np.stack([np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), np.sin(el)], axis=-1)
    used = sky["visible"].transpose("time", "source").values[:, relay].astype(bool)
    return dilution.dop(los, used)


def in_view_figure(skies, title=None):
    """Radio sources in view and the relays' DOP against time, per track of one site.

    Parameters
    ----------
    skies : sequence of xarray.Dataset
        Sky files of one site (scenario): ``visible`` (source, time) and ``source_kind``,
        ``azimuth`` and ``elevation``. DOP variables in a file (:data:`DOP_VARIABLES`, per
        time) are drawn as they are; otherwise they are computed from its lines of sight
        (:func:`relay_dop`).
    title : str or None

    Returns
    -------
    matplotlib.figure.Figure
        Top panel: per track, the number of usable relay satellites and of all usable radio
        sources (:data:`RADIO_KINDS`: Earth, DSN stations, relays, beacon) at each time.
        Bottom panel: GDOP, PDOP, HDOP, VDOP and TDOP of the relay pseudoranges (log scale;
        gaps where fewer than 4 relays are usable).
    """
    width_in = 9.0
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(width_in, 6.4), sharex=True, layout="constrained")
    top, computed = 0, False
    for j, sky in enumerate(skies):
        t_h = elapsed_seconds(sky) / HOUR
        kinds = np.array(_kinds(sky))
        vis = sky["visible"].transpose("source", "time").values.astype(bool)
        relays = vis[kinds == "relay"].sum(axis=0)
        radio = vis[np.isin(kinds, RADIO_KINDS)].sum(axis=0)
        track = sky.attrs.get("lunarnav_track", f"track {j}")
        color = cycle_color(j)
        ax.step(t_h, radio, where="post", color=color, lw=1.4, label=f"{track}: all radio sources")
        ax.step(t_h, relays, where="post", color=color, lw=1.0, ls="--", label=f"{track}: relay satellites")
        top = max(top, int(radio.max()) if radio.size else 0)
        stored = [v for v in DOP_VARIABLES if v in sky]
        d = None if stored else relay_dop(sky)
        for k, name in enumerate(DOP_VARIABLES):
            if stored and name not in stored:
                continue
            values = np.asarray(sky[name].values if stored else getattr(d, name), dtype=float)
            if not np.any(np.isfinite(values) & (values > 0)):
                continue
            ax2.semilogy(
                t_h,
                values,
                color=color,
                ls=("-", "--", ":", "-.", (0, (1, 3)))[k],
                lw=1.2,
                label=f"{track}: {name.upper()}",
            )
        computed = computed or not stored
    ax.set_ylim(-0.3, top + 0.8)
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.set_ylabel("sources in view (usable)")
    ax.grid(True, alpha=GRID_ALPHA)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5, frameon=False)
    if ax2.lines:
        ax2.set_ylabel("DOP of the relay pseudoranges" + (" (3-D + clock)" if computed else ""))
        ax2.grid(True, which="both", alpha=GRID_ALPHA)
        ax2.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5, frameon=False)
    else:
        ax2.text(
            0.5,
            0.5,
            "fewer than 4 usable relays at every time: no DOP",
            ha="center",
            va="center",
            transform=ax2.transAxes,
            color="0.4",
        )
        ax2.set_yticks([])
    ax2.set_xlabel("Time since the scenario epoch [h]")
    t_end = max(float(elapsed_seconds(s)[-1]) for s in skies) / HOUR
    ax2.set_xlim(0.0, t_end)
    suptitle(fig, title, width_in)
    return fig

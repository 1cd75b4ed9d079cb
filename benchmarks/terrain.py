"""Terrain: the cost of a site's horizon mask, and the south-pole numbers beside the published anchors.

Run ``python benchmarks/terrain.py`` (options ``--years``, ``--step-h``, ``--epoch``,
``--no-masks``, ``--no-sky``, ``--no-case``, ``--repeat``, ``--no-anchors``). First one line
per site and stack::

    mask site=<name> stack=<grids> azimuths=720 ranges=<n> reach_km=<min> cpu_s=<t>

(CPU time, user + sys, of :func:`lunarnav.terrain.horizon.horizon_mask` after a warm-up
that compiles or loads the numba cache; goal < 0.1 s per site). Then, unless ``--no-sky``,
the default sources' sky of a 6-h 1-Hz track parked on, circling (the paper's 15-km circle,
940 masks), driving the paper's straight track from (``straight-connecting-ridge``) and
driving out and back on Connecting Ridge (the draped traverse
``traverse-connecting-ridge`` of ``config/extras.yaml``, :data:`lunarnav.terrain.drape.TRAVERSE`,
47 masks), after a warm-up of the terrain kernels (a 10-min parked track), smooth and
with ``sky.terrain: {dem: south-pole}`` (masks every 100 m; goal: within 2x),
the masks split into near and far fields (:mod:`lunarnav.terrain.farfield`) and, before that
split, a full mask at every mask point (``full_cpu_s``, ``full_ratio``); ``max_diff_deg`` is
the largest difference of the two sets of masks' horizons::

    sky track=<preset> samples=<n> sources=<m> smooth_cpu_s=<t> terrain_cpu_s=<t> masks=<k> ratio=<r>
        anchors=<a> full_cpu_s=<t> full_ratio=<r> max_diff_deg=<d> bins_share=<f> far_rays_share=<f>

The masks are computed column by column as the sky asks (:mod:`lunarnav.sky.terrain_masks`):
``bins_share`` is the share of the masks' azimuth bins computed (near field at least),
``far_rays_share`` the share of the anchors' far rays; ``max_diff_deg`` computes every bin
of both sets of masks (after the timings).

Then, unless ``--no-case``, the default run's terrain case (``ridge-summit-terrain`` of
``config/config.yaml``: a 152-m circle at Connecting Ridge's summit, 2 h at 1 Hz, masks
every 100 m) beside its smooth twin ``ridge-summit-smooth``, the best of ``--repeat`` warm
runs (CPU time) of :func:`lunarnav.sky.geometry.sky_geometry` (goal: within 2x), and the
cost of its masks alone, every bin of their horizons (``track_masks(...).horizons``, the
cost the sky had before it computed only the bins it reads) per mask::

    case scenario=ridge-summit-terrain samples=<n> masks=<k> smooth_cpu_s=<t> terrain_cpu_s=<t>
        ratio=<r> masks_cpu_s=<t> per_mask_ms=<t>

Then, unless
``--no-anchors``, the Earth-visible share and the sunlit fraction over ``--years`` (default
1) from ``--epoch`` (default 2026-01-01) every ``--step-h`` hours (default 1) with the DE421
sky (:func:`lunarnav.sky.terrain_sky.site_visibility`), at the named sites of
:mod:`lunarnav.terrain.bundled` (Malapert's highest LDEM_4 cell, Connecting Ridge's summit
on the 200-m grid, the highest point of Shackleton's rim), 2 m (and 10 m) above the
terrain, each beside the smooth sphere's share, the disc's centre and its limb, one line
each::

    share site=<name> body=<earth|sun> height_m=<h> dem=<grid> smooth=<f> centre=<f> limb=<f>
        far_field=<f> near_set_km=<d> [unresolved] theirs=<f> anchor="<publication: statement>"

(:func:`lunarnav.study.terrain_anchors.terrain_shares`). ``far_field`` is the centre share
against the mask without the terrain nearer than two cells of the grid answering at the
site (15 km for LDEM_4, 400 m for the 200-m grid); ``near_set_km`` is the median range at
which the mask toward the body is set. Where that range is within two cells the near
horizon is not resolved and the line says ``unresolved``. Then the published-table rows
(:func:`lunarnav.report.published_table.terrain_rows`).
Timings are printed, never asserted; the machine may be shared (the load average is printed
at the start and the end).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import time
from pathlib import Path

import numpy as np
import yaml

from lunarnav.core import navigation_errors, tracks
from lunarnav.report.published_table import terrain_rows
from lunarnav.sky import geometry as sky
from lunarnav.sky import terrain_masks
from lunarnav.study import check, sky_config
from lunarnav.study import scenario as lscen
from lunarnav.study.terrain_anchors import STACK, terrain_shares
from lunarnav.terrain import bundled, drape, horizon


def _load():
    one, five, fifteen = os.getloadavg()
    print(f"# load average (1, 5, 15 min) {one:.2f} {five:.2f} {fifteen:.2f}")


def _cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def masks():
    for names in (STACK, ("LDEM_4", "south_pole_200m", "south_pole_40m")):
        stack = bundled.south_pole_stack(names)
        for name, site in bundled.sites().items():
            horizon.horizon_mask(stack, site["lat"], site["lon"], 2.0)  # warm-up
            c0 = _cpu()
            m = horizon.horizon_mask(stack, site["lat"], site["lon"], 2.0)
            dt = _cpu() - c0
            print(
                f"mask site={name} stack={'+'.join(names)} azimuths={len(m.azimuth)} ranges={len(m.range)} "
                f"reach_km={m.reached.min() / 1e3:.0f} cpu_s={dt:.3f}"
            )


def skies(epoch):
    """The 6-h 1-Hz sky of the default sources along tracks near Connecting Ridge: smooth vs terrain."""
    cfg = sky_config.sky_config({})
    sources = sky_config.sky_sources(cfg)
    option = sky_config.sky_terrain(sky_config.sky_config({"sky": {"terrain": {"dem": "south-pole"}}}))
    spec = tracks.PRESETS["static-connecting-ridge"]  # warm-up of the terrain kernels (one mask)
    sky.sky_geometry(tracks.make_track(spec, tracks.time_grid(600.0, 1.0)), epoch, sources, terrain=option)
    for name in (
        "static-connecting-ridge",
        "circle-connecting-ridge",
        "straight-connecting-ridge",
        drape.TRAVERSE.name,
    ):
        if name == drape.TRAVERSE.name:  # the driven traverse, draped on the 40-m grid (its height unused)
            track, _ = drape.traverse()
        else:
            spec = tracks.PRESETS[name]
            track = tracks.make_track(spec, tracks.time_grid(spec.duration, 1.0))
        sky.sky_geometry(track, epoch, sources)  # warm-up (ephemeris, caches)
        c0 = _cpu()
        sky.sky_geometry(track, epoch, sources)
        smooth = _cpu() - c0
        c0 = _cpu()
        geo = sky.sky_geometry(track, epoch, sources, terrain=option)
        with_terrain = _cpu() - c0
        fast = geo["earth"].extra["terrain_masks"]
        n_masks = len(fast.masks)
        cols = fast.columns  # what the sky asked for: bins per mask, far rays per anchor
        col_share = float(np.mean(cols._have | cols._have_near))
        far_share = float(np.mean([a.n for a in cols.anchors])) / cols.n_az if cols.anchors else 0.0
        c0 = _cpu()
        geo_full = sky.sky_geometry(track, epoch, sources, terrain=dataclasses.replace(option, r_near=None))
        full = _cpu() - c0
        slow = geo_full["earth"].extra["terrain_masks"]
        diff = max(float(np.max(np.abs(a.horizon - b.horizon))) for a, b in zip(fast.masks, slow.masks))
        anchors = sum(
            1 for a, b in zip(fast.masks, slow.masks) if np.max(np.abs(a.horizon - b.horizon)) < 1e-12
        )
        print(
            f"sky track={name} samples={len(track.t)} sources={len(geo)} smooth_cpu_s={smooth:.2f} "
            f"terrain_cpu_s={with_terrain:.2f} masks={n_masks} ratio={with_terrain / smooth:.1f} "
            f"anchors={anchors} full_cpu_s={full:.2f} full_ratio={full / smooth:.1f} "
            f"max_diff_deg={np.degrees(diff):.3f} bins_share={col_share:.3f} far_rays_share={far_share:.3f}"
        )


ROOT = Path(__file__).resolve().parents[1]


def _best(f, repeat):
    best = np.inf
    for _ in range(max(1, repeat)):
        c0 = _cpu()
        f()
        best = min(best, _cpu() - c0)
    return best


def case(repeat, name="ridge-summit-terrain", twin="ridge-summit-smooth"):
    """The default run's terrain case's sky beside its smooth twin's (best of ``repeat``, CPU)."""
    study = check.check_study(yaml.safe_load((ROOT / "config" / "config.yaml").read_text()))
    runs = {}
    for sc in (name, twin):
        scen = study.scenarios[sc]
        p = lscen.track_params(scen, scen.track_names[0])
        track = lscen.track_from_params(p)
        cfg = study.scenario_sky[sc]
        runs[sc] = (track, p["epoch"], sky_config.sky_sources(cfg), sky_config.sky_terrain(cfg))
    for track, epoch, sources, terrain in runs.values():
        sky.sky_geometry(track, epoch, sources, terrain=terrain)  # warm-up (ephemeris, kernels)
    cost = {
        sc: _best(lambda r=r: sky.sky_geometry(r[0], r[1], r[2], terrain=r[3]), repeat)
        for sc, r in runs.items()
    }
    track, _, _, terrain = runs[name]
    C = navigation_errors.C_mn_along(track)
    tm = terrain_masks.track_masks(terrain, track, C)
    masks = _best(lambda: terrain_masks.track_masks(terrain, track, C).horizons, repeat)
    print(
        f"case scenario={name} samples={len(track.t)} masks={len(tm.masks)} "
        f"smooth_cpu_s={cost[twin]:.3f} terrain_cpu_s={cost[name]:.3f} ratio={cost[name] / cost[twin]:.2f} "
        f"masks_cpu_s={masks:.3f} per_mask_ms={1e3 * masks / len(tm.masks):.1f}"
    )


def anchors(epoch, years, step_h):
    rows = terrain_shares(epoch, years, step_h)
    print(f"# {rows[0]['span']}; stack {rows[0]['stack']}")
    for r in rows:
        print(
            f"share site={r['site']} body={r['body']} height_m={r['height_m']:g} dem={r['dem']} "
            f"smooth={r['smooth']:.4f} centre={r['centre']:.4f} limb={r['limb']:.4f} "
            f"far_field={r['far_field']:.4f} near_set_km={r['near_set_m'] / 1e3:.1f}"
            f"{'' if r['resolved'] else ' unresolved'} theirs={r['theirs']:.4f} "
            f'anchor="{r["source"]}: {r["how"]}"'
        )
    for row in terrain_rows(rows):
        cells = (row["source"], row["quantity"], f"{row['theirs']:g}", f"{row['ours']:.4g}", row["within"])
        print("row " + " | ".join(cells))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--years", type=float, default=1.0)
    p.add_argument("--step-h", type=float, default=1.0)
    p.add_argument("--epoch", default="2026-01-01T00:00:00Z")
    p.add_argument("--no-anchors", action="store_true")
    p.add_argument("--no-sky", action="store_true")
    p.add_argument("--no-case", action="store_true")
    p.add_argument("--no-masks", action="store_true")
    p.add_argument("--repeat", type=int, default=5, help="warm runs of the case's sky (the best is printed)")
    a = p.parse_args(argv)
    t0 = time.perf_counter()
    _load()
    if not a.no_masks:
        masks()
    if not a.no_sky:
        skies(a.epoch)
    if not a.no_case:
        case(a.repeat)
    if not a.no_anchors:
        anchors(a.epoch, a.years, a.step_h)
    print(f"# wall {time.perf_counter() - t0:.1f} s")
    _load()


if __name__ == "__main__":
    main()

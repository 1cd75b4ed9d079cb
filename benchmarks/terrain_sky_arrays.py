"""Terrain sky: every array of the default sources' terrain-aware sky, to compare two checkouts bit for bit.

Run ``python benchmarks/terrain_sky_arrays.py dump OUT.npz`` in each checkout (with its own
``PYTHONPATH=src``), then ``python benchmarks/terrain_sky_arrays.py compare A.npz B.npz``.

``dump`` computes :func:`lunarnav.sky.geometry.sky_geometry` with ``sky.terrain: {dem:
south-pole}`` on the 6-h 1-Hz circle and straight track near Connecting Ridge, the draped
traverse (:data:`lunarnav.terrain.drape.TRAVERSE`) and the default run's terrain case
(``ridge-summit-terrain`` of ``config/config.yaml``), each with the near/far split and with
``r_near=None`` (a full mask at every point), and keeps per source its visibility, elevation,
azimuth, range, position, ``blocked_by_terrain``, station elevation, ground distance and the
Sun's ``sunlit`` (centre and limb), per track the masks' sample index, the horizon bins the sky
computed and every mask's horizon at all 720 bins (``TrackMasks.horizons``; with ``r_near=None``
only for tracks of fewer than 100 masks unless ``--all-horizons``: the circle's 940 full masks
take minutes). ``compare`` says how many arrays it compared and which differ (``np.array_equal``,
NaN equal to NaN); the computed bins may differ between checkouts that compute different
columns, so only the bins both computed are compared there.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import yaml

from lunarnav.core import tracks
from lunarnav.sky import geometry as sky
from lunarnav.study import check, sky_config
from lunarnav.study import scenario as lscen
from lunarnav.terrain import drape

ROOT = Path(__file__).resolve().parents[1]
EPOCH = "2026-01-01T00:00:00Z"
FIELDS = ("visible", "elevation", "azimuth", "range", "r_m")
EXTRAS = ("blocked_by_terrain", "station_elevation", "ground_distance")


def _runs():
    sources = sky_config.sky_sources(sky_config.sky_config({}))
    option = sky_config.sky_terrain(sky_config.sky_config({"sky": {"terrain": {"dem": "south-pole"}}}))
    runs = {}
    for name in ("circle-connecting-ridge", "straight-connecting-ridge", drape.TRAVERSE.name):
        if name == drape.TRAVERSE.name:
            track, _ = drape.traverse()
        else:
            spec = tracks.PRESETS[name]
            track = tracks.make_track(spec, tracks.time_grid(spec.duration, 1.0))
        runs[name] = (track, EPOCH, sources, option)
    study = check.check_study(yaml.safe_load((ROOT / "config" / "config.yaml").read_text()))
    name = "ridge-summit-terrain"
    scen = study.scenarios[name]
    p = lscen.track_params(scen, scen.track_names[0])
    cfg = study.scenario_sky[name]
    runs[name] = (
        lscen.track_from_params(p),
        p["epoch"],
        sky_config.sky_sources(cfg),
        sky_config.sky_terrain(cfg),
    )
    return runs


def dump(path, all_horizons=False):
    out = {}
    for name, (track, epoch, sources, option) in _runs().items():
        for mode, o in (("split", option), ("none", dataclasses.replace(option, r_near=None))):
            c0 = time.process_time()
            geo = sky.sky_geometry(track, epoch, sources, terrain=o)
            for s, g in geo.items():
                key = f"{name}/{mode}/{s}/"
                for f in FIELDS:
                    out[key + f] = np.asarray(getattr(g, f))
                for f in EXTRAS:
                    if f in g.extra:
                        out[key + f] = np.asarray(g.extra[f])
                for disc, v in g.extra.get("sunlit", {}).items():
                    out[key + "sunlit_" + disc] = v
            tm = next(iter(geo.values())).extra["terrain_masks"]
            out[f"{name}/{mode}/masks_index"] = tm.index
            out[f"{name}/{mode}/computed_horizon"] = tm.columns.horizon.copy()
            c1 = time.process_time()
            if mode == "split" or all_horizons or len(tm.masks) < 100:
                out[f"{name}/{mode}/horizons"] = tm.horizons.copy()
            print(
                f"dump track={name} mode={mode} masks={len(tm.masks)} sky_cpu_s={c1 - c0:.1f} "
                f"horizons_cpu_s={time.process_time() - c1:.1f}",
                flush=True,
            )
    np.savez_compressed(path, **out)


def compare(a_path, b_path):
    a, b = np.load(a_path), np.load(b_path)
    ka, kb = set(a.files), set(b.files)
    for k in sorted(ka ^ kb):
        print(f"only in {'first' if k in ka else 'second'}: {k}")
    n = differ = 0
    for k in sorted(ka & kb):
        x, y = a[k], b[k]
        n += 1
        if k.endswith("computed_horizon"):  # the bins both computed
            both = ~np.isnan(x) & ~np.isnan(y)
            same = x.shape == y.shape and np.array_equal(x[both], y[both])
        else:
            same = x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
        if not same:
            differ += 1
            print(f"differs: {k}")
    print(f"arrays compared={n} differing={differ} only_in_one={len(ka ^ kb)}")
    return differ


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("dump")
    d.add_argument("out")
    d.add_argument("--all-horizons", action="store_true")
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    a = p.parse_args(argv)
    if a.cmd == "dump":
        dump(a.out, a.all_horizons)
    else:
        raise SystemExit(1 if compare(a.a, a.b) else 0)


if __name__ == "__main__":
    main()

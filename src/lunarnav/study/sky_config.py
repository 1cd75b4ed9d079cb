"""The ``sky:`` configuration block: engineering units -> :class:`lunarnav.sky.geometry.SourceSpec`.

Configuration contract (``config/config.yaml``; schema ``workflow/schemas/config.schema.yaml``)
------------------------------------------------------------------------------------------------
::

    sky:
      month_start: "2026-01-01T00:00:00Z"   # start of the one-month Earth-elevation figure
      month_sites: [south-pole, connecting-ridge, far-side]   # keys of lunarnav.core.tracks.SITES
      sources:                               # name -> source; every key but kind is optional
        earth:  {kind: earth, mask_deg: 0}
        sun:    {kind: sun, mask_deg: 0}
        dss14:  {kind: dsn, station: DSS-14, mask_deg: 0, station_mask_deg: 10}
        relay:  {kind: relay, constellation: navi613-12, propagator: j2+earth,
                 mask_deg: 5, occultation_margin_km: 0,
                 epoch: "2026-01-28T10:00:00Z"}      # of the elements; absent: every scenario's
        beacon: {kind: beacon, mast_m: 2, rover_antenna_m: 2}   # + lat_deg/lon_deg; default: track start
      constellations:                        # user-defined relay constellations
        my-elfo:
          frame: op                          # op (Earth-Moon orbit plane) | me (lunar mean equator)
          satellites:
            - {a_km: 6143, e: 0.6, i_deg: 51.7, raan_deg: 0, argp_deg: 90, mean_anomaly_deg: 0}
      terrain: none                          # or {dem: south-pole | [files], disc: centre | limb,
                                             #     antenna_height_m: 2, mask_spacing_m: 100}

``terrain: none`` (the default) is the smooth sphere, and the filled block leaves it out, so
that every product recording the block is today's byte for byte; a mapping turns on the
terrain masks (:func:`sky_terrain`, :mod:`lunarnav.sky.terrain_masks`).

A scenario's own ``terrain:`` key (the same grammar) overrides the global one for that
scenario's sky files and for the aiding cases on it (:func:`scenario_sky`,
:func:`scenario_terrain`): ``terrain: none`` there is the smooth sphere whatever the global
block says, and a scenario without the key keeps the global block unchanged, so one config
can hold a terrain case and its smooth twin (docs/sites.md, terrain cases).

A scenario with ``sky: true`` gets ``results/sky/<scenario>/<track>.nc``; its ``epoch`` (or
the global one) is t = 0. Every bad value raises a one-line ``ValueError`` naming the key.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from lunarnav.core import tracks as _tracks
from lunarnav.core.constants import DEG, KM
from lunarnav.core.errors import must
from lunarnav.sky import geometry as _sky
from lunarnav.sky import orbits
from lunarnav.sky.terrain_masks import TerrainOption
from lunarnav.study import config as _config
from lunarnav.study import terrain_config as _terrain

__all__ = [
    "DEFAULT_SKY",
    "SOURCE_DEFAULTS",
    "SOURCE_KEYS",
    "sky_config",
    "sky_sources",
    "sky_scenarios",
    "sky_terrain",
    "scenario_sky",
    "scenario_terrain",
    "check_terrain",
    "terrain_option",
    "filled_terrain",
    "terrain_twins",
    "TERRAIN_DEFAULTS",
    "constellation",
    "check_epoch",
]

#: The sky block when the configuration gives none (or leaves keys out): the schema's
#: (``workflow/schemas/config.schema.yaml``, ``sky``), read by :mod:`lunarnav.study.config`.
DEFAULT_SKY = _config.sky_defaults()
#: Defaults of a source's optional keys (the schema's ``$defs/sky_source``).
SOURCE_DEFAULTS = _config.sky_source_defaults()

#: Allowed keys of a source by kind.
SOURCE_KEYS = {
    "earth": ("kind", "mask_deg"),
    "sun": ("kind", "mask_deg"),
    "dsn": ("kind", "mask_deg", "station", "station_mask_deg"),
    "relay": ("kind", "mask_deg", "constellation", "propagator", "occultation_margin_km", "epoch"),
    "beacon": ("kind", "mast_m", "rover_antenna_m", "lat_deg", "lon_deg"),
}
_SAT_KEYS = ("a_km", "e", "i_deg", "raan_deg", "argp_deg", "mean_anomaly_deg")
#: Schemas (ranges) and defaults of a satellite's elements, and the default element frame.
_SAT_SCHEMA = {k: _config.schema_node("sky", "constellations", "*", "satellites", "[]", k) for k in _SAT_KEYS}
_SAT_DEFAULTS = {k: v["default"] for k, v in _SAT_SCHEMA.items() if "default" in v}
_FRAME_DEFAULT = _config.schema_node("sky", "constellations", "*", "frame")["default"]
#: Defaults of a ``sky.terrain`` mapping's keys (the schema's ``$defs/sky_terrain``).
_TERRAIN_SCHEMA = _config.load_schema()["$defs"]["sky_terrain"]["properties"]
TERRAIN_DEFAULTS = {k: v["default"] for k, v in _TERRAIN_SCHEMA.items() if "default" in v}


def _option(src, key, where):
    """A source's numeric option ``key`` (its schema default if absent) checked against the schema's range."""
    node = _config.schema_node("sky", "sources", "*", key)
    return _config.check_number(src.get(key, SOURCE_DEFAULTS.get(key)), node, f"{where}.{key}")


def sky_config(config):
    """The ``sky`` block of a configuration with the defaults filled in (a new dict)."""
    block = config.get("sky") or {}
    if not isinstance(block, Mapping):
        must("config.sky", "a mapping (month_start, month_sites, sources, constellations)", block)
    for key in block:
        if key not in DEFAULT_SKY:
            must("config.sky", f"a mapping with keys {', '.join(DEFAULT_SKY)}", key)
    out = {
        k: (dict(v) if isinstance(v, Mapping) else list(v) if isinstance(v, list) else v)
        for k, v in DEFAULT_SKY.items()
    }
    out.update({k: v for k, v in block.items()})
    if out.get("terrain") == "none":
        del out["terrain"]  # the smooth sphere: the block as before the option existed
    for site in out["month_sites"]:
        if site not in _tracks.SITES:
            must("config.sky.month_sites", f"a list of sites ({', '.join(_tracks.SITES)})", site)
    try:
        _sky.epoch_datetime(out["month_start"])
    except ValueError:
        must(
            "config.sky.month_start", "an ISO 8601 UTC time such as 2026-01-01T00:00:00Z", out["month_start"]
        )
    return out


def constellation(name, sky_cfg, where):
    """``(element frame, elements)`` of a preset (:data:`lunarnav.sky.orbits.CONSTELLATIONS`) or user's."""
    user = sky_cfg.get("constellations") or {}
    if name in user:
        entry = user[name]
        w = f"config.sky.constellations.{name}"
        if not isinstance(entry, Mapping) or "satellites" not in entry:
            must(w, "a mapping with frame and satellites", entry)
        frame = entry.get("frame", _FRAME_DEFAULT)
        if frame not in orbits.ELEMENT_FRAMES:
            must(f"{w}.frame", f"one of {', '.join(orbits.ELEMENT_FRAMES)}", frame)
        sats = entry["satellites"]
        if not isinstance(sats, list) or not sats:
            must(f"{w}.satellites", "a non-empty list of element mappings", sats)
        els = []
        for k, sat in enumerate(sats):
            ws = f"{w}.satellites[{k}]"
            if not isinstance(sat, Mapping) or set(sat) - set(_SAT_KEYS) or not {"a_km", "e"} <= set(sat):
                must(ws, f"a mapping of {', '.join(_SAT_KEYS)} (a_km and e required)", sat)
            num = {
                key: _config.check_number(
                    sat.get(key, _SAT_DEFAULTS.get(key)), _SAT_SCHEMA[key], f"{ws}.{key}"
                )
                for key in _SAT_KEYS
            }
            a, e = num["a_km"] * KM, num["e"]
            ang = {key: num[key] * DEG for key in _SAT_KEYS[2:]}
            if a * (1 - e) <= orbits.R_MOON:
                must(
                    f"{ws}.a_km",
                    f"a periapsis a (1 - e) above the Moon's radius {orbits.R_MOON / KM:g} km",
                    sat["a_km"],
                )
            els.append(
                orbits.KeplerElements(
                    a, e, ang["i_deg"], ang["raan_deg"], ang["argp_deg"], ang["mean_anomaly_deg"]
                )
            )
        return frame, tuple(els)
    if name in orbits.CONSTELLATIONS:
        return orbits.CONSTELLATIONS[name]
    known = sorted(set(orbits.CONSTELLATIONS) | set(user))
    must(where, f"one of {', '.join(known)}", name)


def sky_sources(sky_cfg):
    """The :class:`lunarnav.sky.geometry.SourceSpec` list of a (filled) sky block, in config order."""
    sources = sky_cfg.get("sources") or {}
    if not isinstance(sources, Mapping) or not sources:
        must("config.sky.sources", "a non-empty mapping of source names to sources", sources)
    out = []
    for name, src in sources.items():
        w = f"config.sky.sources.{name}"
        if not isinstance(src, Mapping):
            must(w, "a mapping with kind and options", src)
        kind = src.get("kind", name if name in ("earth", "sun", "beacon") else None)
        if kind not in SOURCE_KEYS:
            must(f"{w}.kind", f"one of {', '.join(SOURCE_KEYS)}", kind)
        for key in src:
            if key not in SOURCE_KEYS[kind]:
                must(w, f"a {kind} source with keys among {', '.join(SOURCE_KEYS[kind])}", key)
        mask = _option(src, "mask_deg", w) * DEG
        kw = {"name": str(name), "kind": kind, "mask": mask}
        if kind == "dsn":
            station = src.get("station")
            if station not in _sky.DSN_STATIONS:
                must(f"{w}.station", f"one of {', '.join(_sky.DSN_STATIONS)}", station)
            kw.update(
                station=station,
                station_mask=_option(src, "station_mask_deg", w) * DEG,
            )
        elif kind == "relay":
            frame, els = constellation(
                src.get("constellation", SOURCE_DEFAULTS["constellation"]), sky_cfg, f"{w}.constellation"
            )
            prop = src.get("propagator", SOURCE_DEFAULTS["propagator"])
            if prop not in orbits.PROPAGATORS:
                must(f"{w}.propagator", f"one of {', '.join(orbits.PROPAGATORS)}", prop)
            epoch = src.get("epoch")
            if epoch is not None:
                _sky.check_span(epoch, 0.0, f"{w}.epoch")
            kw.update(
                elements=els,
                element_epoch=None if epoch is None else str(epoch),
                element_frame=frame,
                propagator=prop,
                occultation_margin=_option(src, "occultation_margin_km", w) * KM,
            )
        elif kind == "beacon":
            if ("lat_deg" in src) != ("lon_deg" in src):
                must(w, "given both lat_deg and lon_deg or neither", dict(src))
            if "lat_deg" in src:
                kw.update(
                    beacon_lat=_option(src, "lat_deg", w) * DEG,
                    beacon_lon=_option(src, "lon_deg", w) * DEG,
                )
            kw.update(
                beacon_height=_option(src, "mast_m", w),
                rover_antenna_height=_option(src, "rover_antenna_m", w),
            )
        out.append(_sky.SourceSpec(**kw))
    return out


def sky_scenarios(config):
    """Names of the scenarios with ``sky: true``, in config order."""
    return [
        name
        for name, entry in (config.get("scenarios") or {}).items()
        if isinstance(entry, Mapping) and entry.get("sky", False) is True
    ]


def check_epoch(scenario, where):
    """One-line ``ValueError`` unless a resolved scenario's run lies in the ephemeris span.

    Parameters
    ----------
    scenario : lunarnav.study.scenario.Scenario
    where : str
        Config key for the message, e.g. ``config.scenarios.far-side.epoch``.
    """
    _sky.check_span(scenario.epoch, scenario.duration_s, where)


def sky_terrain(sky_cfg, base=None):
    """The :class:`~lunarnav.sky.terrain_masks.TerrainOption` of a (filled) sky block, or None.

    None for ``terrain: none`` (absent). ``dem: south-pole`` is the shipped LDEM_4 + 200-m
    stack (:func:`lunarnav.terrain.bundled.south_pole_stack`); a list of files is read by
    suffix (``.lbl``: PDS3, ``.nc``: NetCDF, ``.tif``: GeoTIFF), relative paths against ``base``.
    """
    return terrain_option(sky_cfg.get("terrain", "none"), "config.sky.terrain", base)


def scenario_terrain(config, name):
    """``(block, where)``: the terrain block a scenario uses (``"none"`` for the smooth sphere).

    The scenario's own ``terrain:`` key if it has one, else the global ``sky.terrain``.
    """
    entry = (config.get("scenarios") or {}).get(name) or {}
    if isinstance(entry, Mapping) and "terrain" in entry:
        block, where = entry["terrain"], f"config.scenarios.{name}.terrain"
    else:
        block, where = (config.get("sky") or {}).get("terrain", "none"), "config.sky.terrain"
    return ("none" if block is None else block), where


def scenario_sky(sky_cfg, config, name):
    """The filled sky block of scenario ``name``: ``sky_cfg`` with the scenario's ``terrain:``.

    A scenario without the key gets ``sky_cfg`` itself (the same dict: the sky rule's params,
    and so every product, exactly as before the key existed); ``terrain: none`` leaves the
    terrain out, a mapping replaces the global one.
    """
    entry = (config.get("scenarios") or {}).get(name) or {}
    if not (isinstance(entry, Mapping) and "terrain" in entry):
        return sky_cfg
    out = {k: v for k, v in sky_cfg.items() if k != "terrain"}
    if entry["terrain"] not in ("none", None):
        out["terrain"] = entry["terrain"]
    return out


def check_terrain(block, where, base=None):
    """One-line ``ValueError`` unless ``block`` is ``none`` or a terrain mapping (keys, disc,
    numbers in range, the DEM files and the SHA256SUMS file existing, relative paths against
    ``base``; the DEM itself is read and checked by the job, :func:`terrain_option`)."""
    if block in ("none", None):
        return
    if not isinstance(block, Mapping):
        must(where, "none or a mapping with keys " + ", ".join(_TERRAIN_SCHEMA), block)
    for key in block:
        if key not in _TERRAIN_SCHEMA:
            must(where, "a mapping with keys " + ", ".join(_TERRAIN_SCHEMA), key)
    opt = {**TERRAIN_DEFAULTS, **block}
    if opt["disc"] not in ("centre", "limb"):
        must(f"{where}.disc", "centre or limb", opt["disc"])
    for key in ("antenna_height_m", "mask_spacing_m"):
        _config.check_number(opt[key], _TERRAIN_SCHEMA[key], f"{where}.{key}")
    root = Path(base or ".")
    if isinstance(opt["dem"], list):
        for k, name in enumerate(opt["dem"]):
            if isinstance(name, str) and name and not (root / name).is_file():
                must(f"{where}.dem[{k}]", "an existing DEM file (.lbl, .nc, .tif or .tiff)", name)
    sums = opt.get("sha256sums")
    if isinstance(sums, str) and sums and not (root / sums).is_file():
        must(f"{where}.sha256sums", "an existing SHA256SUMS file", sums)


def terrain_option(block, where, base=None):
    """The :class:`~lunarnav.sky.terrain_masks.TerrainOption` of a terrain block, or None for
    ``none``; ``where`` names the key in messages (:func:`sky_terrain`, :func:`check_terrain`)."""
    check_terrain(block, where, base)
    if block == "none" or block is None:
        return None
    opt = {**TERRAIN_DEFAULTS, **block}
    stack, label = _terrain.dem_stack(opt["dem"], where, opt.get("sha256sums"), base, shipped="sky")
    return TerrainOption(
        stack=stack,
        disc=opt["disc"],
        height=float(opt["antenna_height_m"]),
        spacing=float(opt["mask_spacing_m"]),
        dem=label,
    )


def filled_terrain(block):
    """A terrain block with the schema's defaults filled in (a new dict), or None for ``none``."""
    if block in ("none", None):
        return None
    return {**TERRAIN_DEFAULTS, **block}


def terrain_twins(config):
    """``[(terrain scenario, smooth twin)]``: each ``sky: true`` scenario with terrain beside the
    ``sky: true`` scenarios whose entries are the same but for ``terrain`` (and which see the
    smooth sphere), in config order."""
    scenarios = config.get("scenarios") or {}
    sky = sky_scenarios(config)

    def rest(name):
        return {k: v for k, v in scenarios[name].items() if k != "terrain"}

    out = []
    for a in sky:
        if scenario_terrain(config, a)[0] == "none":
            continue
        smooth = [b for b in sky if b != a and scenario_terrain(config, b)[0] == "none"]
        out += [(a, b) for b in smooth if rest(b) == rest(a)]
    return out

"""Terrain from the configuration: the DEM stacks of ``sky.terrain`` and of a track's ``drape:``.

Configuration contract (schema ``workflow/schemas/config.schema.yaml``, ``$defs/track_drape``)
-----------------------------------------------------------------------------------------------
::

    tracks:
      ridge:
        preset: straight
        # ... the track's keys (the TRAVERSE of lunarnav.terrain.drape in config/extras.yaml)
        drape:                     # absent: the smooth sphere, today's track bit for bit
          dem: south-pole          # the shipped 40-m, 200-m and LDEM_4 grids, or [files]
          sha256sums: SHA256SUMS   # optional, checks the files on load
          smoothing_m: 40          # optional; default: the finest cell under the path
          max_slope_deg: 25        # optional; default lunarnav.terrain.drape.MAX_SLOPE
    scenarios:
      s:
        tracks: [ridge]
        # drape: {...}             # a scenario-level drape applies to every track of it

A draped track keeps its horizontal path and timing; its height and attitude follow the
ground (:mod:`lunarnav.terrain.drape`, ``docs/physics.md``, tracks on terrain).
:func:`build_track` is the one place a scenario's track is made (the smooth track when the
drape is None); :func:`check_drapes` drapes every draped track of a scenario at planning
(:func:`lunarnav.study.check.check_study`), so that a DEM that does not cover the track or a
track steeper than its ``max_slope_deg`` is refused in one line naming the key, before any
job. :func:`dem_stack` reads the DEMs of both blocks (``sky.terrain`` and ``drape``).

``dem: south-pole`` under a track is all three shipped grids, the 40-m one first (the
traverse preset :data:`lunarnav.terrain.drape.TRAVERSE` lies on it); ``sky.terrain``'s
``south-pole`` leaves the 40-m grid out, whose seam with the 200-m grid would be a false near
horizon (:func:`lunarnav.terrain.bundled.south_pole_stack`).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from lunarnav.core import tracks as _tracks
from lunarnav.core.constants import DEG
from lunarnav.core.errors import ConfigError, must
from lunarnav.study import config as _config
from lunarnav.terrain import bundled as _bundled
from lunarnav.terrain import drape as _drape
from lunarnav.terrain import geotiff as _geotiff
from lunarnav.terrain import netcdf_grid as _netcdf_grid
from lunarnav.terrain import pds3 as _pds3
from lunarnav.terrain.stack import TerrainStack

__all__ = [
    "SHIPPED",
    "DEM_SUFFIXES",
    "DRAPE_KEYS",
    "DrapeOption",
    "dem_stack",
    "drape_option",
    "drape_of",
    "build_track",
    "check_drapes",
]

#: The shipped stacks ``dem: south-pole`` names, by block: grid names of
#: :data:`lunarnav.terrain.bundled.GRIDS` (finest first) and their one-line description.
SHIPPED = {
    "sky": (
        ("LDEM_4", "south_pole_200m"),
        "south-pole: LOLA LDEM_4 + the 200-m south-pole grid (lunarnav.terrain.bundled)",
    ),
    "drape": (
        ("LDEM_4", "south_pole_200m", "south_pole_40m"),
        "south-pole: LOLA LDEM_4 + the 200-m and 40-m south-pole grids (lunarnav.terrain.bundled)",
    ),
}

#: The suffixes of DEM files :func:`dem_stack` reads (PDS3 label, NetCDF, GeoTIFF).
DEM_SUFFIXES = (".lbl", ".nc", ".tif", ".tiff")
_KINDS = "a PDS3 label (.lbl), a NetCDF grid (.nc) or a GeoTIFF (.tif, .tiff)"
_EXISTING = "an existing DEM file (.lbl, .nc, .tif or .tiff)"

#: The schema of a ``drape:`` block's keys.
_DRAPE_SCHEMA = _config.load_schema()["$defs"]["track_drape"]["properties"]
#: Keys of a ``drape:`` block.
DRAPE_KEYS = tuple(_DRAPE_SCHEMA)


def dem_stack(dem, where, sums=None, base=None, shipped="sky"):
    """``(TerrainStack, label)`` of a configured ``dem`` (``south-pole`` or a list of files).

    Parameters
    ----------
    dem : str or sequence of str
        ``south-pole`` (the grids :data:`SHIPPED` names for ``shipped``) or DEM files read by
        suffix (``.lbl``: PDS3, ``.nc``: NetCDF, ``.tif``/``.tiff``: GeoTIFF), finest wins;
        relative paths against ``base``.
    where : str
        The key, for the message (e.g. ``config.sky.terrain``; ``.dem[k]`` is appended).
    sums : str or None
        A SHA256SUMS file (relative to ``base``) checking the files on load.
    """
    if dem == "south-pole":
        names, label = SHIPPED[shipped]
        return _bundled.south_pole_stack(names), label
    if isinstance(dem, tuple):
        dem = list(dem)
    if not isinstance(dem, list) or not dem or not all(isinstance(p, str) and p for p in dem):
        must(f"{where}.dem", "south-pole or a non-empty list of DEM file paths", dem)
    root = Path(base or ".")
    sums = None if sums is None else root / sums
    grids = []
    for k, name in enumerate(dem):
        path = root / name
        if not path.exists():
            must(f"{where}.dem[{k}]", _EXISTING, name)
        suffix = path.suffix.lower()
        if suffix == ".lbl":
            grids.append(_pds3.read_img(path, sums=sums))
        elif suffix == ".nc":
            grids.append(_netcdf_grid.read_netcdf(path, sums=sums))
        elif suffix in (".tif", ".tiff"):
            grids.append(_geotiff.read_geotiff(path, sums=sums))
        else:
            must(f"{where}.dem[{k}]", _KINDS, name)
    return TerrainStack.of(grids), ", ".join(dem)


@functools.lru_cache(maxsize=8)
def _drape_stack(dem, sums):
    return dem_stack(dem, "drape", sums, shipped="drape")[0]


@dataclass(frozen=True)
class DrapeOption:
    """A track's resolved ``drape:`` block (SI).

    Attributes
    ----------
    dem : str or tuple of str
        ``"south-pole"`` or the DEM files.
    sha256sums : str or None
    smoothing : float or None [m]
        The smoothing length; None: the finest cell under the path
        (:func:`lunarnav.terrain.drape.smoothing_length`).
    max_slope : float [rad]
    where : str
        The configuration key of the block (for the messages; not compared).
    """

    dem: object
    sha256sums: object = None
    smoothing: object = None
    max_slope: float = _drape.MAX_SLOPE
    where: str = field(default="drape", compare=False)

    def to_config(self):
        """The block in engineering units, the keys given and ``dem``, ``max_slope_deg`` (JSON-able)."""
        out = {"dem": self.dem if isinstance(self.dem, str) else list(self.dem)}
        if self.sha256sums is not None:
            out["sha256sums"] = self.sha256sums
        if self.smoothing is not None:
            out["smoothing_m"] = self.smoothing
        out["max_slope_deg"] = self.max_slope / DEG
        return out

    @property
    def stack(self):
        """The :class:`~lunarnav.terrain.stack.TerrainStack` of ``dem`` (read once per process)."""
        return _drape_stack(self.dem, self.sha256sums)


def drape_option(block, where):
    """The :class:`DrapeOption` of a ``drape:`` mapping (checked; the DEM files and the SHA256SUMS
    file must exist), or None for None.

    ``where`` is the block's key, e.g. ``config.tracks.ridge.drape``.
    """
    if block is None:
        return None
    if not isinstance(block, Mapping):
        must(where, "a mapping with keys " + ", ".join(DRAPE_KEYS), block)
    for key in block:
        if key not in _DRAPE_SCHEMA:
            must(where, "a mapping with keys " + ", ".join(DRAPE_KEYS), key)
    dem = block.get("dem", _DRAPE_SCHEMA["dem"]["default"])
    if dem != "south-pole":
        if not isinstance(dem, (list, tuple)) or not dem or not all(isinstance(p, str) and p for p in dem):
            must(f"{where}.dem", "south-pole or a non-empty list of DEM file paths", dem)
        for k, name in enumerate(dem):
            if Path(name).suffix.lower() not in DEM_SUFFIXES:
                must(f"{where}.dem[{k}]", _KINDS, name)
            if not Path(name).exists():
                must(f"{where}.dem[{k}]", _EXISTING, name)
        dem = tuple(dem)
    sums = block.get("sha256sums")
    if sums is not None and not (isinstance(sums, str) and sums):
        must(f"{where}.sha256sums", "a SHA256SUMS file path", sums)
    if sums is not None and not Path(sums).is_file():  # read by the job's DEM reader
        must(f"{where}.sha256sums", "an existing SHA256SUMS file", sums)
    smoothing = block.get("smoothing_m")
    if smoothing is not None:
        smoothing = _config.check_number(smoothing, _DRAPE_SCHEMA["smoothing_m"], f"{where}.smoothing_m")
    max_slope = _drape.MAX_SLOPE
    if "max_slope_deg" in block:
        node = _DRAPE_SCHEMA["max_slope_deg"]
        max_slope = _config.check_number(block["max_slope_deg"], node, f"{where}.max_slope_deg") * DEG
    return DrapeOption(dem=dem, sha256sums=sums, smoothing=smoothing, max_slope=max_slope, where=where)


@functools.lru_cache(maxsize=32)
def _drape_cached(spec, option):
    return _drape.drape(spec, option.stack, sigma=option.smoothing, max_slope=option.max_slope)


def drape_of(spec, option):
    """The :class:`lunarnav.terrain.drape.Drape` of ``spec`` under ``option`` (cached per process).

    Raises
    ------
    ConfigError
        One line naming the key: ``<where>.dem`` when the DEM does not cover the path,
        ``<where>.max_slope_deg`` when the track drives steeper, ``<where>.smoothing_m``.
    """
    try:
        return _drape_cached(spec, option)
    except ConfigError as exc:
        text = str(exc)
        head = f"track {spec.name!r}: "
        body = text[len(head) :] if text.startswith(head) else text
        if "does not cover" in body:
            key = "dem"
        elif "smoothing length" in body:
            key = "smoothing_m"
        else:
            key = "max_slope_deg"
            body = body.replace(" (max_slope)", "")
        raise ConfigError(f"{option.where}.{key}: track {spec.name!r} {body}") from None


def build_track(spec, t, drape=None):
    """The :class:`~lunarnav.core.tracks.Track` of ``spec`` on times ``t``: smooth, or draped by ``drape``.

    The one place a scenario's track is made (:func:`lunarnav.study.scenario.scenario_track`,
    :func:`~lunarnav.study.scenario.track_from_params`): ``drape`` None is
    :func:`lunarnav.core.tracks.make_track` of ``spec`` itself, bit for bit; a
    :class:`DrapeOption` adds the relief of :func:`drape_of`.
    """
    if drape is None:
        return _tracks.make_track(spec, t)
    return _tracks.make_track(spec, t, relief=drape_of(spec, drape).relief)


def check_drapes(scenario):
    """Drape every draped track of a resolved scenario: one-line ConfigError naming the key if one fails."""
    for spec in scenario.tracks:
        option = scenario.drape(spec.name)
        if option is not None:
            drape_of(spec, option)

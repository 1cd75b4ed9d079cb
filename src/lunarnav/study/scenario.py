"""Resolve a study scenario from the configuration: one place, used by the workflow and the tests.

The configuration (``config/config.yaml``, schema ``workflow/schemas/config.schema.yaml``)
is written in engineering units (hours, Hz, degrees, deg/h, ppm, milli-g, arcsec). This
module checks it, fills the defaults, converts to SI once and returns a frozen
:class:`Scenario`. The reverse, :func:`resolved_config`, gives the fully explicit,
JSON-able engineering-unit description of a scenario that the NetCDF cubes carry and
that the workflow passes to its jobs (``params``), so Snakemake reruns exactly the jobs
whose inputs changed; :func:`scenario_from_resolved` turns it back into the same
:class:`Scenario`.

Configuration contract
----------------------
::

    seed: 214354                      # master seed (history k: SeedSequence(seed, spawn_key=(k, s)))
    epoch: "2006-05-01T00:00:00Z"     # t = 0 of every scenario, UTC (CF time reference)
    tracks:                           # optional: preset overrides and new named tracks
      circle: {radius_deg: 0.5}       #   override a preset in place
      cruise: {preset: straight, speed_profile: trapezoid, ramp_time_s: 600}
      ridge: {preset: straight, center_lat_deg: -89.5498, ..., drape: {dem: south-pole}}
                                      #   draped on the DEM (lunarnav.study.terrain_config)
    scenarios:
      paper:
        tracks: [circle, straight]    # names: presets or keys of `tracks:`
        histories: 20
        imu: paper-best-case          # preset name, or {preset: name, <engineering key>: value}
        duration_h: 6                 # navigated time span (a prefix of each track)
        rate_hz: 1
        vertical: surface             # surface | free
        histories_per_job: 10
        # optional, applied to every track of this scenario (sweep-friendly):
        # speed_profile, ramp_time_s, turn_duration_s, ... (any track key but preset/kind/duration_h)
        # stops: {every_s: 1800, for_s: 300, ramp_s: 30}   # or at_s: [3600, 7200]; rest stops
        # drape: {dem: south-pole, smoothing_m: 40, max_slope_deg: 25}   # every track on the DEM
        # initial: {position_m: 100, velocity_m_s: 0.01, level_deg: 0.1, heading_deg: 1}
        #   1-sigma initial navigation errors (default 0: the paper's known start), used by the
        #   IMU-only LinCov and Monte Carlo (lunarnav.core.initial_knowledge) and inherited by
        #   every aiding case of this scenario that states no initial_* key of its own

Precedence of track parameters: preset < ``tracks.<name>`` < scenario-level track keys.
``duration_h`` of a scenario is the span navigated on its grid; it must not exceed the
duration of any of its tracks (a track's own ``duration_h``, 6 h for the presets: the
circle's lap time and the straight track's out-and-back time). A shorter scenario
navigates the first part of the same rover run.

A track's ``drape:`` block (:mod:`lunarnav.study.terrain_config`) is kept beside its
:class:`~lunarnav.core.tracks.TrackSpec` (:attr:`Scenario.drapes`) and in its params only when
given, so a smooth track's params and products are as before the key;
:func:`scenario_track`, :func:`track_from_params` and :func:`lincov_truth` make a scenario's
track, draped or not (:func:`lunarnav.study.terrain_config.build_track`).

Every bad value raises a one-line :class:`lunarnav.core.errors.ConfigError` (a
``ValueError``) of the form ``config.scenarios.paper.histories: must be an integer in
[1, 1000000], got 0``; the ranges are the schema's (:func:`lunarnav.study.config.schema_node`,
checked by :func:`lunarnav.core.errors.check_integer` / ``check_number``). The raw
configuration's schema, defaults and names are checked by :mod:`lunarnav.study.config` first;
the defaults used here are the schema's.

Why one module (about 870 lines)
--------------------------------
It is one concept: the scenario's resolution and its inverse. The checks, the defaults
and the unit conversions of :func:`resolve_scenario`, its JSON form :func:`resolved_config`
and the way back :func:`scenario_from_resolved`, and the jobs' params read from that form
(:func:`propagate_params`, :func:`lincov_params`, ...) must agree key by key
(``tests/test_scenario.py`` round-trips them); split apart, a key added on one side would
silently be dropped on the other.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from lunarnav.core import imu as _imu
from lunarnav.core import tracks as _tracks
from lunarnav.core import units as _units
from lunarnav.core.constants import DEG, HOUR, VERTICAL_MODES
from lunarnav.core.errors import check_integer, check_number, fail
from lunarnav.core.initial_knowledge import ZERO as _NO_INITIAL
from lunarnav.core.initial_knowledge import InitialKnowledge
from lunarnav.io import storage as _storage
from lunarnav.study import config as _config
from lunarnav.study import terrain_config as _terrain
from lunarnav.study.yaml_loader import load_yaml

__all__ = [
    "DEFAULT_SEED",
    "DEFAULT_EPOCH",
    "SCENARIO_DEFAULTS",
    "TRACK_KEYS",
    "SCENARIO_TRACK_KEYS",
    "INITIAL_KEYS",
    "Scenario",
    "resolve_scenario",
    "resolve_all",
    "resolved_config",
    "scenario_from_resolved",
    "job_batches",
    "track_to_config",
    "track_params",
    "noise_params",
    "propagate_params",
    "LINCOV_FREE_KEYS",
    "lincov_params",
    "initial_to_config",
    "initial_from_params",
    "lincov_track",
    "lincov_truth",
    "spec_from_params",
    "scenario_track",
    "track_from_params",
    "dumps",
    "load_config",
]

# The defaults live in the schema only (workflow/schemas/config.schema.yaml, read by
# lunarnav.study.config); these names are the library's handles on them.
_DEFAULTS = _config.defaults()
#: Master seed when the config gives none (the report number of NASA/TM-2006-214354).
DEFAULT_SEED = _DEFAULTS["seed"]
#: Scenario epoch (t = 0) when the config gives none: the paper's month of issue, UTC.
DEFAULT_EPOCH = _DEFAULTS["epoch"]
#: Defaults of the scenario keys (the paper's run).
SCENARIO_DEFAULTS = _config.scenario_defaults()

#: TrackSpec field of every track configuration key (engineering units: the key's suffix).
_TRACK_FIELDS = {
    "kind": "kind",
    "center_lat_deg": "center_lat",
    "center_lon_deg": "center_lon",
    "radius_deg": "radius",
    "duration_h": "duration",
    "direction": "direction",
    "azimuth_deg": "azimuth",
    "speed_profile": "speed_profile",
    "ramp_time_s": "ramp_time",
    "turn_duration_s": "turn_duration",
    "turn_direction": "turn_direction",
    "heading_deg": "heading",
    "height_m": "height",
    # polar-safe error frame (lunarnav.core.navigation_errors): auto | enu | grid, and the
    # distance from a pole within which `auto` picks grid
    "error_frame": "error_frame",
    "polar_frame_within_km": "polar_distance",
}
#: Track configuration keys -> (TrackSpec field, factor to SI or None), factors from
#: :mod:`lunarnav.core.units`.
TRACK_KEYS = {
    key: (field, _units.unit_of(key).factor if _units.unit_of(key) else None)
    for key, field in _TRACK_FIELDS.items()
}

#: Track keys a scenario may set directly (applied to all its tracks).
SCENARIO_TRACK_KEYS = tuple(k for k in TRACK_KEYS if k not in ("kind", "duration_h"))

#: Keys of a track's ``stops:`` mapping -> TrackSpec field (seconds; defaults from the schema).
STOP_KEYS = {
    "every_s": "stop_every",
    "at_s": "stop_times",
    "for_s": "stop_length",
    "ramp_s": "stop_ramp",
    "parks_s": "parks",
}
_STOP_DEFAULTS = _config.track_stop_defaults()

#: Optional scenario keys of the sky geometry (lunarnav.study.sky_config): ``epoch`` overrides
#: the global epoch for this scenario; ``sky: true`` writes results/sky/<scenario>/;
#: ``terrain`` overrides ``sky.terrain`` for this scenario's sky and aiding geometry
#: (:func:`lunarnav.study.sky_config.scenario_sky`; the IMU side never reads it).
SKY_SCENARIO_KEYS = ("epoch", "sky", "terrain")

#: Keys of a scenario's ``initial:`` block -> (InitialKnowledge field, factor to SI).
INITIAL_KEYS = {
    "position_m": ("position", 1.0),
    "velocity_m_s": ("velocity", 1.0),
    "level_deg": ("level", DEG),
    "heading_deg": ("heading", DEG),
}

_SCENARIO_KEYS = (
    "tracks",
    *SCENARIO_DEFAULTS,
    *SCENARIO_TRACK_KEYS,
    "stops",
    "drape",
    *SKY_SCENARIO_KEYS,
    "archive",
    "initial",
)


# ------------------------------------------------------------------------------ scenario
@dataclass(frozen=True)
class Scenario:
    """A fully resolved study scenario, SI units.

    Attributes
    ----------
    name : str
    tracks : tuple of lunarnav.core.tracks.TrackSpec
        The tracks of the scenario, in config order; ``spec.name`` is the track name
        used in file paths.
    imu : lunarnav.core.imu.ImuModel
        1-sigma error model.
    imu_label : str
        Human-readable IMU name for titles: the preset name, ``"<preset> (modified: keys)"``
        or ``"custom"``.
    histories : int
        Number of Monte Carlo histories, indices ``0 .. histories-1``.
    seed : int
        Master seed.
    duration_s : float [s]
        Navigated span; the time grid is ``0 .. duration_s`` inclusive.
    rate_hz : float [Hz]
        IMU rate.
    vertical : str
        ``"surface"`` or ``"free"``.
    histories_per_job : int
        Histories propagated per workflow job.
    epoch : str
        ISO 8601 UTC instant of t = 0, ``YYYY-MM-DDTHH:MM:SSZ``.
    archive : lunarnav.io.storage.Storage or None
        How the Monte Carlo errors are stored (the ``archive:`` mapping; None: defaults).
    initial : lunarnav.core.initial_knowledge.InitialKnowledge
        1-sigma initial navigation errors (the ``initial:`` block, SI; zero by default).
    drapes : tuple of (str, lunarnav.study.terrain_config.DrapeOption)
        The draped tracks (``drape:`` of the track or the scenario) and their option; the
        other tracks lie on the smooth sphere. Empty by default.
    imu_study : bool
        Whether the default run builds the scenario's IMU Monte Carlo products (figures,
        cube, tables, LinCov, budget, maxima, Allan, archive, REPORT:
        :func:`lunarnav.io.layout.scenario_outputs`). False: the scenario serves its sky files
        and aiding cases only (a covariance analysis reads the track alone; a case's Monte
        Carlo still builds the cube it replays). A workflow choice, not physics: it is not in
        :func:`resolved_config`, so no product changes with it.
    """

    name: str
    tracks: tuple
    imu: object
    imu_label: str
    histories: int
    seed: int
    duration_s: float
    rate_hz: float
    vertical: str
    histories_per_job: int
    epoch: str
    archive: object = None
    initial: object = _NO_INITIAL
    drapes: tuple = ()
    imu_study: bool = dataclasses.field(default=True, compare=False)  # a choice of targets: not in ==

    @property
    def storage(self):
        """The :class:`lunarnav.io.storage.Storage` of the scenario (defaults if unset)."""
        return self.archive if self.archive is not None else _storage.resolve_storage(None, "archive")

    @property
    def track_names(self) -> tuple:
        """Names of the tracks, in order."""
        return tuple(s.name for s in self.tracks)

    def track(self, name):
        """The :class:`~lunarnav.core.tracks.TrackSpec` called ``name``."""
        for spec in self.tracks:
            if spec.name == name:
                return spec
        fail(f"scenario {self.name}", f"no track {name!r} (tracks: {', '.join(self.track_names)})")

    def drape(self, name):
        """The :class:`~lunarnav.study.terrain_config.DrapeOption` of track ``name``, or None (smooth)."""
        self.track(name)
        return dict(self.drapes).get(name)

    def time_grid(self):
        """Time grid [s], (n_time,): ``0, 1/rate_hz, ..., duration_s``."""
        return _tracks.time_grid(self.duration_s, self.rate_hz)

    @property
    def n_time(self) -> int:
        """Number of samples of the time grid."""
        return int(round(self.duration_s * self.rate_hz)) + 1


# ----------------------------------------------------------------------- conversions
def _to_si(key, value, where):
    field, factor = TRACK_KEYS[key]
    if factor is None:
        if key in ("direction", "turn_direction"):
            if isinstance(value, bool) or value not in (1, -1):
                fail(f"{where}.{key}", f"must be +1 or -1, got {value!r}")
            return field, int(value)
        if not isinstance(value, str):
            fail(f"{where}.{key}", f"must be a string, got {value!r}")
        return field, value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        fail(f"{where}.{key}", f"must be a finite number, got {value!r}")
    return field, float(value) * factor


def track_to_config(spec):
    """Engineering-unit mapping of every track parameter (JSON-able).

    Parameters
    ----------
    spec : lunarnav.core.tracks.TrackSpec

    Returns
    -------
    dict
        Keys of :data:`TRACK_KEYS`; ``kind`` first.
    """
    out = {}
    for key, (field, factor) in TRACK_KEYS.items():
        value = getattr(spec, field)
        out[key] = value if factor is None else _units.engineering_value(value, factor)
    # only then: tracks without stops keep their params
    if spec.stop_every > 0.0 or spec.stop_times or spec.parks:
        out["stops"] = {
            "every_s": spec.stop_every,
            "at_s": list(spec.stop_times),
            "for_s": spec.stop_length,
            "ramp_s": spec.stop_ramp,
        }
        if spec.parks:  # only then: the shipped tracks with stops keep their params
            out["stops"]["parks_s"] = [list(p) for p in spec.parks]
    return out


def _stops_to_fields(value, where):
    """TrackSpec fields of a ``stops:`` mapping (seconds), defaults from the schema."""
    if not isinstance(value, Mapping):
        fail(f"{where}.stops", f"must be a mapping with keys {', '.join(STOP_KEYS)}, got {value!r}")
    out = {}
    for key, default in {**_STOP_DEFAULTS, **value}.items():
        if key not in STOP_KEYS:
            fail(f"{where}.stops", f"unknown key {key!r}; allowed keys: {', '.join(STOP_KEYS)}")
        if key == "at_s":
            if isinstance(default, (str, bytes)) or not isinstance(default, (list, tuple)):
                fail(f"{where}.stops.at_s", f"must be a list of times in s, got {default!r}")
            items = list(default)
            for x in items:
                if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                    fail(f"{where}.stops.at_s", f"must be a list of finite times in s, got {default!r}")
            out[STOP_KEYS[key]] = tuple(float(x) for x in items)
        elif key == "parks_s":
            what = "a list of [start_s, for_s] pairs in s"
            if isinstance(default, (str, bytes)) or not isinstance(default, (list, tuple)):
                fail(f"{where}.stops.parks_s", f"must be {what}, got {default!r}")
            for pair in default:
                if not isinstance(pair, (list, tuple)) or len(pair) != 2:
                    fail(f"{where}.stops.parks_s", f"must be {what}, got {default!r}")
                for x in pair:
                    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                        fail(f"{where}.stops.parks_s", f"must be {what} (finite), got {default!r}")
            out[STOP_KEYS[key]] = tuple((float(a), float(b)) for a, b in default)
        else:
            ok = isinstance(default, (int, float)) and not isinstance(default, bool)
            if not (ok and math.isfinite(default)):
                fail(f"{where}.stops.{key}", f"must be a finite number of s, got {default!r}")
            out[STOP_KEYS[key]] = float(default)
    return out


def _build_spec(name, preset, changes, where):
    """``tracks.preset(preset, name=name, **changes)`` with config-style error messages."""
    try:
        return dataclasses.replace(_tracks.preset(preset, **changes), name=name)
    except ValueError as exc:
        text = str(exc)
        for key, (field, _) in TRACK_KEYS.items():
            prefix = f"track.{field}:"
            if text.startswith(prefix):
                fail(f"{where}.{key}", text[len(prefix) :].strip())
        for key, field in STOP_KEYS.items():
            prefix = f"track.{field}:"
            if text.startswith(prefix):
                fail(f"{where}.stops.{key}", text[len(prefix) :].strip())
        fail(where, text)


def _track_and_drape(name, mapping, where, drape_where=None):
    """``(TrackSpec, DrapeOption or None)`` of a track mapping with an optional ``drape:`` block.

    ``drape_where`` is the block's key (default ``<where>.drape``).
    """
    if not isinstance(mapping, Mapping):
        fail(where, f"must be a mapping of track parameters, got {mapping!r}")
    mapping = dict(mapping)
    block = mapping.pop("drape", None)
    spec = _track_from_mapping(name, mapping, where)
    return spec, _terrain.drape_option(block, drape_where or f"{where}.drape")


def _track_from_mapping(name, mapping, where):
    """TrackSpec from ``{preset|kind: ..., <track keys>}``; the preset defaults to the name."""
    if not isinstance(mapping, Mapping):
        fail(where, f"must be a mapping of track parameters, got {mapping!r}")
    mapping = dict(mapping)
    base = mapping.pop("preset", None)
    kind = mapping.get("kind")
    if base is None:
        base = kind if kind is not None else name
    if base not in _tracks.PRESETS:
        fail(f"{where}.preset", f"must be one of {', '.join(_tracks.PRESETS)}, got {base!r}")
    changes = {}
    stops = mapping.pop("stops", None)
    if stops is not None:
        changes.update(_stops_to_fields(stops, where))
    for key, value in mapping.items():
        if key not in TRACK_KEYS:
            fail(where, f"unknown key {key!r}; allowed keys: preset, {', '.join(TRACK_KEYS)}, stops, drape")
        field, v = _to_si(key, value, where)
        changes[field] = v
    return _build_spec(name, base, changes, where)


def _parse_epoch(value, where="config.epoch"):
    if not isinstance(value, str):
        fail(where, f"must be an ISO 8601 UTC time such as {DEFAULT_EPOCH}, got {value!r}")
    try:
        t = _dt.datetime.fromisoformat(value.replace("Z", "+00:00"))
    except ValueError:
        fail(where, f"must be an ISO 8601 UTC time such as {DEFAULT_EPOCH}, got {value!r}")
    if t.tzinfo is None:
        t = t.replace(tzinfo=_dt.UTC)
    if t.utcoffset() != _dt.timedelta(0):
        fail(where, f"must be in UTC (suffix Z or +00:00), got {value!r}")
    return t.strftime("%Y-%m-%dT%H:%M:%SZ")


def _scenario_value(s, key, where, check):
    """``s[key]`` checked (``check_integer`` or ``check_number``) against its schema range."""
    return check(s[key], _config.schema_node("scenarios", "*", key), f"{where}.{key}")


def _imu_label(spec):
    if isinstance(spec, str):
        return spec
    base = spec.get("preset")
    keys = [k for k in spec if k != "preset"]
    if base is None:
        return "custom"
    return f"{base} (modified: {', '.join(keys)})" if keys else base


def _initial(value, where):
    """The ``initial:`` block (engineering units) as an InitialKnowledge (SI)."""
    if value is None:
        return _NO_INITIAL
    if not isinstance(value, Mapping):
        fail(where, f"must be a mapping of {', '.join(INITIAL_KEYS)}, got {value!r}")
    out = {}
    for key, v in value.items():
        if key not in INITIAL_KEYS:
            fail(where, f"unknown key {key!r}; allowed keys: {', '.join(INITIAL_KEYS)}")
        field, factor = INITIAL_KEYS[key]
        node = _config.schema_node("scenarios", "*", "initial", key)
        out[field] = check_number(v, node, f"{where}.{key}") * factor
    return InitialKnowledge(**out)


def initial_to_config(knowledge):
    """Engineering ``initial:`` mapping of an InitialKnowledge (all four keys)."""
    return {
        key: _units.engineering_value(getattr(knowledge, field), factor)
        for key, (field, factor) in INITIAL_KEYS.items()
    }


# --------------------------------------------------------------------------- resolution
def resolve_scenario(config, name):
    """Resolve scenario ``name`` of a configuration.

    Parameters
    ----------
    config : Mapping
        The whole configuration (``seed``, ``epoch``, ``tracks``, ``scenarios``).
    name : str
        Key of ``config["scenarios"]``.

    Returns
    -------
    Scenario
    """
    scenarios = config.get("scenarios") or {}
    if name not in scenarios:
        fail("config.scenarios", f"no scenario {name!r} (defined: {', '.join(scenarios) or 'none'})")
    where = f"config.scenarios.{name}"
    _config.check_name(name, "config.scenarios")
    if name.casefold() in _config.RESERVED_NAMES:
        fail(
            "config.scenarios",
            f"scenario name {name!r} is reserved (it names a file or folder of results/); "
            f"reserved: {', '.join(sorted(_config.RESERVED_NAMES))}",
        )
    entry = scenarios[name]
    if not isinstance(entry, Mapping):
        fail(where, f"must be a mapping of scenario keys, got {entry!r}")
    for key in entry:
        if key not in _SCENARIO_KEYS:
            fail(where, f"unknown key {key!r}; allowed keys: {', '.join(_SCENARIO_KEYS)}")
    seed = check_integer(config.get("seed", DEFAULT_SEED), _config.schema_node("seed"), "config.seed")
    if "epoch" in entry:
        epoch = _parse_epoch(entry["epoch"], f"{where}.epoch")
    else:
        epoch = _parse_epoch(config.get("epoch", DEFAULT_EPOCH))
    for flag in ("sky", "imu_study"):
        if flag in entry and not isinstance(entry[flag], bool):
            fail(f"{where}.{flag}", f"must be true or false, got {entry[flag]!r}")
    s = {**SCENARIO_DEFAULTS, **entry}

    histories = _scenario_value(s, "histories", where, check_integer)
    per_job = _scenario_value(s, "histories_per_job", where, check_integer)
    rate_hz = _scenario_value(s, "rate_hz", where, check_number)
    duration_s = _scenario_value(s, "duration_h", where, check_number) * HOUR
    steps = duration_s * rate_hz
    if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        fail(
            f"{where}.duration_h",
            f"must be a whole number of IMU intervals (duration_h * 3600 * "
            f"rate_hz an integer), got {s['duration_h']!r} h at {rate_hz:g} Hz",
        )
    vertical = s["vertical"]
    if vertical not in VERTICAL_MODES:
        fail(f"{where}.vertical", f"must be one of {', '.join(VERTICAL_MODES)}, got {vertical!r}")
    try:
        model = _imu.resolve_imu(s["imu"])
    except ValueError as exc:
        text = str(exc)  # "imu: ..." or "imu.<key>: ..." from lunarnav.core.imu
        if text.startswith(("imu:", "imu.")):
            raise ValueError(f"{where}.{text}") from None
        fail(f"{where}.imu", text)

    # tracks: names (presets or config.tracks entries) or an inline mapping name -> parameters
    scenario_changes = {}
    for key in (*SCENARIO_TRACK_KEYS, "stops", "drape"):
        if key in entry:
            scenario_changes[key] = entry[key]
    user_tracks = config.get("tracks") or {}
    if not isinstance(user_tracks, Mapping):
        fail("config.tracks", f"must be a mapping of track names to parameters, got {user_tracks!r}")
    listed = s["tracks"]
    if isinstance(listed, Mapping):
        items = [
            (_config.check_name(k, f"{where}.tracks"), dict(v or {}), f"{where}.tracks.{k}")
            for k, v in listed.items()
        ]
    elif isinstance(listed, (list, tuple)) and listed:
        items = []
        for i, tname in enumerate(listed):
            _config.check_name(tname, f"{where}.tracks[{i}]")
            if tname in user_tracks:
                items.append((tname, dict(user_tracks[tname] or {}), f"config.tracks.{tname}"))
            elif tname in _tracks.PRESETS:
                items.append((tname, {}, f"{where}.tracks[{i}]"))
            else:
                known = sorted(set(_tracks.PRESETS) | set(user_tracks))
                fail(f"{where}.tracks[{i}]", f"unknown track {tname!r}; known: {', '.join(known)}")
    else:
        fail(f"{where}.tracks", f"must be a non-empty list of track names, got {listed!r}")
    names = [n for n, _, _ in items]
    if len(set(names)) != len(names):
        fail(f"{where}.tracks", f"must not repeat a track, got {names!r}")
    specs, drapes = [], []
    for tname, mapping, twhere in items:
        track_where = where if scenario_changes else twhere
        drape_where = f"{where if 'drape' in scenario_changes else twhere}.drape"
        spec, drape = _track_and_drape(tname, {**mapping, **scenario_changes}, track_where, drape_where)
        if drape is not None:
            drapes.append((tname, drape))
        if duration_s > spec.duration * (1 + 1e-12):
            fail(
                f"{where}.duration_h",
                f"must be <= {spec.duration / HOUR:g} h, the duration of track "
                f"{tname!r} (set its duration_h under tracks: to lengthen it), got {s['duration_h']!r}",
            )
        specs.append(spec)
    return Scenario(
        name=name,
        tracks=tuple(specs),
        imu=model,
        imu_label=_imu_label(s["imu"]),
        histories=histories,
        seed=seed,
        duration_s=duration_s,
        rate_hz=rate_hz,
        vertical=vertical,
        histories_per_job=per_job,
        epoch=epoch,
        archive=_storage.resolve_storage(entry.get("archive"), f"{where}.archive", rate_hz, duration_s),
        initial=_initial(entry.get("initial"), f"{where}.initial"),
        drapes=tuple(drapes),
        imu_study=s["imu_study"],
    )


def resolve_all(config):
    """All scenarios of a configuration: ``{name: Scenario}`` in config order."""
    scenarios = config.get("scenarios")
    if not isinstance(scenarios, Mapping) or not scenarios:
        fail("config.scenarios", "must be a non-empty mapping of scenario names to scenarios")
    return {name: resolve_scenario(config, name) for name in scenarios}


def resolved_config(scenario, tracks=None):
    """Fully explicit, JSON-able engineering-unit description of a scenario.

    Parameters
    ----------
    scenario : Scenario
    tracks : sequence of str or None
        Restrict ``tracks`` to these (e.g. the one track of a cube, so that adding a
        track to a scenario does not touch the other tracks' cubes). Default: all.

    Returns
    -------
    dict
        ``name, seed, epoch, duration_h, rate_hz, vertical, histories,
        histories_per_job, imu_label, imu`` (all 14 engineering keys of
        :data:`lunarnav.core.imu.ENGINEERING_KEYS`) and ``tracks`` (name -> every key of
        :data:`TRACK_KEYS`), and ``initial`` (:data:`INITIAL_KEYS`) only when the scenario's
        initial knowledge is not zero, so that the paper's known start leaves every job's
        params (and every product) as they were. ``scenario_from_resolved(resolved_config(s))
        == s``.
    """
    out = {
        "name": scenario.name,
        "seed": scenario.seed,
        "epoch": scenario.epoch,
        "duration_h": _units.engineering_value(scenario.duration_s, HOUR),
        "rate_hz": scenario.rate_hz,
        "vertical": scenario.vertical,
        "histories": scenario.histories,
        "histories_per_job": scenario.histories_per_job,
        "imu_label": scenario.imu_label,
        "imu": scenario.imu.to_config(),
        "archive": scenario.storage.to_config(),
        "tracks": {
            spec.name: _track_config(scenario, spec.name)
            for spec in scenario.tracks
            if tracks is None or spec.name in tracks
        },
    }
    if not scenario.initial.is_zero:
        out["initial"] = initial_to_config(scenario.initial)
    return out


def scenario_from_resolved(resolved):
    """Inverse of :func:`resolved_config`.

    Parameters
    ----------
    resolved : Mapping
        As returned by :func:`resolved_config` (or its JSON round trip).

    Returns
    -------
    Scenario
    """
    r = dict(resolved)
    config = {
        "seed": r["seed"],
        "epoch": r["epoch"],
        "scenarios": {
            r["name"]: {
                "tracks": {name: dict(t) for name, t in r["tracks"].items()},
                "histories": r["histories"],
                "imu": dict(r["imu"]),
                "duration_h": r["duration_h"],
                "rate_hz": r["rate_hz"],
                "vertical": r["vertical"],
                "histories_per_job": r["histories_per_job"],
                **({"archive": dict(r["archive"])} if "archive" in r else {}),
                **({"initial": dict(r["initial"])} if "initial" in r else {}),
            }
        },
    }
    sc = resolve_scenario(config, r["name"])
    return dataclasses.replace(sc, imu_label=r.get("imu_label", sc.imu_label))


def job_batches(scenario):
    """History ranges of the propagation jobs.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    list of (first, stop)
        Half-open ranges ``first .. stop-1`` of ``histories_per_job`` histories (the last
        one may be shorter) covering ``0 .. histories-1``.
    """
    n, k = scenario.histories, scenario.histories_per_job
    return [(first, min(first + k, n)) for first in range(0, n, k)]


# --------------------------------------------------------------------- per-stage params
def _track_config(scenario, track):
    """:func:`track_to_config` of a scenario's track, with its ``drape`` block only when draped
    (so that a smooth track's params, and every product recording them, are as before the key)."""
    out = track_to_config(scenario.track(track))
    drape = scenario.drape(track)
    if drape is not None:
        out["drape"] = drape.to_config()
    return out


def track_params(scenario, track):
    """What the truth file of one track depends on (JSON-able): track, grid, epoch."""
    return {
        "track_name": track,
        "track": _track_config(scenario, track),
        "duration_h": _units.engineering_value(scenario.duration_s, HOUR),
        "rate_hz": scenario.rate_hz,
        "epoch": scenario.epoch,
    }


def noise_params(scenario):
    """What the sampled per-history error parameters depend on (JSON-able)."""
    return {
        "seed": scenario.seed,
        "histories": scenario.histories,
        "imu": scenario.imu.to_config(),
        "imu_label": scenario.imu_label,
    }


def propagate_params(scenario, track):
    """What one propagation batch depends on (JSON-able); not ``histories`` nor the batch size.

    A batch's content depends only on its history indices (in the file name), the
    track, the grid, the IMU model, the seed and the vertical mode, so adding
    histories to a scenario reruns only the new batches.
    """
    out = {
        **track_params(scenario, track),
        "seed": scenario.seed,
        "imu": scenario.imu.to_config(),
        "vertical": scenario.vertical,
        "archive": scenario.storage.to_config(),
    }
    if not scenario.initial.is_zero:  # absent when zero: today's params, no rerun
        out["initial"] = initial_to_config(scenario.initial)
    return out


def maxima_params(scenario, histories):
    """What rule ``maxima`` depends on (JSON-able): per-track propagation params, set size.

    Parameters
    ----------
    scenario : Scenario
    histories : int
        Histories per track (config ``maxima_histories``).
    """
    return {
        "tracks": {
            t: {k: v for k, v in propagate_params(scenario, t).items() if k != "archive"}
            for t in scenario.track_names
        },
        "set_size": scenario.histories,
        "histories": int(histories),
        "duration_s": scenario.duration_s,
    }


#: Keys of :func:`resolved_config` that the LinCov does not depend on (the Monte Carlo's).
LINCOV_FREE_KEYS = ("seed", "histories", "histories_per_job", "archive")


def lincov_params(scenario, tracks=None):
    """What the LinCov (and the error budget) of a scenario depends on (JSON-able).

    :func:`resolved_config` without :data:`LINCOV_FREE_KEYS`: adding histories or
    changing the seed reruns no LinCov.

    Parameters
    ----------
    scenario : Scenario
    tracks : sequence of str or None
        Restrict ``tracks`` to these (default: all).

    Returns
    -------
    dict
    """
    resolved = resolved_config(scenario, tracks=tracks)
    return {k: v for k, v in resolved.items() if k not in LINCOV_FREE_KEYS}


def lincov_track(params, track):
    """``(TrackSpec, t)`` of one track from :func:`lincov_params` (or :func:`resolved_config`) output."""
    return spec_from_params(
        {
            "track_name": track,
            "track": params["tracks"][track],
            "duration_h": params["duration_h"],
            "rate_hz": params["rate_hz"],
        }
    )


def initial_from_params(params):
    """The InitialKnowledge (SI) of :func:`propagate_params` / :func:`lincov_params` output
    (zero when they carry no ``initial``)."""
    return _initial(params.get("initial"), "params.initial")


def _spec_drape_t(params):
    name = params["track_name"]
    spec, drape = _track_and_drape(name, dict(params["track"]), f"params.track.{name}")
    t = _tracks.time_grid(float(params["duration_h"]) * HOUR, float(params["rate_hz"]))
    return spec, drape, t


def spec_from_params(params):
    """``(TrackSpec, t)`` from :func:`track_params` / :func:`propagate_params` output.

    The horizontal path and timing only: the truth of a draped track is
    :func:`track_from_params`.
    """
    spec, _, t = _spec_drape_t(params)
    return spec, t


def track_from_params(params):
    """The :class:`~lunarnav.core.tracks.Track` of :func:`track_params` / :func:`propagate_params`
    output, draped if its track carries a ``drape`` block
    (:func:`lunarnav.study.terrain_config.build_track`)."""
    spec, drape, t = _spec_drape_t(params)
    return _terrain.build_track(spec, t, drape)


def lincov_truth(params, track):
    """The :class:`~lunarnav.core.tracks.Track` of one track of :func:`lincov_params` output
    (draped if configured)."""
    return track_from_params(
        {
            "track_name": track,
            "track": params["tracks"][track],
            "duration_h": params["duration_h"],
            "rate_hz": params["rate_hz"],
        }
    )


def scenario_track(scenario, name, t=None):
    """The :class:`~lunarnav.core.tracks.Track` of a scenario's track ``name`` on ``t``
    (default the scenario's time grid), draped if configured
    (:func:`lunarnav.study.terrain_config.build_track`)."""
    return _terrain.build_track(
        scenario.track(name), scenario.time_grid() if t is None else t, scenario.drape(name)
    )


def dumps(resolved):
    """Canonical JSON text of a resolved configuration (sorted keys)."""
    return json.dumps(resolved, sort_keys=True, separators=(", ", ": "))


def load_config(path):
    """Read a YAML configuration file into a dict (:func:`lunarnav.study.yaml_loader.load_yaml`:
    duplicate keys and runaway nesting refused in one line)."""
    return load_yaml(Path(path)) or {}

"""Parameter sweeps: a grid of "what if" variations of a scenario, one job per point.

Configuration (``config/config.yaml``, section ``sweeps``)
---------------------------------------------------------
::

    sweeps:
      imu-grades:                         # NAME: letters, digits, '-', '_', '.'
        base: paper                       # a scenario of `scenarios:`
        method: lincov                    # lincov | montecarlo
        grid:                             # the cross product of these lists
          imu.gyro_bias_deg_per_h: [0.001, 0.01, 0.1, 1]
          imu.accel_bias_mg: [0.006, 0.06, 0.6]
      speed-profiles:
        base: paper
        method: montecarlo
        tracks: [straight]                # optional: the tracks of every point (default: the base's)
        fixed: {histories: 100}           # optional: values set on every point, not swept
        grid:
          speed_profile: [constant, half-sine, trapezoid]

A parameter (``PARAM``) is any scenario key but ``tracks`` (:func:`allowed_parameters`:
``imu`` (a preset name), ``histories``, ``duration_h``, ``rate_hz``, ``vertical``,
``histories_per_job`` and the scenario-level track keys such as ``speed_profile``,
``ramp_time_s``, ``radius_deg``), or an IMU engineering parameter ``imu.<key>`` (a key of
:data:`lunarnav.core.imu.ENGINEERING_KEYS`, e.g. ``imu.gyro_bias_deg_per_h``, ``imu.accel_bias_mg``).

A point's scenario is the base scenario's entry, then ``tracks``, then ``fixed``, then the
point's values. ``imu`` (a preset name) replaces the base's IMU entirely; ``imu.<key>``
values then override single parameters of it (of the base's IMU when ``imu`` is not set).
Everything is resolved by :func:`lunarnav.study.scenario.resolve_scenario`, so a point obeys the
same rules and gives the same one-line errors as a scenario, with the key renamed to where
the value came from: ``config.sweeps.NAME.grid.PARAM: ...`` (or ``.fixed.PARAM``).

Points and their paths
----------------------
The points are the cross product of the grid lists, the first list outermost, in config
order; a point's path (the Snakemake wildcard ``{point}``) and its canonical values are
those of :mod:`lunarnav.study.sweeps_paths` (re-exported here).

Results
-------
:mod:`lunarnav.study.sweep_points` computes them (this module defines the sweeps, their
points and each point's scenario): its ``compute_point`` runs one point: LinCov
(:func:`lunarnav.core.lincov.covariance`) or the Monte Carlo
(:func:`lunarnav.core.strapdown.propagate`, histories ``0 .. histories-1`` of the master
seed) on each track; :mod:`lunarnav.study.sweeps_summary`'s ``lincov_stats`` /
``montecarlo_stats`` reduce one track to the summary quantities and ``summary_rows`` gives one
row per point and track.

This module computes nothing (no engine runs here, no snakemake or matplotlib): the
workflow's definition of the sweeps and a summary job's code (its imports) are apart
from the engines a point runs.
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Mapping
from dataclasses import dataclass

from lunarnav.core import imu as _imu
from lunarnav.core.errors import fail
from lunarnav.io.sweep_columns import MONTECARLO_COLUMNS, STAT_COLUMNS, param_label
from lunarnav.study import aiding_config as _acfg
from lunarnav.study import config as _config
from lunarnav.study import scenario as _scen
from lunarnav.study.sweeps_paths import (
    METHODS,
    PARAM_SEP,
    POINT_REGEX,
    format_value,
    parse_point_path,
    parse_value,
    point_path,
)

__all__ = [
    "METHODS",
    "PARAM_SEP",
    "POINT_REGEX",
    "STAT_COLUMNS",
    "MONTECARLO_COLUMNS",
    "Sweep",
    "allowed_parameters",
    "param_label",
    "format_value",
    "parse_value",
    "point_path",
    "parse_point_path",
    "point_from_path",
    "point_file",
    "point_files",
    "output_files",
    "expand_grid",
    "resolve_sweep",
    "resolve_sweeps",
    "point_scenario",
    "point_params",
    "scenario_from_point_params",
]


# ------------------------------------------------------------------------ parameters
def allowed_parameters():
    """Names a sweep may vary (grid keys) or fix (``fixed`` keys), in a stable order.

    Returns
    -------
    tuple of str
        Scenario keys but ``tracks`` (see :data:`lunarnav.study.scenario.SCENARIO_DEFAULTS`,
        :data:`lunarnav.study.scenario.SCENARIO_TRACK_KEYS`), then ``imu.<key>`` for every key
        of :data:`lunarnav.core.imu.ENGINEERING_KEYS`.
    """
    return (
        *_scen.SCENARIO_DEFAULTS,
        *_scen.SCENARIO_TRACK_KEYS,
        *(f"imu.{k}" for k in _imu.ENGINEERING_KEYS),
    )


# ------------------------------------------------------------------------------ sweeps
@dataclass(frozen=True)
class Sweep:
    """A checked sweep definition and its points.

    Attributes
    ----------
    name : str
    base : str
        Base scenario name.
    method : str
        ``"lincov"``, ``"montecarlo"`` or ``"aiding"`` (the aided filter's covariance
        analysis of ``aiding["architecture"]`` in aiding case ``aiding["case"]``; grid
        parameters also ``aiding.<key>`` of :func:`lunarnav.study.aiding_config.parameters`).
    grid : tuple of (str, tuple)
        ``(PARAM, values)`` in config order.
    tracks : tuple of str or None
        Track names of every point (None: the base scenario's).
    fixed : dict
        ``{PARAM: value}`` applied to every point before its own values.
    points : tuple of dict
        The cross product, first grid parameter outermost.
    paths : tuple of str
        :func:`point_path` of each point (unique).
    """

    name: str
    base: str
    method: str
    grid: tuple
    tracks: tuple | None
    fixed: dict
    points: tuple
    paths: tuple
    aiding: dict | None = None

    @property
    def params(self):
        """Grid parameter names, in order."""
        return tuple(p for p, _ in self.grid)

    @property
    def size(self):
        """Number of points (the product of the grid list lengths)."""
        return len(self.points)

    def point(self, path):
        """The point of a path (see :func:`point_from_path`)."""
        return point_from_path(self, path)

    def definition(self):
        """JSON-able definition: ``name, base, method, grid, tracks, fixed, paths``.

        What the summary of the sweep depends on (the workflow's ``sweep_summary`` params).
        """
        return {
            "name": self.name,
            "base": self.base,
            "method": self.method,
            "grid": [[param, list(values)] for param, values in self.grid],
            "tracks": list(self.tracks) if self.tracks is not None else None,
            "fixed": dict(self.fixed),
            "paths": list(self.paths),
        }


def expand_grid(grid):
    """Cross product of a grid.

    Parameters
    ----------
    grid : Mapping[str, sequence] or sequence of (str, sequence)
        Parameter -> values, in order.

    Returns
    -------
    list of dict
        One ordered ``{PARAM: value}`` per point; the first parameter varies slowest.
    """
    items = list(grid.items()) if isinstance(grid, Mapping) else list(grid)
    names = [p for p, _ in items]
    return [dict(zip(names, combo)) for combo in itertools.product(*(list(v) for _, v in items))]


def point_from_path(sweep, path):
    """The point (exact grid values) whose path is ``path``.

    Raises
    ------
    ValueError
        ``config.sweeps.NAME: no point 'path' ...`` if the path is not one of the sweep's.
    """
    for p, point in zip(sweep.paths, sweep.points):
        if p == path:
            return dict(point)
    parse_point_path(path)  # a malformed path gets the format message
    fail(
        f"config.sweeps.{sweep.name}",
        f"no point {path!r} in the grid ({sweep.size} points, parameters: {', '.join(sweep.params)})",
    )


def point_file(sweep, path):
    """Workflow file of a point: ``results/sweeps/{sweep}/points/{path}.nc``."""
    return f"results/sweeps/{sweep.name}/points/{path}.nc"


def point_files(sweep):
    """Workflow files of all points of a sweep, in grid order."""
    return [point_file(sweep, path) for path in sweep.paths]


def output_files(sweeps):
    """Final workflow outputs of the sweeps: ``results/sweeps/{name}/summary.{nc,csv,png}``.

    Parameters
    ----------
    sweeps : Mapping[str, Sweep]
        :func:`resolve_sweeps` output.
    """
    return [f"results/sweeps/{name}/summary.{ext}" for name in sweeps for ext in ("nc", "csv", "png")]


def _check_param(param, where, method=None):
    if method == "aiding" and isinstance(param, str) and param.startswith("aiding."):
        if not _acfg.is_parameter(param[len("aiding.") :]):
            fail(
                where,
                f"unknown aiding parameter; allowed: {', '.join('aiding.' + p for p in _acfg.parameters())}",
            )
        return
    allowed = allowed_parameters()
    if not isinstance(param, str) or param not in allowed:
        extra = " (and aiding.<key> for method aiding)" if method != "aiding" else ", aiding.<key>"
        fail(where, f"unknown parameter; allowed: {', '.join(allowed)}{extra}")


def _check_value(value, where):
    try:
        return format_value(value)
    except ValueError as exc:
        fail(where, str(exc))


def resolve_sweep(config, name):
    """Check sweep ``name`` of a configuration and expand its grid.

    Every point is also resolved (:func:`point_scenario`), so a bad value fails here,
    before any job, with a one-line ``ValueError``.

    Parameters
    ----------
    config : Mapping
        The whole configuration.
    name : str
        Key of ``config["sweeps"]``.

    Returns
    -------
    Sweep
    """
    sweeps = config.get("sweeps") or {}
    if not isinstance(sweeps, Mapping):
        fail("config.sweeps", f"must be a mapping of sweep names to sweep definitions, got {sweeps!r}")
    if name not in sweeps:
        fail("config.sweeps", f"no sweep {name!r} (defined: {', '.join(sweeps) or 'none'})")
    where = f"config.sweeps.{name}"
    _config.check_name(name, "config.sweeps")  # the schema's one name pattern
    entry = sweeps[name]
    if not isinstance(entry, Mapping):
        fail(where, f"must be a mapping with keys base, method, grid (and tracks, fixed), got {entry!r}")
    keys = ("base", "method", "grid", "tracks", "fixed", "aiding")
    for key in entry:
        if key not in keys:
            fail(where, f"unknown key {key!r}; allowed keys: {', '.join(keys)}")
    for key in ("base", "method", "grid"):
        if key not in entry:
            fail(where, f"missing required key {key!r}")
    scenarios = config.get("scenarios") or {}
    base = entry["base"]
    if not isinstance(base, str) or base not in scenarios:
        fail(
            f"{where}.base", f"must be one of the scenarios ({', '.join(scenarios) or 'none'}), got {base!r}"
        )
    method = entry["method"]
    if method not in METHODS:
        fail(f"{where}.method", f"must be one of {', '.join(METHODS)}, got {method!r}")

    aid = entry.get("aiding")
    if method == "aiding":
        cases = (config.get("aiding") or {}).get("cases") or {}
        if not isinstance(aid, Mapping) or set(aid) != {"case", "architecture"}:
            fail(
                f"{where}.aiding",
                f"must be a mapping with keys case and architecture for method aiding, got {aid!r}",
            )
        if aid["case"] not in cases:
            fail(
                f"{where}.aiding.case",
                f"must be one of the aiding cases ({', '.join(cases) or 'none'}), got {aid['case']!r}",
            )
        if cases[aid["case"]].get("scenario") != base:
            fail(f"{where}.base", f"must be the scenario of aiding case {aid['case']!r}, got {base!r}")
        if not _acfg.is_filter_architecture(aid["architecture"]):
            fail(
                f"{where}.aiding.architecture",
                f"must be one of {', '.join(_acfg.filter_architectures())} or imu+ rover sensors "
                f"(lunarnav.aiding.trades.trades.parse_architecture), got {aid['architecture']!r}",
            )
    elif aid is not None:
        fail(f"{where}.aiding", "is only allowed with method aiding")
    tracks = entry.get("tracks")
    if tracks is not None:
        if (
            not isinstance(tracks, (list, tuple))
            or not tracks
            or not all(isinstance(t, str) for t in tracks)
            or len(set(tracks)) != len(tracks)
        ):
            fail(f"{where}.tracks", f"must be a non-empty list of distinct track names, got {tracks!r}")
        tracks = tuple(tracks)

    fixed = entry.get("fixed") or {}
    if not isinstance(fixed, Mapping):
        fail(f"{where}.fixed", f"must be a mapping of parameter names to values, got {fixed!r}")
    for param, value in fixed.items():
        _check_param(param, f"{where}.fixed.{param}", method)
        _check_value(value, f"{where}.fixed.{param}")

    for param in fixed:
        if param in _IRRELEVANT[method]:
            fail(f"{where}.fixed.{param}", f"has no effect on a {method} sweep (it does not depend on it)")
    grid = entry["grid"]
    if not isinstance(grid, Mapping) or not grid:
        fail(
            f"{where}.grid",
            f"must be a non-empty mapping of parameter names to lists of values, got {grid!r}",
        )
    items = []
    for param, values in grid.items():
        pwhere = f"{where}.grid.{param}"
        _check_param(param, pwhere, method)
        if param in fixed:
            fail(pwhere, "must not also be in fixed")
        if param in _IRRELEVANT[method]:
            fail(pwhere, f"has no effect on a {method} sweep (it does not depend on it)")
        if not isinstance(values, (list, tuple)) or not values:
            fail(pwhere, f"must be a non-empty list of values, got {values!r}")
        seen = {}
        for v in values:
            text = _check_value(v, pwhere)
            if text in seen:
                fail(
                    pwhere,
                    f"values must be distinct, got {seen[text]!r} and {v!r} (both "
                    f"'{param_label(param)}{PARAM_SEP}{text}')",
                )
            seen[text] = v
        items.append((param, tuple(values)))

    points = tuple(expand_grid(items))
    sweep = Sweep(
        name=name,
        base=base,
        method=method,
        grid=tuple(items),
        tracks=tracks,
        fixed=dict(fixed),
        points=points,
        paths=tuple(point_path(p) for p in points),
        aiding=dict(aid) if method == "aiding" else None,
    )
    for point in points:  # every point must resolve (one-line error before any job)
        point_scenario(config, sweep, point)
        if method == "aiding":
            _aiding_params(config, sweep, point)
    return sweep


def resolve_sweeps(config):
    """All sweeps of a configuration: ``{name: Sweep}`` in config order (``{}`` if none)."""
    sweeps = config.get("sweeps") or {}
    if not isinstance(sweeps, Mapping):
        fail("config.sweeps", f"must be a mapping of sweep names to sweep definitions, got {sweeps!r}")
    return {name: resolve_sweep(config, name) for name in sweeps}


# ------------------------------------------------------------------ point -> scenario
def _point_entry(config, sweep, point):
    """The base scenario entry with the sweep's tracks, fixed values and the point applied."""
    base = copy.deepcopy(dict(config["scenarios"][sweep.base]))
    if sweep.tracks is not None:
        listed = base.get("tracks")
        if isinstance(listed, Mapping):
            missing = [t for t in sweep.tracks if t not in listed]
            if missing:
                fail(
                    f"config.sweeps.{sweep.name}.tracks",
                    f"track {missing[0]!r} is not a track of scenario {sweep.base!r} ({', '.join(listed)})",
                )
            base["tracks"] = {t: listed[t] for t in sweep.tracks}
        else:
            base["tracks"] = list(sweep.tracks)
    values = {**sweep.fixed, **point}
    if "imu" in values:
        base["imu"] = values["imu"]
    overrides = {p[4:]: v for p, v in values.items() if p.startswith("imu.")}
    if overrides:
        spec = base.get("imu", _scen.SCENARIO_DEFAULTS["imu"])
        spec = {"preset": spec} if isinstance(spec, str) else dict(spec)
        spec.update(overrides)
        base["imu"] = spec
    for p, v in values.items():
        if p != "imu" and not p.startswith(("imu.", "aiding.")):
            base[p] = v
    return base


def _aiding_params(config, sweep, point):
    """The aiding case params of one point of an ``aiding`` sweep (the point's scenario and
    ``aiding.<key>`` values applied)."""
    values = {**sweep.fixed, **point}
    over = {p[len("aiding.") :]: v for p, v in values.items() if p.startswith("aiding.")}
    cfg = copy.deepcopy(dict(config))
    cfg["scenarios"] = {**cfg["scenarios"], sweep.base: _point_entry(config, sweep, point)}
    where = f"config.sweeps.{sweep.name}"
    try:
        return _acfg.case_with(cfg, sweep.aiding["case"], over)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc} (point {point_path(point)})") from None


def _origin(sweep, point, key):
    """Where a failed scenario key came from: ``"grid.P"``, ``"fixed.P"``, ``"tracks..."`` or None."""
    if key.startswith("tracks") and sweep.tracks is not None:
        return key
    cands = [key]
    if key.startswith("imu"):
        cands.append("imu")
    cands.append(key.split(".", 1)[0].split("[", 1)[0])
    for c in cands:
        if c in point:
            return f"grid.{c}"
        if c in sweep.fixed:
            return f"fixed.{c}"
    return None


def point_scenario(config, sweep, point):
    """The resolved scenario of one point.

    Parameters
    ----------
    config : Mapping
        The whole configuration.
    sweep : Sweep
    point : Mapping
        ``{PARAM: value}`` (one of ``sweep.points``).

    Returns
    -------
    lunarnav.study.scenario.Scenario
        Named after the base scenario.

    Raises
    ------
    ValueError
        One line, ``config.sweeps.NAME.grid.PARAM: <what is wrong> (point <path>)`` when
        the point's own value is at fault, else the scenario's message.
    """
    entry = _point_entry(config, sweep, point)
    derived = {k: v for k, v in config.items() if k not in ("scenarios", "sweeps")}
    derived["scenarios"] = {sweep.base: entry}
    try:
        return _scen.resolve_scenario(derived, sweep.base)
    except ValueError as exc:
        text = str(exc)
        prefix = f"config.scenarios.{sweep.base}."
        if text.startswith(prefix):
            key, _, msg = text[len(prefix) :].partition(":")
            origin = _origin(sweep, point, key.strip())
            if origin is not None:
                raise ValueError(
                    f"config.sweeps.{sweep.name}.{origin}:{msg} (point {point_path(point)})"
                ) from None
        raise ValueError(f"{text} (sweep {sweep.name}, point {point_path(point)})") from None


#: Scenario fields a method does not depend on (left out of its point params).
_IRRELEVANT = {
    "lincov": _scen.LINCOV_FREE_KEYS,
    "montecarlo": ("histories_per_job",),
    "aiding": _scen.LINCOV_FREE_KEYS,
}


def point_params(config, sweep, point):
    """What one point's job depends on (JSON-able): the workflow passes it as ``params``.

    Parameters
    ----------
    config : Mapping
    sweep : Sweep
    point : Mapping

    Returns
    -------
    dict
        ``sweep, method, point`` (the path), ``values`` (``{PARAM: value}``) and
        ``scenario``: :func:`lunarnav.study.scenario.resolved_config` of the point's scenario
        without the fields the method ignores (LinCov: ``seed``, ``histories``,
        ``histories_per_job``; Monte Carlo: ``histories_per_job``). It does not depend
        on the other points of the grid.
    """
    sc = point_scenario(config, sweep, point)
    resolved = _scen.resolved_config(sc)
    for key in _IRRELEVANT[sweep.method]:
        resolved.pop(key, None)
    out = {
        "sweep": sweep.name,
        "method": sweep.method,
        "point": point_path(point),
        "values": {p: v for p, v in point.items()},
        "scenario": resolved,
    }
    if sweep.method == "aiding":
        out["aiding"] = _aiding_params(config, sweep, point)
        out["architecture"] = sweep.aiding["architecture"]
        out["scenario"] = out["aiding"]["scenario"]  # the case's tracks (moved/shortened as the case says)
    return out


def scenario_from_point_params(params):
    """The :class:`lunarnav.study.scenario.Scenario` of :func:`point_params` output."""
    r = dict(params["scenario"])
    r.setdefault("seed", _scen.DEFAULT_SEED)
    r.setdefault("histories", 1)
    r.setdefault("histories_per_job", _scen.SCENARIO_DEFAULTS["histories_per_job"])
    return _scen.scenario_from_resolved(r)

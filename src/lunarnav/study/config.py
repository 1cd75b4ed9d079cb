"""The study configuration's schema, its defaults and its one-line check (an edge module).

``workflow/schemas/config.schema.yaml`` is the one home of every configuration default,
unit and allowed range: this module reads it once (:func:`load_schema`) and gives

* the defaults (:func:`defaults`, :func:`scenario_defaults`, :func:`limits_defaults`,
  :func:`sky_defaults`, :func:`sky_source_defaults`, :func:`aiding_defaults`), which
  :mod:`lunarnav.study.scenario`, :mod:`lunarnav.study.sky_config`, :mod:`lunarnav.study.aiding_config`
  and the workflow use instead of repeating them, and the allowed ranges
  (:func:`schema_node`, and :func:`lunarnav.core.errors.number_range` /
  :func:`lunarnav.core.errors.check_number`, re-exported here) those modules check against;
* :func:`check_config`: the whole raw configuration checked before anything is resolved,
  with one line naming the key for every problem the schema finds (all at once, an unknown
  key with the nearest allowed one: "unknown key 'histores'; did you mean 'histories'?")
  -- first the structure
  (:func:`check_structure`: mapping keys are strings, numbers are finite, the nesting depth
  and the number of values are bounded, so a YAML alias bomb or a deeply nested file is
  refused at once), then the JSON schema, then the names that become paths
  (:func:`check_names`);
* :func:`numeric_sweep_values`: sweep grid values such as ``1e-3``, which YAML 1.1 (and so
  Snakemake) reads as strings, turned into numbers;
* :func:`catalogue_markdown`: ``config/README.md``, every key with its unit, default and
  allowed range, generated from the schema.

Messages have the form ``config.scenarios.paper.histories: must be an integer in
[1, 1000000] -- <reason>, got 0``.

The schema is read from the checkout (``<repository>/workflow/schemas``) when the library
runs from it (``PYTHONPATH=src``, as the workflow does, or an editable install), else from
the copy ``pip install .`` puts under ``<prefix>/share/lunarnav``.
"""

from __future__ import annotations

import copy
import difflib
import math
import re
import sys
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path

import jsonschema
import yaml

from lunarnav.core.errors import ConfigError, check_number, fail, number_range
from lunarnav.core.imu import PRESETS
from lunarnav.core.units import unit_of
from lunarnav.study.yaml_loader import load_yaml

__all__ = [
    "MAX_DEPTH",
    "MAX_NODES",
    "RESERVED_NAMES",
    "SCHEMA_PATH",
    "catalogue_markdown",
    "check_config",
    "check_name",
    "check_names",
    "check_number",
    "check_structure",
    "schema_problems",
    "unknown_key_message",
    "aiding_defaults",
    "defaults",
    "limits_defaults",
    "load_schema",
    "number_range",
    "numeric_sweep_values",
    "scenario_defaults",
    "schema_node",
    "sky_defaults",
    "sky_source_defaults",
]


def _schema_path():
    """The schema of the checkout this module belongs to, else the installed copy.

    ``pip install .`` installs ``workflow/schemas/config.schema.yaml`` as
    ``<prefix>/share/lunarnav/config.schema.yaml`` (``tool.setuptools.data-files``).
    """
    checkout = Path(__file__).resolve().parents[3] / "workflow" / "schemas" / "config.schema.yaml"
    installed = Path(sys.prefix) / "share" / "lunarnav" / "config.schema.yaml"
    return checkout if checkout.is_file() or not installed.is_file() else installed


#: The configuration schema: the checkout's, or the copy installed with the package.
SCHEMA_PATH = _schema_path()

#: Names that are not scenario names: the files and stage folders directly under results/
#: (compared case-insensitively, so that the study also runs on case-insensitive disks).
RESERVED_NAMES = frozenset(
    {
        "report.html",
        "readme.md",
        "report",
        "tracks",
        "noise",
        "runs",
        "cubes",
        "figures",
        "tables",
        "lincov",
        "budget",
        "sweeps",
        "logs",
        "archive",
        "sky",
        "aiding",
        "allan",
        "sites",
        "benchmarks",
    }
)

#: Most values (mapping entries and list items, counted along every alias) a configuration
#: may hold: the shipped one has about 60, a big study a few thousand.
MAX_NODES = 100_000
#: Deepest nesting of mappings and lists: the schema needs 6 levels (sweeps.NAME.grid.P[i]).
MAX_DEPTH = 16

_MAX_REPR = 80
_NUMBER_TEXT = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


def _short(value):
    """``repr(value)`` cut to one short line."""
    text = repr(value)
    if len(text) > _MAX_REPR:
        text = text[: _MAX_REPR - 5] + " ...]" if text[0] in "[{" else text[: _MAX_REPR - 4] + " ..."
    return text


def _path(parts):
    out = "config"
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else f".{p}"
    return out


# ------------------------------------------------------------------------------ schema
@lru_cache(maxsize=8)
def _load(path):
    # the project's loader (duplicate keys refused; libyaml's parser where PyYAML has it: the
    # schema is read by every Snakemake start)
    if not Path(path).is_file():
        raise ValueError(
            f"lunarnav.study.config: no schema at {path} (run lunarnav from its checkout: "
            "PYTHONPATH=src or pip install -e .)"
        )
    return load_yaml(Path(path))


def load_schema(path=None):
    """The configuration schema (a dict, read once per path; do not modify it).

    Parameters
    ----------
    path : str or Path or None
        Default :data:`SCHEMA_PATH`.
    """
    return _load(str(Path(path) if path is not None else SCHEMA_PATH))


def _resolve_ref(schema, node):
    while "$ref" in node:
        target = schema
        for part in node["$ref"].lstrip("#/").split("/"):
            target = target[part]
        node = {**target, **{k: v for k, v in node.items() if k != "$ref"}}
    return node


def _defaults_of(schema, props):
    out = {}
    for key, node in props.items():
        node = _resolve_ref(schema, node)
        if "default" in node:
            out[key] = copy.deepcopy(node["default"])
    return out


def defaults(path=None):
    """Top-level defaults of the schema: ``seed, maxima_histories, epoch, limits, tracks, sweeps``.

    ``limits`` is filled with :func:`limits_defaults`.
    """
    schema = load_schema(path)
    out = _defaults_of(schema, schema["properties"])
    out["limits"] = limits_defaults(path)
    return out


def scenario_defaults(path=None):
    """Defaults of a scenario's keys (histories, imu, duration_h, rate_hz, vertical, histories_per_job)."""
    schema = load_schema(path)
    return _defaults_of(schema, schema["$defs"]["scenario"]["properties"])


def track_stop_defaults(path=None):
    """Defaults of a track's ``stops:`` keys (``for_s``, ``ramp_s``, ``every_s``, ``at_s``) [s]."""
    schema = load_schema(path)
    return _defaults_of(schema, schema["$defs"]["track_stops"]["properties"])


def limits_defaults(path=None):
    """Defaults of ``limits``: ``disk_gb`` [GB], ``memory_gb_per_job`` [GB], ``jobs``, ``enforce``."""
    schema = load_schema(path)
    return _defaults_of(schema, schema["properties"]["limits"]["properties"])


def _nested_defaults(schema, props):
    """Defaults of ``props``; a mapping key without its own default gets its keys' defaults."""
    out = {}
    for key, node in props.items():
        node = _resolve_ref(schema, node)
        has_keys = "properties" in node
        if "default" in node and not (has_keys and node["default"] == {}):
            out[key] = copy.deepcopy(node["default"])
        elif has_keys:
            sub = _nested_defaults(schema, node["properties"])
            if sub:
                out[key] = sub
    return out


def sky_defaults(path=None):
    """Defaults of the ``sky:`` block: ``month_start, month_sites, sources, constellations``."""
    schema = load_schema(path)
    return _nested_defaults(schema, schema["properties"]["sky"]["properties"])


def sky_source_defaults(path=None):
    """Defaults of the optional keys of a ``sky.sources.NAME`` source (mask_deg, propagator, ...)."""
    schema = load_schema(path)
    return _defaults_of(schema, schema["$defs"]["sky_source"]["properties"])


def aiding_defaults(path=None):
    """Defaults of every key of an aiding case (config units), without ``cases``.

    ``geometry, architectures, output_interval_s, initial_position_sigma_m,
    converge_threshold_m, links.{dsn,relay,beacon}.*, clock.*, relay.*, beacon.*, earth.*,
    montecarlo.*``.
    """
    schema = load_schema(path)
    out = _nested_defaults(schema, schema["properties"]["aiding"]["properties"])
    out.pop("cases", None)
    return out


def schema_node(*keys, path=None):
    """The schema of the configuration key ``keys`` (``$ref`` resolved; do not modify it).

    ``"*"`` stands for any name of a mapping of names (its ``additionalProperties``) and
    ``"[]"`` for any item of a list, e.g. ``schema_node("aiding", "links", "relay",
    "range_m")`` or ``schema_node("sky", "sources", "*", "mask_deg")``.
    """
    schema = load_schema(path)
    node = {"properties": schema["properties"]}
    for key in keys:
        step = {"*": "additionalProperties", "[]": "items"}
        node = node[step[key]] if key in step else node["properties"][key]
        node = _resolve_ref(schema, node)
    return node


# --------------------------------------------------------------------------- structure
def check_structure(config, max_nodes=MAX_NODES, max_depth=MAX_DEPTH):
    """Refuse what the JSON schema check cannot handle, in time proportional to ``max_nodes``.

    Every mapping key must be a string (YAML reads ``1:`` and ``true:`` as an integer and a
    bool), every float finite (``.nan``, ``.inf``), the nesting at most ``max_depth`` deep
    and the values at most ``max_nodes`` (counted along every YAML alias, so an alias bomb
    -- aliases of aliases that expand to billions of values -- is refused after
    ``max_nodes`` steps instead of hanging the schema check).

    Parameters
    ----------
    config : Mapping
    max_nodes, max_depth : int

    Raises
    ------
    ValueError
        One line naming the key.
    """
    if not isinstance(config, Mapping):
        fail("config", f"must be a mapping of keys (seed, scenarios, ...), got {_short(config)}")
    count = 0
    stack = [((), config)]
    while stack:
        parts, node = stack.pop()
        count += 1
        if count > max_nodes:
            fail(
                _path(parts),
                f"the configuration holds more than {max_nodes} values (counting every "
                "YAML alias *name as a copy: an alias bomb?); a study needs a few hundred",
            )
        if isinstance(node, float) and not math.isfinite(node):
            fail(_path(parts), f"must be a finite number, got {node!r}")
        if isinstance(node, (Mapping, list, tuple)):
            if len(parts) >= max_depth:
                fail(_path(parts), f"nested deeper than {max_depth} levels; the configuration needs 6")
            if isinstance(node, Mapping):
                for key in node:
                    if not isinstance(key, str):
                        what = "true/false" if isinstance(key, bool) else type(key).__name__
                        fail(
                            _path(parts),
                            f"key names must be strings (quote the key: YAML reads it as "
                            f"{what}), got {key!r}",
                        )
                children = [((*parts, k), v) for k, v in node.items()]
            else:
                children = [((*parts, i), v) for i, v in enumerate(node)]
            stack.extend(reversed(children))


# ---------------------------------------------------------------------------- messages
def _yaml11_float(x):
    """``x`` as YAML 1.1 reads a float: a '.' and a signed exponent (``1.0e+06``)."""
    mantissa, exponent = f"{x:e}".split("e")
    mantissa = mantissa.rstrip("0")
    return f"{mantissa}0e{exponent}" if mantissa.endswith(".") else f"{mantissa}e{exponent}"


def _hint(instance):
    if isinstance(instance, str) and _NUMBER_TEXT.match(instance.strip()):
        return (
            f" (a string: YAML 1.1 reads {instance} as text; write {_yaml11_float(float(instance))} "
            "or the plain decimal)"
        )
    return ""


def _branch_error(error):
    """For a failed anyOf/oneOf: the error of the branch the instance was meant for, or None."""
    by_branch = {}
    for e in error.context:
        by_branch.setdefault(e.relative_schema_path[0], []).append(e)
    meant = []
    for errs in by_branch.values():
        # a branch whose type the instance has: its errors are deeper or about other rules
        if not any(e.validator == "type" and not e.relative_path for e in errs):
            meant.append(errs)
    if len(meant) != 1:
        return None
    errs = sorted(meant[0], key=lambda e: -len(e.relative_path))
    return errs[0]


def _schema_message(error):
    """One line for a ``jsonschema.ValidationError``: ``<key>: must be <what>, got <value>``."""
    v, schema = error.validator, error.schema
    if v in ("anyOf", "oneOf") and error.context:
        inner = _branch_error(error)
        if inner is not None:
            return _schema_message(inner)
    where = _path(list(error.absolute_path))
    if v == "required":
        missing = [k for k in error.validator_value if k not in error.instance]
        return f"{where}: missing required key {missing[0]!r}"
    if v == "additionalProperties" and error.validator_value is False:
        allowed = sorted(schema.get("properties", {}))
        extra = sorted(k for k in error.instance if k not in allowed)
        return "\n".join(unknown_key_message(where, k, allowed) for k in extra)
    if v == "propertyNames":
        what = _resolve_ref(load_schema(), error.validator_value).get("description", "valid names")
        return f"{where}: key names must be {what}, got {_short(error.instance)}"
    what = schema.get("description")
    if what is None:
        return f"{where}: {error.message}"
    what = " ".join(what.split()).split(" -- ")[0]  # the reason for the range is in the docs
    if "propertyNames" in error.absolute_schema_path:
        return f"{where}: key names must be {what}, got {_short(error.instance)}"
    return f"{where}: must be {what}, got {_short(error.instance)}{_hint(error.instance)}"


def unknown_key_message(where, key, allowed):
    """``"<where>: unknown key 'k'; did you mean 'm'?"`` (the nearest allowed key), or the allowed keys.

    Parameters
    ----------
    where : str
        The mapping holding the key, e.g. ``"config.scenarios.paper"``.
    key : str
        The unknown key.
    allowed : sequence of str
        The keys allowed there.
    """
    near = difflib.get_close_matches(str(key), list(allowed), n=1, cutoff=0.6)
    if near:
        return f"{where}: unknown key {key!r}; did you mean {near[0]!r}?"
    return f"{where}: unknown key {key!r}; allowed keys: {', '.join(sorted(allowed))}"


def schema_problems(config, schema):
    """Every problem the JSON schema finds in ``config``: one line each, sorted by key.

    Parameters
    ----------
    config : Mapping
    schema : Mapping

    Returns
    -------
    list of str
        Deepest keys first, then by key path; the same line is never listed twice.
    """
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(
        validator.iter_errors(config),
        key=lambda e: (-len(e.absolute_path), [str(p) for p in e.absolute_path]),
    )
    lines = []
    for error in errors:
        for line in _schema_message(error).splitlines():
            if line not in lines:
                lines.append(line)
    return lines


def _schema_check(config, schema):
    problems = schema_problems(config, schema)
    if problems:
        raise ConfigError(problems)


# ------------------------------------------------------------------------------- names
def check_name(name, where):
    """Refuse a name that would not be a safe file name (the schema's ``$defs/name``).

    Parameters
    ----------
    name : object
        A scenario, track or sweep name.
    where : str
        The config key it is under, for the message.
    """
    node = load_schema()["$defs"]["name"]
    if not isinstance(name, str) or not re.fullmatch(node["pattern"], name):
        fail(where, f"key names must be {' '.join(node['description'].split())}, got {_short(name)}")
    return name


def _unique(names, where, what):
    seen = {}
    for name in names:
        low = name.casefold()
        if low in seen and seen[low] != name:
            fail(
                where,
                f"{what} names must differ in more than letter case (they name files), "
                f"got {seen[low]!r} and {name!r}",
            )
        seen[low] = name


def check_names(config):
    """Names that become paths: unique case-insensitively, scenarios not named like results/ entries.

    Their characters and length are the schema's ``$defs/name`` (checked before).

    Parameters
    ----------
    config : Mapping
        A configuration that passed the schema.
    """
    scenarios = config.get("scenarios") or {}
    for name in scenarios:
        if name.casefold() in RESERVED_NAMES:
            fail(
                "config.scenarios",
                f"scenario name {name!r} is reserved (it names a file or folder of "
                f"results/); reserved: {', '.join(sorted(RESERVED_NAMES))}",
            )
    _unique(scenarios, "config.scenarios", "scenario")
    _unique(config.get("tracks") or {}, "config.tracks", "track")
    _unique(config.get("sweeps") or {}, "config.sweeps", "sweep")
    for name, entry in scenarios.items():
        listed = entry.get("tracks")
        if listed:
            _unique(listed, f"config.scenarios.{name}.tracks", "track")


# ----------------------------------------------------------------------------- values
def numeric_sweep_values(config):
    """A copy of ``config`` with numeric-looking strings of sweep grids and fixed values as floats.

    YAML 1.1 (PyYAML, so Snakemake) reads ``1e-3`` (no dot, or an unsigned exponent) as the
    string ``"1e-3"``; in a sweep it is meant as the number 0.001.

    Parameters
    ----------
    config : Mapping

    Returns
    -------
    dict
        ``config`` itself when nothing changed, else a copy.
    """
    sweeps = config.get("sweeps")
    if not isinstance(sweeps, Mapping):
        return config

    def num(v):
        return float(v) if isinstance(v, str) and _NUMBER_TEXT.match(v.strip()) else v

    out = None
    for name, entry in sweeps.items():
        if not isinstance(entry, Mapping):
            continue
        for part in ("grid", "fixed"):
            block = entry.get(part)
            if not isinstance(block, Mapping):
                continue
            for param, values in block.items():
                new = [num(v) for v in values] if isinstance(values, list) else num(values)
                if new != values or type(new) is not type(values):
                    if out is None:
                        out = copy.deepcopy(dict(config))
                    out["sweeps"][name][part][param] = new
    return config if out is None else out


def _sweep_value_check(config, schema):
    """Every sweep grid and fixed value against the schema of the key it sets (its range), all at once."""
    defs = schema["$defs"]
    targets = {
        **{k: v for k, v in defs["scenario"]["properties"].items() if k != "tracks"},
        **{f"imu.{k}": v for k, v in defs["imu_mapping"]["properties"].items() if k != "preset"},
    }
    problems = []
    for name, entry in (config.get("sweeps") or {}).items():
        for part in ("fixed", "grid"):
            for param, values in (entry.get(part) or {}).items():
                if param not in targets:
                    continue  # lunarnav.study.sweeps names the allowed parameters
                validator = jsonschema.Draft202012Validator({"$defs": defs, **targets[param]})
                items = list(enumerate(values)) if part == "grid" else [(None, values)]
                for i, value in items:
                    error = jsonschema.exceptions.best_match(validator.iter_errors(value))
                    if error is not None:
                        where = f"config.sweeps.{name}.{part}.{param}" + ("" if i is None else f"[{i}]")
                        what = " ".join(targets[param].get("description", "").split()).split(" -- ")[0]
                        what = what or _resolve_ref(schema, targets[param]).get("description", "valid")
                        what = " ".join(what.split()).split(" -- ")[0]
                        problems.append(f"{where}: must be {what}, got {_short(value)}{_hint(value)}")
    if problems:
        raise ConfigError(problems)


def check_config(config, schema_path=None):
    """Check a raw configuration: structure, JSON schema, names.

    Parameters
    ----------
    config : Mapping
        The parsed configuration (``config/config.yaml`` merged with ``--configfile``).
    schema_path : str or Path or None
        Default :data:`SCHEMA_PATH`.

    Raises
    ------
    lunarnav.core.errors.ConfigError
        A ValueError with one line ``"config.<key path>: must be <description>, got <value>"``
        per violation of the schema (deepest first), all at once; else the first problem
        of the names or the sweep values.
    """
    check_structure(config)
    schema = load_schema(schema_path)
    numeric = numeric_sweep_values(config)
    _schema_check(numeric, schema)
    check_names(config)
    _sweep_value_check(numeric, schema)


# --------------------------------------------------------------------------- catalogue
def _range(node):
    lo, hi = node.get("minimum"), node.get("maximum")
    xlo, xhi = node.get("exclusiveMinimum"), node.get("exclusiveMaximum")
    if "enum" in node:
        return ", ".join(str(v) for v in node["enum"])
    left = (
        f"[{lo:g}"
        if isinstance(lo, float)
        else f"[{lo}"
        if lo is not None
        else (f"({xlo}" if xlo is not None else "(-inf")
    )
    right = f"{hi}]" if hi is not None else (f"{xhi})" if xhi is not None else "inf)")
    if node.get("type") in ("number", "integer") or lo is not None or xlo is not None:
        return f"{left}, {right}"
    if node.get("type") == "boolean":
        return "true, false"
    return ""


def _row(schema, key, node):
    node = _resolve_ref(schema, node)
    desc = " ".join(str(node.get("description", "")).split())
    what, _, why = desc.partition(" -- ")
    default = node.get("default", "")
    if default != "":  # one line: a table cell cannot break
        default = yaml.safe_dump(default, default_flow_style=True, width=math.inf)
        default = f"`{default.strip().removesuffix('...').strip()}`"
    unit = unit_of(key.rsplit(".", 1)[-1])  # the one registry of units (lunarnav.core.units)
    unit = node["x-unit"] if "x-unit" in node else unit.text if unit is not None else ""
    return f"| `{key}` | {unit} | {default} | {_range(node)} | {what}{'; ' + why if why else ''} |"


def _flat(schema, props, prefix=""):
    """``{dotted key: node}``: a mapping key without a default is followed by its keys."""
    out = {}
    for key, node in props.items():
        out[prefix + key] = node
        node = _resolve_ref(schema, node)
        if "properties" in node and "default" not in node:
            out.update(_flat(schema, node["properties"], f"{prefix}{key}."))
    return out


def catalogue_markdown(path=None):
    """``config/README.md``: every configuration key, its unit, default and allowed range.

    Generated from the schema (``python -m lunarnav.study.config > config/README.md``);
    ``tests/test_config_catalogue.py`` fails when the file and the schema differ.
    """
    schema = load_schema(path)
    d = schema["$defs"]
    head = "| key | unit | default | allowed | meaning; why this range |\n|---|---|---|---|---|"

    lenient = []

    def table(title, props, prefix=""):
        rows = [_row(schema, f"{prefix}{k}", v) for k, v in props.items()]
        for k, v in props.items():
            note = _resolve_ref(schema, v).get("x-leniency")
            if note:
                lenient.append(f"- `{prefix}{k}`: {' '.join(str(note).split())}")
        return [f"## {title}", "", head, *rows, ""]

    top = {k: v for k, v in schema["properties"].items() if k != "limits"}
    lines = [
        "# Configuration keys",
        "",
        "<!-- Generated from workflow/schemas/config.schema.yaml by `PYTHONPATH=src python -m",
        "lunarnav.study.config > config/README.md`; do not edit by hand (tests/test_config_catalogue.py",
        "fails when this file and the schema differ). -->",
        "",
        "`config/config.yaml` is the study run by `snakemake --cores 2`. Units are engineering",
        "units (hours, Hz, degrees, deg/h, ppm, milli-g, arcsec); the library works in SI. A bad",
        "value stops the run before any job with one line naming the key, e.g.",
        "`config.scenarios.paper.histories: must be an integer in [1, 1000000] ..., got 0`.",
        "",
        f"Names that become paths (scenarios, tracks, sweeps) match `{d['name']['pattern']}`,",
        "differ in more than letter case, and a scenario is not called like an entry of `results/`",
        "(" + ", ".join(sorted(RESERVED_NAMES)) + ").",
        "",
        "**Your own configuration.** `--configfile my.yaml` is *merged* into `config/config.yaml`",
        "(mappings key by key), so it can change or add a scenario or a sweep but not remove one. To run",
        "only your file, add Snakemake's `--replace-workflow-config`:",
        "`snakemake --cores 2 --configfile my.yaml --replace-workflow-config`.",
        "",
        "Mapping keys must be strings (quote `1:` or `true:`), numbers finite, the nesting at most",
        f"{MAX_DEPTH} levels and the values at most {MAX_NODES} (counting YAML aliases as copies, so an",
        "alias bomb is refused at once). A file nested deeper than about 300 levels is refused by",
        "Snakemake's own YAML loader (a `RecursionError`) before the workflow can check it.",
        "",
        "**Sweep values** such as `1e-3` are strings in YAML 1.1 (the YAML Snakemake reads); in sweep",
        "`grid` and `fixed` values they are read as numbers (0.001). Elsewhere write `1.0e-3`.",
        "",
        "**Resources.** Before any job the workflow estimates, for every scenario and sweep, its",
        "disk, the peak memory of its biggest job and its job count (lunarnav.study.resources), prints one",
        "line each, and refuses what exceeds `limits` with the numbers and the key to change. Set",
        "`limits: {enforce: false}` to run anyway (a bigger machine, a cluster).",
        "",
        *table("Top level", top),
        *table("limits", schema["properties"]["limits"]["properties"], "limits."),
        *table("scenarios.NAME", d["scenario"]["properties"], "scenarios.NAME."),
        *table("scenarios.NAME.imu (a preset name or a mapping)", d["imu_mapping"]["properties"], "imu."),
        "IMU presets (lunarnav.core.imu.PRESETS): "
        + ", ".join(f"`{p}`" for p in PRESETS)
        + ". A mapping without",
        "`preset` starts from `perfect` (all zero).",
        "",
        *table("tracks.NAME (and scenarios.NAME.tracks.NAME)", d["track"]["properties"], "tracks.NAME."),
        *table(
            "tracks.NAME.drape (and scenarios.NAME.drape: every track of the scenario)",
            d["track_drape"]["properties"],
            "tracks.NAME.drape.",
        ),
        *table("sweeps.NAME", d["sweep"]["properties"], "sweeps.NAME."),
        *table("sky", schema["properties"]["sky"]["properties"], "sky."),
        *table("sky.sources.NAME", d["sky_source"]["properties"], "sky.sources.NAME."),
        *table(
            "aiding (defaults of every case; a case overrides any of them)",
            _flat(schema, schema["properties"]["aiding"]["properties"]),
            "aiding.",
        ),
        *table(
            "aiding.links.KIND (KIND: dsn, relay, beacon)",
            d["aiding_link"]["properties"],
            "aiding.links.KIND.",
        ),
        *table(
            "aiding.cases.NAME (besides the keys above)",
            {k: v for k, v in d["aiding_case"]["properties"].items() if k not in d["aiding_keys"]},
            "aiding.cases.NAME.",
        ),
    ]
    lines += [
        "## Documented leniencies",
        "",
        "Keys whose range stays open above (`inf`) on purpose: a huge value is a valid model, not",
        "a mistake (each key's `x-leniency` note in the schema; `benchmarks/hostile_probe.py`",
        "counts an accepted huge value as a leniency only on these keys). Every other number has",
        "a finite physical bound in the table above.",
        "",
        *(lenient or ["None today: every number of the schema has a finite bound."]),
    ]
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":  # pragma: no cover - the generator of config/README.md
    print(catalogue_markdown(), end="")

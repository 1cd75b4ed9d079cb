"""Resolve the ``aiding:`` block of the configuration (engineering units) and build its objects (SI).

The block (see ``config/config.yaml``) has top-level defaults and ``cases``; each case
names the IMU ``scenario`` whose IMU model, time grid, vertical mode, seed and tracks it
uses (and whose cube the Monte Carlo replays), may move the tracks to another site
(``center_lat_deg``/``center_lon_deg``) or shorten them (``duration_h``), and may
override any default key (mappings are merged one level deep). :func:`resolve_cases`
returns one JSON-able dict per case: the rule params of the workflow, in config units.
:func:`case_objects` turns one into link models, a clock and source geometry (SI).

Defaults and allowed ranges live in the schema (``workflow/schemas/config.schema.yaml``,
``aiding``; :data:`DEFAULTS`); the link and clock defaults there are the cited ones of
:mod:`lunarnav.aiding.models.measurements` (its docstring names each publication) in config units
(``tests/test_aiding_config_schema.py`` keeps them equal). The engineering link keys map
to the SI fields of :data:`LINK_KEYS`.

Why one module (about 1,050 lines)
----------------------------------
It is one concept: the front door of the ``aiding:`` block. The checks run at planning
(:func:`resolve_cases`, ``_check*``) and the builders the jobs call (:func:`case_objects`,
:func:`case_rover`, :func:`case_sources`, :func:`run_architectures`) read the same keys in
the same units; split apart, a rule could be checked on one reading of a key and built on
another, which is the failure (a job tripping on a value planning let through) this module
exists to prevent.
"""

import copy
import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from lunarnav.aiding import montecarlo as _montecarlo
from lunarnav.aiding.models import faults as _faults
from lunarnav.aiding.models import measurements as _meas
from lunarnav.aiding.models import rover as _rover
from lunarnav.aiding.models import sensors as _sensors
from lunarnav.aiding.models import sources as _sources
from lunarnav.aiding.trades import trades as _trades
from lunarnav.core import imu as _imu
from lunarnav.core.constants import DEG, DEG_PER_H, HOUR, KM, MILLI_G
from lunarnav.core.errors import check_integer, fail
from lunarnav.sky import geometry as _sky
from lunarnav.study import config as _config
from lunarnav.study import rover_start as _rover_start
from lunarnav.study import scenario as _scenario
from lunarnav.study import sky_config
from lunarnav.study.case_labels import INITIAL_KEYS, start_label
from lunarnav.terrain import drape as _drape

__all__ = [
    "DEFAULTS",
    "FILTERS",
    "deprecations",
    "INITIAL_KEYS",
    "INITIAL_MODES",
    "LINK_CHOICES",
    "LINK_KEYS",
    "FAULT_KEYS",
    "case_faults",
    "fault_files",
    "case_gate",
    "case_recovery",
    "case_objects",
    "case_scenario",
    "case_sources",
    "case_start",
    "run_architectures",
    "start_keywords",
    "start_label",
    "initial_knowledge",
    "resolve_cases",
    "sensitivity_cases",
]

#: Engineering link keys -> (LinkModel field, factor to SI).
LINK_KEYS = {
    "range_m": ("range_sigma", 1.0),
    "range_rate_mm_s": ("range_rate_sigma", 1e-3),
    "bias_m": ("bias_sigma", 1.0),
    "interval_s": ("interval", 1.0),
    "elevation_mask_deg": ("elevation_mask", DEG),
    "min_range_m": ("min_range", 1.0),
    "bias_tau_s": ("bias_tau", 1.0),
    "bias_growth_m_sqrt_h": ("bias_growth", 1.0 / np.sqrt(HOUR)),
    "upload_interval_h": ("upload_interval", HOUR),
    "sat_clock_m": ("clock_sigma", 1.0),
    "sat_clock_tau_s": ("clock_tau", 1.0),
    "sat_clock_growth_m_sqrt_h": ("clock_growth", 1.0 / np.sqrt(HOUR)),
}
#: Initial-knowledge keys -> the part of the start they set (:mod:`lunarnav.study.rover_start`).
INITIAL_PARTS = dict(zip(INITIAL_KEYS, _rover_start.PARTS))
#: Values of a case's ``initial`` key: ``auto`` resolves to ``honest`` for a case that flies a
#: rover sensor and to ``known`` otherwise (:func:`resolve_cases`).
INITIAL_MODES = ("auto", "known", "honest")
#: Engineering link keys naming a model -> LinkModel field (one of ``ERROR_MODELS``).
LINK_CHOICES = {"bias_model": "bias_model", "sat_clock_model": "clock_model"}


#: The Monte Carlo's filter (``montecarlo.filter``) -> the runner's gains mode
#: (:data:`lunarnav.aiding.montecarlo.GAIN_MODES`): the extended Kalman filter (each history its
#: own gains) or the linearised filter on the covariance analysis' gains.
FILTERS = {"extended": "own", "linearised": "covariance"}
#: The old spelling ``montecarlo.gains`` -> its ``montecarlo.filter`` value.
_OLD_GAINS = {gains: name for name, gains in FILTERS.items()}


def _renamed_keys(block, where):
    """``block`` (a case or the aiding defaults) with ``montecarlo.gains`` spelt ``montecarlo.filter``."""
    mc = block.get("montecarlo") if isinstance(block, Mapping) else None
    if not isinstance(mc, Mapping) or "gains" not in mc:
        return block
    if "filter" in mc:
        fail(f"{where}.montecarlo.gains", "is the old spelling of montecarlo.filter: give filter only")
    if mc["gains"] not in _OLD_GAINS:
        fail(f"{where}.montecarlo.gains", f"must be one of {', '.join(_OLD_GAINS)}, got {mc['gains']!r}")
    mc = {("filter" if k == "gains" else k): (_OLD_GAINS[v] if k == "gains" else v) for k, v in mc.items()}
    return {**block, "montecarlo": mc}


def deprecations(config):
    """One line per old spelling in ``config["aiding"]`` (``montecarlo.gains``), naming the new one."""
    block = config.get("aiding") or {}
    if not isinstance(block, Mapping):
        return []
    places = {"config.aiding": block}
    cases = block.get("cases") or {}
    if isinstance(cases, Mapping):
        places.update({f"config.aiding.cases.{n}": e for n, e in cases.items()})
    out = []
    for where, entry in places.items():
        mc = entry.get("montecarlo") if isinstance(entry, Mapping) else None
        if isinstance(mc, Mapping) and mc.get("gains") in _OLD_GAINS:
            out.append(
                f"{where}.montecarlo.gains: {mc['gains']} is deprecated, write "
                f"montecarlo.filter: {_OLD_GAINS[mc['gains']]}"
            )
    return out


#: Defaults of every key of a case (config units): the schema's
#: (``workflow/schemas/config.schema.yaml``, ``aiding``), read by :mod:`lunarnav.study.config`.
DEFAULTS = _config.aiding_defaults()
#: The Monte Carlo's measurement faults and innovation gate (``faults``, ``gate``): kept in a
#: case's params only when set away from their defaults (:func:`resolve_cases`), so the params,
#: and the products that archive them, of a case without faults are exactly today's.
FAULT_KEYS = ("faults", "gate")
_CASE_ONLY = ("scenario", "tracks", "duration_h", "center_lat_deg", "center_lon_deg", "sensitivity")


def _merge(base, over, where):
    out = copy.deepcopy(base)
    for k, v in (over or {}).items():
        if k not in base:
            fail(where, f"unknown key {k!r}; allowed keys: {', '.join(list(base) + list(_CASE_ONLY))}")
        if isinstance(base[k], Mapping):
            if not isinstance(v, Mapping):
                fail(f"{where}.{k}", f"must be a mapping, got {v!r}")
            for kk, vv in v.items():
                if kk not in base[k]:
                    fail(f"{where}.{k}", f"unknown key {kk!r}; allowed keys: {', '.join(base[k])}")
                if isinstance(base[k][kk], Mapping):
                    if not isinstance(vv, Mapping):
                        fail(f"{where}.{k}.{kk}", f"must be a mapping, got {vv!r}")
                    for k3 in vv:
                        if k3 not in base[k][kk]:
                            fail(
                                f"{where}.{k}.{kk}",
                                f"unknown key {k3!r}; allowed keys: {', '.join(base[k][kk])}",
                            )
                    out[k][kk].update(vv)
                else:
                    out[k][kk] = vv
        else:
            out[k] = v
    return out


def _ranged(where, v, *keys):
    """``float(v)`` in the range of the schema's ``aiding.<keys>`` (one line naming ``where`` if not)."""
    return _config.check_number(v, _config.schema_node("aiding", *keys), where)


def _integer(where, v, *keys):
    """``v`` as an integer in the range of the schema's ``aiding.<keys>``."""
    return check_integer(v, _config.schema_node("aiding", *keys), where)


#: Source geometry of a case: ``synthetic`` (:mod:`lunarnav.aiding.models.sources`, configured by the
#: case's ``earth``, ``relay`` and ``beacon`` keys) or ``sky`` (the ephemeris geometry of
#: :mod:`lunarnav.sky.geometry` for the DSN stations, relay constellation and beacon of the
#: ``sky:`` block, at the scenario's epoch).
GEOMETRIES = ("synthetic", "sky")


def _sensitivity_schema():
    """The schema of a case's ``sensitivity`` key (``$defs/aiding_case``)."""
    return _config.load_schema()["$defs"]["aiding_case"]["properties"]["sensitivity"]


#: The setting each rover configuration key sets, with its sensor and its conversion to SI
#: (:attr:`lunarnav.aiding.models.sensors.Sensor.config`): key -> (sensor, field, convert).
ROVER_KEYS = {key: (s.name, f, conv) for s in _sensors.REGISTRY for key, f, conv in s.config}
#: The interval [s] of each rover sensor whose interval has no configuration key (its
#: :class:`lunarnav.aiding.models.rover.RoverSensors` default; the ZARU looks with the ZUPT).
_FIXED_ROVER_INTERVALS = {
    s.name: next(f.default for f in dataclasses.fields(_rover.RoverSensors) if f.name == s.interval)
    for s in _sensors.REGISTRY
    if s.interval is not None and s.interval not in {f for _, f, _ in ROVER_KEYS.values()}
}
#: The configuration key of each rover sensor's interval that has one (checked at planning).
_ROVER_INTERVAL_KEYS = {key: s for key, (s, f, _) in ROVER_KEYS.items() if f == _sensors.by_name(s).interval}
#: Rover sensors whose rows need the Sun's elevation from the ephemeris at the scenario's epoch.
_SUN_SENSORS = tuple(s.name for s in _sensors.REGISTRY if "sun_elevation" in s.derived)


def _multiple_of_step(where, value, dt):
    """One line naming ``where`` unless ``value`` [s] is a whole multiple (>= 1) of the IMU step ``dt``.

    Stricter than the engines' own test (``lunarnav.aiding.models.rover`` and
    ``lunarnav.aiding.filter.schedule``: ``|n dt - value| <= 1e-6 value``), so a value that
    passes here never fails in a job.
    """
    n = value / dt
    if round(n) < 1 or abs(n - round(n)) > 1e-9:
        fail(where, f"must be a multiple of the IMU step {dt:g} s, got {value!r}")


def _check_rover_schedule(c, where, scen):
    """The rules the rover sensors' rows (:func:`lunarnav.aiding.models.rover.rover_rows`) apply
    in the job, checked at planning: every flown sensor's interval a multiple of the IMU step
    (``rover.sun_interval_s`` and the fixed intervals), and the ephemeris span of the run for
    the Sun heading and the star tracker (the Sun's elevation along the track)."""
    dt = 1.0 / scen.rate_hz
    for key in _ROVER_INTERVAL_KEYS:
        _multiple_of_step(f"{where}.rover.{key}", c["rover"][key], dt)
    archs = list(c["architectures"])
    if c["sensitivity"] is not None:
        archs.append(c["sensitivity"]["architecture"])
    flown = {s: a for a in reversed(archs) for s in _trades.parse_architecture(a).sensors}
    for sensor in _rover.SENSORS:
        iv = _FIXED_ROVER_INTERVALS.get(sensor)
        if (
            sensor in flown
            and iv is not None
            and (round(iv / dt) < 1 or abs(iv / dt - round(iv / dt)) > 1e-9)
        ):
            fail(
                f"config.scenarios.{c['scenario_name']}.rate_hz",
                f"the IMU step {dt:g} s must divide the {iv:g} s interval of the {sensor} rows "
                f"(flown by {where}.architectures {flown[sensor]!r}), got {scen.rate_hz!r}",
            )
    if c["geometry"] == "sky" or any(s in flown for s in _SUN_SENSORS):
        why = "geometry: sky" if c["geometry"] == "sky" else "the Sun's elevation"
        try:
            _sky.check_span(c["scenario"]["epoch"], c["scenario"]["duration_h"] * HOUR, "epoch")
        except ValueError as exc:
            fail(
                f"config.scenarios.{c['scenario_name']}.epoch",
                f"{str(exc).split(': ', 1)[1]} (needed by {where}: {why})",
            )


def _check(c, where, scen):
    if c["geometry"] not in GEOMETRIES:
        fail(f"{where}.geometry", f"must be one of {', '.join(GEOMETRIES)}, got {c['geometry']!r}")
    for a in c["architectures"]:
        try:
            _trades.parse_architecture(a)
        except ValueError as exc:
            fail(f"{where}.architectures", str(exc).split("architectures: ", 1)[1])
    dt = 1.0 / scen.rate_hz
    _ranged(f"{where}.output_interval_s", c["output_interval_s"], "output_interval_s")
    _multiple_of_step(f"{where}.output_interval_s", c["output_interval_s"], dt)
    for k in INITIAL_KEYS:
        _ranged(f"{where}.{k}", c[k], k)
    if "alignment_s" in c:
        _ranged(f"{where}.alignment_s", c["alignment_s"], "alignment_s")
    _ranged(f"{where}.converge_threshold_m", c["converge_threshold_m"], "converge_threshold_m")
    for kind, lk in c["links"].items():
        w = f"{where}.links.{kind}"
        for k in LINK_KEYS:
            if k != "interval_s":
                _ranged(f"{w}.{k}", lk[k], "links", kind, k)
        for k in LINK_CHOICES:
            if lk[k] not in _meas.ERROR_MODELS:
                fail(f"{w}.{k}", f"must be one of {', '.join(_meas.ERROR_MODELS)}, got {lk[k]!r}")
        _multiple_of_step(
            f"{w}.interval_s", _ranged(f"{w}.interval_s", lk["interval_s"], "links", kind, "interval_s"), dt
        )
    ck = c["clock"]
    for k in ("h0", "h_minus2", "bias_m", "drift_m_s"):
        _ranged(f"{where}.clock.{k}", ck[k], "clock", k)
    rl = c["relay"]
    _integer(f"{where}.relay.satellites", rl["satellites"], "relay", "satellites")
    for k in ("a_km", "e", "inc_deg", "argp_deg", "phase_deg"):
        _ranged(f"{where}.relay.{k}", rl[k], "relay", k)
    if rl["a_km"] * (1 - rl["e"]) <= _sources.R_MOON / KM:
        fail(
            f"{where}.relay",
            f"periapsis a_km (1 - e) must be above the surface ({_sources.R_MOON / KM:g} km), got "
            f"{rl['a_km'] * (1 - rl['e']):g} km",
        )
    bc = c["beacon"]
    for k in ("north_km", "east_km", "mast_m", "rover_antenna_m"):
        _ranged(f"{where}.beacon.{k}", bc[k], "beacon", k)
    for k in ("sub_earth_lat_deg", "sub_earth_lon_deg"):
        _ranged(f"{where}.earth.{k}", c["earth"][k], "earth", k)
    for k, v in c["rover"].items():
        if k == "odometer_slip_in_filter":
            if not isinstance(v, bool):
                fail(f"{where}.rover.{k}", f"must be true or false, got {v!r}")
        else:
            _ranged(f"{where}.rover.{k}", v, "rover", k)
    mc = c["montecarlo"]
    _integer(f"{where}.montecarlo.histories", mc["histories"], "montecarlo", "histories")
    _integer(f"{where}.montecarlo.iterations", mc["iterations"], "montecarlo", "iterations")
    if mc["filter"] not in FILTERS:
        fail(f"{where}.montecarlo.filter", f"must be one of {', '.join(FILTERS)}, got {mc['filter']!r}")
    if mc["range_update"] not in _montecarlo.RANGE_UPDATES:
        fail(
            f"{where}.montecarlo.range_update",
            f"must be one of {', '.join(_montecarlo.RANGE_UPDATES)}, got {mc['range_update']!r}",
        )
    if mc["range_update"] != "linear" and mc["filter"] != "extended":
        fail(
            f"{where}.montecarlo.range_update",
            f"{mc['range_update']} is the extended filter's (the linearised filter shares the "
            "covariance analysis' gains): give filter: extended or range_update: linear",
        )
    mc_ok = [x for x in c["architectures"] if is_montecarlo_architecture(x)]
    for a in mc["architectures"]:
        if a not in mc_ok:
            fail(
                f"{where}.montecarlo.architectures",
                f"must be IMU architectures of the case ({', '.join(mc_ok)}), got {a!r}",
            )
    for t in mc["tracks"]:
        if t not in c["tracks"]:
            fail(
                f"{where}.montecarlo.tracks",
                f"must be tracks of the case ({', '.join(c['tracks'])}), got {t!r}",
            )
    sens = c["sensitivity"]
    if sens is not None:
        w = f"{where}.sensitivity"
        arch = sens["architecture"]
        if arch not in c["architectures"] or not _trades.parse_architecture(arch).with_imu:
            fail(
                f"{w}.architecture",
                f"must be an IMU architecture of the case "
                f"({', '.join(x for x in c['architectures'] if _trades.parse_architecture(x).with_imu)}), "
                f"got {arch!r}",
            )
        at = _config.check_number(sens["at_s"], _sensitivity_schema()["properties"]["at_s"], f"{w}.at_s")
        dur = c["scenario"]["duration_h"] * HOUR
        n_out = at / c["output_interval_s"]
        if at > dur or abs(n_out - round(n_out)) > 1e-9:
            fail(
                f"{w}.at_s",
                f"must be a multiple of output_interval_s ({c['output_interval_s']:g} s) in (0, {dur:g}] s, "
                f"got {sens['at_s']!r}",
            )
        for label, over in sens["variants"].items():
            if not isinstance(over, Mapping):
                fail(f"{w}.variants.{label}", f"must be a mapping of aiding keys to values, got {over!r}")
            for k, v in over.items():
                if k == "imu":
                    if v not in _imu.PRESETS:
                        fail(
                            f"{w}.variants.{label}.imu",
                            f"must be one of {', '.join(_imu.PRESETS)}, got {v!r}",
                        )
                elif not is_parameter(k):
                    fail(
                        f"{w}.variants.{label}.{k}",
                        f"unknown aiding parameter; allowed: imu, {', '.join(parameters())}",
                    )
    if mc["architectures"] and mc["tracks"] and c["moved"]:
        fail(
            f"{where}.montecarlo",
            "needs the scenario's own tracks (the cube replays them): drop "
            "center_lat_deg/center_lon_deg/duration_h or point scenario at a scenario at this site",
        )
    _check_rover_schedule(c, where, scen)


#: A ``bias_jump``'s instrument -> (the scenario IMU key whose unit and range its ``size``
#: takes, that unit in SI).
BIAS_JUMP_UNITS = {"gyro": ("gyro_bias_deg_per_h", DEG_PER_H), "accel": ("accel_bias_mg", MILLI_G)}


def _bias_jump_node(target):
    """The schema range of a ``bias_jump``'s ``size`` on ``target``: +-the maximum of the
    scenario's bias key of its instrument (:data:`BIAS_JUMP_UNITS`)."""
    key = BIAS_JUMP_UNITS[target.split("_")[0]][0]
    hi = _config.load_schema()["$defs"]["imu_mapping"]["properties"][key]["maximum"]
    return {"type": "number", "minimum": -hi, "maximum": hi}


def synthetic_source_names(c):
    """The radio sources' names of a case of ``geometry: synthetic`` (:func:`case_sources`):
    ``dsn``, the relays (:func:`lunarnav.aiding.models.sources.relay_names`), ``beacon``."""
    return ["dsn", *_sources.relay_names(int(c["relay"]["satellites"])), "beacon"]


def _check_faults(c, where):
    """The ``gate`` and ``faults`` keys of a case: ranges of the schema (``aiding_fault``)."""
    _ranged(f"{where}.gate.p_false", c["gate"]["p_false"], "gate", "p_false")
    if "recover_after" in c["gate"]:
        _integer(f"{where}.gate.recover_after", c["gate"]["recover_after"], "gate", "recover_after")
    faults = c["faults"]
    if not isinstance(faults, list):
        fail(f"{where}.faults", f"must be a list of fault mappings, got {faults!r}")
    node = _config.schema_node("aiding", "faults", "[]")
    allowed = list(node["properties"])
    targets = (*_rover.SENSORS, *_faults.IMU_TARGETS)
    for i, f in enumerate(faults):
        w = f"{where}.faults[{i}]"
        if not isinstance(f, Mapping):
            fail(w, f"must be a mapping with keys {', '.join(allowed)}, got {f!r}")
        extra = sorted(set(f) - set(allowed))
        if extra:
            fail(w, f"unknown key {extra[0]!r}; allowed keys: {', '.join(allowed)}")
        for k in node["required"]:
            if k not in f:
                fail(w, f"needs a {k}")
        if f["kind"] not in _faults.FAULT_KINDS:
            fail(f"{w}.kind", f"must be one of {', '.join(_faults.FAULT_KINDS)}, got {f['kind']!r}")
        if not isinstance(f["target"], str) or not f["target"]:
            fail(f"{w}.target", f"must be a source name or one of {', '.join(targets)}, got {f['target']!r}")
        if c["geometry"] == "synthetic":  # the sky geometry's names: checked by the job (case_faults)
            names = synthetic_source_names(c)
            if f["target"] not in (*names, *targets):
                fail(
                    f"{w}.target",
                    f"must be one of the case's sources ({', '.join(names)}), a rover sensor "
                    f"({', '.join(_rover.SENSORS)}) or an IMU axis ({', '.join(_faults.IMU_TARGETS)}), "
                    f"got {f['target']!r}",
                )
        if f["kind"] == "scale" and f["target"] != "odometry":
            fail(f"{w}.target", f"a scale fault acts on odometry, got {f['target']!r}")
        imu = f["kind"] in _faults.IMU_KINDS
        if imu != (f["target"] in _faults.IMU_TARGETS):
            if imu:
                fail(f"{w}.target", f"must be one of {', '.join(_faults.IMU_TARGETS)}, got {f['target']!r}")
            fail(f"{w}.kind", f"an IMU axis {f['target']!r} takes kind bias_jump, got {f['kind']!r}")
        if imu and "size" in f:
            _config.check_number(f["size"], _bias_jump_node(f["target"]), f"{w}.size")
        for k in ("start_s", "rate", "size"):
            if k in f:
                _config.check_number(f[k], node["properties"][k], f"{w}.{k}")
        if f.get("end_s") is not None:
            end = _config.check_number(f["end_s"], node["properties"]["end_s"], f"{w}.end_s")
            if end <= float(f.get("start_s", 0.0)):
                fail(f"{w}.end_s", f"must be after start_s, got {end!r}")


def case_gate(params):
    """The innovation gate's false-alarm probability of a case (0: no gate)."""
    return float(params.get("gate", DEFAULTS["gate"])["p_false"])


def case_recovery(params):
    """The gate's ``recover_after`` of a case (0: no lock-out recovery;
    :mod:`lunarnav.aiding.filter.gate`)."""
    g = params.get("gate", DEFAULTS["gate"])
    return int(g.get("recover_after", DEFAULTS["gate"].get("recover_after", 0)))


def case_faults(params, sources=None):
    """The measurement faults of a case (:class:`lunarnav.aiding.models.faults.Fault`, SI), a tuple.

    ``sources``: the case's radio sources along the track; a fault whose target is neither
    one of them nor a rover sensor is refused in one line naming the key.
    """
    node = _config.schema_node("aiding", "faults", "[]")["properties"]
    names = [s.name for s in sources] if sources is not None else None
    out = []
    for i, f in enumerate(params.get("faults", DEFAULTS["faults"])):
        known = (*_rover.SENSORS, *_faults.IMU_TARGETS)
        if names is not None and f["target"] not in names and f["target"] not in known:
            fail(
                f"config.aiding.cases.{params['name']}.faults[{i}].target",
                f"must be one of the case's sources ({', '.join(names)}) or a rover sensor "
                f"({', '.join(_rover.SENSORS)}), got {f['target']!r}",
            )
        end = f.get("end_s", node["end_s"]["default"])
        size = float(f.get("size", node["size"]["default"]))
        if f["kind"] in _faults.IMU_KINDS:  # deg/h or milli-g -> SI
            size *= BIAS_JUMP_UNITS[f["target"].split("_")[0]][1]
        out.append(
            _faults.Fault(
                kind=str(f["kind"]),
                target=str(f["target"]),
                start=float(f.get("start_s", node["start_s"]["default"])),
                end=math.inf if end is None else float(end),
                rate=float(f.get("rate", node["rate"]["default"])),
                size=size,
            )
        )
    return tuple(out)


#: Scenario ``initial:`` keys -> the aiding case key each one fills when the case sets none.
_INHERITED_INITIAL = {
    "position_m": "initial_position_sigma_m",
    "velocity_m_s": "initial_velocity_sigma_m_s",
    "level_deg": "initial_attitude_sigma_deg",
    "heading_deg": "initial_heading_sigma_deg",
}


def _inherited_initial(scen):
    """The case's initial_* keys (config units) from the scenario's ``initial:`` block."""
    block = _scenario.initial_to_config(scen.initial)
    return {case_key: block[key] for key, case_key in _INHERITED_INITIAL.items()}


def resolve_cases(config):
    """Resolve ``config["aiding"]`` into ``{case: params}`` (config units, JSON-able).

    Each params dict holds every key of :data:`DEFAULTS` plus ``name``, ``scenario``
    (the resolved scenario config of :func:`lunarnav.study.scenario.lincov_params` with the
    case's track overrides applied), ``tracks`` and ``moved`` (tracks moved or shortened).
    A case whose entry and the ``aiding:`` defaults set none of :data:`INITIAL_KEYS` takes
    them from its scenario's ``initial:`` block (position, velocity, level, heading).
    A bad value raises a one-line ``ValueError`` naming the key and its range.
    """
    block = config.get("aiding") or {}
    if not isinstance(block, Mapping):
        fail("config.aiding", f"must be a mapping, got {block!r}")
    top = _renamed_keys({k: v for k, v in block.items() if k != "cases"}, "config.aiding")
    base = _merge(DEFAULTS, top, "config.aiding")
    _check_faults(base, "config.aiding")  # the defaults' faults, also those no case inherits
    cases = block.get("cases") or {}
    out = {}
    for name, entry in cases.items():
        where = f"config.aiding.cases.{name}"
        entry = dict(_renamed_keys(entry or {}, where))
        if "scenario" not in entry:
            fail(where, "needs a scenario (the IMU scenario whose model, tracks and time grid it uses)")
        sname = entry.pop("scenario")
        scen = _scenario.resolve_scenario(config, sname)
        moves = {k: entry.pop(k) for k in ("center_lat_deg", "center_lon_deg", "duration_h") if k in entry}
        sens = entry.pop("sensitivity", None)
        if sens is not None:
            if not isinstance(sens, Mapping) or not isinstance(sens.get("variants"), Mapping):
                fail(f"{where}.sensitivity", f"must be a mapping with a mapping variants, got {sens!r}")
            extra = set(sens) - {"architecture", "at_s", "variants"}
            if extra:
                fail(
                    f"{where}.sensitivity",
                    f"unknown key {sorted(extra)[0]!r}; allowed keys: architecture, at_s, variants",
                )
            node = _sensitivity_schema()
            sens = {
                "architecture": sens.get("architecture", node["properties"]["architecture"]["default"]),
                "at_s": sens.get("at_s", node["properties"]["at_s"]["default"]),
                "variants": {
                    str(k): dict(v) if isinstance(v, Mapping) else v for k, v in sens["variants"].items()
                },
            }
        tracks = entry.pop("tracks", list(scen.track_names))
        if not isinstance(tracks, list) or not tracks or any(t not in scen.track_names for t in tracks):
            fail(
                f"{where}.tracks",
                f"must be a non-empty list of tracks of scenario {sname!r} "
                f"({', '.join(scen.track_names)}), got {tracks!r}",
            )
        c = _merge(base, entry, where)
        mode = c["initial"]
        if mode not in INITIAL_MODES:
            fail(f"{where}.initial", f"must be one of {', '.join(INITIAL_MODES)}, got {mode!r}")
        if mode == "auto":
            # a rover case starts as a rover does; a radio case keeps its configured start
            flies = any(_trades.parse_architecture(a).sensors for a in c["architectures"] if _parses(a))
            mode = "honest" if flies else "known"
        if mode == "honest":
            c["initial"] = "honest"
            # the initial_* keys stated by the case or the aiding defaults replace their part
            c["initial_configured"] = sorted(set(INITIAL_KEYS) & (set(entry) | set(top)))
        else:
            # the paper's known start: the params (and every product) exactly as before the keys
            del c["initial"], c["alignment_s"]
        if (
            mode != "honest"
            and not scen.initial.is_zero
            and not (set(INITIAL_KEYS) & (set(entry) | set(top)))
        ):
            # a case (and the aiding defaults) stating no initial knowledge of its own inherits
            # the scenario's ``initial:`` block (zero: the paper's known start, as before)
            c.update(_inherited_initial(scen))
        params = _scenario.lincov_params(scen)
        for k, v in moves.items():
            if k == "duration_h":
                # the schema's duration_h, capped at the scenario's own length
                node = dict(_config.load_schema()["$defs"]["duration_h"], maximum=scen.duration_s / HOUR)
                d = _config.check_number(v, node, f"{where}.duration_h")
                steps = d * HOUR * scen.rate_hz
                if abs(steps - round(steps)) > 1e-9:
                    fail(f"{where}.duration_h", "must be a whole number of IMU intervals")
                params["duration_h"] = d
            else:
                node = _config.load_schema()["$defs"]["track_parameters"][k]
                val = _config.check_number(v, node, f"{where}.{k}")
                for t in params["tracks"].values():
                    t[k] = val
        c.update(
            name=name,
            scenario=params,
            scenario_name=sname,
            tracks=tracks,
            moved=bool(moves),
            seed=int(scen.seed),
            sensitivity=sens,
        )
        if c["geometry"] == "sky":
            c["sky"] = {
                k: v for k, v in sky_config.sky_config(config).items() if k in ("sources", "constellations")
            }
        terrain, _ = sky_config.scenario_terrain(config, sname)
        if terrain != "none":  # the smooth sphere leaves the params (and every product) as before
            c["terrain"] = copy.deepcopy(sky_config.filled_terrain(terrain))
        _check(c, where, scen)
        _check_faults(c, where)
        for k in FAULT_KEYS:
            if c[k] == DEFAULTS[k]:
                del c[k]
        out[name] = c
    return out


def case_scenario(params):
    """The IMU scenario of a case (tracks moved as configured)."""
    return _scenario.scenario_from_resolved(
        {**params["scenario"], "seed": params["seed"], "histories": 1, "histories_per_job": 1}
    )


def case_objects(params):
    """SI objects of a case: ``links`` (kind -> LinkModel), ``clock`` (ClockModel)."""
    links = {}
    for kind, lk in params["links"].items():
        kw = {f: float(lk[k]) * fac for k, (f, fac) in LINK_KEYS.items()}
        kw.update({f: str(lk[k]) for k, f in LINK_CHOICES.items()})
        links[kind] = _meas.LinkModel(**kw)
    links.setdefault("earth", links.get("dsn"))
    ck = params["clock"]
    clock = _meas.ClockModel(
        h0=float(ck["h0"]),
        hm2=float(ck["h_minus2"]),
        bias_sigma=float(ck["bias_m"]),
        drift_sigma=float(ck["drift_m_s"]),
    )
    return links, clock


def _parses(name):
    try:
        _trades.parse_architecture(name)
    except ValueError:
        return False  # reported by _check with its key
    return True


def is_honest(params):
    """Whether a case starts its drives honestly (``initial`` resolved to ``honest``)."""
    return params.get("initial") == "honest"


def case_start(params, track, model, sensors=None, architecture=None):
    """The :class:`lunarnav.study.rover_start.Start` of an honest case on ``track`` (None: known).

    ``sensors``: the case's :class:`lunarnav.aiding.models.rover.RoverSensors` with the Sun along
    the track for every architecture (default: built here, :func:`case_rover`).
    ``architecture``: the start of the rover that flies it (a Sun or star fix only if it
    carries the sensor); None: of a rover with every sensor of the case.
    """
    if not is_honest(params):
        return None
    if sensors is None:
        sensors = case_rover(params, track)
    if sensors.sun_elevation is None:  # the cameras find the Sun at the start whatever flies
        sensors = dataclasses.replace(
            sensors, sun_elevation=sun_elevation(params, track), sun_visible=sun_visible(params, track)
        )
    archs = params["architectures"] if architecture is None else [architecture]
    flown = {s for a in archs for s in _trades.parse_architecture(a).sensors}
    configured = {
        INITIAL_PARTS[k]: float(params[k]) * INITIAL_KEYS[k][1] for k in params["initial_configured"]
    }
    return _rover_start.honest_start(
        track,
        model,
        sensors,
        flown,
        configured,
        f"config.aiding.cases.{params['name']}",
        alignment_s=float(params["alignment_s"]),
    )


def start_keywords(start):
    """The aided filter's initial-knowledge keywords (SI) of a :class:`~lunarnav.study.rover_start.Start`."""
    vals = (start.position, start.velocity, start.level, start.heading)
    return {kw: float(v) for (kw, _f), v in zip(INITIAL_KEYS.values(), vals)}


def initial_knowledge(params, track=None, model=None, sensors=None, architecture=None):
    """The initial position, velocity, level and heading 1-sigma of a case as the aided
    filter's keywords (SI: m, m/s, rad; :data:`INITIAL_KEYS`).

    A ``known`` case: its ``initial_*`` keys. An ``honest`` case: :func:`case_start` on
    ``track`` with the IMU ``model`` (both needed then; ``sensors``, ``architecture`` as there).
    """
    if is_honest(params):
        if track is None or model is None:
            raise ValueError("initial_knowledge: an honest start needs the track and the IMU model")
        return start_keywords(case_start(params, track, model, sensors, architecture))
    return {kw: float(params[k]) * fac for k, (kw, fac) in INITIAL_KEYS.items()}


def run_architectures(params, track, model, sources, links, clock, architectures, rover, **kwargs):
    """:func:`lunarnav.aiding.trades.trades.run` of ``architectures``, each from its own start.

    A known case runs them in one call with the case's initial keys; an honest case groups
    them by their start (:func:`case_start` per architecture). ``kwargs`` go to ``run``.

    Returns
    -------
    (dict name -> ArchitectureResult, dict name -> str or None)
        The results in the order of ``architectures`` and the line of each one's start
        (:meth:`lunarnav.study.rover_start.Start.describe`; None for a known case).
    """
    if not is_honest(params):
        res = _trades.run(
            track,
            model,
            sources,
            links,
            clock,
            architectures,
            rover=rover,
            **initial_knowledge(params),
            **kwargs,
        )
        return res, dict.fromkeys(architectures)
    starts = {a: case_start(params, track, model, rover, a) for a in architectures}
    groups = {}
    for a, st in starts.items():
        kw = start_keywords(st)
        groups.setdefault(tuple(kw.values()), (kw, []))[1].append(a)
    res = {}
    for kw, archs in groups.values():
        res.update(_trades.run(track, model, sources, links, clock, archs, rover=rover, **kw, **kwargs))
    return {a: res[a] for a in architectures}, {a: st.describe() for a, st in starts.items()}


def sun_elevation(params, track):
    """The Sun's elevation along ``track`` at the case's epoch, (n,) [rad] (the ephemeris:
    :func:`lunarnav.sky.geometry.sky_geometry`)."""
    spec = _sky.SourceSpec(name="sun", kind="sun", mask=-0.5 * math.pi)
    return _sky.sky_geometry(track, params["scenario"]["epoch"], [spec])["sun"].elevation


def case_terrain(params):
    """The :class:`~lunarnav.sky.terrain_masks.TerrainOption` of a case's scenario, or None
    (the smooth sphere): the scenario's ``terrain:`` or the global ``sky.terrain``, stored in
    the params only when it is not ``none`` (:func:`lunarnav.study.sky_config.scenario_terrain`)."""
    return sky_config.terrain_option(
        params.get("terrain", "none"), f"config.scenarios.{params['scenario_name']}.terrain"
    )


def sun_visible(params, track):
    """Where the terrain does not hide the Sun (its skyline plus ``rover.sun_mask_deg``) along
    ``track``, (n,) bool, or None on the smooth sphere (:func:`case_terrain`;
    :func:`lunarnav.sky.geometry.sky_geometry` with the terrain masks)."""
    terrain = case_terrain(params)
    if terrain is None:
        return None
    spec = _sky.SourceSpec(name="sun", kind="sun", mask=float(params["rover"]["sun_mask_deg"]) * DEG)
    return _sky.sky_geometry(track, params["scenario"]["epoch"], [spec], terrain=terrain)["sun"].visible


def case_rover(params, track, architectures=None):
    """The rover sensors' settings of a case (:class:`lunarnav.aiding.models.rover.RoverSensors`, SI).

    The Sun's elevation along the track (for ``sun`` and ``star``) comes from the ephemeris
    (:func:`lunarnav.sky.geometry.sky_geometry`) at the scenario's epoch when one of
    ``architectures`` (default: the case's) flies either sensor; the sensors themselves are
    set per architecture by :func:`lunarnav.aiding.trades.trades.run` (or :func:`architecture_rover`).
    """
    r = params["rover"]
    archs = params["architectures"] if architectures is None else architectures
    needs_sun = any(set(_SUN_SENSORS) & set(_trades.parse_architecture(a).sensors) for a in archs)
    el = sun_elevation(params, track) if needs_sun else None
    vis = sun_visible(params, track) if needs_sun else None
    derived = {"sun_elevation": el, "sun_visible": vis, "dem_cell": dem_cell(params, track)}
    kw = {f: conv(r[key]) for key, (_, f, conv) in ROVER_KEYS.items()}
    for s in _sensors.REGISTRY:
        kw.update({name: derived[name] for name in s.derived})
    return _rover.RoverSensors(**kw)


def dem_cell(params, track):
    """The cell [m] of the finest DEM under a draped ``track``, the coarsest such cell along it
    (:func:`lunarnav.terrain.drape.smoothing_length` of the case's ``drape:`` stack): the cell part
    of a DEM height's noise (:mod:`lunarnav.aiding.models.rover`; also the radio fix's on a draped
    track, :func:`lunarnav.aiding.models.radiofix.radio_fix`); 0 on the smooth sphere."""
    option = case_scenario(params).drape(track.spec.name) if track.relief is not None else None
    if option is None:
        return 0.0
    u = track.r_m / np.linalg.norm(track.r_m, axis=1, keepdims=True)
    return _drape.smoothing_length(option.stack, u[:: max(1, u.shape[0] // 2000)])


def case_sources(params, track):
    """Source geometry of a case along a track.

    ``geometry: sky``: :func:`lunarnav.sky.geometry.sky_geometry` of the DSN stations, relay
    satellites and beacon of the ``sky:`` block (stored in the params) at the scenario's
    epoch, against the scenario's terrain masks where it has terrain (:func:`case_terrain`)
    -- the Earth and Sun bodies are not measured. ``geometry: synthetic``
    (:mod:`lunarnav.aiding.models.sources`): DSN as the Earth's centre at the configured sub-Earth
    point; relays: the configured constellation; beacon: at the track start plus the
    configured offset.
    """
    if params["geometry"] == "sky":
        specs = [s for s in sky_config.sky_sources(params["sky"]) if s.kind in ("dsn", "relay", "beacon")]
        terrain = case_terrain(params)
        return list(_sky.sky_geometry(track, params["scenario"]["epoch"], specs, terrain=terrain).values())
    e = params["earth"]
    out = [
        _sources.earth_source(
            track, e["sub_earth_lat_deg"] * DEG, e["sub_earth_lon_deg"] * DEG, name="dsn", kind="dsn"
        )
    ]
    rl = params["relay"]
    if rl["satellites"] > 0:
        els = _sources.relay_constellation(
            rl["satellites"],
            a=rl["a_km"] * KM,
            e=rl["e"],
            inc=rl["inc_deg"] * DEG,
            argp=rl["argp_deg"] * DEG,
            phase=rl["phase_deg"] * DEG,
        )
        out += _sources.relay_sources(track, els)
    b = params["beacon"]
    lat0, lon0 = float(track.lat[0]), float(track.lon[0])
    lat = lat0 + b["north_km"] * KM / _sources.R_MOON
    lon = lon0 + b["east_km"] * KM / (_sources.R_MOON * max(np.cos(lat0), 1e-9))
    out.append(_sources.beacon_source(track, lat, lon, b["mast_m"], b["rover_antenna_m"]))
    return out


def cube_inputs(params, track):
    """The scenario cube a case's Monte Carlo replays on ``track`` (empty list if none runs)."""
    mc = params["montecarlo"]
    if mc["architectures"] and track in mc["tracks"]:
        return [f"results/cubes/{params['scenario_name']}/{track}.nc"]
    return []


def product_files(params):
    """``results/aiding/{case}/{track}.nc`` of every track of a case."""
    return [f"results/aiding/{params['name']}/{t}.nc" for t in params["tracks"]]


def fault_files(cases):
    """The Monte Carlo products (``results/aiding/{case}/{track}.nc``) of the cases with measurement
    faults: the aiding report's fault-tolerance table reads them (none: the report as before)."""
    return [
        f"results/aiding/{c}/{t}.nc"
        for c, p in cases.items()
        if p.get("faults") and p["montecarlo"]["architectures"]
        for t in p["montecarlo"]["tracks"]
    ]


def observables_files(params):
    """``results/aiding/{case}/{track}-observables.nc`` of every Monte Carlo track of a case
    (the measurements the aided Monte Carlo's filter got; empty if the case runs none)."""
    mc = params["montecarlo"]
    if not mc["architectures"]:
        return []
    return [f"results/aiding/{params['name']}/{t}-observables.nc" for t in mc["tracks"]]


def output_files(cases):
    """The targets of rule all: summary table, Markdown, figure per case and the REPORT."""
    out = [
        f"results/aiding/{c}/{f}"
        for c in cases
        for f in ("summary.csv", "summary.md", "horizontal_3sigma.png", "scorecard.png", "scorecard.md")
    ]
    out += sensitivity_files(cases)
    return out + (["results/aiding/REPORT.md"] if cases else [])


def sensitivity_files(cases):
    """``results/aiding/{case}/sensitivity.csv`` of every case with a ``sensitivity`` key."""
    return [f"results/aiding/{c}/sensitivity.csv" for c, p in cases.items() if p.get("sensitivity")]


def parameters():
    """Keys a sweep may set as ``aiding.<key>``: dotted paths of :data:`DEFAULTS` leaves
    (e.g. ``links.relay.range_m``, ``relay.satellites``, ``beacon.mast_m``)."""
    out = []
    for k, v in DEFAULTS.items():
        if k in ("architectures", "montecarlo", "geometry", "initial", "alignment_s", *FAULT_KEYS):
            continue
        if isinstance(v, Mapping):
            for kk, vv in v.items():
                if isinstance(vv, Mapping):
                    out += [f"{k}.{kk}.{k3}" for k3 in vv]
                else:
                    out.append(f"{k}.{kk}")
        else:
            out.append(k)
    return tuple(out)


def is_parameter(path):
    """Whether ``path`` is one of :func:`parameters`."""
    return path in parameters()


def filter_architectures():
    """The architectures with the IMU in the loop (the aided filter)."""
    return tuple(a for a in _trades.ARCHITECTURES if _trades.ARCHITECTURE_KINDS[a][0])


def architecture_rover(params, name, track):
    """The :class:`lunarnav.aiding.models.rover.RoverSensors` architecture ``name`` flies (None: none)."""
    sensors = _trades.parse_architecture(name).sensors
    if not sensors:
        return None
    return dataclasses.replace(case_rover(params, track, [name]), sensors=sensors)


def is_montecarlo_architecture(name):
    """Whether the closed-loop Monte Carlo can fly architecture ``name``: the IMU in the loop
    (every rover sensor flies, the ZARU on the history's own gyro output:
    :mod:`lunarnav.aiding.montecarlo`)."""
    try:
        return _trades.parse_architecture(name).with_imu
    except ValueError:
        return False


def is_filter_architecture(name):
    """Whether ``name`` is an architecture with the IMU in the loop (fixed or a ``+`` combination)."""
    try:
        return _trades.parse_architecture(name).with_imu
    except ValueError:
        return False


def architecture_sources(name, sources):
    """:func:`lunarnav.aiding.trades.trades.architecture_sources`."""
    return _trades.architecture_sources(name, sources)


def case_with(config, case, overrides):
    """The params of aiding ``case`` with ``{dotted key: value}`` overrides, checked.

    For a covariance analysis (sweep points, sensitivity variants): the case's Monte Carlo
    and sensitivity keys are dropped (a sweep may run the case on other tracks).
    Raises a one-line ``ValueError`` naming the key.
    """
    cfg = copy.deepcopy(dict(config))
    block = copy.deepcopy(dict(cfg.get("aiding") or {}))
    block.pop("montecarlo", None)
    entry = copy.deepcopy(dict(block["cases"][case]))
    entry.pop("sensitivity", None)
    entry.pop("montecarlo", None)
    for path, value in overrides.items():
        if not is_parameter(path):
            fail(f"aiding.{path}", f"unknown aiding parameter; allowed: {', '.join(parameters())}")
        node = entry
        parts = path.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    block["cases"] = {case: entry}
    cfg["aiding"] = block
    return resolve_cases(cfg)[case]


def sensitivity_cases(config, case):
    """The params of every sensitivity variant of aiding ``case`` (empty if it has none).

    Each variant is the case with its ``sensitivity.variants[label]`` applied: dotted aiding
    keys as in :func:`case_with`, and ``imu`` (an IMU preset name) replacing the scenario's
    IMU. The first entry, ``"as configured"``, is the case itself.

    Returns
    -------
    dict label -> params (JSON-able, config units), each without ``sensitivity``.
    """
    base = resolve_cases(config)[case]
    sens = base["sensitivity"]
    if sens is None:
        return {}
    out = {"as configured": case_with(config, case, {})}
    for label, over in sens["variants"].items():
        over = dict(over)
        preset = over.pop("imu", None)
        try:
            p = case_with(config, case, over)
        except ValueError as exc:
            fail(f"config.aiding.cases.{case}.sensitivity.variants.{label}", str(exc))
        if preset is not None:
            p["scenario"]["imu"] = _imu.PRESETS[preset].to_config()
            p["scenario"]["imu_label"] = preset
        out[label] = p
    return out

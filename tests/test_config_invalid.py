"""A generated suite of invalid configurations: each refused before any job with one line naming the key.

Most cases run in process through :func:`lunarnav.study.check.check_study` (what
``workflow/rules/common.smk`` runs). A sample written as YAML text is read as the Snakefile
reads it, in process (``workflow/rules/yaml_guard.smk``'s loader, Snakemake's own
``configfile:`` loader, then ``check_study``), and one case per code path by which the
Snakefile refuses a configuration goes through a real ``snakemake -n`` (exit status 1,
exactly one line on stderr, nothing under results/): the YAML guard and ``common.smk``.

Cases are generated from the schema itself (every key of a scenario, an IMU mapping, a
track and ``limits``: wrong type, below and above its range, NaN and infinity) plus the
hand-written ones (unsafe names, non-string keys, aliases, depth, seeds,
resources). Expected ranges are the ones a navigation engineer sets (docs in the schema).
"""

import copy
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from snakemake.common.configfile import load_configfile
from snakemake.utils import update_config

from lunarnav.study import check as study
from lunarnav.study import config as C
from lunarnav.study import yaml_loader

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = C.load_schema()
DEFS = SCHEMA["$defs"]

#: A small valid study: one scenario, one track, a short run, no sweeps.
BASE = {
    "seed": 7,
    "maxima_histories": 0,
    "scenarios": {"s": {"tracks": ["circle"], "histories": 2, "duration_h": 1 / 60, "histories_per_job": 1}},
}


def _with(path, value, base=BASE):
    """``base`` with the value at ``path`` (tuple of keys) set (``...``: removed)."""
    c = copy.deepcopy(base)
    node = c
    for key in path[:-1]:
        node = node.setdefault(key, {})
    if value is ...:
        node.pop(path[-1])
    else:
        node[path[-1]] = value
    return c


def _resolved(node):
    return C._resolve_ref(SCHEMA, node)


def _numeric_cases(prefix, props, path_of):
    """Wrong type, out of range, NaN, inf for every numeric key of ``props``."""
    out = []
    for key, node in props.items():
        node = _resolved(node)
        if node.get("type") not in ("number", "integer"):
            continue
        where = f"{prefix}.{key}"
        bad = ["12", True, [1.0], {"x": 1}, math.nan, math.inf, -math.inf]
        if node.get("type") == "integer":
            bad.append(1.5)
        if "minimum" in node:
            bad.append(node["minimum"] - max(1, abs(node["minimum"])) * 0.5)
        if "exclusiveMinimum" in node:
            bad.append(node["exclusiveMinimum"])
        if "maximum" in node:
            bad.append(node["maximum"] * 2 + 1)
        for value in bad:
            out.append(pytest.param(path_of(key), value, where, id=f"{where}={value!r}"))
    return out


def _enum_cases(prefix, props, path_of):
    out = []
    for key, node in props.items():
        node = _resolved(node)
        if "enum" in node:
            for value in ("nonsense", 3, None):
                if value not in node["enum"]:
                    out.append(
                        pytest.param(path_of(key), value, f"{prefix}.{key}", id=f"{prefix}.{key}={value!r}")
                    )
    return out


SCENARIO = DEFS["scenario"]["properties"]
IMU = DEFS["imu_mapping"]["properties"]
TRACK = DEFS["track"]["properties"]
LIMITS = SCHEMA["properties"]["limits"]["properties"]

GENERATED = (
    _numeric_cases("config.scenarios.s", SCENARIO, lambda k: ("scenarios", "s", k))
    + _enum_cases("config.scenarios.s", SCENARIO, lambda k: ("scenarios", "s", k))
    + _numeric_cases("config.scenarios.s.imu", IMU, lambda k: ("scenarios", "s", "imu", k))
    + _numeric_cases("config.tracks.circle", TRACK, lambda k: ("tracks", "circle", k))
    + _enum_cases("config.tracks.circle", TRACK, lambda k: ("tracks", "circle", k))
    + _numeric_cases("config.limits", LIMITS, lambda k: ("limits", k))
    + _numeric_cases(
        "config",
        {k: v for k, v in SCHEMA["properties"].items() if k in ("seed", "maxima_histories")},
        lambda k: (k,),
    )
)


def _unknown_and_missing():
    out = []
    for path, where in [
        ((), "config"),
        (("scenarios", "s"), "config.scenarios.s"),
        (("scenarios", "s", "imu"), "config.scenarios.s.imu"),
        (("limits",), "config.limits"),
        (("tracks", "circle"), "config.tracks.circle"),
    ]:
        out.append(pytest.param((*path, "colour"), "red", where, id=f"unknown key under {where}"))
    out.append(pytest.param(("scenarios",), ..., "config", id="missing scenarios"))
    out.append(pytest.param(("scenarios", "s", "tracks"), ..., "config.scenarios.s", id="missing tracks"))
    out.append(pytest.param(("scenarios",), {}, "config.scenarios", id="no scenario"))
    out.append(
        pytest.param(("scenarios", "s", "tracks"), [], "config.scenarios.s.tracks", id="empty track list")
    )
    out.append(
        pytest.param(("scenarios", "s", "tracks"), {}, "config.scenarios.s.tracks", id="empty track map")
    )
    out.append(
        pytest.param(
            ("scenarios", "s", "tracks"), ["nowhere"], "config.scenarios.s.tracks[0]", id="unknown track"
        )
    )
    out.append(
        pytest.param(
            ("scenarios", "s", "imu"), "consumer-grade", "config.scenarios.s.imu", id="unknown IMU preset"
        )
    )
    out.append(
        pytest.param(
            ("scenarios", "s", "imu"),
            {"preset": "nope"},
            "config.scenarios.s.imu.preset",
            id="unknown IMU preset in mapping",
        )
    )
    out.append(pytest.param(("epoch",), "yesterday", "config.epoch", id="epoch text"))
    out.append(pytest.param(("epoch",), "2006-05-01T00:00:00+02:00", "config.epoch", id="epoch not UTC"))
    out.append(
        pytest.param(
            ("scenarios", "s", "duration_h"),
            7.0,
            "config.scenarios.s.duration_h",
            id="duration beyond the 6-h track",
        )
    )
    return out


UNSAFE_NAMES = [
    "a/b",
    "../evil",
    "..",
    ".",
    "a b",
    "",
    "-lead",
    "x" * 65,
    "naïve",
    "a\\b",
    "a:b",
    "a\nb",
    "~home",
    "$HOME",
    "*",
    "a|b",
]


def _names():
    out = []
    for name in UNSAFE_NAMES:
        out.append(
            pytest.param(
                ("scenarios", name), {"tracks": ["circle"]}, "config.scenarios", id=f"scenario name {name!r}"
            )
        )
        out.append(
            pytest.param(
                ("scenarios", "s", "tracks"),
                {name: {"preset": "circle"}},
                "config.scenarios.s.tracks",
                id=f"inline track name {name!r}",
            )
        )
        out.append(
            pytest.param(("tracks", name), {"preset": "circle"}, "config.tracks", id=f"track name {name!r}")
        )
    for name in [
        "report.html",
        "README.md",
        "readme.md",
        "Tracks",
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
        "noise",
    ]:
        out.append(
            pytest.param(
                ("scenarios", name),
                {"tracks": ["circle"]},
                "config.scenarios",
                id=f"reserved scenario name {name!r}",
            )
        )
    out.append(
        pytest.param(("scenarios", "S"), {"tracks": ["circle"]}, "config.scenarios", id="case-only duplicate")
    )
    out.append(
        pytest.param(
            ("tracks",),
            {"cruise": {"preset": "straight"}, "Cruise": {"preset": "circle"}},
            "config.tracks",
            id="case-only duplicate track",
        )
    )
    out.append(
        pytest.param(
            ("scenarios", "s", "tracks"),
            {"up": {"preset": "circle"}, "UP": {"preset": "circle"}},
            "config.scenarios.s.tracks",
            id="case-only duplicate inline track",
        )
    )
    out.append(
        pytest.param(("tracks", "../../../ESCAPED"), {"preset": "circle"}, "config.tracks", id="escape")
    )
    out.append(
        pytest.param(
            ("scenarios", "s", "tracks"),
            {"../../../ESCAPED": {"preset": "circle"}},
            "config.scenarios.s.tracks",
            id="inline escape",
        )
    )
    out.append(
        pytest.param(("scenarios", "s", "tracks"), [3], "config.scenarios.s.tracks[0]", id="track integer 3")
    )
    return out


def _keys_and_structure():
    bomb = ["x"] * 10
    for _ in range(7):
        bomb = [bomb] * 10
    deep = []
    for _ in range(40):
        deep = [deep]
    return [
        pytest.param(("scenarios", 1), {"tracks": ["circle"]}, "config.scenarios", id="scenario key 1"),
        pytest.param(("scenarios", True), {"tracks": ["circle"]}, "config.scenarios", id="scenario key true"),
        pytest.param(("scenarios", None), {"tracks": ["circle"]}, "config.scenarios", id="scenario key null"),
        pytest.param(("tracks", 7), {"preset": "circle"}, "config.tracks", id="track key 7"),
        pytest.param(
            ("scenarios", "s", "tracks"), {7: None}, "config.scenarios.s.tracks", id="inline track key 7"
        ),
        pytest.param(("scenarios", "s", "imu"), {1.5: 2}, "config.scenarios.s.imu", id="imu key 1.5"),
        pytest.param(("sweeps",), {2: {"base": "s"}}, "config.sweeps", id="sweep key 2"),
        pytest.param(("scenarios", "s", "histories"), bomb, "config.scenarios.s.histories", id="alias bomb"),
        pytest.param(("scenarios", "s", "imu"), deep, "config.scenarios.s.imu", id="deeply nested"),
        pytest.param(("seed",), 2**64, "config.seed", id="seed 2^64"),
        pytest.param(("seed",), 2**70, "config.seed", id="seed 2^70"),
        pytest.param(("seed",), -1, "config.seed", id="seed -1"),
        pytest.param(("seed",), "214354", "config.seed", id="seed string"),
    ]


#: A sweep of 30^4 = 810,000 valid points: refused by its job count alone.
GRID_30_4 = {
    "rate_hz": list(range(1, 31)),
    **{
        p: [i / 100 for i in range(1, 31)]
        for p in ("imu.gyro_bias_deg_per_h", "imu.accel_bias_mg", "imu.gyro_arw_deg_per_sqrt_h")
    },
}


def _sweeps():
    ok = {"base": "s", "method": "lincov", "grid": {"imu.gyro_bias_deg_per_h": [0.01, 0.1]}}
    cases = [
        ({**ok, "method": "exact"}, "config.sweeps.w.method"),
        ({**ok, "base": "missing"}, "config.sweeps.w.base"),
        ({k: v for k, v in ok.items() if k != "grid"}, "config.sweeps.w"),
        ({**ok, "grid": {}}, "config.sweeps.w.grid"),
        ({**ok, "grid": {"imu.gyro_bias_deg_per_h": []}}, "config.sweeps.w.grid.imu.gyro_bias_deg_per_h"),
        (
            {**ok, "grid": {"imu.gyro_bias_deg_per_h": [1e9]}},
            "config.sweeps.w.grid.imu.gyro_bias_deg_per_h[0]",
        ),
        (
            {**ok, "grid": {"imu.gyro_bias_deg_per_h": ["1e9"]}},
            "config.sweeps.w.grid.imu.gyro_bias_deg_per_h[0]",
        ),
        ({**ok, "grid": {"imu.accel_bias_mg": [-1]}}, "config.sweeps.w.grid.imu.accel_bias_mg"),
        ({**ok, "grid": {"imu.nonsense": [1]}}, "config.sweeps.w.grid.imu.nonsense"),
        ({**ok, "grid": {"rate_hz": ["fast"]}}, "config.sweeps.w.grid.rate_hz"),
        ({**ok, "grid": {"rate_hz": [math.nan]}}, "config.sweeps.w.grid.rate_hz[0]"),
        ({**ok, "grid": {"speed_profile": ["a/b"]}}, "config.sweeps.w.grid.speed_profile[0]"),
        ({**ok, "grid": {"imu": ["x" * 65]}}, "config.sweeps.w.grid.imu[0]"),
        ({**ok, "grid": {"imu": [".."]}}, "config.sweeps.w.grid.imu"),
        ({**ok, "tracks": ["nowhere"]}, "config.sweeps.w.tracks"),
        ({**ok, "fixed": {"histories": 5}}, "config.sweeps.w.fixed.histories"),
        ({**ok, "colour": 1}, "config.sweeps.w"),
        ({**ok, "grid": GRID_30_4}, "config.sweeps.w.grid: the sweep 'w' has 810000 points"),
    ]
    return [
        pytest.param(("sweeps", "w"), entry, where, id=f"sweep {i}: {where}")
        for i, (entry, where) in enumerate(cases)
    ] + [
        pytest.param(("sweeps", "W"), ok, "config.sweeps", id="sweep case-only duplicate"),
    ]


def _resources():
    s = ("scenarios", "s")
    return [
        pytest.param((*s, "histories"), 1_000_000, "config.scenarios.s.histories", id="1e6 histories"),
        pytest.param(
            s,
            # every sample archived in float64: 1000 x 2,160,001 x 9 x 8 B = 156 GB per track
            {
                "tracks": ["circle", "straight"],
                "histories": 1000,
                "rate_hz": 100,
                "archive": {"store_every_s": 0.01, "dtype": "float64"},
            },
            "config.scenarios.s.histories",
            id="1000 histories at 100 Hz, all archived",
        ),
        pytest.param(
            s,
            # one job holding 10000 x 21601 x 9 float64 (15.6 GB) of archived errors
            {
                "tracks": ["circle"],
                "histories": 10000,
                "histories_per_job": 10000,
                "archive": {"store_every_s": 1, "dtype": "float64"},
            },
            "config.scenarios.s.histories_per_job",
            id="one job of 10000 histories at full rate",
        ),
        pytest.param(
            s,
            {"tracks": ["circle"], "histories": 100000, "histories_per_job": 1, "duration_h": 1 / 60},
            "config.scenarios.s.histories_per_job",
            id="100000 jobs",
        ),
        pytest.param(("limits", "disk_gb"), 1e-6, "config.scenarios.s.histories", id="tiny disk budget"),
        pytest.param(("limits", "memory_gb_per_job"), 0.01, "config.scenarios.s", id="tiny memory budget"),
        pytest.param(("limits", "jobs"), 3, "config.scenarios.s.histories_per_job", id="tiny job budget"),
    ]


CASES = GENERATED + _unknown_and_missing() + _names() + _keys_and_structure() + _sweeps() + _resources()
SWEEP_DUP = {"sweeps": {"w": {"base": "s", "method": "lincov", "grid": {"imu.gyro_bias_deg_per_h": [0.01]}}}}


def _case_config(path, value):
    base = BASE
    if path[:2] == ("sweeps", "W"):
        base = {**BASE, **SWEEP_DUP}
    if path[0] == "tracks" and len(path) == 3:
        base = {**BASE, "tracks": {"circle": {}}}
    return _with(path, value, base)


def test_the_suite_is_big_enough():
    assert len(CASES) >= 200


def test_the_base_configuration_is_valid():
    st = study.check_study(BASE)
    assert list(st.scenarios) == ["s"]


@pytest.mark.parametrize("path, value, where", CASES)
def test_invalid_configuration_is_one_line_naming_the_key(path, value, where):
    cfg = _case_config(path, value)
    with pytest.raises(ValueError) as err:
        study.check_study(cfg)
    text = str(err.value)
    assert "\n" not in text, text
    assert len(text) < 1000, text
    assert text.startswith(where), f"expected {where!r} first, got: {text}"
    assert re.match(r"^config[.\[:]", text)


@pytest.mark.parametrize("path, value, where", _resources() + [_sweeps()[-2]])
def test_oversized_study_is_refused_with_the_numbers_and_the_limit(path, value, where):
    with pytest.raises(ValueError) as err:
        study.check_study(_case_config(path, value))
    text = str(err.value)
    assert re.search(r"\d+(\.\d+)? (MB|GB|TB) |\d+ (jobs|points)", text), text
    assert "config.limits." in text and "config.limits.enforce: false" in text, text


def test_limits_enforce_false_is_the_explicit_override():
    cfg = _with(("scenarios", "s", "histories"), 1_000_000)
    cfg["limits"] = {"enforce": False}
    st = study.check_study(cfg)
    (line,) = st.estimate_lines()
    # one track: tracks, noise, lincov, cube, figures + 1e6 one-history batches;
    # per scenario: budget, tables, maxima, report, allan, archive
    assert line.startswith("lunarnav estimate: scenario s:") and line.endswith(", 1000011 jobs")


# ------------------------------------------------------------------ through Snakemake
SNAKEMAKE_SAMPLE = [
    ("scenario key 1", "scenarios:\n  1: {tracks: [circle]}\n"),
    ("scenario key true", "scenarios:\n  true: {tracks: [circle]}\n"),
    ("track key 7", "tracks:\n  7: {preset: circle}\nscenarios:\n  s: {tracks: [circle]}\n"),
    ("inline escape", 'scenarios:\n  s:\n    tracks: {"../../../ESCAPED": {preset: circle}}\n'),
    ("inline a/b", 'scenarios:\n  s:\n    tracks: {"a/b": {preset: circle}}\n'),
    ("README.md scenario", "scenarios:\n  README.md: {tracks: [circle]}\n"),
    ("seed 2^64", "seed: 18446744073709551616\nscenarios:\n  s: {tracks: [circle]}\n"),
    ("accel 1e300", "scenarios:\n  s: {tracks: [circle], imu: {accel_bias_mg: 1.0e+300}}\n"),
    ("accel '1e6'", "scenarios:\n  s: {tracks: [circle], imu: {accel_bias_mg: 1e6}}\n"),
    ("nan rate", "scenarios:\n  s: {tracks: [circle], rate_hz: .nan}\n"),
    ("histories 1e6", "scenarios:\n  s: {tracks: [circle, straight], histories: 1000000}\n"),
    (
        "1000 at 100 Hz, all archived",
        "scenarios:\n  s: {tracks: [circle, straight], histories: 1000, rate_hz: 100,\n"
        "      archive: {store_every_s: 0.01, dtype: float64}}\n",
    ),
    (
        "alias bomb",
        "a: &a [x, x, x, x, x, x, x, x, x, x]\n"
        + "".join(f"{n}: &{n} [{', '.join(['*' + p] * 10)}]\n" for p, n in zip("abcde", "bcdef"))
        + "scenarios:\n  s: {tracks: [circle], histories: *f}\n",
    ),
    ("deep", "scenarios:\n  s: {tracks: [circle], histories: " + "[" * 100 + "]" * 100 + "}\n"),
    (
        "30^4 sweep",
        yaml.safe_dump(
            {
                "scenarios": {"s": {"tracks": ["circle"]}},
                "sweeps": {"big": {"base": "s", "method": "lincov", "grid": GRID_30_4}},
            }
        ),
    ),
    ("unknown key", "scenarios:\n  s: {tracks: [circle], colour: red}\n"),
]


#: One sample per code path by which the Snakefile refuses a configuration, through a real
#: ``snakemake -n``: the YAML guard (``workflow/rules/yaml_guard.smk``: nested deeper than the
#: loader reads) and ``workflow/rules/common.smk`` (``check_study``: a name that would escape
#: results/, the hostile case of the rest). Every other sample takes one of these two paths and
#: differs only in what the loaders and ``check_study`` make of its text, which
#: :func:`test_the_snakefile_refuses_the_yaml_text_in_one_line` asserts in process.
THROUGH_SNAKEMAKE = ("deep", "inline escape")

#: The Snakefile's schema (``workflow/rules/common.smk``: SCHEMA).
SNAKEFILE_SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"


def _read_as_the_snakefile_does(path):
    """config/config.yaml as the Snakefile reads it before any job, in process.

    ``yaml_guard.smk`` (:func:`lunarnav.study.yaml_loader.load_yaml`), then ``configfile:``
    (Snakemake's ``load_configfile`` merged into the empty config with ``update_config``, as
    ``Workflow.configfile`` does), then ``common.smk``'s ``check_study`` against the schema.
    Each of them refuses with a ``ValueError`` whose text the Snakefile writes to stderr as
    it is before ``sys.exit(1)``.
    """
    yaml_loader.load_yaml(path)
    config = {}
    update_config(config, load_configfile(path))
    return study.check_study(config, SNAKEFILE_SCHEMA)


@pytest.mark.parametrize("label, text", SNAKEMAKE_SAMPLE, ids=[s[0] for s in SNAKEMAKE_SAMPLE])
def test_the_snakefile_refuses_the_yaml_text_in_one_line(tmp_path, monkeypatch, label, text):
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "config.yaml").write_text(text)
    monkeypatch.chdir(tmp_path)  # the Snakefile reads the path relative to the working directory
    with pytest.raises(ValueError) as err:
        _read_as_the_snakefile_does("config/config.yaml")
    said = str(err.value)
    assert "\n" not in said and said.strip() == said and said, said
    assert said.startswith("config"), said


def _workdir(path, text):
    (path / "workflow").symlink_to(ROOT / "workflow")
    (path / "Snakefile").symlink_to(ROOT / "Snakefile")
    (path / "config").mkdir()
    (path / "config" / "config.yaml").write_text(text)
    return path


@pytest.mark.slow
@pytest.mark.parametrize(
    "label, text",
    [s for s in SNAKEMAKE_SAMPLE if s[0] in THROUGH_SNAKEMAKE],
    ids=[s[0] for s in SNAKEMAKE_SAMPLE if s[0] in THROUGH_SNAKEMAKE],
)
def test_snakemake_refuses_with_one_line(tmp_path, label, text):
    work = _workdir(tmp_path, text)
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "-n", "--cores", "1"],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
        check=False,
        env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "PYTHONPATH": str(ROOT / "src")},
    )
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert len(lines) == 1, proc.stderr[-2000:]
    assert lines[0].startswith("config"), lines[0]
    assert "Traceback" not in proc.stderr + proc.stdout
    assert not (work / "results").exists()
    assert not (tmp_path.parent / "ESCAPED.nc").exists()


# ------------------------------------------------------------- every problem at once
def test_every_problem_is_reported_at_once_one_line_each():
    cfg = copy.deepcopy(BASE)
    cfg["scenarios"]["s"].update({"histories": 0, "rate_hz": -1.0, "colour": "red"})
    cfg["scenarios"]["t"] = {"tracks": ["circle"], "duration_h": -2.0}
    with pytest.raises(C.ConfigError) as err:
        study.check_study(cfg)
    lines = str(err.value).splitlines()
    assert lines == list(err.value.problems)
    # four independent problems in two scenarios, none hidden behind "... more problems"
    assert len(lines) == 4, lines
    assert "more problem" not in str(err.value)
    starts = sorted(line.split(":")[0] for line in lines)
    assert starts == [
        "config.scenarios.s",
        "config.scenarios.s.histories",
        "config.scenarios.s.rate_hz",
        "config.scenarios.t.duration_h",
    ]
    assert all(re.match(r"^config[.\[:]", line) and len(line) < 1000 for line in lines)
    assert isinstance(err.value, ValueError)  # callers catching ValueError still do


@pytest.mark.parametrize(
    ("path", "typo", "meant"),
    [
        (("scenarios", "s"), "histores", "histories"),
        (("scenarios", "s"), "duraton_h", "duration_h"),
        (("scenarios", "s"), "Rate_hz", "rate_hz"),
        ((), "maxima_historys", "maxima_histories"),
        ((), "seeed", "seed"),
    ],
)
def test_a_misspelt_key_is_told_the_nearest_valid_key(path, typo, meant):
    cfg = _with((*path, typo), 1)
    with pytest.raises(ValueError) as err:
        study.check_study(cfg)
    where = ".".join(("config", *path))
    assert str(err.value) == f"{where}: unknown key {typo!r}; did you mean {meant!r}?"


def test_an_unknown_key_far_from_any_valid_one_lists_the_allowed_keys():
    with pytest.raises(ValueError) as err:
        study.check_study(_with(("scenarios", "s", "colour"), "red"))
    text = str(err.value)
    assert text.startswith("config.scenarios.s: unknown key 'colour'; allowed keys: ")
    allowed = text.split("allowed keys: ")[1].split(", ")
    assert allowed == sorted(DEFS["scenario"]["properties"])


# ------------------------------------------------------------------ found by benchmarks/hostile_probe.py
def test_every_numeric_bound_of_the_schema_is_a_number():
    # YAML 1.1 (PyYAML) reads 1.0e12 without an exponent sign as a string: a bound of the schema
    # spelt so made jsonschema raise a TypeError on every value of the key (published.navi613.cond_max)
    bad = []

    def walk(node, where):
        if isinstance(node, dict):
            for k, v in node.items():
                if k in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum", "default"):
                    if k != "default" and (isinstance(v, bool) or not isinstance(v, (int, float))):
                        bad.append(f"{where}.{k} = {v!r}")
                walk(v, f"{where}.{k}")
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, f"{where}[{i}]")

    walk(SCHEMA, "schema")
    assert not bad, bad


def test_published_cond_max_is_checked_not_a_traceback():
    for key in ("cond_max", "cond_max_sensitivity"):
        ok = 5000.0 if key == "cond_max" else [5000.0]
        study.check_study({**BASE, "published": {"navi613": {key: ok}}})
        big = 1e13 if key == "cond_max" else [1e13]
        with pytest.raises(ValueError) as err:
            study.check_study({**BASE, "published": {"navi613": {key: big}}})
        text = str(err.value)
        assert text.startswith(f"config.published.navi613.{key}") and "\n" not in text, text


@pytest.mark.parametrize("value", [1e300, 100_001, 10**30])
def test_aided_monte_carlo_histories_have_a_maximum(value):
    # 1e300 histories passed the check and failed inside the aiding job (np.arange of 1e300)
    cfg = {**BASE, "aiding": {"cases": {"c": {"scenario": "s", "montecarlo": {"histories": value}}}}}
    with pytest.raises(ValueError) as err:
        study.check_study(cfg)
    text = str(err.value)
    assert text.startswith("config.aiding.cases.c.montecarlo.histories") and "\n" not in text, text
    assert "100000" in text, text

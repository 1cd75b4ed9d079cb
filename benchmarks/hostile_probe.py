"""The hostile user probe: invalid configurations for every leaf key of the schema, counted.

Run ``PYTHONPATH=src python benchmarks/hostile_probe.py [--snakemake N]``. From the schema
(``workflow/schemas/config.schema.yaml``, :func:`lunarnav.study.config.load_schema`) it builds,
for every leaf key reachable from a small valid study (one scenario, one track, one aiding case
with a fault and a gate, one sweep, the sky and published blocks), a catalogue of invalid values
by the key's type: wrong types, NaN, +-inf, below its minimum and above its maximum, huge,
an integer's fraction, enum values outside the enum, empty lists and strings, unknown keys of
every mapping; then the file-level ones (duplicate YAML keys, nesting 3,000 deep, an alias bomb).
Each goes through the project's check in process (:func:`lunarnav.study.check.check_study`,
what ``workflow/rules/common.smk`` runs; the YAML ones through
:func:`lunarnav.study.yaml_loader.load_yaml` first, as Snakemake's loader sees the file) and a
sample through a real ``snakemake -n`` in a temporary copy of the workflow (symlinks to this
checkout, as ``benchmarks/config_refusal.py``). Counted:

* refused in one line (a ``ValueError`` of one line starting ``config``; Snakemake: exit 1,
  no traceback);
* a traceback of the project's own (any other exception, or a message of several lines);
* a hang (no answer within the timeout);
* a documented leniency: a value above any physical range (``huge 1e300``) accepted on a key
  whose schema node carries an ``x-leniency`` note (the one home of the list: the schema;
  ``config/README.md`` lists them, generated from it), e.g. a correlation time, for which any
  positive value is a valid model;
* silently accepted.

It prints the counts, every traceback and every accepted case (an accepted value is not
necessarily wrong: a nullable key takes ``None``, a free name any string -- read the list), and
its run time. Not part of the test suite.
"""

import argparse
import copy
import math
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

import yaml

from lunarnav.study import check as study
from lunarnav.study import config as C
from lunarnav.study import yaml_loader

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = C.load_schema()

#: A small valid study holding one of every container the probe fills.
BASE = {
    "seed": 7,
    "maxima_histories": 0,
    "tracks": {"loop": {"preset": "circle"}},
    "scenarios": {
        "s": {"tracks": ["circle", "loop"], "histories": 2, "duration_h": 1 / 60, "histories_per_job": 1}
    },
    "aiding": {
        "cases": {
            "c": {
                "scenario": "s",
                "gate": {"p_false": 0.01},
                "faults": [{"kind": "step", "target": "relay1", "start_s": 10, "size": 1.0}],
            }
        },
        "faults": [{"kind": "outlier", "target": "beacon", "rate": 0.01, "size": 20.0}],
    },
    "sweeps": {"w": {"base": "s", "method": "lincov", "grid": {"imu.gyro_bias_deg_per_h": [0.01, 0.1]}}},
}
#: The name a mapping of names is probed under (its key in BASE).
NAMES = {("tracks",): "loop", ("scenarios",): "s", ("aiding", "cases"): "c", ("sweeps",): "w"}
TIMEOUT_S = 30


def _resolve(node):
    """``node`` with its ``$ref`` resolved and an ``anyOf`` of null and one schema taken as that schema."""
    node = C._resolve_ref(SCHEMA, node)
    alts = [a for a in node.get("anyOf", ()) if a.get("type") != "null"]
    if len(alts) == 1:
        node = C._resolve_ref(SCHEMA, alts[0])
    return node


def _types(node):
    t = node.get("type")
    return set(t) if isinstance(t, list) else {t} if t else set()


def leaves(node=None, path=(), depth=0):
    """``(path, node)`` of every leaf key under ``node`` (the schema's root by default)."""
    node = _resolve(node if node is not None else SCHEMA)
    if depth > 12:
        return
    props = node.get("properties")
    addl = node.get("additionalProperties")
    if props:
        yield path, node  # the mapping itself (its unknown keys)
        for k, sub in props.items():
            yield from leaves(sub, (*path, k), depth + 1)
    elif isinstance(addl, dict) and path in NAMES:
        yield path, node
        yield from leaves(addl, (*path, NAMES[path]), depth + 1)
    elif (
        "array" in _types(node)
        and isinstance(node.get("items"), dict)
        and _resolve(node["items"]).get("properties")
    ):
        yield path, node
        yield from leaves(node["items"], (*path, 0), depth + 1)
    elif path:
        yield path, node


def bad_values(node):
    """Invalid values for a leaf of schema ``node`` (label, value)."""
    node = _resolve(node)
    types = _types(node)
    out = []
    if "properties" in node or ("object" in types and node.get("additionalProperties") is False):
        out += [("unknown key", {"colour_of_the_sky": 1}), ("a list for a mapping", [1]), ("a string", "x")]
        return out
    if "object" in types:  # a mapping of names
        return [("a list for a mapping", [1]), ("a string", "x"), ("a number", 3)]
    if "enum" in node:
        for v in ("nonsense", 3, "", [node["enum"][0]]):
            if v not in node["enum"]:
                out.append((f"enum {v!r}", v))
        return out
    if types & {"number", "integer"}:
        out += [
            ("string '12'", "12"),
            ("bool", True),
            ("list", [1.0]),
            ("mapping", {"x": 1}),
            ("nan", math.nan),
            ("inf", math.inf),
            ("-inf", -math.inf),
            ("huge 1e300", 1e300),
            ("-huge -1e300", -1e300),
        ]
        if "null" not in types:
            out.append(("null", None))
        if "integer" in types and "number" not in types:
            out.append(("fraction 1.5", 1.5))
        lo = node.get("minimum", node.get("exclusiveMinimum"))
        if isinstance(lo, (int, float)):
            out.append(("below min", lo - max(1.0, abs(lo)) * 0.5))
        if isinstance(node.get("exclusiveMinimum"), (int, float)):
            out.append(("at exclusive min", node["exclusiveMinimum"]))
        hi = node.get("maximum", node.get("exclusiveMaximum"))
        if isinstance(hi, (int, float)):
            out.append(("above max", hi + max(1.0, abs(hi))))
        return out
    if "array" in types:
        out += [("a string for a list", "x"), ("mapping for a list", {"x": 1}), ("list of null", [None])]
        if node.get("minItems", 0) >= 1:
            out.append(("empty list", []))
        out.append(("deep list", [[[[[1]]]]]))
        return out
    if "boolean" in types:
        return [("string 'yes'", "yes"), ("integer 2", 2), ("list", [True])]
    if "string" in types:
        out += [("integer 3", 3), ("list", ["a"]), ("mapping", {"a": 1}), ("a name nothing has", "nonesuch9")]
        if "null" not in types:
            out.append(("null", None))
        if node.get("minLength", 0) >= 1 or "pattern" in node or "$ref" in node:
            out.append(("empty string", ""))
        return out
    return out


def _set(cfg, path, value):
    node = cfg
    for key in path[:-1]:
        if isinstance(key, int):
            node = node[key]
        else:
            node = node.setdefault(key, {})
            if not isinstance(node, (dict, list)):
                raise KeyError(path)
    node[path[-1]] = value


def catalogue():
    """``[(label, config or None, yaml text or None, leniency or None)]``: every generated case
    (``leniency``: the key's ``x-leniency`` note when the value is the huge one)."""
    out = []
    for path, node in leaves():
        note = _resolve(node).get("x-leniency")
        for label, value in bad_values(node):
            cfg = copy.deepcopy(BASE)
            if label == "unknown key":
                try:
                    target = cfg
                    for k in path:
                        target = target[k] if not isinstance(target, dict) else target.setdefault(k, {})
                    if not isinstance(target, dict):
                        continue
                    target["colour_of_the_sky"] = 1
                except (KeyError, IndexError, TypeError):
                    continue
            else:
                try:
                    _set(cfg, path, value)
                except (KeyError, IndexError, TypeError):
                    continue
            where = ".".join(str(p) for p in path) or "config"
            out.append((f"{where} = {label}", cfg, None, note if label == "huge 1e300" else None))
    base = yaml.safe_dump(BASE, sort_keys=False)
    out.append(
        (
            "duplicate key (histories twice)",
            None,
            base.replace("histories: 2\n", "histories: 2\n    histories: 2000\n", 1),
            None,
        )
    )
    out.append(("duplicate top-level key", None, base + "seed: 8\n", None))
    out.append(("nesting 3000 deep", None, base + "sky: " + "[" * 3000 + "]" * 3000 + "\n", None))
    out.append(
        (
            "nesting 100 deep mappings",
            None,
            base + "published: " + "{a: " * 100 + "1" + "}" * 100 + "\n",
            None,
        )
    )
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [{', '.join(['*' + p] * 10)}]\n" for p, c in zip("abcdefgh", "bcdefghi")
    )
    out.append(("alias bomb under an unknown key", None, base + bomb, None))
    out.append(("empty file", None, "", None))
    out.append(("a list at the top", None, "- 1\n- 2\n", None))
    out.append(("tab indentation", None, "scenarios:\n\ts: {tracks: [circle]}\n", None))
    return out


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout


def classify(cfg, text):
    """``(kind, message)``: kind one of refused, traceback, hang, accepted."""
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(TIMEOUT_S)
    try:
        if text is not None:
            with tempfile.TemporaryDirectory() as tmp:
                p = Path(tmp) / "config.yaml"
                p.write_text(text)
                cfg = yaml_loader.load_yaml(p)
        study.check_study(cfg)
        return "accepted", ""
    except _Timeout:
        return "hang", f"no answer in {TIMEOUT_S} s"
    except ValueError as exc:
        msg = str(exc)
        if "\n" in msg or not (msg.startswith("config") or text is not None):
            return "traceback", "".join(traceback.format_exception(exc)[-3:])
        return "refused", msg
    except Exception as exc:  # noqa: BLE001 - what the probe is for
        return "traceback", "".join(traceback.format_exception(exc)[-3:])
    finally:
        signal.alarm(0)


def snakemake_dry_run(cfg, text, timeout=180):
    """A real ``snakemake -n`` on the case: ``(kind, message)``."""
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "workflow").symlink_to(ROOT / "workflow")
        (work / "Snakefile").symlink_to(ROOT / "Snakefile")
        (work / "docs").symlink_to(ROOT / "docs")  # the archive rule's input docs/dataset.md
        (work / "config").mkdir()
        (work / "config" / "config.yaml").write_text(text if text is not None else yaml.safe_dump(cfg))
        try:
            proc = subprocess.run(
                [sys.executable, "-m", "snakemake", "-n", "--cores", "1"],
                cwd=work,
                capture_output=True,
                text=True,
                stdin=subprocess.DEVNULL,
                timeout=timeout,
                check=False,
            )
        except subprocess.TimeoutExpired:
            return "hang", f"no answer in {timeout} s"
        err = proc.stderr.strip()
        if "Traceback" in err or "Traceback" in proc.stdout:
            return "traceback", (err + proc.stdout)[-600:]
        if proc.returncode == 0:
            return "accepted", ""
        lines = [ln for ln in err.splitlines() if ln.strip()]
        if len(lines) == 1:
            return "refused", lines[0]
        return "traceback", (err + "\n" + proc.stdout)[-600:]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--snakemake", type=int, default=15, help="cases through a real snakemake -n")
    args = ap.parse_args()
    t0 = time.perf_counter()
    assert classify(copy.deepcopy(BASE), None)[0] == "accepted", classify(copy.deepcopy(BASE), None)
    cases = catalogue()
    counts = {"refused": 0, "traceback": 0, "hang": 0, "leniency": 0, "accepted": 0}
    report = {"traceback": [], "hang": [], "leniency": [], "accepted": []}
    for label, cfg, text, note in cases:
        kind, msg = classify(cfg, text)
        if kind == "accepted" and note:
            kind, msg = "leniency", note
        counts[kind] += 1
        if kind in report:
            report[kind].append((label, msg))
    t_proc = time.perf_counter() - t0
    print(f"in process: {len(cases)} invalid configurations in {t_proc:.1f} s: {counts}")
    for kind in ("traceback", "hang", "accepted", "leniency"):
        for label, msg in report[kind]:
            print(f"  {kind}: {label}" + (f"\n    {msg.strip()}" if msg else ""))
    # the snakemake sample: every traceback/accepted case first, then spread over the rest
    flagged = {label for k in ("traceback", "hang", "accepted") for label, _ in report[k]}
    pick = [c for c in cases if c[0] in flagged][: args.snakemake // 3]
    rest = [c for c in cases if c[0] not in flagged]
    step = max(1, len(rest) // max(1, args.snakemake - len(pick)))
    pick += rest[::step][: max(0, args.snakemake - len(pick))]
    t1 = time.perf_counter()
    s_counts = {"refused": 0, "traceback": 0, "hang": 0, "leniency": 0, "accepted": 0}
    for label, cfg, text, note in pick:
        kind, msg = snakemake_dry_run(cfg, text)
        if kind == "accepted" and note:
            kind, msg = "leniency", ""
        s_counts[kind] += 1
        print(f"  snakemake -n: {kind}: {label}" + (f": {msg.splitlines()[-1]}" if msg else ""))
    print(f"snakemake -n: {len(pick)} cases in {time.perf_counter() - t1:.1f} s: {s_counts}")
    print(f"run time {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()

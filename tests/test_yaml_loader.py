"""The project's YAML reader (lunarnav.study.yaml_loader): duplicate keys and runaway nesting
refused in one line, in the library and in the workflow (a dry run of Snakemake).

A duplicate key is what PyYAML keeps silently (the last wins): the test reads the same text
with PyYAML to show the silent value, then with the loader to show the refusal naming the key
and both lines. The depth bound is the loader's :data:`MAX_FILE_DEPTH`: a file exactly that
deep is read, one level more is refused.
"""

import glob
import subprocess
import sys

import pytest
import yaml
from conftest import ROOT, TINY, make_workdir

from lunarnav.core.errors import ConfigError
from lunarnav.study import config as lconfig
from lunarnav.study import scenario as lscenario
from lunarnav.study.yaml_loader import MAX_FILE_DEPTH, load_yaml

TWICE = """seed: 7
scenarios:
  s:
    tracks: [circle]
    histories: 20
    duration_h: 0.1
    histories: 2000
"""


def nested(depth):
    """A mapping ``depth`` levels deep in block style (each level one line)."""
    return "".join(f"{'  ' * i}k{i}:\n" for i in range(depth - 1)) + f"{'  ' * (depth - 1)}leaf: 1\n"


def test_duplicate_key_is_refused_naming_the_key_and_both_lines(tmp_path):
    assert yaml.safe_load(TWICE)["scenarios"]["s"]["histories"] == 2000  # what YAML does silently
    with pytest.raises(ConfigError) as exc:
        load_yaml(TWICE, name="my.yaml")
    assert str(exc.value) == (
        "my.yaml: duplicate key 'histories' at lines 5 and 7 (a key may appear once in a mapping; "
        "YAML would keep the last silently)"
    )
    f = tmp_path / "config.yaml"
    f.write_text(TWICE)
    with pytest.raises(ConfigError, match=r"config.yaml: duplicate key 'histories' at lines 5 and 7"):
        lscenario.load_config(f)  # the library's configuration reader
    # equal keys in other mappings, and a merge key overridden by an explicit one, are not duplicates
    assert load_yaml("a: {x: 1}\nb: {x: 2}\n", name="t") == {"a": {"x": 1}, "b": {"x": 2}}
    assert load_yaml("base: &b {x: 1, y: 2}\nc:\n  <<: *b\n  x: 3\n", name="t")["c"] == {"x": 3, "y": 2}
    # 1 and 1.0 are one key in YAML (equal numbers), "1" is another
    with pytest.raises(ConfigError, match="duplicate key 1.0 at lines 1 and 2"):
        load_yaml("1: a\n1.0: b\n", name="t")
    assert load_yaml("1: a\n'1': b\n", name="t") == {1: "a", "1": "b"}


def test_nesting_beyond_the_bound_is_refused_before_composing(tmp_path):
    assert load_yaml(nested(MAX_FILE_DEPTH), name="t") is not None
    with pytest.raises(ConfigError) as exc:
        load_yaml(nested(MAX_FILE_DEPTH + 1), name="deep.yaml")
    assert str(exc.value) == (
        f"deep.yaml: line {MAX_FILE_DEPTH + 1}: nested deeper than {MAX_FILE_DEPTH} levels of mappings "
        "and lists (the configuration needs 6)"
    )
    # 5,000 levels of flow lists: PyYAML's own composer would recurse 5,000 times
    with pytest.raises(ConfigError, match=r"^flow.yaml: .*nest"):
        load_yaml("[" * 5000 + "]" * 5000, name="flow.yaml")
    with pytest.raises(ConfigError, match=r"^bad.yaml: not valid YAML \(.* at line 2\)$"):
        load_yaml("a: [1, 2\nb: 3\n", name="bad.yaml")


def test_every_yaml_file_of_the_project_reads_with_the_loader():
    files = [
        f
        for pattern in ("config/*.yaml", "profiles/*/*.yaml", "workflow/**/*.yaml", ".ci/**/*.yaml")
        for f in glob.glob(str(ROOT / pattern), recursive=True)
    ]
    assert any(f.endswith("config.schema.yaml") for f in files) and any("profiles" in f for f in files)
    for f in files:
        load_yaml(f)
    assert lconfig.load_schema()["properties"]  # the schema is read with it


def _dry_run(work, *args):
    return subprocess.run(
        [sys.executable, "-m", "snakemake", "-n", "--cores", "1", *args],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )


@pytest.mark.slow
def test_workflow_refuses_duplicate_keys_and_deep_nesting_in_one_line(tmp_path, monkeypatch):
    work = make_workdir(tmp_path, TINY)
    good = (work / "config/config.yaml").read_text()
    # config/config.yaml: checked before Snakemake reads it
    (work / "config/config.yaml").write_text(TWICE)
    proc = _dry_run(work)
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith("config/config.yaml: duplicate key 'histories' at lines 5 and 7"), proc.stderr
    assert "Traceback" not in proc.stderr
    # nested 200 deep: the same guard as the duplicate above (yaml_guard.smk writes load_yaml's
    # error and exits 1), so its line is checked in process, on the path the guard reads from
    # the working directory (tests/test_config_invalid.py runs a nested file through a real
    # `snakemake -n`: exit 1, that one line)
    (work / "config/config.yaml").write_text(nested(200))
    monkeypatch.chdir(work)
    with pytest.raises(ConfigError) as err:
        load_yaml("config/config.yaml")
    assert str(err.value).startswith(f"config/config.yaml: line {MAX_FILE_DEPTH + 1}: nested deeper than")
    monkeypatch.undo()
    # a --configfile: Snakemake has read it first (last wins); the workflow re-reads it and refuses
    (work / "config/config.yaml").write_text(good)
    mine = tmp_path / "mine.yaml"
    mine.write_text(TWICE)
    proc = _dry_run(work, "--configfile", str(mine))
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert (
        proc.stderr.strip().splitlines()[-1].startswith(f"{mine}: duplicate key 'histories' at lines 5 and 7")
    )

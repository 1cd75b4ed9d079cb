"""The compiled kernels' cache (lunarnav.core.jit): keyed by the whole package's source.

Numba keys a cached kernel by its own file's time stamp and size; a kernel that inlines a
kernel of another module kept running the old code after only that module changed (a new
measurement type made the cached extended filter divide by zero). The cache folder is
therefore named after a digest of every source file.
"""

import os
import subprocess
import sys
from pathlib import Path

import numba

from lunarnav.core import jit


def _tree(root, files):
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return jit.source_digest(root)


def test_the_digest_changes_with_any_source_file_and_only_with_sources(tmp_path):
    files = {"a.py": "x = 1\n", "sub/b.py": "y = 2\n"}
    base = _tree(tmp_path / "t0", files)
    assert _tree(tmp_path / "t1", files) == base  # the same sources: the same folder
    assert _tree(tmp_path / "t2", {**files, "sub/b.py": "y = 3\n"}) != base  # a callee's module
    assert _tree(tmp_path / "t3", {"a.py": "x = 1\n", "sub/c.py": "y = 2\n"}) != base  # a rename
    assert _tree(tmp_path / "t4", {**files, "data.txt": "not code"}) == base  # not a source


def test_the_digest_does_not_walk_the_cache_folders(tmp_path, monkeypatch):
    """Another job removes old cache folders under ``__pycache__`` when the sources change;
    the digest must neither read them nor trip over one vanishing mid-walk."""
    files = {"a.py": "x = 1\n", "sub/b.py": "y = 2\n"}
    base = _tree(tmp_path / "t", files)
    stale = tmp_path / "t" / "__pycache__" / "numba-0123456789abcdef" / "deep"
    stale.mkdir(parents=True)
    (stale / "stray.py").write_text("not a source of the package\n")
    walked = []
    real_scandir = os.scandir

    def scandir(path="."):
        walked.append(Path(path).name)
        return real_scandir(path)

    monkeypatch.setattr(os, "scandir", scandir)
    assert jit.source_digest(tmp_path / "t") == base
    assert "__pycache__" not in walked and "deep" not in walked


def test_the_package_kernels_cache_in_the_folder_of_this_source():
    assert jit.CACHE_DIR is not None  # writable here: the package's __pycache__ or the user cache
    assert jit.CACHE_DIR.name == "numba-" + jit.source_digest()[:16]
    assert numba.config.CACHE_DIR == str(jit.CACHE_DIR)


def test_a_kernel_compiled_in_a_fresh_interpreter_is_written_under_the_folder(tmp_path):
    """A kernel of a temporary module decorated with jit.njit writes its index there."""
    mod = tmp_path / "kernel_probe.py"
    mod.write_text(
        "from lunarnav.core.jit import njit\n\n@njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), *sys.path])
    code = "import kernel_probe, lunarnav.core.jit as j; print(kernel_probe.twice(21.0)); print(j.CACHE_DIR)"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    value, folder = out.stdout.split()
    assert float(value) == 42.0
    assert Path(folder).parent == tmp_path / "cache"
    assert list(Path(folder).rglob("*twice*.nbi")), sorted(Path(folder).rglob("*"))


def test_processes_started_side_by_side_compile_a_kernel_once(tmp_path):
    """Two interpreters calling the same cold kernel at once: one compiles it (and the kernel it
    calls) under the kernels' lock files, the other waits and loads it from the cache."""
    mod = tmp_path / "kernel_pair.py"
    mod.write_text(
        "from lunarnav.core.jit import njit\n\n@njit(cache=True)\ndef inner(x):\n    return 3.0 * x\n\n"
        "@njit(cache=True)\ndef outer(x):\n    return 2.0 * inner(x)\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), *sys.path])
    code = (
        "import kernel_pair as k\n"
        "v = k.outer(21.0)\n"
        "print(v, sum(k.outer.stats.cache_misses.values()), sum(k.inner.stats.cache_misses.values()))\n"
    )
    cmd = [sys.executable, "-c", code]
    procs = [subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=300)[0].split() for p in procs]
    assert [p.returncode for p in procs] == [0, 0]
    assert [float(o[0]) for o in outs] == [126.0, 126.0]
    assert sorted(int(o[1]) for o in outs) == [0, 1]  # compiled once, loaded once
    assert sorted(int(o[2]) for o in outs) == [0, 1]
    assert len(list((tmp_path / "cache").glob("numba-*/locks/*.lock"))) == 2

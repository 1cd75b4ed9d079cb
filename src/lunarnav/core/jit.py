"""The compiled kernels' decorator and their on-disk cache, keyed by the package's source.

Every compiled kernel of the package is declared with :func:`njit` from here (``numba.njit``
with ``cache=True``). Numba's own cache keys a kernel by the modification time and size of
the file that defines it, not of the files of the kernels it calls and compiles into itself:
a kernel of ``lunarnav.aiding.montecarlo`` that inlines an observation kernel of
``lunarnav.aiding.models`` kept running the old observation code after only that module
changed (measured 2026-12-24 on an editable install: a new measurement type made the cached
extended filter divide by zero; clearing the cache fixed it). So the cache lives in a folder
named after a SHA-256 of every ``.py`` file of the package (about 10 ms to compute): a
changed source, anywhere, is a new folder and a fresh compile, and a cached kernel never
outlives the code it was built from.

The folder is ``numba-<digest>`` under ``$NUMBA_CACHE_DIR`` if the user set one, else under
the package's own ``__pycache__`` if it is writable, else under ``$XDG_CACHE_HOME/lunarnav``
(``~/.cache/lunarnav``). Folders of other digests there are old builds and are removed
when a new one is made. Setting ``numba.config.CACHE_DIR`` is process-wide: another
package's cached kernels in the same process are then kept under the same folder (a
location, not a behaviour, changes for them).

Jobs started side by side on a cold cache (Snakemake's jobs on two cores, the test suite's
xdist workers) would each compile the same kernels: a kernel's compilation therefore holds a
lock file of its own in the cache folder (``locks/<name>.lock``, ``fcntl.flock``), and numba's
cache is read under it: the second process waits (asleep, no CPU) while the first compiles and
saves, then loads the saved kernel (its machine code, so every result bit is the same). The
lock is taken inside numba's in-process compiler lock, so a thread of the same process never
holds one while waiting for the other; kernels call kernels along a call graph without
cycles, so two processes never wait for each other. Without ``fcntl`` (Windows) or a
writable folder each process compiles on its own, as numba does.
Measured 2026-12-25 (a loaded 2-core machine): the aiding job of the paper's straight track
beside the observables job of its circle, on one cold cache, 55.0 s of CPU together before and
45.7 s after (the covariance analysis' kernel compiled once, loaded by the other job).
"""

import functools
import hashlib
import os
import shutil
import threading
from pathlib import Path

import numba
from numba.core.caching import NullCache
from numba.core.compiler_lock import global_compiler_lock
from numba.core.dispatcher import Dispatcher

try:
    import fcntl
except ImportError:  # not POSIX: each process compiles on its own
    fcntl = None

__all__ = ["CACHE_DIR", "njit", "source_digest"]

_PACKAGE = Path(__file__).resolve().parents[1]
_PREFIX = "numba-"


def _sources(root):
    """Every ``.py`` file under ``root``, in the order of their path parts.

    The ``__pycache__`` folders are not entered: they hold no sources, and the cache folders
    in them are removed by other processes when the sources change (walking into one that
    disappears mid-walk raised in a job started beside the one that removed it).
    """
    root = Path(root)
    files = []
    for folder, subfolders, names in os.walk(root):
        subfolders[:] = [d for d in subfolders if d != "__pycache__"]
        files.extend(Path(folder, n) for n in names if n.endswith(".py"))
    return sorted(files, key=lambda f: f.relative_to(root).parts)


def source_digest(root=_PACKAGE):
    """SHA-256 (hex) of the relative path and bytes of every ``.py`` file under ``root``."""
    h = hashlib.sha256()
    for f in _sources(root):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(f.read_bytes())
    return h.hexdigest()


def _writable(folder):
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK | os.X_OK)


def _cache_dir(digest):
    user = os.environ.get("NUMBA_CACHE_DIR")
    xdg = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    bases = [Path(user)] if user else [_PACKAGE / "__pycache__", xdg / "lunarnav"]
    for base in bases:
        folder = base / f"{_PREFIX}{digest[:16]}"
        if _writable(folder):
            for old in base.glob(f"{_PREFIX}*"):
                if old != folder and old.is_dir():
                    shutil.rmtree(old, ignore_errors=True)  # a build of other sources
            return folder
    return None  # nowhere writable: numba's own locators decide (or it compiles uncached)


#: The folder of this source's compiled kernels (None: none writable was found).
CACHE_DIR = _cache_dir(source_digest())
if CACHE_DIR is not None:
    numba.config.CACHE_DIR = str(CACHE_DIR)


_HELD = threading.local()  # the lock files this thread holds (nested compilations)


def _lock_path(dispatcher):
    py = dispatcher.py_func
    name = f"{py.__module__}.{py.__qualname__}"
    return CACHE_DIR / "locks" / (hashlib.sha256(name.encode()).hexdigest()[:24] + ".lock")


def _locked_compile(dispatcher, compile_, sig):
    """``dispatcher.compile(sig)`` under the kernel's lock file (module docstring)."""
    with global_compiler_lock:
        held = _HELD.__dict__.setdefault("paths", set())
        path = _lock_path(dispatcher)
        if path in held:
            return compile_(sig)
        try:
            path.parent.mkdir(exist_ok=True)
            f = open(path, "a")
        except OSError:
            return compile_(sig)  # the folder is gone or read-only: compile unlocked
        with f:
            fcntl.flock(f, fcntl.LOCK_EX)
            held.add(path)
            try:
                return compile_(sig)
            finally:
                held.discard(path)
                fcntl.flock(f, fcntl.LOCK_UN)


def _shared(dispatcher):
    if CACHE_DIR is not None and fcntl is not None and not isinstance(dispatcher._cache, NullCache):
        dispatcher.compile = functools.partial(_locked_compile, dispatcher, dispatcher.compile)
    return dispatcher


def njit(*args, **kwargs):
    """``numba.njit`` with ``cache=True`` (the cache in :data:`CACHE_DIR`); same arguments.

    Each kernel compiles under its lock file (module docstring), so processes started side by
    side compile it once."""
    kwargs.setdefault("cache", True)
    out = numba.njit(*args, **kwargs)
    if callable(out) and not isinstance(out, Dispatcher):  # a decorator
        return lambda f: _shared(out(f))
    return _shared(out)

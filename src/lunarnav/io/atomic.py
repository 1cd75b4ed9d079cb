"""Atomic file writes: a temporary file next to the target, renamed onto it on success.

No half-written file is ever visible, and a full disk ends the write with one line naming the
file, the space needed and the space free. Any output of the study is written so: the NetCDF
products (:func:`lunarnav.io.netcdf.write_netcdf`), the tables, figures and reports. Only the
standard library: a job that writes a CSV or a PNG imports no NetCDF machinery for it
(``docs/architecture.md``).
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path, need_bytes=None):
    """Yield a temporary path next to ``path``; on success move it onto ``path`` atomically.

    The temporary file lives in the same directory (so ``os.replace`` is atomic) and is
    removed if the block raises. Parent directories are created.

    Parameters
    ----------
    path : str or Path
    need_bytes : int or None
        What the file needs at most on disk, for the message of a full disk.

    Raises
    ------
    OSError
        ``errno.ENOSPC``, one line naming ``path``, the space needed and the space free,
        when the file system fills during the write (the temporary is removed first).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:  # no inode or block left even for the empty temporary
        if exc.errno == errno.ENOSPC:
            raise disk_full(path, need_bytes) from exc
        raise
    os.close(fd)
    try:
        yield Path(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file the usual mode
        os.replace(tmp, path)
    except BaseException as exc:
        written = _size_or_zero(tmp)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.errno == errno.ENOSPC and _FULL not in str(exc):
            raise disk_full(path, need_bytes, written) from exc
        raise


#: The start of the one line of a full disk (:func:`disk_full`).
_FULL = "no space left on device while writing"


def _size_or_zero(path):
    try:
        return os.stat(path).st_size
    except OSError:
        return 0


def _mib(n):
    return f"{n / 2**20:.1f} MiB" if n >= 2**20 else f"{n / 2**10:.1f} KiB"


def disk_full(path, need_bytes=None, written=0):
    """The one-line ``OSError(ENOSPC)`` of a full disk: the path, the space needed and free.

    Parameters
    ----------
    path : Path
        The output that could not be written.
    need_bytes : int or None
        At most what it needs (e.g. a dataset's uncompressed size); None: unknown, then the
        bytes written when the disk filled are quoted as a lower bound.
    written : int
        Bytes of the temporary when the write failed.
    """
    path = Path(path)
    try:
        st = os.statvfs(path.parent)
        free = _mib(st.f_bavail * st.f_frsize)
    except OSError:
        free = "unknown"
    need = f"at most {_mib(need_bytes)}" if need_bytes else f"more than {_mib(written)}"
    return OSError(
        errno.ENOSPC,
        f"{_FULL} {path}: it needs {need}, {free} free in {path.parent}; "
        "free space and rerun the same command",
    )


def temporary_pattern(path):
    """Glob of the temporaries :func:`atomic_path` makes for ``path`` (hidden, ``.tmp``)."""
    path = Path(path)
    return f".{path.name}.*.tmp"


def remove_stale_temporaries(path):
    """Remove temporaries of ``path`` left by a killed writer; returns the paths removed.

    Only one job writes a given output at a time (Snakemake's contract), so when a job
    starts writing ``path`` any temporary of it is stale. Temporaries are hidden files
    ending in ``.tmp``: no rule or glob of the workflow reads them.
    """
    path = Path(path)
    gone = []
    for tmp in path.parent.glob(temporary_pattern(path)):
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
            gone.append(tmp)
    return gone

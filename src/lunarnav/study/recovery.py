"""Recovery after an interrupted run: stale Snakemake locks and stale temporaries.

A SIGKILL of Snakemake leaves its lock (``.snakemake/locks/``), the incomplete markers of
the jobs that were running and, of a killed job, the hidden temporary of its output
(``.<name>.<random>.tmp``, :func:`lunarnav.io.atomic.atomic_path`). The workflow calls
:func:`clear_stale_state` when it starts (``workflow/rules/common.smk``, main process
only): when no other Snakemake process runs in the working directory, the lock is stale
and the temporaries are orphans, and both are removed; the incomplete jobs are rerun by
``rerun-incomplete: true`` of the default profile (``profiles/default/config.yaml``).
Recovery is then the ordinary command, ``snakemake --cores 2``.

Linux only (reads ``/proc``); elsewhere nothing is removed and ``snakemake --unlock``
does it by hand.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path

__all__ = ["clear_stale_state", "snakemake_processes"]


def _ancestors(pid):
    out = set()
    while pid > 1:
        out.add(pid)
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            break
        pid = int(stat.rsplit(")", 1)[1].split()[1])
    return out


def _is_snakemake_main(cmdline):
    """A Snakemake invocation (not a job's script, which runs from .snakemake/scripts/)."""
    args = [a for a in cmdline if a]
    if not args or any("/.snakemake/scripts/" in a for a in args):
        return False
    head = args[:3]
    return any(Path(a).name in ("snakemake", "snakemake.exe") for a in head) or (
        "-m" in head and "snakemake" in args[args.index("-m") + 1 : args.index("-m") + 2]
    )


def snakemake_processes(workdir):
    """PIDs of the other Snakemake main processes whose working directory is ``workdir``.

    Returns None when it cannot be known (no ``/proc``).
    """
    proc = Path("/proc")
    if not proc.is_dir():
        return None
    workdir = Path(workdir).resolve()
    mine = _ancestors(os.getpid())
    found = []
    for entry in proc.iterdir():
        if not entry.name.isdigit() or int(entry.name) in mine:
            continue
        try:
            if Path(os.readlink(entry / "cwd")).resolve() != workdir:
                continue
            cmdline = (entry / "cmdline").read_bytes().decode(errors="replace").split("\0")
        except OSError:
            continue
        if _is_snakemake_main(cmdline):
            found.append(int(entry.name))
    return found


def clear_stale_state(workdir, results="results"):
    """Remove a stale Snakemake lock and orphaned temporaries when no other Snakemake runs here.

    Parameters
    ----------
    workdir : str or Path
        The workflow's working directory.
    results : str
        The results folder under it whose hidden ``.*.tmp`` files are orphans.

    Returns
    -------
    list of Path
        What was removed (empty when another Snakemake runs here, or it cannot be known).
    """
    workdir = Path(workdir)
    others = snakemake_processes(workdir)
    if others is None or others:
        return []
    removed = []
    for lock in sorted((workdir / ".snakemake" / "locks").glob("*.lock")):
        with contextlib.suppress(FileNotFoundError):
            lock.unlink()
            removed.append(lock)
    res = workdir / results
    if res.is_dir():
        for tmp in res.rglob(".*.tmp"):
            with contextlib.suppress(FileNotFoundError):
                if tmp.is_dir():  # an interrupted archive build
                    shutil.rmtree(tmp, ignore_errors=True)
                else:
                    tmp.unlink()
                removed.append(tmp)
    return removed

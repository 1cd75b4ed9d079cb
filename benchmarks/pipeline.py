"""Benchmark of the whole pipeline at scale: the paper's two tracks, 6 h at 1 Hz, N histories.

Run from the repository root (defaults: 10,000 histories, 2,500 per job, ``--cores 2``)::

    PYTHONPATH=$PWD/src python benchmarks/pipeline.py [--histories 10000] [--per-job 500]

It writes its own working configuration (``<workdir>/config/config.yaml``: one scenario
``scale`` with tracks circle and straight, no sweeps, ``maxima_histories: 0``; the
repository's config/config.yaml is not read, so nothing is deep-merged into it) and runs
the repository's Snakefile in ``<workdir>`` (default ``results/benchmarks/pipeline``,
emptied first) the way a user does: one ``snakemake --cores 2`` of the default target
from an empty ``results/``. Its wall time is the total. The per-stage lines come from
the run itself: every rule has a Snakemake ``benchmark:`` file per job
(``results/benchmarks/<rule>/...tsv``: wall ``s``, ``max_rss``, ``cpu_time``), and
``snakemake --detailed-summary`` says which rule wrote which file. Per rule (stage) it
prints the jobs, the span from the first job's start to the last one's end (stages
overlap: the two cores run whatever is ready), the summed CPU time, the peak memory of
its largest job and the bytes its outputs hold (hard links counted once); then a total
line with the peak memory of any process (Snakemake itself included, from
``getrusage(RUSAGE_CHILDREN)`` in a wrapper process) and the disk ratio: everything on
disk over one copy of the archived errors (the batch files). Figures are printed, never
asserted. Targets: every job <= 2 GiB, total <= 100 s on this machine, disk ratio <= 1.1.

The job size (``--per-job``, the scenario's ``histories_per_job``) is chosen from the costs
of a propagation job (measured on 2026-12-25; README, "The 10,000 x 2 archive: job size and
codec"): a fixed start-up ``S`` per job (the interpreter, the library, numba's cached
kernels, the truth rebuilt and checked, dask on the first xarray variable: about 2 s of CPU)
and per history ``c`` to propagate (2.9 ms of CPU for 6 h at 1 Hz) plus ``w`` to cast,
check, checksum, compress and write (2.5-2.7 ms with zlib level 1 + shuffle, 1.7 ms
uncompressed; 1.2-1.6 ms with zlib since the write path casts once and a batch's statistics
are one chunk: ``benchmarks/storage.py --job``). The stage's CPU is ``J S + 2 N (c + w)``
for ``J = 2 N / n`` jobs of ``n`` histories: 500 per job spend 80 s of it on start-ups,
2,500 per job 16 s. Larger jobs save little more (4 jobs of 5,000: 8 s) but need twice the
memory (2,500 per job peak near 1 GB: the stored errors in float64, their concatenation and
the float32 copy written) and leave
one core idle in the last round; 4 jobs per track keep both cores busy while the other
track's truth and noise are built. The per-job figures of the run are printed after the
stage table (``propagate jobs``).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]

#: Rules in the order the data flows (others follow in order of their first job's start).
FLOW = ("tracks", "noise", "propagate", "cube", "lincov", "budget", "maxima", "tables", "figures")

_WRAPPER = (
    "import resource, subprocess, sys\n"
    "rc = subprocess.run(sys.argv[1:]).returncode\n"
    "print('MAXRSS_KB', resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr)\n"
    "sys.exit(rc)\n"
)


def disk_bytes(folder):
    """Bytes allocated under ``folder`` (each inode once: hard links are not a second copy)."""
    seen, total = set(), 0
    for p in Path(folder).rglob("*"):
        try:
            st = p.lstat()
        except OSError:
            continue
        if p.is_file() and (st.st_dev, st.st_ino) not in seen:
            seen.add((st.st_dev, st.st_ino))
            total += st.st_blocks * 512
    return total


def file_bytes(folder, pattern):
    return sum(p.stat().st_blocks * 512 for p in Path(folder).glob(pattern) if p.is_file())


def snakemake_cmd(workdir, cores, *args):
    return [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(ROOT / "Snakefile"),
        "--directory",
        str(workdir),
        "--cores",
        str(cores),
        *args,
    ]


def run_workflow(workdir, cores, env):
    """One ``snakemake --cores N`` of the default target; (wall s, peak RSS of any process, bytes)."""
    cmd = [sys.executable, "-c", _WRAPPER, *snakemake_cmd(workdir, cores, "--quiet", "rules")]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    rss = next((int(line.split()[1]) for line in proc.stderr.splitlines() if line.startswith("MAXRSS_KB")), 0)
    if proc.returncode != 0:
        sys.stderr.write(proc.stdout[-3000:] + proc.stderr[-5000:])
        raise SystemExit("the workflow failed")
    return wall, rss * 1024


def job_benchmarks(results):
    """Rule -> list of (start, end, cpu_s, max_rss_MiB) of its jobs, from the benchmark files."""
    jobs = {}
    for f in sorted((results / "benchmarks").rglob("*.tsv")):
        rule = f.relative_to(results / "benchmarks").parts[0]
        header, row = f.read_text().splitlines()[:2]
        rec = dict(zip(header.split("\t"), row.split("\t")))
        num = {k: float(v) if v not in ("NA", "-", "") else 0.0 for k, v in rec.items() if k != "h:m:s"}
        end = f.stat().st_mtime
        jobs.setdefault(rule, []).append((end - num["s"], end, num.get("cpu_time", 0.0), num["max_rss"]))
    return jobs


def bytes_by_rule(workdir, cores, env):
    """Rule -> bytes of the files it wrote (``snakemake --detailed-summary``; each inode once)."""
    proc = subprocess.run(
        snakemake_cmd(workdir, cores, "--detailed-summary"), capture_output=True, text=True, env=env
    )
    lines = [line.split("\t") for line in proc.stdout.splitlines() if "\t" in line]
    if not lines:
        return {}
    col = {name: i for i, name in enumerate(lines[0])}
    seen, out = set(), {}
    for row in lines[1:]:
        path = Path(workdir) / row[col["output_file"]]
        try:
            st = path.lstat()
        except OSError:
            continue
        if (st.st_dev, st.st_ino) in seen:
            continue
        seen.add((st.st_dev, st.st_ino))
        rule = row[col["rule"]]
        out[rule] = out.get(rule, 0) + st.st_blocks * 512
    return out


_REPLAY = """
import resource, sys
import numpy as np
from lunarnav.io import archive
from lunarnav.study import replay
from lunarnav.core import strapdown
folder, k = sys.argv[1], int(sys.argv[2])
cube = archive.open_archive(folder, track="circle")
r = replay.replay(cube, [k])
again = strapdown.propagate(r.track, r.model, r.seed, [k], vertical=r.vertical)
stored = cube["position_error"].sel(history=k).transpose("time", "enu").values
step = (r.track.t.size - 1) // (stored.shape[0] - 1)
diff = float(np.max(np.abs(again.position_error[0, ::step].astype(stored.dtype) - stored)))
err = float(np.max(np.abs(again.position_error[0, ::step] - stored)))
print(f"replay of history {k}: |cast(replayed) - archived| = {diff:.3g} m, "
      f"|replayed - archived| = {err:.3g} m "
      f"(stated worst {cube.attrs['position_error_archived_max_abs_error']:.3g} m); "
      f"peak memory {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--histories", type=int, default=10_000)
    ap.add_argument("--per-job", type=int, default=2500)
    ap.add_argument("--hours", type=float, default=6.0)
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--workdir", default=str(ROOT / "results" / "benchmarks" / "pipeline"))
    ap.add_argument(
        "--archive", default=None, help="JSON of the scenario's archive: mapping (default: defaults)"
    )
    args = ap.parse_args(argv)

    work = Path(args.workdir)
    shutil.rmtree(work, ignore_errors=True)
    (work / "config").mkdir(parents=True)
    scenario = {
        "tracks": ["circle", "straight"],
        "histories": args.histories,
        "duration_h": args.hours,
        "rate_hz": 1,
        "histories_per_job": args.per_job,
    }
    if args.archive:
        scenario["archive"] = json.loads(args.archive)
    config = {"seed": 214354, "maxima_histories": 0, "scenarios": {"scale": scenario}, "sweeps": {}}
    (work / "config" / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    # the archive ships the dataset contract (rule archive reads docs/dataset.md)
    (work / "docs").mkdir()
    shutil.copy(ROOT / "docs" / "dataset.md", work / "docs" / "dataset.md")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", "")}
    load = os.getloadavg()
    print(
        f"# {args.histories} histories x 2 tracks, {args.hours:g} h at 1 Hz, {args.per_job} per job, "
        f"--cores {args.cores}; load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    )
    wall, peak = run_workflow(work, args.cores, env)
    r = work / "results"
    jobs = job_benchmarks(r)
    written = bytes_by_rule(work, args.cores, env)
    t0 = min(j[0] for js in jobs.values() for j in js)
    order = sorted(
        jobs, key=lambda k: (FLOW.index(k) if k in FLOW else len(FLOW), min(j[0] for j in jobs[k]))
    )
    print(
        f"{'stage (rule)':<18}{'jobs':>5}{'from_s':>8}{'to_s':>8}{'cpu_s':>9}"
        f"{'peak_job_MiB':>14}{'written_MB':>12}"
    )
    for rule in order:
        js = jobs[rule]
        print(
            f"{rule:<18}{len(js):>5}{min(j[0] for j in js) - t0:>8.1f}{max(j[1] for j in js) - t0:>8.1f}"
            f"{sum(j[2] for j in js):>9.1f}{max(j[3] for j in js):>14.0f}{written.get(rule, 0) / 1e6:>12.1f}"
        )
    prop = jobs.get("propagate", [])
    if prop:
        cpu_job = sorted(j[2] for j in prop)[len(prop) // 2]
        print(
            f"# propagate jobs: {len(prop)} of {args.per_job} histories, median CPU {cpu_job:.1f} s a job "
            f"({1e3 * cpu_job / args.per_job:.2f} ms a history, start-up included), "
            f"largest {max(j[3] for j in prop):.0f} MiB"
        )
    archived = file_bytes(r, "runs/scale/*/batch*.nc")
    total = disk_bytes(r) - disk_bytes(r / "logs") - disk_bytes(r / "benchmarks")
    cpu = sum(j[2] for js in jobs.values() for j in js)
    biggest = max(j[3] for js in jobs.values() for j in js)
    load = os.getloadavg()
    print(
        f"{'total':<18}{sum(len(js) for js in jobs.values()):>5}{0.0:>8.1f}{wall:>8.1f}{cpu:>9.1f}"
        f"{biggest:>14.0f}{total / 1e6:>12.1f}"
    )
    print(f"# total wall {wall:.1f} s (one snakemake run); peak memory of any process {peak / 2**20:.0f} MiB")
    rp = subprocess.run(
        [sys.executable, "-c", _REPLAY, str(r / "archive" / "scale"), str(args.histories - 1)],
        capture_output=True,
        text=True,
        env=env,
    )
    print("# " + (rp.stdout.strip() or rp.stderr.strip()[-500:]))
    print(
        f"# archived errors (batch files) {archived / 1e6:.1f} MB; all results but logs and benchmarks "
        f"{total / 1e6:.1f} MB; disk ratio {total / max(archived, 1):.3f}; "
        f"load average after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    )


if __name__ == "__main__":
    main()

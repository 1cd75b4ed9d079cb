"""Where a run's time goes: a per-rule table from Snakemake's benchmark files.

Every rule of the workflow writes a Snakemake benchmark file under
``results/benchmarks/<rule>/...tsv`` (wall seconds ``s``, ``cpu_time`` in seconds, ``max_rss``
in MB; the one-job-per-sweep rules ``sweep_points_<sweep>`` of ``sweep_jobs: sweep`` share the
folder ``sweep_points``, one row; the one-job-per-scenario rules ``<rule>_of_<scenario>`` of
``track_jobs: scenario`` write into their per-track rule's folder, e.g. ``tracks``, so its row
counts one job per scenario). This script adds them up per rule -- jobs, wall and CPU
seconds, the largest RSS -- and prints a Markdown table, the rules by CPU, with the share of the
run's CPU each takes and the wall time a job spends beyond its CPU (start-up, imports and I/O
waits show there).

Usage (after ``snakemake --cores 2``)::

    python benchmarks/rule_table.py [RESULTS]                 # default: results
    python benchmarks/rule_table.py RESULTS --vs OTHER        # two runs, rule by rule

The README's per-rule table (its quick start) is this script's output for a real run.

``--vs`` puts a second run's results folder beside the first: per rule the jobs and CPU
seconds of both and the difference. Run the default study twice from fresh results folders,
once on a cold numba cache (a fresh clone: no ``__pycache__/*.nbi`` beside the kernels) and
once warm (the same checkout again, ``results/`` and ``.snakemake/`` removed): the difference
is the numba compilation each rule pays on a cold cache. Two checkouts' runs (before and
after a change) compare the same way.

Where the default run's time went (2026-12-24, the code of commit 2bf4aaf, one cold and
one warm run of ``snakemake --cores 2`` from fresh results folders on this project's 2-core
machine, shared with other runs at a load average of 10-13: the wall times, 18 min 07 s cold
and 29 min 15 s warm, are the load's, and only the CPU figures compare):

- 113 jobs (plus ``all``). Whole run (``/usr/bin/time -v``): 570 s user + 100 s system cold,
  518 s + 118 s warm. The jobs' own CPU (this table): 503 s cold, 395 s warm. The rest is the
  Snakemake main process (about 0.7 s CPU per job it starts, read with ``ps``; its dry run
  alone takes 4 s) and what a job spends before Snakemake's benchmark sees it.
- numba compilation (cold minus warm, ``--vs``): 108 s of the jobs' 503 s, in few first
  jobs: ``aiding`` +54 s (the aided Monte Carlo of paper/circle: its first history took 141 s
  wall, the other 99 took 85 s -- the extended-filter kernel compiling, single-threaded, in a
  job that holds both cores with ``threads: 2``), ``propagate`` +14 s (the first two jobs,
  8.4 and 10.5 s against 2.3-2.9 s: two parallel jobs compile the same strapdown kernel),
  ``terrain_anchors`` +10 s, ``sweep_point`` +8 s, ``navi613`` +7 s, ``sky`` +6 s,
  ``figures`` +6 s; every other rule within +-2 s (the noise of a loaded machine).
- start-up: every job, whatever it computes, costs about 2 s CPU (``tracks``, ``noise``,
  ``cube``, ``tables``, ``allan``, ``archive``: 1.7-2.7 s per job), about 230 s of the warm
  run's 395 s. The interpreter is 0.02 s of it, Snakemake's script preamble (``import
  snakemake.script``) 0.2 s, the library imports the rest: numpy, numba, xarray with pandas,
  jsonschema, and scipy.interpolate with scipy.ndimage, which added 0.6 s to a job that has
  the others (paired, 7 runs each: 2.02 s against 1.40 s CPU median). ``study.scenario``
  reached them through ``study.terrain_config`` -> ``terrain.drape`` in every job that reads
  a scenario, draped or not; drape now imports them where a track is draped, and the start
  of a ``noise`` job (``import snakemake.script`` + its library imports, paired, 7 runs) went
  from 1.93 to 1.26 s CPU median (peak 200 -> 160 MiB). ``study.aiding_config`` still brings
  skyfield, ``sky.geometry`` and scipy.interpolate into every aiding, sweep and report job
  (parsing and running a case live in one module).
- after that change, one cold run (unpaired: a load of 9-10 and two test files running beside
  it): 113 jobs, 23 min 17 s wall, 664 s user + 121 s system, the jobs' own CPU 556 s. The
  seven rules that lost scipy moved by -1.6 to +7 s each, as much as rules the change does not
  touch (``aiding`` +11 s): on a shared machine the spread between unpaired whole runs hides
  0.6 s per job, so the per-job figure above is the paired one. All 120 NetCDF results were
  identical to the run before in every variable (only the provenance attributes differ).
"""

import argparse
import csv
import sys
from collections import defaultdict
from pathlib import Path


def read_benchmarks(results: Path) -> dict:
    """Per rule: ``{"jobs", "wall_s", "cpu_s", "max_rss_mb"}`` summed over its benchmark files."""
    root = results / "benchmarks"
    if not root.is_dir():
        raise SystemExit(f"rule_table: no {root}: run the workflow first (snakemake --cores 2)")
    rules = defaultdict(lambda: {"jobs": 0, "wall_s": 0.0, "cpu_s": 0.0, "max_rss_mb": 0.0})
    for path in sorted(root.rglob("*.tsv")):
        rule = path.relative_to(root).parts[0].removesuffix(".tsv")
        with path.open() as f:
            for row in csv.DictReader(f, delimiter="\t"):
                r = rules[rule]
                r["jobs"] += 1
                r["wall_s"] += float(row["s"])
                cpu = row.get("cpu_time", "NA")
                r["cpu_s"] += float(cpu) if cpu not in ("NA", "") else 0.0
                rss = row.get("max_rss", "NA")
                if rss not in ("NA", ""):
                    r["max_rss_mb"] = max(r["max_rss_mb"], float(rss))
    return dict(rules)


def markdown(rules: dict) -> str:
    """The Markdown table of :func:`read_benchmarks`, rules by CPU seconds, with a total row."""
    total_cpu = sum(r["cpu_s"] for r in rules.values()) or 1.0
    lines = [
        "| rule | jobs | CPU [s] | share of CPU | wall [s] | wall beyond CPU per job [s] | max RSS [MB] |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, r in sorted(rules.items(), key=lambda kv: -kv[1]["cpu_s"]):
        idle = (r["wall_s"] - r["cpu_s"]) / r["jobs"]
        lines.append(
            f"| {name} | {r['jobs']} | {r['cpu_s']:.1f} | {100 * r['cpu_s'] / total_cpu:.1f} % | "
            f"{r['wall_s']:.1f} | {idle:.1f} | {r['max_rss_mb']:.0f} |"
        )
    jobs = sum(r["jobs"] for r in rules.values())
    wall = sum(r["wall_s"] for r in rules.values())
    idle = (wall - total_cpu) / jobs
    lines.append(
        f"| **all** (`all` itself has no benchmark) | {jobs} | {total_cpu:.1f} | 100 % "
        f"| {wall:.1f} | {idle:.1f} | |"
    )
    return "\n".join(lines)


def markdown_vs(rules: dict, other: dict, names=("A", "B")) -> str:
    """Two runs rule by rule: jobs and CPU seconds of each, the difference A - B, by that difference."""
    a, b = names
    lines = [
        f"| rule | jobs {a} | jobs {b} | CPU {a} [s] | CPU {b} [s] | {a} - {b} [s] |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    empty = {"jobs": 0, "cpu_s": 0.0}
    both = {name: (rules.get(name, empty), other.get(name, empty)) for name in {*rules, *other}}
    for name, (ra, rb) in sorted(both.items(), key=lambda kv: -(kv[1][0]["cpu_s"] - kv[1][1]["cpu_s"])):
        lines.append(
            f"| {name} | {ra['jobs']} | {rb['jobs']} | {ra['cpu_s']:.1f} | {rb['cpu_s']:.1f} | "
            f"{ra['cpu_s'] - rb['cpu_s']:+.1f} |"
        )
    ta = sum(r["cpu_s"] for r in rules.values())
    tb = sum(r["cpu_s"] for r in other.values())
    ja = sum(r["jobs"] for r in rules.values())
    jb = sum(r["jobs"] for r in other.values())
    lines.append(f"| **all** | {ja} | {jb} | {ta:.1f} | {tb:.1f} | {ta - tb:+.1f} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="?", default="results", type=Path, help="the run's results folder")
    ap.add_argument(
        "--vs", type=Path, default=None, help="a second run's results folder, compared rule by rule"
    )
    args = ap.parse_args(argv)
    if args.vs is None:
        print(markdown(read_benchmarks(args.results)))
    else:
        names = (str(args.results), str(args.vs))
        print(markdown_vs(read_benchmarks(args.results), read_benchmarks(args.vs), names))


if __name__ == "__main__":
    sys.exit(main())

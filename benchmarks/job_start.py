"""Benchmark of a workflow job's start: the library imports of each workflow script, in a fresh interpreter.

Every Snakemake job is a new Python process that imports what its script imports before it
computes anything; with the library in layer folders a job imports only the layers it needs
(``docs/architecture.md``). This times that start for every script of ``workflow/scripts`` of a
checkout (default: this one), or against another checkout, run by run in turn (A B A B ...) so
that both see the same load::

    python benchmarks/job_start.py [--checkout DIR] [--vs OTHER_DIR] [--repeat N]

For each script the ``lunarnav`` imports at its top level are read with ``ast`` (the same
statements the job runs, nothing else of the script) and executed ``--repeat`` times, each in a
new interpreter with the checkout's ``src`` first on the path; the line printed is::

    script=<name> modules=<n loaded lunarnav modules> median_s=<t> min_s=<t> cpu_s=<t> heavy=<libs>

where ``median_s``/``min_s`` are the wall time of the imports, ``cpu_s`` the median CPU
(user + system) of the whole child process, interpreter start included, and ``heavy`` the
heavy third-party libraries the imports loaded (of :data:`HEAVY`: numba, scipy, skyfield,
xarray, matplotlib; ``-`` for none), and a total over the scripts (with ``--vs``: both medians
and their ratio, for the scripts both checkouts have). Timings are printed, never asserted:
they depend on the machine and its load (quote medians; compare two checkouts in the same run of the machine).
"""

import argparse
import ast
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The heavy third-party libraries whose loading a job's start is checked for.
HEAVY = ("numba", "scipy", "skyfield", "xarray", "matplotlib")

#: Run in the child: the script's lunarnav imports, then the count of loaded lunarnav modules,
#: the process' CPU so far (user + system, interpreter start included) and the heavy libraries.
_CHILD = "import sys, time, os\nt0 = time.perf_counter()\n{imports}\ndt = time.perf_counter() - t0\n" + (
    "c = os.times()\n"
    "print(dt, sum(1 for m in sys.modules if m == 'lunarnav' or m.startswith('lunarnav.')),"
    " c.user + c.system, ','.join(h for h in {heavy!r} if h in sys.modules) or '-')"
)


def script_imports(path):
    """The top-level ``import``/``from ... import`` statements of ``path`` that name ``lunarnav``."""
    tree = ast.parse(Path(path).read_text())
    out = []
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "lunarnav":
            out.append(ast.unparse(node))
        elif isinstance(node, ast.Import) and any(a.name.split(".")[0] == "lunarnav" for a in node.names):
            out.append(ast.unparse(node))
    return out


def time_imports(src, imports, repeat):
    """``(times [s], modules, cpus [s], heavy)`` of ``repeat`` fresh interpreters running ``imports``."""
    code = _CHILD.format(imports="\n".join(imports), heavy=HEAVY)
    env_path = str(src)
    times, cpus, modules, heavy = [], [], 0, "-"
    for _ in range(repeat):
        res = subprocess.run(
            [sys.executable, "-c", f"import sys; sys.path.insert(0, {env_path!r})\n{code}"],
            capture_output=True,
            text=True,
            check=True,
        )
        dt, n, cpu, heavy = res.stdout.split()
        times.append(float(dt))
        cpus.append(float(cpu))
        modules = int(n)
    return times, modules, cpus, heavy


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--checkout", type=Path, default=ROOT, help="the checkout whose scripts and src/ are timed"
    )
    ap.add_argument("--vs", type=Path, default=None, help="a second checkout, timed in turn with the first")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    sides = [args.checkout] + ([args.vs] if args.vs is not None else [])
    names = sorted(
        set.intersection(*({p.name for p in (d / "workflow" / "scripts").glob("*.py")} for d in sides))
    )
    totals = [0.0] * len(sides)
    cpu_totals = [0.0] * len(sides)
    for name in names:
        imports = [script_imports(d / "workflow" / "scripts" / name) for d in sides]
        if not all(imports):
            continue
        runs = [[] for _ in sides]
        cpu_runs = [[] for _ in sides]
        mods = [0] * len(sides)
        heavy = ["-"] * len(sides)
        for _ in range(max(1, args.repeat)):
            for i, d in enumerate(sides):
                times, mods[i], cpus, heavy[i] = time_imports(d / "src", imports[i], 1)
                runs[i] += times
                cpu_runs[i] += cpus
        med = [statistics.median(r) for r in runs]
        cpu = [statistics.median(r) for r in cpu_runs]
        for i, m in enumerate(med):
            totals[i] += m
            cpu_totals[i] += cpu[i]
        line = " ".join(
            f"{d.name}: modules={mods[i]} median_s={med[i]:.3f} min_s={min(runs[i]):.3f}"
            f" cpu_s={cpu[i]:.3f} heavy={heavy[i]}"
            for i, d in enumerate(sides)
        )
        ratio = f" ratio={med[0] / med[1]:.2f}" if len(sides) == 2 else ""
        print(f"script={name} {line}{ratio}")
    line = " ".join(
        f"{d.name}: total_median_s={totals[i]:.2f} total_cpu_s={cpu_totals[i]:.2f}"
        for i, d in enumerate(sides)
    )
    ratio = f" ratio={totals[0] / totals[1]:.2f}" if len(sides) == 2 else ""
    print(f"scripts={len(names)} {line}{ratio}")


if __name__ == "__main__":
    main()

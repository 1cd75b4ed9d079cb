"""Benchmark of numba compilation: every kernel a job compiles from a cold cache, with its time.

Run ``python benchmarks/compile.py workflow/scripts/aiding.py case=paper track=circle`` (any
script and its arguments; a workflow script runs outside Snakemake with its rule's own input,
output and params, :func:`_helpers.mock_snakemake`, so the study's inputs -- here the scenario's
cube -- must exist). The job runs with ``NUMBA_CACHE_DIR`` set to a fresh temporary folder
(``--cache DIR`` to keep one: a second run on it measures the cache's loading), so the
project's own caches are neither read nor touched (:mod:`lunarnav.core.jit`). Numba's compile
event (``numba.core.event``, fired on a cache miss only) gives one line per compiled
specialisation, largest first::

    <self_cpu_s> <incl_cpu_s> <function> <signature>

``self`` is the kernel's own compilation, ``incl`` with the kernels it compiled on its way
(called, not inlined: an inlined kernel is part of its caller's time). CPU seconds of the
compiling thread (``time.thread_time``: a job's worker threads running beside it are not
counted). Then the sum per family (the first two parts of the module path under
``lunarnav``, e.g. ``aiding.montecarlo``; numba's own helpers as ``numba``), the number of
functions compiled under more than one signature (each is a specialisation compiled again),
and the process's CPU (user + system) and its part in compilation. Timings are printed, never
asserted.
"""

import argparse
import os
import resource
import runpy
import sys
import tempfile
import time
from collections import defaultdict

from numba.core import event


class _Recorder(event.Listener):
    """A ``numba:compile`` listener: self and inclusive thread CPU per (function, signature)."""

    def __init__(self):
        self.stack = []
        self.rows = defaultdict(lambda: [0.0, 0.0])

    def on_start(self, event):
        self.stack.append([time.thread_time(), 0.0])

    def on_end(self, event):
        t0, children = self.stack.pop()
        incl = time.thread_time() - t0
        if self.stack:
            self.stack[-1][1] += incl
        py = event.data["dispatcher"].py_func
        row = self.rows[(f"{py.__module__}.{py.__qualname__}", str(event.data["args"]))]
        row[0] += incl - children
        row[1] += incl

    def report(self, out):
        def family(name):
            parts = name.split(".")
            return ".".join(parts[1:3]) if parts[0] == "lunarnav" else parts[0]

        rows = sorted(self.rows.items(), key=lambda kv: -kv[1][0])
        for (name, sig), (own, incl) in rows:
            print(f"{own:8.2f} {incl:8.2f} {name} {sig[:160]}", file=out)
        per = defaultdict(float)
        names = defaultdict(int)
        for (name, _), (own, _) in rows:
            per[family(name)] += own
            names[name] += 1
        print("family compile_cpu_s", file=out)
        for fam, t in sorted(per.items(), key=lambda kv: -kv[1]):
            print(f"  {fam} {t:.2f}", file=out)
        again = sorted(n for n, c in names.items() if c > 1)
        print(f"functions compiled under more than one signature: {len(again)}", file=out)
        for n in again:
            print(f"  {n} x{names[n]}", file=out)
        ru = resource.getrusage(resource.RUSAGE_SELF)
        total = ru.ru_utime + ru.ru_stime
        compiled = sum(own for own, _ in self.rows.values())
        print(f"process_cpu_s={total:.2f} compile_cpu_s={compiled:.2f}", file=out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", help="numba cache folder (default: a fresh temporary one)")
    ap.add_argument("script", help="the Python script of the job, e.g. workflow/scripts/aiding.py")
    ap.add_argument("args", nargs=argparse.REMAINDER, help="its arguments, e.g. case=paper track=circle")
    args = ap.parse_args(argv)
    cache = args.cache or tempfile.mkdtemp(prefix="lunarnav-compile-")
    os.environ["NUMBA_CACHE_DIR"] = cache  # read by lunarnav.core.jit when the job imports it
    recorder = _Recorder()
    event.register("numba:compile", recorder)
    script = os.path.abspath(args.script)
    sys.argv = [script, *args.args]
    sys.path.insert(0, os.path.dirname(script))
    try:
        runpy.run_path(script, run_name="__main__")
    except SystemExit as e:
        if e.code not in (None, 0):
            raise
    finally:
        print(f"compile benchmark: {script} {' '.join(args.args)} (cache {cache})")
        recorder.report(sys.stdout)


if __name__ == "__main__":
    main()

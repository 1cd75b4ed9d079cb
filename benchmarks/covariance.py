"""Benchmark of the covariance analysis: time, flops and the machine's flop ceiling per architecture.

Run ``python benchmarks/covariance.py`` (options ``--hours``, ``--repeat``). One thread
throughout (``OMP_NUM_THREADS=1`` and the BLAS equivalents are set before numpy loads). It
first measures the machine's ceiling, the rate of a dense one-thread float64 GEMM with numpy
(``ceiling gemm n=<n> gflops=<r>``, best of several, per CPU second like ``cpu_s``, for
``n = 48`` -- a filter-sized product -- and ``n = 512``, the core's practical flop ceiling;
:func:`gemm_gflops`, whose home is ``benchmarks/ceiling.py``), then prints one line per
architecture::

    covariance architecture=<a> states=<d> live=<l> measurements=<m> cpu_s=<t>
        gflop_dense=<fd> gflop_kernel=<fk> gflops=<fk/t> ceiling_fraction=<fk/t/r48>
        ceiling_fraction_512=<fk/t/r512>

for the architectures of ``benchmarks/aiding.py`` (the paper case's synthetic sources on the
circle, the IMU architectures of :data:`lunarnav.aiding.trades.trades.ARCHITECTURES`) and of
``benchmarks/rover.py`` (the ``rover-paper`` case of ``config/config.yaml`` on the circle, its
architectures plus ``imu+odometry+nhc+zupt``), 6 h at 1 Hz. ``cpu_s`` is the process CPU
time (``time.process_time``) of one :func:`lunarnav.aiding.filter.covariance.covariance`
call, the median of ``--repeat``; compilation (or cache loading) is excluded by a warm-up run.

The flop counts follow the compiled loops of :mod:`lunarnav.aiding.filter._kalman`
(:func:`lunarnav.aiding.filter.covariance.flop_count`: a multiply-add is 2 flops):
``gflop_dense`` is the straightforward dense recursion over all ``d`` states (``F P F^T + Q``
as two ``d x d x d`` products per step, each scalar Joseph update in its rank-one form),
``gflop_kernel`` what the kernel actually performs. ``ceiling_fraction`` is the kernel's
rate over the ``n = 48`` GEMM's; ``ceiling_fraction_512`` over the ``n = 512`` one. Timings
are printed, never asserted; the machine this runs on is usually shared, so quote medians.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402
from ceiling import gemm_gflops  # noqa: E402  (benchmarks/ceiling.py: the machine's GEMM rate, its home)

from lunarnav.aiding.filter import covariance  # noqa: E402
from lunarnav.aiding.trades import trades  # noqa: E402
from lunarnav.core import imu, tracks  # noqa: E402
from lunarnav.study import aiding_config as acfg  # noqa: E402
from lunarnav.study import scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: Rover architectures timed beyond the ``rover-paper`` case's own.
EXTRA_ROVER = ("imu+odometry+nhc+zupt",)


def cases(hours):
    """``[(label, track, model, kwargs)]``: the runs of ``benchmarks/aiding.py`` and ``rover.py``."""
    out = []
    config = {
        "scenarios": {"paper": {"tracks": ["circle"], "duration_h": hours}},
        "aiding": {"cases": {"bench": {"scenario": "paper"}}},
    }
    p = acfg.resolve_cases(config)["bench"]
    sc = scenario.resolve_scenario(config, "paper")
    track = tracks.make_track(sc.track("circle"), sc.time_grid())
    model = imu.resolve_imu(sc.imu)
    links, clock = acfg.case_objects(p)
    srcs = acfg.case_sources(p, track)
    for name in trades.ARCHITECTURES:
        if trades.ARCHITECTURE_KINDS[name][0]:
            s = trades.architecture_sources(name, srcs)
            out.append((name, track, model, {"sources": s, "links": links, "clock": clock}))
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    p = acfg.resolve_cases(config)["rover-paper"]
    sc = acfg.case_scenario(p)
    n = int(round(hours * 3600 * sc.rate_hz)) + 1
    track = tracks.make_track(sc.track("circle"), sc.time_grid()[:n])
    links, clock = acfg.case_objects(p)
    srcs = acfg.case_sources(p, track)
    for arch in (*p["architectures"], *EXTRA_ROVER):
        if arch == "imu":
            continue
        rs = trades.parse_architecture(arch).sensors
        rv = dataclasses.replace(acfg.case_rover(p, track, [arch]), sensors=rs)
        s = trades.architecture_sources(arch, srcs)
        kw = {"sources": s, "links": links, "clock": clock, "rover": rv, "vertical": sc.vertical}
        out.append((f"rover:{arch}", track, sc.imu, kw))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=6.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*", default=None, help="labels to time (default all)")
    args = ap.parse_args(argv)
    r48, r512 = gemm_gflops(48), gemm_gflops(512)
    print(f"ceiling gemm n=48 gflops={r48:.2f}", flush=True)
    print(f"ceiling gemm n=512 gflops={r512:.2f}", flush=True)
    runs = cases(args.hours)
    if args.only:
        runs = [r for r in runs if r[0] in args.only]
    for label, track, model, kw in runs:
        covariance.covariance(track, model, **kw)  # warm-up: compile / load the cache, first touch
        secs = []
        for _ in range(args.repeat):
            c0 = time.process_time()
            cov = covariance.covariance(track, model, **kw)
            secs.append(time.process_time() - c0)
        t = float(np.median(secs))
        fl = covariance.flop_count(cov, track, kw.get("vertical", "surface"))
        print(
            f"covariance architecture={label} states={cov.schedule.n_state} live={fl['live']} "
            f"measurements={cov.schedule.step.size} cpu_s={t:.3f} gflop_dense={fl['dense'] / 1e9:.3f} "
            f"gflop_kernel={fl['kernel'] / 1e9:.3f} gflops={fl['kernel'] / 1e9 / t:.2f} "
            f"ceiling_fraction={fl['kernel'] / 1e9 / t / r48:.3f} "
            f"ceiling_fraction_512={fl['kernel'] / 1e9 / t / r512:.3f}",
            flush=True,
        )


if __name__ == "__main__":
    main()

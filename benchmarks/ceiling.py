"""The Monte Carlo engine against its ceiling: the same arithmetic on data that stays in cache.

Run ``python benchmarks/ceiling.py`` (options: ``--n 1 20 1000 10000``, ``--threads``,
``--hours``, ``--repeat``, ``--window``). It prints, on this machine in this run:

``ceiling``
    A roofline-style reference: a compiled loop (numba, ``nogil``, one per thread) that runs
    the engine's own kernel (:func:`lunarnav.core._strapdown_kernel.strapdown_history`: the
    mechanization, the corruption of the increments, the ARW/VRW draws of numba's ziggurat,
    the errors against the truth and their full-rate statistics) over and over on a
    ``--window``-sample piece of the paper's circle track (256 samples: 90 KB of truth, in
    the L2 cache), storing one sample per pass. No memory traffic beyond the caches, no
    Python between passes: the rate the arithmetic allows.
``N=<n> mode=<stored|full>``
    The engine on the 6-h, 1-Hz circle track with the paper's IMU, through its public
    entries: ``stored`` is :func:`lunarnav.core.strapdown.propagate_stored` as a propagation job
    runs it (every 10 s, float32, the three variables, full-rate statistics and
    checkpoints), ``full`` is :func:`lunarnav.core.strapdown.propagate` (full-rate output,
    3 x N x 21,601 x 3 float64). Each line gives the best of ``--repeat`` warm runs: rate in
    history-steps per wall second and its fraction of the ceiling's, the same per CPU
    second (user + system: the figure that holds on a loaded machine, where wall time
    measures the other work), user and system CPU time and minor page
    faults of that run (``resource.getrusage``), and the peak resident memory of the
    process. Every case runs in a fresh process, so its peak is its own (it includes about
    200 MB of interpreter, numpy, numba and the loaded kernels). ``full`` is skipped above
    N = 1,000 (15 GB at N = 10,000).

``flops``
    The flop-based roofline beside it. ``step_flops`` is the floating-point work of one
    strapdown step, counted from the kernel's source (:func:`step_flops`): the Python source
    of each compiled piece a step runs -- :func:`lunarnav.core._strapdown_kernel.navigation_errors`,
    ``sensor_increment`` (twice: gyro and accelerometer),
    :func:`lunarnav.core._mechanization.advance` with the pieces it inlines (``rodrigues``,
    ``gravity`` twice, ``surface`` on the ``surface`` vertical mode) -- is parsed with ``ast``
    and every ``+ - * /`` (also ``+=``, ``-=``, ``*=``) counts one flop, every ``math.sqrt`` one
    flop (divides and square roots are also given apart: they cost several multiplies'
    time); where a piece branches, the branch a step of the paper's circle takes is counted
    (the series of ``rodrigues`` below 1e-2 rad and of the attitude error below 1e-3 rad),
    a unary minus is free (a sign). Written out by hand in the kernel's loop: the white-noise
    terms ``s * z`` added to the six increments (12 flops; the six Gaussian draws themselves,
    numba's ziggurat on PCG64, are integer work and are timed apart: ``draw_ns``), the
    full-rate statistics (:func:`lunarnav.core._extrema_kernel.fold_extrema`: ``e*e + n*n`` per
    variable, 9 flops; its compares are not flops). Loop-invariant products (``d * dt``,
    ``0.5 * dt``) are counted as written, as the source does them, so the count is an upper
    bound of what the compiled code must do. ``gemm_gflops`` is the machine's rate of a dense
    float64 GEMM (numpy's BLAS, ``n = 512``: fused multiply-adds at the vector width, the
    practical flop ceiling of a core), each measured in a child process with the BLAS thread
    count set before numpy loads: on one thread per CPU second (like the engine's
    ``history_steps_per_cpu_s``, so that other work on the machine moves both alike) and on
    ``--threads`` threads per wall second. ``roofline_history_steps_per_cpu_s`` is that
    one-thread rate over ``step_flops``, ``with_draws`` adds the six draws' time per step;
    ``cache_resident_ceiling_flop_fraction`` is the ``ceiling`` loop's flops per CPU second
    over the GEMM's. A kernel that runs one history at a time in scalar registers can use
    one float64 lane of the vector units GEMM fills (8 with AVX-512), so about 1/8 is what it
    can reach without histories across SIMD lanes. Each
    engine line then adds ``gflops_cpu`` (history-steps per CPU second x ``step_flops``) and
    ``flop_fraction`` (that over the one-thread GEMM rate): how much of a core's arithmetic
    the engine uses, where the cache-resident ``cpu_fraction`` says how much of its own
    kernel's speed it keeps.

Timings are printed, never asserted; on a machine shared with other work they are not
final.
"""

import argparse
import ast
import inspect
import json
import os
import resource
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba import njit

from lunarnav.core import _extrema_kernel, _mechanization, _strapdown_kernel, imu, strapdown, tracks
from lunarnav.core._strapdown_kernel import strapdown_history
from lunarnav.core.constants import GM_MOON, OMEGA_MOON
from lunarnav.report import tables

STORE_EVERY = 10  # samples (10 s at 1 Hz): the archive's default stored step
#: Flops of a step written out in the kernel's loop (not in an inlined piece): the white-noise
#: terms ``a += s * z`` of the six increments, and ``e*e + n*n`` of fold_extrema per variable.
LOOP_FLOPS = {"noise terms (6 x s*z, +)": 12, "statistics (3 x e*e + n*n)": 9}
#: Gaussian draws per step (gyro and accelerometer white noise, 3 each).
DRAWS_PER_STEP = 6
_ARITH = (ast.Add, ast.Sub, ast.Mult, ast.Div)
#: Inlined compiled pieces a piece calls (by name): their flops are added at the call.
_PIECES = {
    "rodrigues": _mechanization.rodrigues,
    "gravity": _mechanization.gravity,
    "surface": _mechanization.surface,
    "sensor_increment": _strapdown_kernel.sensor_increment,
    "navigation_errors": _strapdown_kernel.navigation_errors,
    "advance": _mechanization.advance,
}


def _source_tree(fn):
    return ast.parse(inspect.getsource(getattr(fn, "py_func", fn)).lstrip())


def source_flops(fn, surface=True):
    """``{"flops", "div", "sqrt"}`` of one call of compiled piece ``fn``, counted from its source.

    Every ``+ - * /`` (binary or augmented) is one flop, ``math.sqrt`` one flop; of an ``if``
    only the first branch is counted (the series branches a step of the paper's track takes),
    except ``if surf:`` which is counted when ``surface``; calls of other pieces
    (:data:`_PIECES`) add their own count. ``assert`` and docstrings are not code.
    """
    out = {"flops": 0, "div": 0, "sqrt": 0}

    def visit(node):
        if isinstance(node, ast.If):
            test = ast.unparse(node.test)
            if test == "surf":
                if surface:
                    for n in node.body:
                        visit(n)
                return
            visit(node.test)
            for n in node.body:
                visit(n)
            return
        if isinstance(node, (ast.BinOp, ast.AugAssign)) and isinstance(node.op, _ARITH):
            out["flops"] += 1
            out["div"] += isinstance(node.op, ast.Div)
        if isinstance(node, ast.Call):
            name = ast.unparse(node.func)
            if name == "math.sqrt":
                out["flops"] += 1
                out["sqrt"] += 1
            elif name in _PIECES:
                for k, v in source_flops(_PIECES[name], surface).items():
                    out[k] += v
        for child in ast.iter_child_nodes(node):
            visit(child)

    fn_def = _source_tree(fn).body[0]
    for node in fn_def.body:
        visit(node)
    return out


def step_flops(surface=True):
    """Flops of one strapdown step of :func:`strapdown_history` (see the module docstring).

    Returns ``(total, parts)``: ``parts`` maps each piece to its ``{"flops", "div", "sqrt"}``.
    """
    parts = {
        "navigation_errors": source_flops(_strapdown_kernel.navigation_errors, surface),
        "sensor_increment x 2": {
            k: 2 * v for k, v in source_flops(_strapdown_kernel.sensor_increment, surface).items()
        },
        "advance (rodrigues, gravity x 2, surface)": source_flops(_mechanization.advance, surface),
    }
    for name, n in LOOP_FLOPS.items():
        parts[name] = {"flops": n, "div": 0, "sqrt": 0}
    assert _extrema_kernel.fold_extrema is not None  # the statistics' home, counted by hand above
    return sum(p["flops"] for p in parts.values()), parts


def gemm_gflops(n=512, seconds=1.0, clock=time.process_time):
    """Best rate [GFLOP/s] of ``a @ b`` for ``n x n`` float64 (``2 n^3`` flops each), on the
    BLAS threads this process has, per second of ``clock`` (default the process's CPU time:
    on a shared machine the figure a CPU-second rate is compared with; ``time.perf_counter``
    for wall time)."""
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((2, n, n))
    out = np.empty((n, n))
    reps = max(1, int(2e7 / n**3))
    best = 0.0
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end:
        t0 = clock()
        for _ in range(reps):
            np.matmul(a, b, out=out)
        best = max(best, 2.0 * n**3 * reps / max(clock() - t0, 1e-9))
    return best / 1e9


def gemm_in_child(threads, clock="cpu"):
    """:func:`gemm_gflops` in a child process whose BLAS runs ``threads`` threads, per CPU
    second (``clock="cpu"``) or per wall second (``"wall"``: the machine's rate on those
    threads; per CPU second a multi-threaded BLAS also counts its threads' spin-waiting)."""
    env = dict(os.environ)
    for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env[v] = str(threads)
    out = subprocess.run(
        [sys.executable, __file__, "--gemm", clock], check=True, capture_output=True, text=True, env=env
    ).stdout
    return float(out.strip().splitlines()[-1])


@njit(nogil=True)
def _draw_loop(gen, n):
    acc = 0.0
    for _ in range(n):
        acc += gen.standard_normal()
    return acc


def draw_ns(n=2_000_000):
    """CPU nanoseconds of one Gaussian draw of the kernel's generator (numba's ziggurat), best of 3."""
    g = imu.generator(2006, 0, imu.STREAM_GYRO_WHITE)
    _draw_loop(g, 10)  # compile
    best = np.inf
    for _ in range(3):
        c0 = time.thread_time()
        _draw_loop(g, n)
        best = min(best, time.thread_time() - c0)
    return 1e9 * best / n


def peak_rss_mb():
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024.0 if sys.platform != "darwin" else kb / 2**20


def _setup(hours):
    track = tracks.make_track(tracks.preset("circle"), tracks.time_grid(hours * 3600.0, 1.0))
    return track, imu.resolve_imu("paper-best-case")


@njit(nogil=True)
def _ceiling_loop(truth, T_g, d_g, T_a, b_a, gen_g, gen_a, s_g, s_a, C0, dt, radius, passes, sink):
    """``passes`` runs of the engine's kernel over the cache-resident window ``truth``."""
    dth, dvb, r, v, C, Cni = truth
    none = np.zeros((0, 3))
    checks = np.zeros(0, dtype=np.int64)
    stride = dth.shape[0]  # one stored sample per pass (the first)
    out = np.empty((1, 3))
    empty = np.empty((0, 3))
    stat_i = np.zeros((3, 4), dtype=np.int64)
    stat_f = np.zeros((3, 6))
    at = np.zeros((3, 0, 3))
    last = np.zeros((3, 3))
    acc = 0.0
    for _ in range(passes):
        strapdown_history(
            dth, dvb, r, v, C, Cni, T_g, d_g, T_a, b_a, none, none, gen_g, gen_a, s_g, s_a,
            none, none, C0, r[0].copy(), v[0].copy(), dt, GM_MOON, OMEGA_MOON, radius, True, stride, checks,
            out, empty, empty, stat_i, stat_f, at, last,
        )  # fmt: skip
        acc += last[0, 0]
    sink[0] = acc


def ceiling(track, model, threads, window, seconds=2.0):
    """history-steps per CPU-second and per wall second of :func:`_ceiling_loop` on ``threads``
    threads (one history each; the CPU time is each thread's own, so it does not depend on
    other work sharing the machine)."""
    sl = slice(0, window + 1)
    truth = tuple(
        np.ascontiguousarray(x[sl if x.shape[0] == track.t.size else slice(0, window)])
        for x in strapdown._truth(track)
    )
    errors = imu.sample_errors(model, 2006, np.arange(threads))
    T_g = imu.gyro_error_matrix(errors)
    T_a = imu.accel_error_matrix(errors)
    C0 = strapdown.initial_attitude(track, errors)
    s_g = model.gyro_arw * np.sqrt(track.dt)
    s_a = model.accel_vrw * np.sqrt(track.dt)
    radius = float(np.linalg.norm(track.r_i[0]))
    sink = np.zeros((threads, 1))

    def run(i, passes):
        g = imu.generator(2006, i, imu.STREAM_GYRO_WHITE)
        a = imu.generator(2006, i, imu.STREAM_ACCEL_WHITE)
        c0 = time.thread_time()
        _ceiling_loop(
            truth, T_g[i], errors.gyro_bias[i], T_a[i], errors.accel_bias[i], g, a, s_g, s_a, C0[i],
            float(track.dt), radius, passes, sink[i],
        )  # fmt: skip
        return time.thread_time() - c0

    run(0, 1)  # compile
    passes = 1
    while run(0, passes) < seconds / 8 and passes < 1 << 24:  # passes for ~seconds of CPU
        passes *= 2
    best_cpu = best_wall = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        with ThreadPoolExecutor(threads) as ex:
            cpu = sum(ex.map(lambda i: run(i, passes), range(threads)))
        best_wall = min(best_wall, time.perf_counter() - t0)
        best_cpu = min(best_cpu, cpu)
    work = threads * passes * window
    return work / best_cpu, work / best_wall


def one_case(n, mode, threads, hours, repeat):
    """Time one engine case in this process; returns a dict of its figures."""
    track, model = _setup(hours)
    steps = track.t.size - 1
    checks = tables.checkpoint_times(track.t)

    def go():
        if mode == "full":
            return strapdown.propagate(track, model, 2006, range(n), n_threads=threads)
        return strapdown.propagate_stored(
            track, model, 2006, range(n), stride=STORE_EVERY, checkpoints=checks, dtype="float32",
            n_threads=threads,
        )  # fmt: skip

    go_n, n = n, 1
    go()  # compile or load this case's specialisation of the kernel, not timed
    n = go_n
    best = None
    for _ in range(max(1, repeat)):
        r0 = resource.getrusage(resource.RUSAGE_SELF)
        t0 = time.perf_counter()
        res = go()
        wall = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_SELF)
        del res
        row = {
            "seconds": wall,
            "user_s": r1.ru_utime - r0.ru_utime,
            "system_s": r1.ru_stime - r0.ru_stime,
            "minor_faults": r1.ru_minflt - r0.ru_minflt,
        }
        if best is None or wall < best["seconds"]:
            best = row
    best["rate"] = n * steps / best["seconds"]
    best["rate_cpu"] = n * steps / max(best["user_s"] + best["system_s"], 1e-9)
    best["peak_rss_mb"] = peak_rss_mb()
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[1, 20, 1000, 10000])
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--hours", type=float, default=6.0)
    ap.add_argument("--repeat", type=int, default=2, help="warm runs per case (the best is printed)")
    ap.add_argument("--window", type=int, default=256, help="samples of truth the ceiling loops over")
    ap.add_argument("--case", nargs=2, metavar=("N", "MODE"), help=argparse.SUPPRESS)
    ap.add_argument("--gemm", choices=("cpu", "wall"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.gemm:  # a child: the GEMM rate on the BLAS threads of its environment
        print(gemm_gflops(clock=time.process_time if args.gemm == "cpu" else time.perf_counter), flush=True)
        return
    if args.case:  # a child: one case, one JSON line
        n, mode = int(args.case[0]), args.case[1]
        print(json.dumps(one_case(n, mode, args.threads, args.hours, args.repeat)), flush=True)
        return
    track, model = _setup(min(args.hours, 0.1))
    ceil_cpu, ceil = ceiling(track, model, args.threads, args.window)
    print(
        f"ceiling threads={args.threads} window={args.window} history_steps_per_s={ceil:.3e} "
        f"history_steps_per_cpu_s={ceil_cpu:.3e}",
        flush=True,
    )
    flops, parts = step_flops(surface=True)
    g1, gt = gemm_in_child(1), gemm_in_child(args.threads, "wall")
    dns = draw_ns()
    for name, p in parts.items():
        print(f"# step flops: {name}: {p['flops']} ({p['div']} divides, {p['sqrt']} square roots)")
    roof = g1 * 1e9 / flops
    print(
        f"flops step_flops={flops} draws_per_step={DRAWS_PER_STEP} draw_ns={dns:.1f} "
        f"gemm_gflops_per_cpu_s_1_thread={g1:.2f} gemm_gflops_per_wall_s_{args.threads}_threads={gt:.2f} "
        f"roofline_history_steps_per_cpu_s={roof:.3e} "
        f"with_draws={1.0 / (1.0 / roof + DRAWS_PER_STEP * dns * 1e-9):.3e} "
        f"cache_resident_ceiling_flop_fraction={ceil_cpu * flops / 1e9 / g1:.3f}",
        flush=True,
    )
    steps = int(round(args.hours * 3600.0))
    for n in args.n:
        for mode in ("stored", "full"):
            if mode == "full" and n > 1000:
                continue
            cmd = [sys.executable, __file__, "--case", str(n), mode, "--threads", str(args.threads)]
            cmd += ["--hours", str(args.hours), "--repeat", str(args.repeat)]
            out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            r = json.loads(out.strip().splitlines()[-1])
            print(
                f"N={n} mode={mode} steps={steps} seconds={r['seconds']:.3f} "
                f"history_steps_per_s={r['rate']:.3e} fraction_of_ceiling={r['rate'] / ceil:.2f} "
                f"history_steps_per_cpu_s={r['rate_cpu']:.3e} cpu_fraction={r['rate_cpu'] / ceil_cpu:.2f} "
                f"user_s={r['user_s']:.2f} system_s={r['system_s']:.2f} "
                f"minor_faults={r['minor_faults']} peak_rss_mb={r['peak_rss_mb']:.0f} "
                f"gflops_cpu={r['rate_cpu'] * flops / 1e9:.2f} "
                f"flop_fraction={r['rate_cpu'] * flops / 1e9 / g1:.3f}",
                flush=True,
            )


if __name__ == "__main__":
    main()

"""Benchmark of the storage settings (lunarnav.io.storage): write speed, size and worst error.

Run ``PYTHONPATH=$PWD/src python benchmarks/storage.py [--n 100] [--hours 6]``. It propagates
N histories of the paper's circle (6 h at 1 Hz) once, then writes the three error variables
with each candidate setting (through the same code as the workflow:
:func:`lunarnav.io.archive.write_batch`) and prints one line per setting::

    dtype codec level nsd mode every_s  write_s  MB/s(float64-equivalent)  ratio  worst_position_error_m

next to the propagation time of the same histories, the criterion of the defaults
("writing no slower than propagating"). Figures are printed, never asserted.

``--codecs`` instead measures the codec of the default storage (float32 every 10 s, the
three variables) with each codec, level and shuffle of :data:`CODEC_GRID`, as a propagation
job writes it (:func:`lunarnav.io.archive.write_batch`: cast, bound check, checksum,
compression, atomic write) and as the readers read it::

    codec level shuffle  write_cpu_ms_per_history  ratio  read_all_cpu_ms_per_history  read_one_ms

``write`` and ``read_all`` (the three variables of every history, as the cube job's
covariance reads them) are CPU time (``time.process_time``, best of ``--repeat``): on a
shared machine the figure other work moves least. ``ratio`` is the file over the raw float32
values; ``read_one`` the wall time to read one history's position error (a replay). Use
``--n 500`` (the histories of a job) for figures comparable with a job's.

``--job`` measures the write path of a propagation job with the default storage: the
histories propagated at the stored step as the job does (the kernel writes only the stored
samples, so the arrays are contiguous, unlike the strided views of the tables above), then
:func:`lunarnav.io.archive.write_batch` (cast, bound check, checksum, compression, atomic
write) timed in CPU, best of ``--repeat``::

    write_batch_cpu_ms_per_history  file_MB
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

import netCDF4
import numpy as np

from lunarnav.core import imu, navigation_errors, tracks
from lunarnav.core.strapdown import StoredPropagation
from lunarnav.io import archive, storage
from lunarnav.study.run.batch import propagate_batch

CANDIDATES = [
    {"dtype": "float64", "codec": "zlib", "level": 4, "store_every_s": 1},
    {"dtype": "float64", "codec": "none", "level": 0, "store_every_s": 1},
    {"dtype": "float32", "codec": "zlib", "level": 1, "store_every_s": 1},
    {"dtype": "float32", "codec": "zstd", "level": 1, "store_every_s": 1},
    {
        "dtype": "float64",
        "codec": "zstd",
        "level": 1,
        "significant_digits": 16,
        "quantize_mode": "BitRound",
        "store_every_s": 1,
    },
    {"dtype": "float64", "codec": "zlib", "level": 1, "store_every_s": 10},
    {"dtype": "float32", "codec": "none", "level": 0, "store_every_s": 10},
    {"dtype": "float32", "codec": "zlib", "level": 1, "store_every_s": 10},  # the default
    {"dtype": "float32", "codec": "zstd", "level": 1, "store_every_s": 10},
]


#: (codec, level, shuffle) measured by ``--codecs``; none and zlib read everywhere, the rest
#: need the HDF5 filter plugins (lunarnav.io.storage).
CODEC_GRID = [
    ("none", 0, False),
    ("zlib", 1, False),
    ("zlib", 1, True),
    ("zlib", 3, True),
    ("zlib", 6, True),
    ("zlib", 9, True),
    ("zstd", 1, True),
    ("zstd", 3, True),
    ("zstd", 9, True),
    ("blosc_lz4", 1, True),
    ("blosc_lz4", 5, True),
    ("blosc_zstd", 1, True),
    ("blosc_zstd", 5, True),
]


def codec_table(res, t, repeat, tmp):
    """Print one line per :data:`CODEC_GRID` entry (see the module docstring)."""
    base = storage.resolve_storage({}, "archive", 1.0, float(t[-1]))
    stride = storage.store_stride(base, 1.0)
    sub = StoredPropagation(
        res.history,
        res.t,
        res.stored_index[::stride],
        {k: v[:, ::stride] for k, v in res.errors.items()},
        res.stats,
        res.checkpoints,
        res.errors_sampled,
        res.vertical,
    )
    n = res.history.size
    raw32 = sum(v.size * 4 for v in sub.errors.values())
    path = Path(tmp) / "c.nc"
    print(
        "codec      level shuffle  write_cpu_ms_per_history  ratio  read_all_cpu_ms_per_history  read_one_ms"
    )
    for codec, level, shuffle in CODEC_GRID:
        st = storage.resolve_storage(
            {"codec": codec, "level": level, "shuffle": shuffle}, "archive", 1.0, float(t[-1])
        )
        w = r = one = np.inf
        for _ in range(repeat):
            c0 = time.process_time()
            archive.write_batch(sub, path, st, "2006-05-01T00:00:00Z")
            w = min(w, time.process_time() - c0)
            c0 = time.process_time()
            with netCDF4.Dataset(path) as nc:
                for name in st.variables:
                    nc[name][:]
            r = min(r, time.process_time() - c0)
            t0 = time.perf_counter()
            with netCDF4.Dataset(path) as nc:
                nc["position_error"][n - 1]
            one = min(one, time.perf_counter() - t0)
        print(
            f"{codec:<11}{level:>5} {shuffle!s:<8}{1e3 * w / n:>25.2f}{path.stat().st_size / raw32:>7.3f}"
            f"{1e3 * r / n:>29.3f}{1e3 * one:>13.1f}",
            flush=True,
        )


def job_write(track, model, h, t, checks, repeat):
    """Print the write path of a propagation job (``--job``, see the module docstring)."""
    st = storage.resolve_storage({}, "archive", 1.0, float(t[-1]))
    res = propagate_batch(track, model, 1, h, "surface", storage.store_stride(st, 1.0), checks, st.variables)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "b.nc"
        w = np.inf
        for _ in range(repeat):
            c0 = time.process_time()
            archive.write_batch(res, path, st, "2006-05-01T00:00:00Z")
            w = min(w, time.process_time() - c0)
        print(f"# load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        print("write_batch_cpu_ms_per_history  file_MB")
        print(f"{1e3 * w / h.size:>30.3f}{path.stat().st_size / 1e6:>9.1f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--hours", type=float, default=6.0)
    ap.add_argument("--codecs", action="store_true", help="the codec table of the default storage")
    ap.add_argument("--repeat", type=int, default=3, help="best of (--codecs, --job)")
    ap.add_argument("--job", action="store_true", help="the write path of a propagation job")
    args = ap.parse_args(argv)
    t = tracks.time_grid(args.hours * 3600.0, 1.0)
    track = tracks.make_track(tracks.preset("circle"), t)
    model = imu.resolve_imu("paper-best-case")
    h = np.arange(args.n)
    checks = navigation_errors.checkpoint_times(t)
    propagate_batch(track, model, 1, h[:1], "surface", 1, checks, ())  # compile
    if args.job:
        job_write(track, model, h, t, checks, args.repeat)
        return
    t0 = time.perf_counter()
    res = propagate_batch(
        track, model, 1, h, "surface", 1, navigation_errors.checkpoint_times(t), storage.ERROR_VARIABLE_NAMES
    )
    prop_s = time.perf_counter() - t0
    print(f"# propagation of {args.n} histories x {args.hours:g} h: {prop_s:.2f} s (1 thread)")
    if args.codecs:
        lib = f"netCDF-C {netCDF4.__netcdf4libversion__}, HDF5 {netCDF4.__hdf5libversion__}"
        print(f"# {lib}; load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        with tempfile.TemporaryDirectory() as tmp:
            codec_table(res, t, args.repeat, tmp)
        return
    print("dtype   codec level nsd mode      every_s  write_s  MB/s  ratio  worst_position_error_m")
    with tempfile.TemporaryDirectory() as tmp:
        for c in CANDIDATES:
            st = storage.resolve_storage(c, "archive", 1.0, float(t[-1]))
            stride = storage.store_stride(st, 1.0)
            sub = StoredPropagation(
                res.history,
                res.t,
                res.stored_index[::stride],
                {k: v[:, ::stride] for k, v in res.errors.items()},
                res.stats,
                res.checkpoints,
                res.errors_sampled,
                res.vertical,
            )
            path = Path(tmp) / "b.nc"
            t0 = time.perf_counter()
            worst = archive.write_batch(sub, path, st, "2006-05-01T00:00:00Z")
            dt = time.perf_counter() - t0
            raw = sum(v.nbytes for v in sub.errors.values())
            print(
                f"{st.dtype:<8}{st.codec:<6}{st.level:>5} {st.significant_digits!s:>3} "
                f"{st.quantize_mode if st.significant_digits else '-':<9}{st.store_every_s:>8g}{dt:>9.2f}"
                f"{raw / dt / 1e6:>6.0f}{path.stat().st_size / raw:>7.2f}  {worst['position_error']:.3g}"
            )


if __name__ == "__main__":
    main()

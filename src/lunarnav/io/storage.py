"""Storage settings of the archived Monte Carlo errors: dtype, quantization, codec, stored
time step and stored variables (the ``archive:`` mapping of a scenario).

One home for the storage facts: the defaults (:data:`ARCHIVE_DEFAULTS`), the allowed
values, the NetCDF encoding they give (:func:`encoding`), the CF-1.11 section 8.4
``quantization`` container variable (:func:`quantization_container`), the a-priori
bound of the archived error (:func:`relative_error_bound`) and its measure on writing
(:func:`archived_error`).

Defaults, chosen by measurement (``benchmarks/storage.py``, 100 histories of 6 h of the
paper's circle on this machine): ``float32`` + zlib level 1 + shuffle, every 10 s. At the
full 1 Hz rate zlib writes about 37 MB/s of float64-equivalent data, several times
slower than propagating; every 10 s the write of a batch takes less time than its
propagation, and the file is 0.37 of the raw float64 size. float32 rounds each value to
24 significant bits: the archived error is at most ``|x| 2**-24`` (0.3 mm on 5 km).
Maxima and statistics are always computed at the full IMU rate by the propagation job,
before storage (:func:`lunarnav.core.navigation_errors.history_statistics`).

Codecs and readers: ``none`` and ``zlib`` (deflate) are read by every netCDF-4 / HDF5
reader; ``zstd``, ``blosc_lz4`` and ``blosc_zstd`` need netCDF-C >= 4.9 built with the
HDF5 filter plugins (netCDF4-python wheels >= 1.6 ship them) or h5py with hdf5plugin.
Quantization (``significant_digits`` + ``quantize_mode``) needs netCDF-C >= 4.9 to
write; any netCDF-4 reader reads the result (the values are ordinary floats).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from lunarnav.core.errors import fail
from lunarnav.core.navigation_errors import ERROR_VARIABLES

__all__ = [
    "ARCHIVE_DEFAULTS",
    "COMPARE_HISTORIES",
    "archived_error",
    "CODECS",
    "DTYPES",
    "ERROR_VARIABLE_NAMES",
    "QUANTIZE_MODES",
    "STOCK_CODECS",
    "Storage",
    "encoding",
    "quantization_attrs",
    "quantization_container",
    "relative_error_bound",
    "resolve_storage",
    "store_stride",
    "CHUNK_HISTORIES",
    "FULL_RATE_CHUNK",
    "BAND_TIMES",
]

#: The Monte Carlo error variables that can be stored (their home:
#: :data:`lunarnav.core.navigation_errors.ERROR_VARIABLES`; described in
#: lunarnav.io.products.ERROR_VARIABLES).
ERROR_VARIABLE_NAMES = ERROR_VARIABLES
#: codec name -> netCDF4-python ``compression`` argument (None: uncompressed).
CODECS = {"none": None, "zlib": "zlib", "zstd": "zstd", "blosc_lz4": "blosc_lz4", "blosc_zstd": "blosc_zstd"}
#: Codecs every netCDF-4 reader decodes (no filter plugin needed).
STOCK_CODECS = ("none", "zlib")
#: quantize_mode -> (CF-1.11 8.4 algorithm name, unit of significant_digits, CF attribute).
QUANTIZE_MODES = {
    "BitGroom": ("bitgroom", "decimal digits", "quantization_nsd"),
    "GranularBitRound": ("granular_bitround", "decimal digits", "quantization_nsd"),
    "BitRound": ("bitround", "bits", "quantization_nsb"),
}
#: Stored floating-point types -> significant bits of the mantissa (with the implicit one).
DTYPES = {"float64": 53, "float32": 24}

ARCHIVE_DEFAULTS = {
    "dtype": "float32",
    "codec": "zlib",
    "level": 1,
    "shuffle": True,
    "significant_digits": None,
    "quantize_mode": "BitRound",
    "store_every_s": 10.0,
    "variables": list(ERROR_VARIABLE_NAMES),
}
#: Histories per chunk of a stored error variable (one history: a replay reads one chunk).
CHUNK_HISTORIES = 1
#: Histories a propagation job holds at the full IMU rate at once (lunarnav.study.run.batch): the
#: memory bound of writing, whatever histories_per_job is.
FULL_RATE_CHUNK = 100
#: Time samples at which a figure draws percentile bands across histories (lunarnav.report.plots.errors):
#: the memory bound of reading, n_hist x 3 x BAND_TIMES values.
BAND_TIMES = 400


@dataclass(frozen=True)
class Storage:
    """Resolved storage settings of one scenario (see :data:`ARCHIVE_DEFAULTS`).

    Attributes
    ----------
    dtype : {"float64", "float32"}
    codec : str
        Key of :data:`CODECS`.
    level : int
        Compression level (zlib 1-9, zstd 1-22, blosc 1-9; ignored for ``none``).
    shuffle : bool
        HDF5 byte shuffle before compression.
    significant_digits : int or None
        Quantization: decimal digits (BitGroom, GranularBitRound) or bits (BitRound)
        kept; None: no quantization.
    quantize_mode : str
        Key of :data:`QUANTIZE_MODES`.
    store_every_s : float [s]
        Stored time step (a whole multiple of the IMU interval).
    variables : tuple of str
        Stored error variables (of :data:`ERROR_VARIABLE_NAMES`).
    """

    dtype: str
    codec: str
    level: int
    shuffle: bool
    significant_digits: int | None
    quantize_mode: str
    store_every_s: float
    variables: tuple

    def to_config(self):
        """JSON-able mapping (the ``archive:`` keys)."""
        return {
            "dtype": self.dtype,
            "codec": self.codec,
            "level": self.level,
            "shuffle": self.shuffle,
            "significant_digits": self.significant_digits,
            "quantize_mode": self.quantize_mode,
            "store_every_s": self.store_every_s,
            "variables": list(self.variables),
        }

    @property
    def lossless(self):
        """True when the stored values are the float64 values bit for bit."""
        return self.dtype == "float64" and self.significant_digits is None

    @property
    def stock_readable(self):
        """True when any netCDF-4 reader decodes the files (no filter plugin)."""
        return self.codec in STOCK_CODECS


def resolve_storage(mapping, where, rate_hz=None, duration_s=None):
    """Check and resolve a scenario's ``archive:`` mapping.

    Parameters
    ----------
    mapping : Mapping or None
        User keys (missing ones take :data:`ARCHIVE_DEFAULTS`).
    where : str
        Config path for messages, e.g. ``"config.scenarios.paper.archive"``.
    rate_hz : float or None [Hz]
        IMU rate: ``store_every_s`` must be a whole number of IMU intervals.
    duration_s : float or None [s]
        Run length: ``store_every_s`` must divide it (the last sample is stored).

    Returns
    -------
    Storage

    Raises
    ------
    ValueError
        One line naming the key and the allowed values.
    """
    mapping = {} if mapping is None else mapping
    if not isinstance(mapping, Mapping):
        fail(where, f"must be a mapping of storage settings ({', '.join(ARCHIVE_DEFAULTS)}), got {mapping!r}")
    for key in mapping:
        if key not in ARCHIVE_DEFAULTS:
            fail(where, f"unknown key {key!r}; allowed keys: {', '.join(ARCHIVE_DEFAULTS)}")
    s = {**ARCHIVE_DEFAULTS, **mapping}
    if s["dtype"] not in DTYPES:
        fail(f"{where}.dtype", f"must be one of {', '.join(DTYPES)}, got {s['dtype']!r}")
    if s["codec"] not in CODECS:
        fail(f"{where}.codec", f"must be one of {', '.join(CODECS)}, got {s['codec']!r}")
    level = s["level"]
    top = 22 if s["codec"] == "zstd" else 9
    if (
        isinstance(level, bool)
        or not isinstance(level, int)
        or not (0 if s["codec"] == "none" else 1) <= level <= top
    ):
        fail(f"{where}.level", f"must be an integer in [1, {top}] for codec {s['codec']}, got {level!r}")
    if not isinstance(s["shuffle"], bool):
        fail(f"{where}.shuffle", f"must be true or false, got {s['shuffle']!r}")
    mode = s["quantize_mode"]
    if mode not in QUANTIZE_MODES:
        fail(f"{where}.quantize_mode", f"must be one of {', '.join(QUANTIZE_MODES)}, got {mode!r}")
    nsd = s["significant_digits"]
    if nsd is not None:
        unit = QUANTIZE_MODES[mode][1]
        top = DTYPES[s["dtype"]] - 1 if unit == "bits" else (15 if s["dtype"] == "float64" else 7)
        if isinstance(nsd, bool) or not isinstance(nsd, int) or not 1 <= nsd <= top:
            fail(
                f"{where}.significant_digits",
                f"must be null or an integer in [1, {top}] ({unit} kept by "
                f"{mode} on {s['dtype']}), got {nsd!r}",
            )
    every = s["store_every_s"]
    if (
        isinstance(every, bool)
        or not isinstance(every, (int, float))
        or not math.isfinite(every)
        or every <= 0
    ):
        fail(f"{where}.store_every_s", f"must be a time step in seconds > 0, got {every!r}")
    if rate_hz is not None and "store_every_s" not in mapping and not _divides(every, rate_hz, duration_s):
        every = 1.0 / rate_hz  # the default step does not fit this grid: store every IMU sample
    if rate_hz is not None:
        k = every * rate_hz
        if abs(k - round(k)) > 1e-9 * max(1.0, k) or round(k) < 1:
            fail(
                f"{where}.store_every_s",
                f"must be a whole number of IMU intervals (1/rate_hz = {1 / rate_hz:g} s), got {every!r}",
            )
        if duration_s is not None:
            n = duration_s * rate_hz / round(k)
            if abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) < 1:  # at most the run
                fail(
                    f"{where}.store_every_s",
                    f"must divide the run length ({duration_s:g} s) so that the "
                    f"last sample is stored, got {every!r}",
                )
    variables = s["variables"]
    if (
        not isinstance(variables, (list, tuple))
        or not variables
        or any(v not in ERROR_VARIABLE_NAMES for v in variables)
        or len(set(variables)) != len(variables)
    ):
        fail(
            f"{where}.variables",
            f"must be a non-empty list of distinct names of "
            f"{', '.join(ERROR_VARIABLE_NAMES)}, got {variables!r}",
        )
    return Storage(
        dtype=s["dtype"],
        codec=s["codec"],
        level=int(level),
        shuffle=bool(s["shuffle"]),
        significant_digits=None if nsd is None else int(nsd),
        quantize_mode=mode,
        store_every_s=float(every),
        variables=tuple(v for v in ERROR_VARIABLE_NAMES if v in variables),
    )


def _divides(every, rate_hz, duration_s):
    k = every * rate_hz
    if abs(k - round(k)) > 1e-9 * max(1.0, k) or round(k) < 1:
        return False
    if duration_s is None:
        return True
    n = duration_s * rate_hz / round(k)
    return abs(n - round(n)) <= 1e-9 * max(1.0, n) and round(n) >= 1


def store_stride(storage, rate_hz):
    """IMU samples per stored sample (``store_every_s * rate_hz``, an integer)."""
    return int(round(storage.store_every_s * rate_hz))


def encoding(storage, shape):
    """NetCDF-4 encoding of one stored error variable (history, enu, time).

    Parameters
    ----------
    storage : Storage
    shape : tuple of int
        ``(n_hist, 3, n_time_stored)``.

    Returns
    -------
    dict
        For :meth:`xarray.Dataset.to_netcdf` (netcdf4 engine).
    """
    n_hist, n_enu, n_time = shape
    enc = {
        "dtype": storage.dtype,
        "_FillValue": None,
        "chunksizes": (max(1, min(CHUNK_HISTORIES, n_hist)), max(1, n_enu), max(1, n_time)),
    }
    comp = CODECS[storage.codec]
    if comp is not None:
        enc.update(compression=comp, complevel=storage.level, shuffle=storage.shuffle)
    if storage.significant_digits is not None:
        enc.update(significant_digits=storage.significant_digits, quantize_mode=storage.quantize_mode)
    return enc


def quantization_container(storage, libversion):
    """Attributes of the CF-1.11 (section 8.4) ``quantization_info`` container variable, or None.

    Parameters
    ----------
    storage : Storage
    libversion : str
        netCDF-C version that quantized (``netCDF4.__netcdf4libversion__``).
    """
    if storage.significant_digits is None:
        return None
    algorithm = QUANTIZE_MODES[storage.quantize_mode][0]
    return {
        "algorithm": algorithm,
        "implementation": f"libnetcdf version {libversion}",
        "long_name": "quantization applied to the stored error variables (CF-1.11 section 8.4)",
    }


def quantization_attrs(storage):
    """Attributes a quantized data variable carries (CF-1.11 8.4), or ``{}``."""
    if storage.significant_digits is None:
        return {}
    return {
        "quantization": "quantization_info",
        QUANTIZE_MODES[storage.quantize_mode][2]: int(storage.significant_digits),
    }


def relative_error_bound(storage):
    """A-priori bound of ``|stored - x| / |x|`` (rounding to the stored precision).

    float32 keeps 24 significant bits (round to nearest: ``2**-24``); BitRound to ``n``
    bits keeps ``n`` explicit mantissa bits (``2**-(n+1)``, quoted as ``2**-n``);
    BitGroom / GranularBitRound to ``d`` significant decimal digits round within half a
    unit of the ``d``-th digit, at most ``0.5 * 10**(1-d)`` of the value's leading decimal
    (quoted as ``10**(1-d)``); float64 unquantized: 0.

    Returns
    -------
    float
    """
    rel = 0.0 if storage.dtype == "float64" else 2.0 ** -DTYPES[storage.dtype]
    nsd = storage.significant_digits
    if nsd is not None:
        q = 2.0**-nsd if storage.quantize_mode == "BitRound" else 10.0 ** (1 - nsd)
        rel = max(rel, q)
    return rel


#: Histories compared at a time by :func:`archived_error` (bounded temporaries).
COMPARE_HISTORIES = 64


def archived_error(stored, x):
    """``max |stored - x|`` (in float64) and ``max |x|`` of two arrays of shape (history, ...):
    the archived error of stored values and the scale of :func:`relative_error_bound`.

    Both are maxima of exactly widened or correctly rounded element-wise values (NaN
    propagates, as ``np.max``), so taking them ``COMPARE_HISTORIES`` histories at a time gives
    the same floats as over the whole arrays, without a float64 copy of the batch. 0 for
    empty arrays.
    """
    err = peak = 0.0
    for a in range(0, x.shape[0], COMPARE_HISTORIES):
        xs = x[a : a + COMPARE_HISTORIES]
        if not xs.size:
            continue
        d = np.subtract(stored[a : a + COMPARE_HISTORIES], xs, dtype=float)
        err = float(np.max([err, np.max(np.abs(d, out=d))]))
        peak = float(np.max([peak, np.max(np.abs(xs))]))
    return err, peak

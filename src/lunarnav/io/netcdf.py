"""NetCDF input/output of the study: atomic writes, encodings, CF-1.11 / ACDD-1.3 global
attributes, software provenance and the reading helpers.

The product schemas (what each file holds) are in the package :mod:`lunarnav.io.products`; this module
only knows how any of them is written and read:

- :func:`write_netcdf`: through :func:`lunarnav.io.atomic.atomic_path` (a temporary file in
  the target directory, renamed onto the target on success: no half-written file is ever
  visible); ``atomic_path`` is importable from here too.
- :func:`encoding_for`: zlib + shuffle, chunks along ``history``, no fill values,
  labels as character arrays.
- :func:`global_attrs`: the CF/ACDD global attributes every file carries, with
  :func:`provenance` (lunarnav version, git commit, Snakemake version in a workflow job).
- :func:`open_product`, :func:`elapsed_seconds`, :func:`errors_array`,
  :func:`scenario_of`: reading any lunarnav file back.
"""

from __future__ import annotations

import datetime as _dt
import errno
import hashlib
import json
import os
import subprocess
from importlib import metadata
from pathlib import Path

import numpy as np
import xarray as xr

from lunarnav import __version__
from lunarnav.core import guard as _guard
from lunarnav.core.constants import DEG
from lunarnav.core.errors import DamagedFileError
from lunarnav.core.frames import ENU
from lunarnav.core.paper import CITATION
from lunarnav.io.atomic import atomic_path, disk_full, remove_stale_temporaries, temporary_pattern

__all__ = [
    "CONVENTIONS",
    "atomic_path",
    "disk_full",
    "temporary_pattern",
    "remove_stale_temporaries",
    "encoding_for",
    "write_netcdf",
    "DIGEST_ATTR",
    "DamagedFileError",
    "damaged",
    "rebuild_hint",
    "content_digest",
    "file_sha256",
    "open_product",
    "LAYOUT_ATTR",
    "CUBE_LAYOUT",
    "cube_root",
    "open_cube_index",
    "open_cube",
    "elapsed_seconds",
    "seconds_since_epoch",
    "errors_array",
    "scenario_of",
    "provenance",
    "attr_value",
    "global_attrs",
    "lon_bounds",
]

CONVENTIONS = "CF-1.11, ACDD-1.3"
_KEYWORDS = (
    "Moon, lunar surface navigation, rover, inertial navigation, IMU, strapdown, "
    "dead reckoning, Monte Carlo, error propagation"
)
_LICENSE = "MIT"
_CREATOR = "lunarnav contributors"
_INSTITUTION = "lunarnav project (independent reproduction, not affiliated with NASA)"
_PROJECT = "lunarnav: reproduction and extension of NASA/TM-2006-214354"
_NAMING_AUTHORITY = "lunarnav"


# ------------------------------------------------------------------------------ I/O
def encoding_for(ds, chunk_history=1, complevel=4):
    """NetCDF encoding: zlib + shuffle, chunks of ``chunk_history`` histories, no fill values.

    Parameters
    ----------
    ds : xarray.Dataset
    chunk_history : int
        Histories per chunk along ``history`` (other dimensions are whole).
    complevel : int
        zlib level.

    Returns
    -------
    dict
        Per-variable encoding for :meth:`xarray.Dataset.to_netcdf`.
    """
    enc = {}
    for name, var in ds.variables.items():
        e = {}
        if var.dtype.kind in "USO":
            e["dtype"] = "S1"
        else:
            e["_FillValue"] = None
            if var.ndim:
                e.update(zlib=True, complevel=complevel, shuffle=True)
                e["chunksizes"] = tuple(
                    max(1, min(chunk_history, n)) if d == "history" else max(1, n)
                    for d, n in zip(var.dims, var.shape)
                )
        enc[name] = e
    return enc


def write_netcdf(ds, path, chunk_history=1, encodings=None, digest=True, finish=None):
    """Write ``ds`` to NetCDF-4 atomically (temporary file in the same directory, then rename).

    Parameters
    ----------
    ds : xarray.Dataset
    path : str or Path
    chunk_history : int
        See :func:`encoding_for`.
    encodings : dict or None
        Per-variable encodings that replace :func:`encoding_for`'s (e.g. the stored
        errors' :func:`lunarnav.io.storage.encoding`).
    digest : bool
        Record :func:`content_digest` in the global attribute ``lunarnav_content_sha256``
        (checked by :func:`open_product`); only for losslessly encoded files.
    finish : callable or None
        ``finish(tmp_path)`` before the rename (e.g. to measure and record what was stored).

    Raises
    ------
    OSError
        ``errno.ENOSPC`` with "no space left on device", the path, the space it needs
        (at most the dataset's uncompressed size) and the space free when the file system
        is full (netCDF-C only says "NetCDF: HDF error"); no temporary is left.
    """
    if digest:
        ds = ds.copy()
        ds.attrs = {**ds.attrs, DIGEST_ATTR: content_digest(ds)}
    enc = encoding_for(ds, chunk_history)
    enc.update(encodings or {})
    with atomic_path(path, need_bytes=ds.nbytes) as tmp:
        try:
            ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=enc)
            if finish is not None:
                finish(tmp)
        except (OSError, RuntimeError) as exc:
            _raise_if_full(exc, tmp)
            raise


#: Global attribute holding :func:`content_digest` of a file's variables.
DIGEST_ATTR = "lunarnav_content_sha256"


def rebuild_hint(path):
    """How to rebuild a damaged result file and what was built on it (one clause).

    Deleting it alone is not enough when files built on it are still there (Snakemake then
    has nothing to do): ``--forcerun`` reruns its job and every job downstream
    (:mod:`lunarnav.study.repair`, ``lunarnav verify --repair``).
    """
    return f"repair: `lunarnav verify --repair results` (or `snakemake --cores 2 --forcerun {path}`)"


def damaged(path, reason):
    """A :class:`DamagedFileError` naming ``path``, what is wrong and how to rebuild it.

    The error keeps ``path`` and ``reason`` as attributes (for :mod:`lunarnav.study.repair`).
    """
    err = DamagedFileError(f"{path}: damaged file ({reason}); {rebuild_hint(path)}")
    err.path, err.reason = Path(path), reason
    return err


def _raise_if_full(exc, tmp):
    """netCDF-C says "NetCDF: HDF error" when the disk fills during a write, and "Permission
    denied" (``EACCES``) when HDF5 cannot create the file on a full file system: either, with
    the file system (nearly) full and its folder writable, is an ``OSError(ENOSPC)`` for
    atomic_path."""
    full = getattr(exc, "errno", None) == errno.ENOSPC or "No space left" in str(exc)
    denied = getattr(exc, "errno", None) == errno.EACCES and os.access(Path(tmp).parent, os.W_OK)
    if not full and ("HDF error" in str(exc) or denied):
        try:
            st = os.statvfs(Path(tmp).parent)
            free = st.f_bavail * st.f_frsize
            full = free < max(16 * 2**20, 0.01 * st.f_blocks * st.f_frsize)
        except OSError:
            full = False
    if full:
        raise OSError(errno.ENOSPC, "No space left on device") from exc


#: Elements converted at a time when a variable's values are hashed (8 MiB of float64): the
#: checksum never holds a second copy of a large variable, and hashlib releases the GIL on it.
_DIGEST_BLOCK = 1 << 20


def _hash_canonical(h, values, block=_DIGEST_BLOCK):
    """Feed ``h`` the canonical bytes of ``values``: integers as little-endian int64, floats as
    little-endian float64 (so a float32 variable hashes as the float64 of its values), C order;
    labels as their str joined by NUL.

    Numbers are converted ``block`` elements at a time: the same byte stream as converting the
    whole array at once (a hash of consecutive pieces is the hash of their concatenation).
    """
    a = np.asarray(values)
    if a.dtype.kind in "USO":
        h.update("\0".join(str(x.decode() if isinstance(x, bytes) else x) for x in a.ravel()).encode())
        return
    target = "<i8" if a.dtype.kind in "biu" else "<f8" if a.dtype.kind == "f" else None
    flat = a.reshape(-1)  # C order (a copy only when ``a`` is not C-contiguous)
    if target is None:
        h.update(np.ascontiguousarray(flat).tobytes())
        return
    for i in range(0, flat.size, block):
        h.update(np.ascontiguousarray(flat[i : i + block], dtype=target))


def content_digest(ds, stored_dtypes=None):
    """SHA-256 of a dataset's variables (names, dims, shapes, values), attributes excluded.

    Identical for the in-memory dataset and the file read back with ``decode_times=False``
    (lossless encodings), so a truncated or edited file is caught on read.

    Parameters
    ----------
    ds : xarray.Dataset
    stored_dtypes : dict or None
        ``{variable: dtype}`` of variables stored in a narrower type than in memory (a
        batch's float32 errors): their values are hashed as they read back, one variable
        at a time. A variable already held in its stored dtype is hashed as it is.
    """
    h = hashlib.sha256()
    for name in sorted(ds.variables):
        var = ds.variables[name]
        h.update(f"{name}|{','.join(var.dims)}|{var.shape}|".encode())
        values = var.values
        if stored_dtypes and name in stored_dtypes and values.dtype != np.dtype(stored_dtypes[name]):
            values = values.astype(stored_dtypes[name])
        _hash_canonical(h, values)
    return h.hexdigest()


def open_product(path, decode_times=True, verify=True):
    """Open one lunarnav NetCDF product file (cube, track, noise, batch, LinCov, sky, aiding,
    sweep) with CF time decoded.

    The file opener; an archive folder is opened with :func:`lunarnav.io.archive.open_archive`.

    Parameters
    ----------
    path : str or Path
    decode_times : bool
        ``True``: ``time`` as ``datetime64`` (UTC); ``False``: seconds since the epoch.
    verify : bool
        Check the file's content checksum (``lunarnav_content_sha256``), and for a cube
        the checksums of its batch files.

    Returns
    -------
    xarray.Dataset
        Loaded into memory (the file is closed); a cube (an index of batch files,
        :func:`open_cube`) is assembled and loaded whole -- open large cubes lazily with
        :func:`open_cube` or :func:`lunarnav.io.archive.open_archive`. Label coordinates
        (``enu``, ``axis``, ``pair``) are str; select with ``ds.sel(enu="up")``.
        :func:`scenario_of` parses the resolved scenario configuration,
        :func:`elapsed_seconds` gives time since the epoch, :func:`errors_array` the
        ``(n_hist, n_time, 3)`` package layout.

    Raises
    ------
    DamagedFileError
        The file (or a batch of a cube) is missing, truncated, unreadable or modified.
    """
    ds = _load(path, verify)
    if ds.attrs.get(LAYOUT_ATTR) == CUBE_LAYOUT:
        return open_cube(path, decode_times=decode_times, verify=verify, index=ds).load()
    return _decode_times(ds) if decode_times else ds


def _decode_times(ds):
    return xr.decode_cf(
        ds, mask_and_scale=False, decode_times=True, concat_characters=False, decode_coords=False
    )


def _load(path, verify=True):
    """Load a whole file undecoded (times as numbers), checking its content checksum."""
    path = Path(path)
    if not path.is_file():
        raise damaged(path, "missing")
    try:
        with xr.open_dataset(path, engine="netcdf4", decode_times=False) as ds:
            ds = ds.load()
    except (OSError, RuntimeError, KeyError, ValueError) as exc:
        raise damaged(path, f"unreadable: {type(exc).__name__}: {exc}") from None
    want = ds.attrs.get(DIGEST_ATTR)
    if verify and want is not None:
        plain = ds.copy()
        plain.attrs = {}
        if content_digest(plain) != want:
            raise damaged(path, "its content checksum does not match: modified after it was written")
    return ds


# ------------------------------------------------------------------------------ cubes
#: Global attribute naming a file's layout; a cube is an index of batch files.
LAYOUT_ATTR = "lunarnav_layout"
CUBE_LAYOUT = "cube-index"


def file_sha256(path, block=1 << 20):
    """SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(block):
            h.update(chunk)
    return h.hexdigest()


def cube_root(index_path):
    """The folder the batch paths of a cube index are relative to (``results/`` or an archive)."""
    return Path(index_path).resolve().parent.parent.parent


def open_cube_index(path, decode_times=True, verify=True):
    """The index of a cube alone (statistics, truth, parameters; no stored errors), loaded.

    What tables and reports read: it never touches the batch files.

    Raises
    ------
    DamagedFileError
        The file is missing, truncated, modified or not a cube.
    """
    idx = _load(path, verify)
    if idx.attrs.get(LAYOUT_ATTR) != CUBE_LAYOUT:
        raise damaged(path, f"not a lunarnav cube index (no {LAYOUT_ATTR} = {CUBE_LAYOUT!r})")
    return _decode_times(idx) if decode_times else idx


def open_cube(path, decode_times=True, verify=True, chunks=None, index=None):
    """Open a cube lazily: its index (truth, parameters, statistics) plus the stored errors
    of its batch files as dask arrays chunked along ``history``.

    Parameters
    ----------
    path : str or Path
        ``results/cubes/{scenario}/{track}.nc`` (or the same path inside an archive).
    decode_times : bool
    verify : bool
        Check the SHA-256 of every batch file against the index (and the index's own
        checksum).
    chunks : int or None
        Histories per dask chunk (default: one batch file per chunk).
    index : xarray.Dataset or None
        The loaded index, if already read.

    Returns
    -------
    xarray.Dataset
        The index's variables and the stored error variables (history, enu, time).

    Raises
    ------
    DamagedFileError
        Naming the index or batch file that is missing, truncated or modified.
    """
    path = Path(path)
    idx = _load(path, verify) if index is None else index
    if idx.attrs.get(LAYOUT_ATTR) != CUBE_LAYOUT:
        raise damaged(path, f"not a lunarnav cube index (no {LAYOUT_ATTR} = {CUBE_LAYOUT!r})")
    root = cube_root(path)
    stored = json.loads(idx.attrs["lunarnav_stored_variables"])
    parts = []
    for rel, sha in zip(idx["batch_file"].values, idx["batch_sha256"].values):
        f = root / str(rel)
        if not f.is_file():
            raise damaged(f, f"missing batch of cube {path}")
        if verify and file_sha256(f) != str(sha):
            raise damaged(f, f"its SHA-256 differs from the one recorded in cube {path}")
        try:
            b = xr.open_dataset(
                f,
                engine="netcdf4",
                decode_times=False,
                chunks={"history": chunks or -1, "enu": -1, "time": -1},
            )
        except (OSError, RuntimeError, KeyError, ValueError) as exc:
            raise damaged(f, f"unreadable: {type(exc).__name__}: {exc}") from None
        parts.append(b[stored])
    ds = idx.copy()
    if parts:
        err = (
            xr.concat(
                parts, dim="history", data_vars="all", coords="minimal", compat="override", join="override"
            )
            if len(parts) > 1
            else parts[0]
        )
        if not np.array_equal(err["history"].values, idx["history"].values):
            raise damaged(path, "its histories differ from those of its batch files")
        if not np.array_equal(err["time"].values, idx["time"].values):
            raise damaged(path, "its time grid differs from that of its batch files")
        for v in stored:
            var = err[v].variable
            ds[v] = (var.dims, var.data, dict(var.attrs))
            ds[v].encoding = dict(var.encoding)
    return _decode_times(ds) if decode_times else ds


def elapsed_seconds(ds):
    """Time since the scenario epoch [s], (n_time,), whether ``time`` is decoded or not."""
    return seconds_since_epoch(ds["time"])


def seconds_since_epoch(var):
    """Seconds since the epoch of any CF time variable (``time``, ``checkpoint``, ``*_time_of_max``).

    Parameters
    ----------
    var : xarray.DataArray
        Decoded (``datetime64``, units in its encoding) or not (float seconds, units
        "seconds since <epoch>").

    Returns
    -------
    numpy.ndarray of float [s], the shape of ``var``.
    """
    if np.issubdtype(var.dtype, np.datetime64):
        units = var.encoding.get("units") or var.attrs.get("units") or ""
        if "since" not in units:
            raise ValueError(f"{var.name}: decoded time without a 'since' reference in its encoding")
        ref = units.split("since", 1)[1].strip().rstrip("Z").replace(" ", "T")
        return (var.values - np.datetime64(ref, "ns")) / np.timedelta64(1, "s")
    return np.asarray(var.values, dtype=float)


def errors_array(ds, name="position_error"):
    """An error variable in the package layout ``(n_hist, n_time, 3)`` (east, north, up)."""
    return np.asarray(ds[name].sel(enu=list(ENU)).transpose("history", "time", "enu").values)


def scenario_of(ds):
    """The resolved scenario configuration stored in a file's ``lunarnav_scenario`` attribute."""
    return json.loads(ds.attrs["lunarnav_scenario"])


# ------------------------------------------------------------------------ attributes
def _git_commit():
    """Commit of the working directory's (or the package's) git checkout, '-dirty' if modified."""
    for where in (Path.cwd(), Path(__file__).resolve().parent):
        try:
            head = subprocess.run(
                ["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True, timeout=10
            )
            if head.returncode != 0:
                continue
            status = subprocess.run(
                ["git", "status", "--porcelain", "--untracked-files=no"],
                cwd=where,
                capture_output=True,
                text=True,
                timeout=30,
            )
            dirty = "-dirty" if status.returncode == 0 and status.stdout.strip() else ""
            return head.stdout.strip() + dirty
        except (OSError, subprocess.SubprocessError):
            continue
    return None


def provenance(snakemake_job=False):
    """Software provenance attributes: lunarnav version, git commit when known, tool versions.

    Parameters
    ----------
    snakemake_job : bool
        Add ``snakemake_version`` (set by the workflow scripts).

    Returns
    -------
    dict of str
    """
    out = {"lunarnav_version": __version__}
    commit = _git_commit()
    if commit:
        out["lunarnav_git_commit"] = commit
    if snakemake_job:
        try:
            out["snakemake_version"] = metadata.version("snakemake")
        except metadata.PackageNotFoundError:  # pragma: no cover
            pass
    out["numpy_version"] = np.__version__
    out["xarray_version"] = xr.__version__
    return out


def _now():
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _iso_duration(seconds):
    return f"PT{float(seconds):g}S"


def attr_value(value):
    """NetCDF-safe attribute value."""
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (dict, list, tuple)):
        return json.dumps(value, sort_keys=True)
    return value


def lon_bounds(lon_deg):
    """ACDD longitude bounds [deg] of a set of longitudes, across 180 E if that is shorter.

    The bounds are the ends of the largest gap between the sorted longitudes on the
    circle; a track across the 180 E meridian (e.g. 179.5 .. -179.5) gets
    ``geospatial_lon_min > geospatial_lon_max`` as ACDD prescribes, a track round a pole
    -180 .. 180.
    """
    lo = np.sort(np.mod(np.asarray(lon_deg, dtype=float).ravel() + 180.0, 360.0) - 180.0)
    gaps = np.diff(np.concatenate([lo, lo[:1] + 360.0]))
    k = int(np.argmax(gaps))
    if k == lo.size - 1 or gaps[k] < 1.0:  # the largest gap spans 180 E, or none (round a pole)
        return (float(lo[0]), float(lo[-1])) if gaps[k] >= 1.0 else (-180.0, 180.0)
    return float(lo[k + 1]), float(lo[k])


def global_attrs(
    title,
    summary,
    *,
    id,
    resolved=None,
    t=None,
    epoch=None,
    lat=None,
    lon=None,
    height=None,
    snakemake_job=False,
    extra=None,
):
    """CF-1.11 / ACDD-1.3 global attributes.

    Parameters
    ----------
    title, summary : str
    id : str
        ACDD ``id`` (unique within ``naming_authority``), e.g. ``"cube.paper.circle"``.
    resolved : dict or None
        Resolved scenario configuration (:func:`lunarnav.study.scenario.resolved_config`),
        stored as JSON in ``lunarnav_scenario``.
    t : array (n_time,) [s] or None
        Time since ``epoch``, for the time coverage attributes.
    epoch : str or None
        ISO UTC epoch.
    lat, lon : arrays [rad] or None
        For the geospatial coverage attributes.
    height : array [m] or None
    snakemake_job : bool
        Record the Snakemake version.
    extra : dict or None
        More attributes (override).

    Returns
    -------
    dict
    """
    now = _now()
    attrs = {
        "Conventions": CONVENTIONS,
        "title": title,
        "summary": summary,
        "keywords": _KEYWORDS,
        "id": id,
        "naming_authority": _NAMING_AUTHORITY,
        "creator_name": _CREATOR,
        "creator_type": "group",
        "creator_institution": _INSTITUTION,
        "institution": _INSTITUTION,
        "publisher_name": _CREATOR,
        "project": _PROJECT,
        "program": "independent reproducible research",
        "license": _LICENSE,
        "date_created": now,
        "date_modified": now,
        "date_issued": now,
        "history": f"{now} created by lunarnav {__version__}",
        "source": f"lunarnav {__version__}: analytic truth tracks, IMU error model and batched "
        "strapdown Monte Carlo on a spherical, rotating Moon",
        "references": CITATION,  # the paper the study reproduces
        "comment": "Simulated data; SI units. Frames: true local east/north/up at the rover; "
        "IMU case axes x forward, y left, z up.",
        "acknowledgement": "After Welch & Connolly (2006), NASA Glenn Research Center.",
        "processing_level": "model output (simulation)",
        "product_version": __version__,
        "standard_name_vocabulary": "CF Standard Name Table v93",
        "platform": "lunar surface rover (simulated)",
        "instrument": "strapdown inertial measurement unit (simulated)",
    }
    if t is not None and epoch is not None:
        t0 = _dt.datetime.fromisoformat(epoch.replace("Z", "+00:00"))
        iso = lambda s: (t0 + _dt.timedelta(seconds=float(s))).strftime("%Y-%m-%dT%H:%M:%SZ")  # noqa: E731
        attrs["time_coverage_start"] = iso(t[0])
        attrs["time_coverage_end"] = iso(t[-1])
        attrs["time_coverage_duration"] = _iso_duration(t[-1] - t[0])
        if len(t) > 1:
            attrs["time_coverage_resolution"] = _iso_duration((t[-1] - t[0]) / (len(t) - 1))
    if lat is not None and lon is not None:
        la, lo = np.asarray(lat) / DEG, np.asarray(lon) / DEG
        lo_min, lo_max = lon_bounds(lo)
        attrs.update(
            geospatial_lat_min=float(la.min()),
            geospatial_lat_max=float(la.max()),
            geospatial_lat_units="degrees_north",
            geospatial_lon_min=lo_min,
            geospatial_lon_max=lo_max,
            geospatial_lon_units="degrees_east",
        )
    if height is not None:
        h = np.asarray(height)
        attrs.update(
            geospatial_vertical_min=float(h.min()),
            geospatial_vertical_max=float(h.max()),
            geospatial_vertical_units="m",
            geospatial_vertical_positive="up",
        )
    if resolved is not None:
        attrs["lunarnav_scenario"] = json.dumps(resolved, sort_keys=True)
    attrs.update(provenance(snakemake_job))
    if extra:
        attrs.update(extra)
    # a free vertical channel over more than an hour is flagged in the file (lunarnav.core.guard)
    vertical = attrs.get("vertical_mode", (resolved or {}).get("vertical"))
    if t is not None and len(t) > 1:
        note = _guard.free_vertical_note(float(t[-1] - t[0]), vertical)
        if note is not None:
            attrs["lunarnav_warning"] = note
    return {k: attr_value(v) for k, v in attrs.items()}

"""The archive of a scenario: batch files written with their storage settings, the cube
index that ties them, the shippable folder ``results/archive/{scenario}/`` with its
``MANIFEST.sha256`` and dataset card, and the checked, lazy reader.

Design: the propagation batches ARE the archive. Each propagate job writes its own batch
file (parallel jobs never share a file); the ``cube`` job writes a small index
(:func:`lunarnav.io.products.cube_dataset`: truth, parameters, seed material, full-rate
per-history statistics, the batch list with SHA-256) and never reads the stored errors.
So there is one copy of the errors on disk, adding histories propagates only the new
batches, and changing a figure or table reruns no propagation. The archive folder holds
hard links to the same files (no second copy).

Downstream users::

    from lunarnav.io.archive import open_archive
    cube = open_archive("results/archive/paper", track="circle")   # checks manifest + version
    cube.position_error.sel(history=9999, enu="east")              # dask: reads one chunk
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import netCDF4
import numpy as np
import xarray as xr

from lunarnav import __version__
from lunarnav.core.frames import ENU
from lunarnav.core.lincov import COVARIANCE_SPACING_S
from lunarnav.io.layout import ARCHIVE_MANIFEST
from lunarnav.io.navigated import navigated_solution
from lunarnav.io.netcdf import (
    CUBE_LAYOUT,
    DIGEST_ATTR,
    LAYOUT_ATTR,
    DamagedFileError,
    _load,
    atomic_path,
    content_digest,
    cube_root,
    damaged,
    file_sha256,
    open_cube,
    open_product,
    write_netcdf,
)
from lunarnav.io.products import (
    DATASET_VERSION,
    batch_dataset,
    cube_dataset,
    index_variables,
    stored_encodings,
)
from lunarnav.io.storage import archived_error, relative_error_bound

__all__ = [
    "CARD",
    "MANIFEST",
    "archive_members",
    "build_archive",
    "dataset_card",
    "extra_descriptions",
    "describe",
    "manifest_problems",
    "read_manifest",
    "open_archive",
    "navigated",
    "read_batch_index",
    "verify_archive",
    "write_batch",
    "write_cube",
    "write_manifest",
]

MANIFEST = ARCHIVE_MANIFEST
CARD = "README.md"


# ------------------------------------------------------------------------------ batches
def write_batch(result, path, storage, epoch, frame="enu"):
    """Write one batch atomically with its storage settings; record the worst archived error.

    ``<name>_archived_max_abs_error`` (global attribute, SI) is the largest ``|stored -
    computed|`` of the batch, checked against the a-priori bound
    ``archived_relative_error_bound * max|x|``. Without quantization the stored values are
    the float64 values cast to the stored dtype by numpy (netCDF4-python casts before the
    C library writes; the tests read files back and compare), so the error is measured
    in memory; with quantization netCDF-C rounds the bits itself, so the written file is
    read back and compared. The batch records the checksum of its values as stored
    (``lunarnav_content_sha256``, :func:`lunarnav.io.netcdf.content_digest`): the cube job
    checks it on reading (:func:`write_cube`), so a batch damaged after it was written is
    named before anything is built on it.

    Parameters
    ----------
    result : lunarnav.core.strapdown.StoredPropagation
    path : str or Path
    storage : lunarnav.io.storage.Storage
    epoch : str
    frame : str
        Error frame of the track (:func:`lunarnav.core.navigation_errors.error_frame`).

    Returns
    -------
    dict
        ``name -> worst archived error`` of the stored variables.
    """
    ds = batch_dataset(result, epoch, storage, frame)
    worst = {}
    bounded = storage.dtype != "float64" or storage.significant_digits is not None
    # statistics and parameters in one chunk (read whole); stored errors per history (storage.encoding)
    whole = max(1, ds.sizes["history"])

    def record(name, err, peak, target):
        limit = relative_error_bound(storage) * peak
        if bounded and err > limit * (1 + 1e-12):
            raise RuntimeError(f"{path}: {name} stored with error {err:.3g} above its bound {limit:.3g}")
        worst[name] = err
        target(name, err)

    if storage.significant_digits is None:

        def in_memory(name, err):
            ds.attrs[f"{name}_archived_max_abs_error"] = err
            ds[name].attrs["archived_max_abs_error"] = err

        for name in storage.variables:
            x = ds[name].values
            # cast once into the file's C order: netCDF4 writes this buffer, the checksum hashes it
            stored = np.empty(x.shape, dtype=storage.dtype)
            stored[...] = x
            record(name, *archived_error(stored, x), in_memory)
            var = ds[name].variable
            ds[name] = xr.Variable(var.dims, stored, var.attrs)
        # the checksum of the values as they read back (the stored dtype): lunarnav.io.netcdf._load
        # checks it, so a batch damaged after it was written is caught before a cube is built on it
        ds.attrs[DIGEST_ATTR] = content_digest(ds)
        write_netcdf(ds, path, whole, encodings=stored_encodings(ds, storage), digest=False)
        return worst

    def measure(tmp):
        with netCDF4.Dataset(tmp, "a") as nc:

            def in_file(name, err):
                # netCDF-C records the quantization as _Quantize<Mode>NumberOfSignificant<Unit>, a
                # name CF 2.3 does not allow; CF-1.11 8.4 says it with quantization_info instead
                for att in [a for a in nc[name].ncattrs() if a.startswith("_Quantize")]:
                    nc[name].delncattr(att)
                nc.setncattr(f"{name}_archived_max_abs_error", err)
                nc[name].setncattr("archived_max_abs_error", err)

            for name in storage.variables:
                record(name, *archived_error(np.asarray(nc[name][:]), ds[name].values), in_file)
        with xr.open_dataset(tmp, engine="netcdf4", decode_times=False) as back:
            back = back.load()
        back.attrs = {}
        with netCDF4.Dataset(tmp, "a") as nc:  # the checksum of the values netCDF-C quantized
            nc.setncattr(DIGEST_ATTR, content_digest(back))

    write_netcdf(ds, path, whole, encodings=stored_encodings(ds, storage), digest=False, finish=measure)
    return worst


def read_batch_index(path):
    """The small part of a batch file (everything but the stored errors), loaded; checked readable."""
    path = Path(path)
    try:
        with xr.open_dataset(path, engine="netcdf4", decode_times=False) as ds:
            return ds.drop_vars([v for v in ds.data_vars if v not in index_variables(ds)]).load()
    except (OSError, RuntimeError, KeyError, ValueError) as exc:
        raise damaged(path, f"unreadable: {type(exc).__name__}: {exc}") from None


#: The order of a batch's stored errors in the sample covariance.
_HTE = ("history", "time", "enu")
#: Stored error variable -> the prefix of its states in a covariance (as the LinCov ENU states).
_STATE_PREFIX = {"position_error": "position", "velocity_error": "velocity", "attitude_error": "attitude"}


def sample_covariance(batch_paths, spacing_s=COVARIANCE_SPACING_S):
    """The Monte Carlo sample mean and covariance of the stored errors at the covariance times.

    The batches are read one at a time and combined with the pairwise update of Chan,
    Golub & LeVeque (1979, "Updating formulae and a pairwise algorithm for computing sample
    variances", Stanford CS report STAN-CS-79-773): per batch its count, mean and centred
    scatter; so the result does not depend on how the histories are split into batches
    beyond rounding.

    Parameters
    ----------
    batch_paths : sequence of str or Path
        Batch files (same stored variables and time grid).
    spacing_s : float [s]
        The stored times that are whole multiples of it are used (the LinCov covariance
        grid, :data:`lunarnav.core.lincov.COVARIANCE_SPACING_S`).

    Returns
    -------
    dict or None
        ``t`` (n_cov,) [s], ``names`` (n_state,) (``position_east`` ... as LinCov's ENU
        states), ``units`` (n_state,), ``mean`` (n_cov, n_state), ``covariance`` (n_cov,
        n_state, n_state) (``ddof = 1``; NaN with fewer than 2 histories), ``n``
        histories; None if no stored time lies on the grid.
    """
    acc = _CovarianceSum(spacing_s)
    for path in batch_paths:
        with xr.open_dataset(path, engine="netcdf4", decode_times=False) as b:
            if not acc.add(b):
                return None
    return acc.result()


class _CovarianceSum:
    """The pairwise (Chan, Golub & LeVeque) sum of :func:`sample_covariance`, one batch at a time."""

    def __init__(self, spacing_s):
        self.spacing_s = spacing_s
        self.n, self.mean, self.scatter, self.t_cov, self.names, self.keep = 0, None, None, None, None, None

    def add(self, b):
        """Add one batch (an open or loaded dataset); False when no stored time lies on the grid."""
        stored = json.loads(b.attrs["lunarnav_stored_variables"])
        if self.t_cov is None:
            t = np.asarray(b["time"].values, dtype=float)
            q = t / self.spacing_s
            self.keep = np.flatnonzero(np.abs(q - np.round(q)) < 1e-9)
            if self.keep.size == 0:
                return False
            self.t_cov = t[self.keep]
            self.names = [f"{_STATE_PREFIX[v]}_{a}" for v in stored for a in ENU]
        # each variable read whole, then the covariance times taken in memory: netCDF4's
        # read of a list of indices costs ten times the whole variable's
        x = np.concatenate(
            [
                np.ascontiguousarray(
                    b[v].load().isel(time=self.keep).sel(enu=list(ENU)).transpose(*_HTE).values, float
                )
                for v in stored
            ],
            axis=-1,
        )  # (n_b, n_cov, n_state)
        nb = x.shape[0]
        mb = x.mean(axis=0)
        d = x - mb
        sb = np.einsum("hti,htj->tij", d, d)
        if self.mean is None:
            self.n, self.mean, self.scatter = nb, mb, sb
            return True
        delta = mb - self.mean
        total = self.n + nb
        self.scatter = self.scatter + sb + np.einsum("ti,tj->tij", delta, delta) * (self.n * nb / total)
        self.mean = self.mean + delta * (nb / total)
        self.n = total
        return True

    def result(self):
        if self.mean is None:
            return None
        n = self.n
        cov = self.scatter / (n - 1) if n > 1 else np.full_like(self.scatter, np.nan)
        units = {"position": "m", "velocity": "m s-1", "attitude": "rad"}
        return {
            "t": self.t_cov,
            "names": self.names,
            "units": [units[nm.split("_")[0]] for nm in self.names],
            "mean": self.mean,
            "covariance": cov,
            "n": n,
        }


def write_cube(
    batch_paths,
    root,
    truth,
    noise,
    resolved,
    track,
    path,
    snakemake_job=False,
    progress=None,
    covariance_spacing_s=COVARIANCE_SPACING_S,
):
    """Write the cube index of one track from its batch files, one batch in memory at a time.

    Each batch is read whole once and checked against the checksum it recorded when it was
    written (:func:`write_batch`; a damaged batch raises :class:`DamagedFileError` naming it).

    Parameters
    ----------
    batch_paths : sequence of str or Path
        The batch files (``root/runs/{scenario}/{track}/batch*.nc``).
    root : str or Path
        The results folder (batch paths are stored relative to it).
    truth, noise : xarray.Dataset
    resolved : dict
    track : str
    path : str or Path
        ``root/cubes/{scenario}/{track}.nc``.
    snakemake_job : bool
    progress : callable or None
        ``progress(done)`` after each batch.
    covariance_spacing_s : float or None [s]
        Spacing of the Monte Carlo sample covariance (:func:`sample_covariance`, at the
        LinCov covariance times); None: none.
    """
    root = Path(root).resolve()
    parts, files, sums = [], [], []
    acc = _CovarianceSum(covariance_spacing_s) if covariance_spacing_s else None
    for i, p in enumerate(batch_paths):
        p = Path(p)
        sums.append(file_sha256(p))
        b = _load(p, verify=True)  # its checksum (write_batch): a damaged batch stops here, named
        parts.append(b.drop_vars([v for v in b.data_vars if v not in index_variables(b)]))
        if acc is not None and not acc.add(b):
            acc = None
        del b
        files.append(str(p.resolve().relative_to(root)))
        if progress is not None:
            progress(i + 1)
    mc = acc.result() if acc is not None else None
    ds = cube_dataset(
        parts, truth, noise, resolved, track, files, sums, snakemake_job=snakemake_job, mc_covariance=mc
    )
    write_netcdf(ds, path, chunk_history=max(1, ds.sizes["history"]))  # an index is read whole
    return ds


# ------------------------------------------------------------------------------ archive
def archive_members(scenario, tracks, root, lincov=True, budget=True):
    """Files of a scenario's archive, relative to ``root`` (results/), from its cube indexes."""
    rel = []
    for t in tracks:
        cube = Path(root) / "cubes" / scenario / f"{t}.nc"
        idx = _load(cube, verify=True)
        rel += [f"cubes/{scenario}/{t}.nc", f"tracks/{scenario}/{t}.nc", f"noise/{scenario}/{t}.nc"]
        rel += [str(f) for f in idx["batch_file"].values]
        if lincov:
            rel.append(f"lincov/{scenario}/{t}.nc")
    if budget:
        rel.append(f"budget/{scenario}/budget.csv")
    return rel


#: Archive folders beyond the IMU Monte Carlo -> what their files hold (for the dataset card).
EXTRA_FOLDERS = {
    "sky": ("sky/<scenario>/<track>.nc", "sky geometry: azimuth, elevation, range, range rate, visibility"),
    "aiding": (
        "aiding/<case>/<track>.nc",
        "aiding trade of a case on the scenario: per architecture 1-sigma errors, fixes, Monte Carlo "
        "checks; `<track>-observables.nc` beside it, where written: the simulated radio measurements "
        "of every aided history (value, noise and bias parts, usable)",
    ),
}


def extra_descriptions(members):
    """(pattern, description) of the :data:`EXTRA_FOLDERS` present among archive ``members``."""
    tops = {str(m).split("/", 1)[0] for m in members}
    return [EXTRA_FOLDERS[k] for k in EXTRA_FOLDERS if k in tops]


def _link(src, dst):
    """Hard link ``src`` at ``dst`` (atomically replacing it); copy if links are impossible."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    tmp = dst.with_name(f".{dst.name}.link.tmp")
    if tmp.exists():
        tmp.unlink()
    try:
        os.link(src, tmp)
    except OSError:
        shutil.copy2(src, tmp)
    os.replace(tmp, dst)


def write_manifest(folder):
    """Write ``MANIFEST.sha256`` (``sha256sum -c`` format) of every file under ``folder``."""
    folder = Path(folder)
    lines = []
    for p in sorted(folder.rglob("*")):
        if p.is_file() and p.name != MANIFEST and not p.name.startswith("."):
            lines.append(f"{file_sha256(p)}  {p.relative_to(folder).as_posix()}")
    with atomic_path(folder / MANIFEST) as tmp:
        tmp.write_text("\n".join(lines) + "\n")
    return len(lines)


def build_archive(folder, root, members, card, documents=None):
    """Build an archive folder: hard links of ``members`` (paths relative to ``root``), the
    dataset card, the ``documents`` (archive name -> source path, e.g. ``dataset.md`` ->
    ``docs/dataset.md``, copied), then the manifest.

    The folder is assembled next to its final place and swapped in at the end, so a
    killed build leaves the previous archive (or none), never a half-built one. Before
    the swap every batch file's SHA-256 (from the manifest just written) is compared with
    the one its cube index recorded: a batch damaged since the cube was built stops the
    build, named in one line (:class:`DamagedFileError`), and the previous archive stays.

    Returns
    -------
    int
        Files in the manifest.
    """
    folder, root = Path(folder), Path(root)
    folder.parent.mkdir(parents=True, exist_ok=True)
    work = folder.with_name(f".{folder.name}.build.tmp")
    old = folder.with_name(f".{folder.name}.old.tmp")
    for stale in (work, old):
        shutil.rmtree(stale, ignore_errors=True)
    work.mkdir()
    for rel in members:
        _link(root / rel, work / rel)
    (work / CARD).write_text(card)
    for name, src in (documents or {}).items():
        shutil.copyfile(src, work / name)
    n = write_manifest(work)
    try:
        _check_recorded_batches(work, root)
    except DamagedFileError:
        shutil.rmtree(work, ignore_errors=True)
        raise
    if folder.exists():
        os.replace(folder, old)
    os.replace(work, folder)
    shutil.rmtree(old, ignore_errors=True)
    return n


def dataset_card(cubes, lincov=True, budget=True, extra_files=()):
    """The archive's README.md: a dataset card with the ACDD-1.3 terms of every track's cube.

    Parameters
    ----------
    cubes : sequence of str or Path
        The scenario's cube indexes (one per track).
    lincov, budget : bool
        Whether the archive holds the LinCov files and the budget.
    extra_files : sequence of (str, str)
        More members: (path pattern, what it holds), listed under "Files".

    Returns
    -------
    str
        Markdown.
    """
    idx = [_load(p, verify=True) for p in cubes]
    a = idx[0].attrs
    sc = json.loads(a["lunarnav_scenario"])
    name = sc["name"]
    tracks = [d.attrs["lunarnav_track"] for d in idx]
    store = json.loads(a["lunarnav_storage"])
    worst = {}
    for d in idx:
        for k, v in d.attrs.items():
            if k.endswith("_archived_max_abs_error"):
                key = k[: -len("_archived_max_abs_error")]
                worst[key] = max(worst.get(key, 0.0), float(v))
    units = {"position_error": "m", "velocity_error": "m/s", "attitude_error": "rad"}
    common = (
        "keywords",
        "Conventions",
        "naming_authority",
        "creator_name",
        "creator_type",
        "institution",
        "publisher_name",
        "project",
        "license",
        "references",
        "source",
        "processing_level",
        "product_version",
        "standard_name_vocabulary",
        "platform",
        "instrument",
    )
    per_track = (
        "title",
        "summary",
        "id",
        "date_created",
        "time_coverage_start",
        "time_coverage_end",
        "time_coverage_duration",
        "geospatial_lat_min",
        "geospatial_lat_max",
        "geospatial_lon_min",
        "geospatial_lon_max",
        "error_frame",
    )
    lines = [
        f"# lunarnav dataset: scenario `{name}`",
        "",
        f"Monte Carlo navigation errors of a strapdown IMU on a rover on the Moon: {idx[0].sizes['history']} "
        f"histories on track(s) {', '.join(tracks)}, {sc['duration_h']:g} h at {sc['rate_hz']:g} Hz, IMU "
        f"{sc['imu_label']}, vertical channel {sc['vertical']}. Variables, dimensions, units and frames: "
        f"`dataset.md` in this folder (dataset version {a.get('lunarnav_dataset_version')}).",
        "",
        "## Files",
        "",
        "- `dataset.md`: the dataset contract (variables, frames, formulas, changelog)",
        "- `cubes/<scenario>/<track>.nc`: the cube index (truth at the stored times, sampled IMU errors and "
        "seed material of every history, full-rate per-history statistics, the Monte Carlo sample "
        "covariance at every stored time, the batch list with SHA-256)",
        "- `runs/<scenario>/<track>/batch<first>-<stop>.nc`: the stored errors (history, enu, time)",
        "- `tracks/<scenario>/<track>.nc`: the full-rate truth (position, velocity, specific force, "
        "angular rate)",
        "- `noise/<scenario>/<track>.nc`: sampled IMU error parameters and seed material",
    ]
    if lincov:
        lines.append(
            "- `lincov/<scenario>/<track>.nc`: linear covariance analysis (1-sigma, full covariance)"
        )
    if budget:
        lines.append("- `budget/<scenario>/budget.csv`: error budget per source")
    lines += [f"- `{pattern}`: {what}" for pattern, what in extra_files]
    lines += [
        f"- `{MANIFEST}`: SHA-256 of every file (`sha256sum -c {MANIFEST}`, or `lunarnav verify .`)",
        "",
        "## Storage",
        "",
        f"Stored variables {', '.join(store['variables'])} as {store['dtype']}, codec {store['codec']} "
        f"(level {store['level']}, shuffle {store['shuffle']}), every {store['store_every_s']:g} s"
        + (
            f", quantized with {store['quantize_mode']} to {store['significant_digits']}"
            if store["significant_digits"]
            else ""
        )
        + ". Maxima and checkpoint statistics in the cube "
        "indexes are computed at the full IMU rate.",
        "",
        "Worst archived error (|stored - computed|, measured on writing, over all tracks): "
        + ", ".join(f"{k} {v:.3g} {units.get(k, '')}" for k, v in worst.items())
        + ".",
        "",
        "Readers: "
        + (
            "any netCDF-4 / HDF5 library (zlib or no compression)."
            if store["codec"] in ("none", "zlib")
            else "netCDF-C >= 4.9 with the HDF5 filter plugins (or h5py + "
            "hdf5plugin) for codec " + store["codec"] + "."
        ),
        "",
        "## Use",
        "",
        "```python",
        "from lunarnav.io.archive import open_archive, navigated",
        f"cube = open_archive('.', track='{tracks[0]}')   # checks the manifest; dask along history",
        "cube.position_error.sel(history=0, enu='east')",
        f"nav = navigated('.', 0, track='{tracks[0]}')   # truth + error: lat, lon, h, velocity, attitude",
        "from lunarnav.study.replay import replay",
        "r = replay(cube, [0])   # IMU data (dtheta, dv) of history 0, bit for bit",
        "```",
        "",
        "## ACDD-1.3 attributes",
        "",
        "Common to every track:",
        "",
        "| attribute | value |",
        "|---|---|",
    ]

    def cell(v):
        return str(v).replace("|", "/")

    for k in common:
        if k in a:
            lines.append(f"| {k} | {cell(a[k])} |")
    lines.append(f"| lunarnav_dataset_version | {a.get('lunarnav_dataset_version')} |")
    lines += [
        "",
        "Per track:",
        "",
        "| attribute | " + " | ".join(tracks) + " |",
        "|---|" + "---|" * len(tracks),
    ]
    for k in per_track:
        if any(k in d.attrs for d in idx):
            lines.append(f"| {k} | " + " | ".join(cell(d.attrs.get(k, "")) for d in idx) + " |")
    lines.append("| histories | " + " | ".join(str(d.sizes["history"]) for d in idx) + " |")
    lines.append("")
    return "\n".join(lines)


def _check_recorded_batches(folder, root):
    """Every batch of the cube indexes in ``folder`` against the manifest's SHA-256 of it."""
    listed = read_manifest(folder)
    for rel in listed:
        if not (rel.startswith("cubes/") and rel.endswith(".nc")):
            continue
        idx = _load(Path(folder) / rel, verify=True)
        if idx.attrs.get(LAYOUT_ATTR) != CUBE_LAYOUT:
            continue
        for f, sha in zip(idx["batch_file"].values, idx["batch_sha256"].values):
            if str(f) in listed and listed[str(f)] != str(sha):
                raise damaged(Path(root) / str(f), f"its SHA-256 differs from the one recorded in cube {rel}")


def read_manifest(folder):
    """``{path relative to folder: SHA-256}`` of an archive's ``MANIFEST.sha256``.

    Raises
    ------
    DamagedFileError
        No manifest, or a line that is not ``<sha256>  <path>``.
    """
    man = Path(folder) / MANIFEST
    if not man.is_file():
        raise damaged(man, "missing: not a lunarnav archive, or its build was interrupted")
    listed = {}
    for n, line in enumerate(man.read_text().splitlines(), 1):
        if not line.strip():
            continue
        digest, sep, rel = line.partition("  ")
        if not sep or len(digest) != 64:
            raise damaged(man, f"line {n} is not '<sha256>  <path>'")
        listed[rel] = digest
    return listed


def manifest_problems(folder):
    """``(path, reason)`` of every member of an archive that is missing or differs from its manifest."""
    folder = Path(folder)
    out = []
    for rel, digest in read_manifest(folder).items():
        p = folder / rel
        if not p.is_file():
            out.append((p, f"missing (listed in {folder / MANIFEST})"))
        elif file_sha256(p) != digest:
            out.append((p, f"its SHA-256 differs from {folder / MANIFEST}: truncated or modified"))
    return out


def verify_archive(folder):
    """Check an archive folder against its manifest and its cubes' dataset version.

    Returns
    -------
    int
        Number of files checked.

    Raises
    ------
    DamagedFileError
        One line naming the first missing, truncated, modified, unlisted or foreign file.
    """
    folder = Path(folder)
    man = folder / MANIFEST
    listed = read_manifest(folder)
    for rel, digest in listed.items():
        p = folder / rel
        if not p.is_file():
            raise DamagedFileError(f"{p}: missing (listed in {man})")
        if file_sha256(p) != digest:
            raise DamagedFileError(
                f"{p}: damaged file (its SHA-256 differs from {man}: truncated or modified)"
            )
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if p.is_file() and p.name not in (MANIFEST,) and not p.name.startswith(".") and rel not in listed:
            raise DamagedFileError(f"{p}: foreign file (not in {man})")
    for rel in listed:
        if rel.startswith("cubes/") and rel.endswith(".nc"):
            _check_version(folder / rel)
    return len(listed)


def _check_version(path):
    ds = _load(path, verify=True)
    if ds.attrs.get(LAYOUT_ATTR) != CUBE_LAYOUT:
        raise DamagedFileError(f"{path}: foreign file (not a lunarnav cube index)")
    version = str(ds.attrs.get("lunarnav_dataset_version", ""))
    if version.split(".")[0] != DATASET_VERSION.split(".")[0]:
        raise DamagedFileError(
            f"{path}: dataset version {version or 'none'} is not readable by lunarnav "
            f"{__version__} (dataset version {DATASET_VERSION})"
        )
    return ds


def _cubes(folder):
    return sorted((Path(folder) / "cubes").glob("*/*.nc"))


def open_archive(path, track=None, verify=True, chunks=None):
    """Open one track of an archive (or a cube file) lazily, after checking it.

    Parameters
    ----------
    path : str or Path
        An archive folder (``results/archive/{scenario}``), or a cube index file.
    track : str or None
        Track to open; may be omitted when the archive has one track.
    verify : bool
        Check the manifest (every file's SHA-256), the dataset version and the batch
        checksums before opening.
    chunks : int or None
        Histories per dask chunk (default: one batch file per chunk).

    Returns
    -------
    xarray.Dataset
        The cube with the stored errors as dask arrays chunked along ``history``
        (:func:`lunarnav.io.netcdf.open_cube`).

    Raises
    ------
    DamagedFileError
        One line naming the damaged, missing or foreign file.
    ValueError
        No such track.
    """
    path = Path(path)
    if path.is_dir():
        if verify:
            verify_archive(path)
        cubes = {p.stem: p for p in _cubes(path)}
        if track is None:
            if len(cubes) != 1:
                raise ValueError(f"{path}: holds tracks {', '.join(cubes)}; pass track=")
            track = next(iter(cubes))
        if track not in cubes:
            raise ValueError(f"{path}: no track {track!r} (tracks: {', '.join(cubes) or 'none'})")
        path = cubes[track]
    index = _check_version(path)
    return open_cube(path, verify=verify, chunks=chunks, index=index)


def navigated(path, history, track=None, frame=None, verify=True):
    """The navigated solution of one archived history (truth + error), on CF time.

    Parameters
    ----------
    path : str or Path
        An archive folder (or a cube index file), as :func:`open_archive`.
    history : int
    track : str or None
        As :func:`open_archive`.
    frame : str or None
        ``enu`` (true local east/north/up) or ``grid`` (the polar grid frame) for the
        velocity and attitude; default the track's error frame.
    verify : bool

    Returns
    -------
    xarray.Dataset
        :func:`lunarnav.io.navigated.navigated_solution`: navigated and true latitude,
        longitude, height, velocity, heading, pitch and roll along the stored times.
    """
    cube = open_archive(path, track=track, verify=verify)
    index = Path(path)
    if index.is_dir():
        index = _cubes(index)[[p.stem for p in _cubes(index)].index(cube.attrs["lunarnav_track"])]
    scenario = json.loads(cube.attrs["lunarnav_scenario"])["name"]
    truth_path = cube_root(index) / "tracks" / scenario / f"{cube.attrs['lunarnav_track']}.nc"
    truth = open_product(truth_path, decode_times=False, verify=verify)
    return navigated_solution(cube, truth, history, frame=frame)


def describe(path):
    """Facts of a lunarnav cube or archive for ``lunarnav info`` (dict of str -> value)."""
    path = Path(path)
    files = _cubes(path) if path.is_dir() else [path]
    if not files:
        raise DamagedFileError(f"{path}: no cube found (expected cubes/<scenario>/<track>.nc)")
    out = {"path": str(path)}
    tracks, histories, size = [], None, 0
    for f in files:
        ds = _load(f, verify=False)
        if ds.attrs.get(LAYOUT_ATTR) != CUBE_LAYOUT:
            raise DamagedFileError(f"{f}: foreign file (not a lunarnav cube index)")
        sc = json.loads(ds.attrs["lunarnav_scenario"])
        tracks.append(ds.attrs["lunarnav_track"])
        histories = int(ds.sizes["history"])
        root = f.resolve().parent.parent.parent
        size += f.stat().st_size + sum(
            (root / str(b)).stat().st_size for b in ds["batch_file"].values if (root / str(b)).is_file()
        )
        out.update(
            {
                "scenario": sc["name"],
                "version": ds.attrs.get("lunarnav_dataset_version"),
                "lunarnav_version": ds.attrs.get("lunarnav_version"),
                "storage": json.loads(ds.attrs["lunarnav_storage"]),
                "stored_times": int(ds.sizes["time"]),
                "duration_h": sc["duration_h"],
                "rate_hz": sc["rate_hz"],
                "worst_archived_error": {
                    k[: -len("_archived_max_abs_error")]: float(v)
                    for k, v in ds.attrs.items()
                    if k.endswith("_archived_max_abs_error")
                },
            }
        )
    out.update({"tracks": tracks, "histories": histories, "size_bytes": int(size)})
    return out

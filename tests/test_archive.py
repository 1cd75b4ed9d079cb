"""The archive on a tiny scenario, through the library (no Snakemake): streaming assembly,
storage bounds, CF with quantization, manifest, damaged files, the console script."""

import errno
import hashlib
import json
import subprocess
import sys
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr

from lunarnav.core import imu, strapdown, tracks
from lunarnav.core.error_statistics import history_statistics
from lunarnav.io import archive, netcdf, products, storage
from lunarnav.report import tables
from lunarnav.study import recovery, replay
from lunarnav.study import scenario as S
from lunarnav.study.run import cube as run_cube
from lunarnav.study.run.batch import propagate_batch
from lunarnav.study.run.track import write_track_files

ROOT = Path(__file__).resolve().parents[1]
EPOCH = "2006-05-01T00:00:00Z"
NAMES = ("position_error", "velocity_error", "attitude_error")


def build(tmp, archive_cfg, histories=5, per_job=2, minutes=4, chunk=1):
    """Propagate, store and index a circle scenario the way the workflow does (results/ layout)."""
    config = {
        "seed": 5,
        "epoch": EPOCH,
        "scenarios": {
            "s": {
                "tracks": ["circle"],
                "histories": histories,
                "duration_h": minutes / 60,
                "histories_per_job": per_job,
                "archive": archive_cfg,
            }
        },
    }
    sc = S.resolve_scenario(config, "s")
    r = tmp / "results"
    track, files = write_track_files(r, sc, "s", "circle", chunk=chunk)
    return sc, track, r, files


def in_memory(sc, track):
    return strapdown.propagate(track, sc.imu, sc.seed, np.arange(sc.histories), vertical=sc.vertical)


@pytest.fixture(scope="module")
def lossless(tmp_path_factory):
    return build(tmp_path_factory.mktemp("lossless"), {"dtype": "float64", "store_every_s": 1})


@pytest.fixture(scope="module")
def default(tmp_path_factory):
    return build(tmp_path_factory.mktemp("default"), None, histories=3, per_job=3, chunk=2)


def test_streaming_assembly_equals_in_memory_bit_for_bit(lossless):
    sc, track, r, _ = lossless
    ref = in_memory(sc, track)
    cube = netcdf.open_cube(r / "cubes/s/circle.nc", decode_times=False)
    assert cube["position_error"].chunks is not None  # lazy, dask along history
    assert cube["position_error"].chunks[0] == (2, 2, 1)  # one chunk per batch file
    for name in NAMES:
        np.testing.assert_array_equal(netcdf.errors_array(cube, name), getattr(ref, name))
    # the index's statistics are the full-rate ones of the in-memory errors
    st = history_statistics(track.t, ref.position_error, tables.checkpoint_times(track.t))
    full = tables.cube_statistics(cube)
    for key in ("max_abs", "time_of_max", "at_checkpoint", "horizontal_max", "horizontal_time_of_max"):
        np.testing.assert_array_equal(full[key], st[key])
    for field in products.PARAMETER_VARIABLES:
        np.testing.assert_array_equal(cube[field].values, getattr(ref.errors, field))
    assert cube.attrs["position_error_archived_max_abs_error"] == 0.0
    assert cube.attrs["lunarnav_dataset_version"] == products.DATASET_VERSION


def test_default_storage_within_its_stated_bound_and_statistics_at_full_rate(default):
    sc, track, r, files = default
    store = sc.storage
    assert (store.dtype, store.codec, store.store_every_s, store.stock_readable) == (
        "float32",
        "zlib",
        10.0,
        True,
    )
    ref = in_memory(sc, track)
    cube = netcdf.open_cube(r / "cubes/s/circle.nc", decode_times=False)
    stride = int(store.store_every_s * sc.rate_hz)
    np.testing.assert_array_equal(netcdf.elapsed_seconds(cube), track.t[::stride])
    rel = storage.relative_error_bound(store)
    assert rel == 2.0**-24
    for name in NAMES:
        exact = getattr(ref, name)[:, ::stride]
        got = netcdf.errors_array(cube, name)
        err = np.max(np.abs(got - exact))
        stated = cube.attrs[f"{name}_archived_max_abs_error"]
        assert err == pytest.approx(stated, rel=0, abs=0)  # the stated worst error is the measured one
        assert err <= rel * np.max(np.abs(exact))  # round to nearest float32
        np.testing.assert_array_equal(got, exact.astype(np.float32))  # float32 storage is a plain cast
    # maxima are of the full 1 Hz series, not of the stored 10 s samples
    full = tables.cube_statistics(cube)
    np.testing.assert_array_equal(full["max_abs"], np.max(np.abs(ref.position_error), axis=1))
    # the stated bound on 6-h position errors: the paper's maxima are < 5.5 km, so < 1 cm
    assert rel * 10_000.0 < 0.01


def test_bitround_quantization_bound_and_cf_container(tmp_path):
    cfg = {"dtype": "float64", "significant_digits": 12, "quantize_mode": "BitRound", "store_every_s": 2}
    sc, track, r, files = build(tmp_path, cfg, histories=2, per_job=2)
    ref = in_memory(sc, track)
    cube = netcdf.open_cube(r / "cubes/s/circle.nc", decode_times=False)
    rel = storage.relative_error_bound(sc.storage)
    assert rel == 2.0**-12
    for name in NAMES:
        exact = getattr(ref, name)[:, ::2]
        err = np.max(np.abs(netcdf.errors_array(cube, name) - exact))
        assert 0 < err <= rel * np.max(np.abs(exact))
        assert cube.attrs[f"{name}_archived_max_abs_error"] == pytest.approx(err, rel=1e-12)
    with netCDF4.Dataset(files[0]) as nc:
        q = nc["quantization_info"]
        assert q.algorithm == "bitround" and q.implementation.startswith("libnetcdf version")
        v = nc["position_error"]
        assert v.getncattr("quantization") == "quantization_info" and v.getncattr("quantization_nsb") == 12


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_compliance_checker_clean_with_quantization_on(tmp_path):
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    cfg = {"dtype": "float32", "significant_digits": 3, "quantize_mode": "GranularBitRound"}
    _, _, r, files = build(tmp_path, cfg, histories=2, per_job=2)
    CheckSuite.load_all_available_checkers()
    for path in (files[0], r / "cubes/s/circle.nc"):
        out = tmp_path / (path.stem + ".json")
        passed, errors = ComplianceChecker.run_checker(
            str(path), ["cf:1.11"], 0, "normal", output_filename=str(out), output_format="json"
        )
        rep = json.loads(out.read_text())["cf:1.11"]
        assert passed and not errors and rep["high_count"] == 0 and rep["medium_count"] == 0, (path, rep)


def test_storage_settings_refused_with_one_line():
    where = "config.scenarios.s.archive"
    cases = [
        ({"dtype": "float16"}, "archive.dtype: must be one of float64, float32"),
        ({"codec": "lzma"}, "archive.codec: must be one of"),
        ({"store_every_s": 0.5}, "archive.store_every_s: must be a whole number of IMU intervals"),
        ({"store_every_s": 7}, "archive.store_every_s: must divide the run length"),
        (
            {"significant_digits": 30, "quantize_mode": "BitRound", "dtype": "float32"},
            "archive.significant_digits: must be null or an integer in [1, 23]",
        ),
        ({"variables": ["position_error", "nope"]}, "archive.variables: must be a non-empty list"),
        ({"bogus": 1}, "archive: unknown key 'bogus'"),
    ]
    for cfg, msg in cases:
        with pytest.raises(ValueError) as exc:
            storage.resolve_storage(cfg, where, rate_hz=1.0, duration_s=600.0)
        assert str(exc.value).startswith(where.rsplit(".archive", 1)[0]) and msg in str(exc.value), str(
            exc.value
        )
        assert "\n" not in str(exc.value)


def _archive(tmp, r):
    members = archive.archive_members("s", ["circle"], r, lincov=False, budget=False)
    folder = r / "archive/s"
    card = archive.dataset_card([r / "cubes/s/circle.nc"], lincov=False, budget=False)
    n = archive.build_archive(folder, r, members, card)
    return folder, n


def test_archive_folder_is_hard_links_with_manifest_and_card(lossless, tmp_path):
    sc, track, r, files = lossless
    folder, n = _archive(tmp_path, r)
    assert n == 1 + 2 + 3 + 1  # cube, track, noise, 3 batches, README
    for f in files:
        a = folder / f.relative_to(r)
        assert a.stat().st_ino == f.stat().st_ino  # the same file: no second copy
    assert archive.verify_archive(folder) == n
    card = (folder / "README.md").read_text()
    for term in (
        "title",
        "summary",
        "license",
        "time_coverage_start",
        "Conventions",
        "lunarnav_dataset_version",
    ):
        assert f"| {term} |" in card
    cube = archive.open_archive(folder, track="circle")
    ref = in_memory(sc, track)
    np.testing.assert_array_equal(
        cube["position_error"].sel(history=4).transpose("time", "enu").values, ref.position_error[4]
    )


def test_replay_of_the_last_history_reads_one_history(lossless):
    sc, track, r, _ = lossless
    cube = netcdf.open_cube(r / "cubes/s/circle.nc")
    last = int(cube["history"].values[-1])
    rp = replay.replay(cube, [last])
    again = strapdown.propagate(rp.track, rp.model, rp.seed, [last], vertical=rp.vertical)
    archived = cube["position_error"].sel(history=last).transpose("time", "enu").values
    np.testing.assert_array_equal(again.position_error[0], archived)


def _damage(tmp_path, how):
    _, _, r, files = build(
        tmp_path, {"dtype": "float64", "store_every_s": 1}, histories=2, per_job=1, minutes=2
    )
    folder, _ = _archive(tmp_path, r)
    victim = folder / files[1].relative_to(r)
    data = bytearray(victim.read_bytes())
    victim.unlink()  # break the hard link: damage the archive's file only
    if how == "flip":
        data[len(data) // 2] ^= 0x01
    else:
        data = data[: len(data) // 2]
    victim.write_bytes(bytes(data))
    return folder, victim, r


@pytest.mark.parametrize("how", ["flip", "truncate"])
def test_manifest_detects_a_flipped_byte_and_a_truncated_file(tmp_path, how):
    folder, victim, _ = _damage(tmp_path, how)
    with pytest.raises(netcdf.DamagedFileError) as exc:
        archive.verify_archive(folder)
    assert str(victim) in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(netcdf.DamagedFileError, match=str(victim)):
        archive.open_archive(folder)
    # the same file read through its cube (no manifest): the cube's SHA-256 catches it
    with pytest.raises(netcdf.DamagedFileError, match=str(victim)):
        netcdf.open_cube(folder / "cubes/s/circle.nc")


def test_foreign_file_and_edited_cube_are_refused(tmp_path):
    _, _, r, _ = build(tmp_path, {"dtype": "float64", "store_every_s": 1}, histories=2, per_job=2, minutes=2)
    folder, _ = _archive(tmp_path, r)
    (folder / "cubes/s/extra.nc").write_bytes(b"not a lunarnav file")
    with pytest.raises(netcdf.DamagedFileError, match="extra.nc: foreign file"):
        archive.verify_archive(folder)
    (folder / "cubes/s/extra.nc").unlink()
    # a cube edited in place (one value) is refused on read, naming the file and how to rebuild it
    cube = r / "cubes/s/circle.nc"
    with netCDF4.Dataset(cube, "a") as nc:
        nc["position_error_max_abs"][0, 0] = 1.0
    with pytest.raises(netcdf.DamagedFileError) as exc:
        netcdf.open_cube_index(cube)
    msg = str(exc.value)
    assert msg.startswith(f"{cube}: damaged file") and "--forcerun" in msg and "\n" not in msg
    # a cube truncated to half: the same one line, not a chained KeyError/OSError
    cube.write_bytes(cube.read_bytes()[: cube.stat().st_size // 2])
    with pytest.raises(netcdf.DamagedFileError, match=f"{cube}: damaged file .unreadable"):
        netcdf.open_product(cube)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "lunarnav.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
        env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"},
    )


def test_lunarnav_verify_exit_codes_and_info(tmp_path):
    folder, victim, r = _damage(tmp_path, "flip")
    ok = _cli("verify", str(r / "cubes/s/circle.nc"))  # the results copy is intact
    assert ok.returncode == 0 and "intact" in ok.stdout, ok.stderr
    bad = _cli("verify", str(folder))
    assert bad.returncode == 1 and str(victim) in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    assert _cli("verify").returncode == 2
    info = _cli("info", str(r / "cubes/s/circle.nc"))
    assert info.returncode == 0, info.stderr
    for text in (
        "scenario: s",
        "tracks: circle",
        "histories: 2",
        f"dataset version: {products.DATASET_VERSION}",
        '"dtype": "float64"',
        "size: ",
    ):
        assert text in info.stdout, info.stdout


def test_full_disk_says_no_space_left_and_the_path(tmp_path, monkeypatch):
    ds = xr.Dataset({"x": (("time",), np.arange(3.0), {"units": "m", "long_name": "x"})})
    target = tmp_path / "full.nc"

    def hdf_error(self, *a, **k):
        raise RuntimeError("NetCDF: HDF error")

    class Full:
        f_bavail, f_frsize, f_blocks = 0, 4096, 256

    monkeypatch.setattr(xr.Dataset, "to_netcdf", hdf_error)
    monkeypatch.setattr(netcdf.os, "statvfs", lambda p: Full())
    with pytest.raises(OSError) as exc:
        netcdf.write_netcdf(ds, target)
    assert exc.value.errno == errno.ENOSPC
    assert "no space left on device" in str(exc.value) and str(target) in str(exc.value)
    assert list(tmp_path.iterdir()) == []  # no temporary left behind


def test_stale_temporaries_removed_on_job_start_and_at_workflow_start(tmp_path):
    ds = xr.Dataset({"x": (("time",), np.arange(3.0), {"units": "m", "long_name": "x"})})
    target = tmp_path / "results" / "a.nc"
    target.parent.mkdir(parents=True)
    stale = target.parent / ".a.nc.k1ll3d.tmp"
    stale.write_bytes(b"\0" * 100)  # what a SIGKILLed writer leaves
    netcdf.write_netcdf(ds, target)
    assert sorted(p.name for p in target.parent.iterdir()) == ["a.nc"]
    # at workflow start: a stale lock and an orphaned temporary, no Snakemake running here
    (tmp_path / ".snakemake/locks").mkdir(parents=True)
    (tmp_path / ".snakemake/locks/0.input.lock").write_text("x")
    (target.parent / ".b.nc.x.tmp").write_text("x")
    assert recovery.snakemake_processes(tmp_path) == []
    gone = recovery.clear_stale_state(tmp_path)
    assert sorted(p.name for p in gone) == [".b.nc.x.tmp", "0.input.lock"]
    assert recovery._is_snakemake_main([".venv/bin/python", "-m", "snakemake", "--cores", "2"])
    assert not recovery._is_snakemake_main(["python", "/w/.snakemake/scripts/tmpab.propagate.py"])


def test_grown_archive_with_products_and_documents_verifies(lossless, tmp_path):
    """Sky/aiding-like members and docs/dataset.md in the folder: listed, linked, verified, carded."""
    sc, track, r, files = lossless
    extra = r / "aiding/c/circle.nc"
    extra.parent.mkdir(parents=True, exist_ok=True)
    netcdf.write_netcdf(products.track_dataset(track, sc.epoch), extra)  # any lunarnav product
    members = archive.archive_members("s", ["circle"], r, lincov=False, budget=False) + ["aiding/c/circle.nc"]
    doc = Path(__file__).resolve().parents[1] / "docs/dataset.md"
    card = archive.dataset_card(
        [r / "cubes/s/circle.nc"], lincov=False, budget=False, extra_files=archive.extra_descriptions(members)
    )
    folder = tmp_path / "archive/s"
    n = archive.build_archive(folder, r, members, card, documents={"dataset.md": doc})
    assert n == 1 + 2 + 3 + 1 + 1 + 1  # cube, track, noise, 3 batches, aiding product, dataset.md, README
    assert archive.verify_archive(folder) == n
    assert (folder / "aiding/c/circle.nc").stat().st_ino == extra.stat().st_ino
    assert (folder / "dataset.md").read_text() == doc.read_text()
    text = (folder / "README.md").read_text()
    assert "aiding/<case>/<track>.nc" in text and "sky/<scenario>" not in text and "`dataset.md`" in text
    (folder / "dataset.md").write_text("edited")
    with pytest.raises(netcdf.DamagedFileError, match="dataset.md: damaged file"):
        archive.verify_archive(folder)


@pytest.mark.parametrize("stride", [1, 10])
def test_batch_is_the_same_whatever_the_chunking_and_its_statistics_are_full_rate(stride):
    """A batch propagated chunk by chunk (no full-rate array at any chunk size) holds the
    full-rate propagation's samples at the stored step and its history_statistics, bit for bit."""
    track = tracks.make_track(tracks.preset("circle"), tracks.time_grid(600.0, 1.0))
    model = imu.resolve_imu("paper-best-case")
    h = np.arange(3, 8)
    checks = tables.checkpoint_times(track.t)
    ref = strapdown.propagate(track, model, 9, h)
    runs = [
        propagate_batch(track, model, 9, h, "surface", stride, checks, NAMES, chunk=c) for c in (1, 2, 100)
    ]
    for res in runs:
        np.testing.assert_array_equal(res.stored_index, np.arange(0, track.t.size, stride))
        for name in NAMES:
            np.testing.assert_array_equal(res.errors[name], getattr(ref, name)[:, ::stride])
            st = history_statistics(track.t, getattr(ref, name), checks)
            for key, want in st.items():
                np.testing.assert_array_equal(res.stats[name][key], want)
        for field in products.PARAMETER_VARIABLES:
            np.testing.assert_array_equal(getattr(res.errors_sampled, field), getattr(ref.errors, field))


@pytest.mark.parametrize("archive_cfg", [None, {"dtype": "float64"}, {"significant_digits": 10}], ids=str)
def test_a_batch_edited_after_writing_is_refused_by_the_cube_naming_it(tmp_path, archive_cfg):
    """One stored value changed in place (a valid file, a plausible value: no reader error) is caught
    by the checksum the batch recorded of its values as stored (float32, float64, quantized)."""
    sc, track, r, files = build(tmp_path, archive_cfg, histories=2, per_job=1)
    resolved = S.resolved_config(sc, tracks=["circle"])
    args = (r / "tracks/s/circle.nc", r / "noise/s/circle.nc", resolved, "circle", r / "cubes/s/again.nc")
    run_cube.write_cube(files, r, *args)  # as written: accepted
    with netCDF4.Dataset(files[1], "a") as nc:
        nc["position_error"][0, 0, 3] = nc["position_error"][0, 0, 3] + 1e-3  # 1 mm
    with pytest.raises(netcdf.DamagedFileError) as exc:
        run_cube.write_cube(files, r, *args)
    msg = str(exc.value)
    assert (
        msg.startswith(f"{files[1]}: damaged file (its content checksum does not match") and "\n" not in msg
    )


def test_batch_statistics_in_one_chunk_errors_one_history_a_chunk_and_checksum_by_definition(lossless):
    """The write path's layout and checksum (README, "The 10,000 x 2 archive"): the stored errors
    one history a chunk (a replay reads one), everything else along history in one chunk; the
    content checksum is the SHA-256 of names, dims, shapes and float64 / int64 values however the
    values are fed to the hash."""
    sc, track, r, files = lossless
    batch = sorted((r / "runs/s/circle").glob("batch*.nc"))[0]
    with netCDF4.Dataset(batch) as nc:
        n_hist = nc.dimensions["history"].size
        for name, var in nc.variables.items():
            if "history" not in var.dimensions or var.chunking() == "contiguous":
                continue
            first = var.chunking()[var.dimensions.index("history")]
            assert first == (1 if name in NAMES else n_hist), name
    with netCDF4.Dataset(r / "cubes/s/circle.nc") as nc:
        n_cube = nc.dimensions["history"].size
        for name, var in nc.variables.items():
            if "history" in var.dimensions and var.chunking() != "contiguous":
                assert var.chunking()[var.dimensions.index("history")] == n_cube, name
    ds = xr.open_dataset(batch, engine="netcdf4", decode_times=False).load()
    recorded = ds.attrs[netcdf.DIGEST_ATTR]
    ds.attrs = {}
    h = hashlib.sha256()  # the definition, each variable converted whole
    for name in sorted(ds.variables):
        var = ds.variables[name]
        h.update(f"{name}|{','.join(var.dims)}|{var.shape}|".encode())
        a = var.values
        if a.dtype.kind in "USO":
            h.update("\0".join(str(x.decode() if isinstance(x, bytes) else x) for x in a.ravel()).encode())
        else:
            h.update(np.ascontiguousarray(a.astype("<i8" if a.dtype.kind in "biu" else "<f8")).tobytes())
    assert netcdf.content_digest(ds) == h.hexdigest() == recorded
    x = ds["position_error"].values
    whole, pieces = hashlib.sha256(), hashlib.sha256()
    netcdf._hash_canonical(whole, x, block=x.size)
    netcdf._hash_canonical(pieces, x, block=7)  # pieces that cut histories and axes
    assert whole.hexdigest() == pieces.hexdigest()


def test_archived_error_is_the_maximum_over_the_whole_batch_whatever_the_block(monkeypatch):
    rng = np.random.default_rng(3)
    x = rng.normal(scale=5e3, size=(11, 3, 40))  # metres: a 6-h position error's scale
    stored = x.astype(np.float32)
    want = (float(np.max(np.abs(stored.astype(float) - x))), float(np.max(np.abs(x))))
    for block in (1, 4, 64):
        monkeypatch.setattr(storage, "COMPARE_HISTORIES", block)
        assert storage.archived_error(stored, x) == want
    assert want[0] <= 2.0**-24 * want[1]  # round to nearest float32
    assert storage.archived_error(stored[:0], x[:0]) == (0.0, 0.0)

"""NetCDF builders on small synthetic arrays: layout, CF/ACDD attributes, round trip, compliance."""

import json

import netCDF4
import numpy as np
import pytest

from lunarnav.core import error_statistics, imu, navigation_errors
from lunarnav.core.strapdown import StoredPropagation
from lunarnav.io import archive, netcdf, products, storage
from lunarnav.report.plots.errors import position_error_figure
from lunarnav.report.plots.style import save_figure
from lunarnav.study import scenario as S
from lunarnav.study.run import cube as run_cube
from lunarnav.study.run import inputs

EPOCH = "2006-05-01T00:00:00Z"


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """A 2-minute circle scenario with 5 histories in batches of 2, synthetic errors."""
    tmp = tmp_path_factory.mktemp("ds")
    config = {
        "seed": 11,
        "epoch": EPOCH,
        "scenarios": {
            "s": {"tracks": ["circle"], "histories": 5, "duration_h": 2 / 60, "histories_per_job": 2}
        },
    }
    sc = S.resolve_scenario(config, "s")
    resolved = S.resolved_config(sc)
    paths = {"track": tmp / "track.nc", "noise": tmp / "noise.nc", "cube": tmp / "cubes/s/circle.nc"}
    # truth and noise as the rules write them (lunarnav.study.run); the batches hold synthetic errors
    track = inputs.write_truth(S.track_params(sc, "circle"), paths["track"], scenario="s")
    inputs.write_noise(S.noise_params(sc), sc.epoch, paths["noise"], name="s.circle")
    rng = np.random.default_rng(0)
    n_time = sc.n_time
    truth_errors = {name: rng.normal(size=(sc.histories, n_time, 3)) for name in products.ERROR_VARIABLES}
    batches, files = [], []
    store = storage.resolve_storage(
        {"dtype": "float64", "store_every_s": 1}, "archive", sc.rate_hz, sc.duration_s
    )
    checks = navigation_errors.checkpoint_times(track.t)
    for first, stop in S.job_batches(sc):
        h = np.arange(first, stop)
        part = {n: truth_errors[n][first:stop] for n in products.ERROR_VARIABLES}
        res = StoredPropagation(
            h,
            track.t,
            np.arange(track.t.size),
            part,
            {n: error_statistics.history_statistics(track.t, e, checks) for n, e in part.items()},
            checks,
            imu.sample_errors(sc.imu, sc.seed, h),
            "surface",
        )
        p = tmp / f"runs/s/circle/batch{first}-{stop}.nc"
        archive.write_batch(res, p, store, sc.epoch)
        files.append(p)
        batches.append(archive.read_batch_index(p))
    truth = netcdf.open_product(paths["track"], decode_times=False)
    noise = netcdf.open_product(paths["noise"], decode_times=False)
    # shuffle the batch order: the cube sorts by history
    run_cube.write_cube(files[::-1], tmp, paths["track"], paths["noise"], resolved, "circle", paths["cube"])
    rel = [str(f.relative_to(tmp)) for f in files]
    sums = [netcdf.file_sha256(f) for f in files]
    return dict(
        sc=sc,
        resolved=resolved,
        track=track,
        errors=truth_errors,
        paths=paths,
        batches=batches,
        truth=truth,
        noise=noise,
        files=files,
        rel=rel,
        sums=sums,
    )


def test_cube_layout_and_round_trip(setup):
    cube = netcdf.open_product(setup["paths"]["cube"])
    pe = cube["position_error"]
    assert pe.dims == ("history", "enu", "time")
    assert list(cube["enu"].values) == ["east", "north", "up"]
    assert cube["history"].values.tolist() == list(range(5))
    assert np.issubdtype(cube["time"].dtype, np.datetime64)
    np.testing.assert_array_equal(netcdf.elapsed_seconds(cube), setup["track"].t)
    for name in products.ERROR_VARIABLES:
        np.testing.assert_array_equal(netcdf.errors_array(cube, name), setup["errors"][name])
    np.testing.assert_allclose(cube["latitude"].values, np.degrees(setup["track"].lat), rtol=0, atol=1e-12)
    assert cube["gyro_bias"].dims == ("history", "axis")
    assert cube["gyro_nonorthogonality"].dims == ("history", "pair")
    np.testing.assert_array_equal(
        cube["spawn_key"].values[:, :, 0], np.repeat(np.arange(5)[:, None], 5, axis=1)
    )


def test_cube_units_names_and_global_attributes(setup):
    cube = netcdf.open_product(setup["paths"]["cube"], decode_times=False)
    units = {
        "position_error": "m",
        "velocity_error": "m s-1",
        "attitude_error": "rad",
        "latitude": "degrees_north",
        "longitude": "degrees_east",
        "height": "m",
    }
    for name, unit in units.items():
        assert cube[name].attrs["units"] == unit
    for name, var in cube.data_vars.items():
        assert var.attrs.get("long_name"), name
        if var.dtype.kind not in "SUO":
            assert "units" in var.attrs, name
    assert cube["latitude"].attrs["standard_name"] == "latitude"
    assert cube["time"].attrs["units"] == f"seconds since {EPOCH}"
    a = cube.attrs
    assert a["Conventions"] == "CF-1.11, ACDD-1.3"
    for key in (
        "title",
        "summary",
        "keywords",
        "id",
        "naming_authority",
        "creator_name",
        "institution",
        "project",
        "license",
        "date_created",
        "history",
        "source",
        "references",
        "geospatial_lat_min",
        "geospatial_lon_max",
        "time_coverage_start",
        "time_coverage_end",
        "time_coverage_duration",
        "lunarnav_version",
    ):
        assert key in a, key
    assert "NASA/TM-2006-214354" in a["references"]
    assert json.loads(a["lunarnav_scenario"]) == setup["resolved"]
    assert a["time_coverage_start"] == EPOCH and a["time_coverage_end"] == "2006-05-01T00:02:00Z"
    assert a["time_coverage_duration"] == "PT120S"
    assert a["geospatial_lat_max"] == pytest.approx(0.496, abs=1e-9)  # the circle starts at its north point


def test_netcdf_encoding_compressed_chunked_no_coordinate_fill(setup):
    with netCDF4.Dataset(setup["files"][0]) as nc:
        assert nc.data_model == "NETCDF4"
        var = nc.variables["position_error"]
        filters = var.filters()
        assert filters["zlib"] and filters["shuffle"]
        assert var.chunking() == [1, 3, setup["sc"].n_time]
        for name in ("time", "history", "checkpoint"):
            assert "_FillValue" not in nc.variables[name].ncattrs(), name
        assert nc.variables["time"].units == f"seconds since {EPOCH}"
    with netCDF4.Dataset(setup["paths"]["cube"]) as nc:
        for name in ("time", "history", "stream"):
            assert "_FillValue" not in nc.variables[name].ncattrs(), name


def test_cube_refuses_batches_that_break_the_seeding_contract(setup):
    batches = [b.copy(deep=True) for b in setup["batches"]]
    batches[0]["gyro_bias"].values[0, 0] += 1e-12
    args = (setup["truth"], setup["noise"], setup["resolved"], "circle")
    rel, sums = setup["rel"], setup["sums"]
    with pytest.raises(ValueError, match="seeding contract"):
        products.cube_dataset(batches, *args, rel, sums)
    with pytest.raises(ValueError, match="more than one batch"):
        products.cube_dataset(setup["batches"] + setup["batches"][:1], *args, rel + rel[:1], sums + sums[:1])
    with pytest.raises(ValueError, match="histories"):
        products.cube_dataset(setup["batches"][:1], *args, rel[:1], sums[:1])


def test_noise_file_regenerates_the_draws(setup):
    noise = netcdf.open_product(setup["paths"]["noise"])
    a = noise.attrs
    assert a["seed_bit_generator"] == "PCG64"
    k, stream = 3, imu.STREAM_CONSTANTS
    key = tuple(int(x) for x in noise["spawn_key"].values[k, stream])
    gen = np.random.Generator(
        np.random.PCG64(np.random.SeedSequence(int(a["seed_master_seed_entropy"]), spawn_key=key))
    )
    z = gen.standard_normal(int(a["seed_n_constants"])).reshape(-1, 3)
    order = a["seed_constant_order"].split(",")
    sigma = noise["gyro_bias"].attrs["sigma"]
    np.testing.assert_array_equal(noise["gyro_bias"].values[k], sigma * z[order.index("gyro_bias")])


@pytest.mark.filterwarnings("ignore:The ioos_sos checker is deprecated:DeprecationWarning")
def test_files_pass_cf_1_11(setup):
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    CheckSuite.load_all_available_checkers()
    for name in ("cube", "track", "noise"):
        out = setup["paths"][name].with_suffix(".json")
        passed, errors = ComplianceChecker.run_checker(
            str(setup["paths"][name]),
            ["cf:1.11"],
            0,
            "normal",
            output_filename=str(out),
            output_format="json",
        )
        report = json.loads(out.read_text())["cf:1.11"]
        assert not errors, (name, errors)
        assert passed, (name, report.get("high_priorities"), report.get("medium_priorities"))
        assert report["high_count"] == 0 and report["medium_count"] == 0, name


def test_atomic_write_leaves_no_partial_file(tmp_path, setup):
    target = tmp_path / "x.nc"
    with pytest.raises(RuntimeError):
        with netcdf.atomic_path(target) as tmp:
            tmp.write_text("partial")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []
    netcdf.write_netcdf(setup["truth"], target)
    assert [p.name for p in tmp_path.iterdir()] == ["x.nc"]


def test_figure_panels_and_lincov_envelope(setup, tmp_path):
    cube = netcdf.open_product(setup["paths"]["cube"])
    t = setup["track"].t
    sigma = np.outer(np.sqrt(t + 1.0), [1.0, 2.0, 3.0])  # m, (time, enu)
    envelope = netcdf.open_product(setup["paths"]["cube"], decode_times=False)[["time"]].assign(
        position_sigma=(("time", "enu"), sigma)
    )
    envelope = envelope.assign_coords(enu=["east", "north", "up"])
    fig = position_error_figure(cube, title="t", bounds_km={"east": 4.5}, envelope=envelope)
    axes = fig.axes
    # every drawn value stays below 1 km here: metres on every panel
    extent = max(float(np.abs(cube["position_error"]).max()), 3 * float(sigma.max()))
    assert extent < 1000.0
    assert [ax.get_ylabel() for ax in axes] == [
        "East (x) error [m]",
        "North (y) error [m]",
        "Up (z) error [m]",
    ]
    assert axes[-1].get_xlabel() == "Time since start [h]"
    n_hist = cube.sizes["history"]
    # the 4.5-km bound is over 20 times the east panel's data: named, not drawn
    assert axes[0].get_title(loc="left") == "paper: |error| < 4.5 km (off this scale)"
    assert [len(ax.lines) for ax in axes] == [n_hist + 2 + 1] * 3
    upper = axes[2].lines[n_hist].get_ydata()
    np.testing.assert_allclose(upper, 3 * sigma[:, 2])  # +3 sigma, m
    save_figure(fig, tmp_path / "f.png", tmp_path / "f.pdf")
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG" and (tmp_path / "f.pdf").read_bytes()[
        :4
    ] == b"%PDF"


def report_vars(path):
    return list(netcdf.open_cube_index(path, decode_times=False).data_vars)


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_acdd_high_priority_gaps_are_only_missing_cf_standard_names(setup):
    """ACDD-1.3 wants a standard_name on every data variable; CF has none for navigation
    errors, IMU error parameters or seed keys, so those (and only those) are allowed to miss it."""
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    CheckSuite.load_all_available_checkers()
    out = setup["paths"]["cube"].with_suffix(".acdd.json")
    ComplianceChecker.run_checker(
        str(setup["paths"]["cube"]), ["acdd:1.3"], 0, "normal", output_filename=str(out), output_format="json"
    )
    report = json.loads(out.read_text())["acdd:1.3"]
    no_cf_name = set(products.ERROR_VARIABLES) | set(products.PARAMETER_VARIABLES) | {"spawn_key"}
    # the full-rate statistics of the errors and the batch list have no CF standard name either
    no_cf_name |= {
        f"{v}_{s}" for v in products.ERROR_VARIABLES for s in ("max_abs", "time_of_max", "at_checkpoint")
    }
    no_cf_name |= {
        v for v in report_vars(setup["paths"]["cube"]) if v.startswith(("mc_mean_", "mc_covariance_"))
    }
    no_cf_name |= {
        "horizontal_position_error_max",
        "horizontal_position_error_time_of_max",
        "batch_first",
        "batch_stop",
    }
    for item in report["high_priorities"]:
        if item["value"][0] == item["value"][1]:
            continue
        assert item["msgs"] == ["standard_name"], item
        assert item["name"].split('"')[1] in no_cf_name, item


def test_schema_layer_runs_no_engine_code():
    """The product schemas describe results; they import no engine (LinCov, strapdown, IMU sampling)."""
    import ast
    from pathlib import Path

    engine = {"lunarnav.core.lincov", "lunarnav.core.strapdown", "lunarnav.core._strapdown_kernel"}
    folder = Path(products.__file__).parent
    seen = set()
    for f in folder.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                seen |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
            elif isinstance(node, ast.Import):
                seen |= {a.name for a in node.names}
    assert "lunarnav.io.products.common" in seen  # the walk sees the package's imports
    assert not seen & engine, seen & engine


def test_every_time_valued_variable_is_cf_time(setup):
    """time, checkpoint and every *_time_of_max: "seconds since <epoch>"; decoded they are datetimes
    whose seconds since the epoch are the stored seconds (the checkpoints of a 2-min run: its end)."""
    raw = netcdf.open_cube_index(setup["paths"]["cube"], decode_times=False)
    dec = netcdf.open_cube_index(setup["paths"]["cube"])
    timed = ["time", "checkpoint"] + [v for v in raw.data_vars if v.endswith("_time_of_max")]
    assert len(timed) == 2 + 3 + 1
    for name in timed:
        assert raw[name].attrs["units"] == f"seconds since {EPOCH}", name
        assert raw[name].attrs["calendar"] == "standard", name
        assert np.issubdtype(dec[name].dtype, np.datetime64), name
        np.testing.assert_allclose(netcdf.seconds_since_epoch(dec[name]), raw[name].values, atol=1e-6)
    assert np.all(raw["position_error_time_of_max"].values <= setup["sc"].duration_s)
    np.testing.assert_array_equal(
        raw["checkpoint"].values, navigation_errors.checkpoint_times(raw["time"].values)
    )

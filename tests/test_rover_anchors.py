"""The rover anchor cases (lunarnav.study.rover_anchors) run and put theirs beside ours
(lunarnav.study.rover_anchor_runs); their extras cases resolve. The published figures are not
asserted against ours (nothing is tuned to them): the test checks the set-ups are what their sources
describe."""

import math

import pytest
import yaml
from conftest import ROOT
from snakemake.utils import update_config

from lunarnav.core import imu
from lunarnav.core.constants import DEG, R_MOON
from lunarnav.study import aiding_config as acfg
from lunarnav.study import rover_anchor_runs
from lunarnav.study import rover_anchors as RA


def test_anchor_set_ups_follow_their_sources():
    lrv, yutu = RA.ANCHORS
    # Apollo 16: 4.5 km maximum range from the LM (out and back), the 5 deg/h gyro
    assert 2 * lrv.track.radius * R_MOON == pytest.approx(4500.0)
    assert imu.resolve_imu(lrv.imu).gyro_bias == pytest.approx(5.0 * DEG / 3600.0)
    # Yutu: 114 m driven in all
    assert 4 * yutu.track.radius * R_MOON == pytest.approx(114.0)


@pytest.mark.slow
def test_anchor_rows_put_theirs_beside_ours():
    rows = rover_anchor_runs.anchor_rows()
    assert {r["anchor"] for r in rows} == {"lrv-apollo16", "yutu"}
    for r in rows:
        assert r["theirs"] and r["source"].startswith("V:") and r["assumptions"].startswith("U:")
        assert math.isfinite(r["ours_3sigma_end_m"]) and r["ours_3sigma_end_m"] > 0
    by = {(r["anchor"], r["architecture"]): r for r in rows}
    # the constraints only help
    assert (
        by[("lrv-apollo16", "imu+odometry+nhc")]["ours_3sigma_end_m"]
        < by[("lrv-apollo16", "imu+odometry")]["ours_3sigma_end_m"]
    )
    assert by[("yutu", "imu+vo")]["ours_3sigma_end_m"] < by[("yutu", "imu")]["ours_3sigma_end_m"]


def test_extras_anchor_cases_resolve():
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    extras = yaml.safe_load((ROOT / "config" / "extras.yaml").read_text())
    for key in ("tracks", "scenarios"):  # deep-merged as --configfile does (viper-like's scenario)
        update_config(cfg.setdefault(key, {}), extras.get(key, {}))
    for name in ("lrv-apollo16", "yutu"):  # the other extras cases deep-merge into config.yaml's
        cfg["aiding"]["cases"][name] = extras["aiding"]["cases"][name]
    cases = acfg.resolve_cases(cfg)
    assert cases["lrv-apollo16"]["architectures"] == list(RA.ANCHORS[0].architectures)
    assert cases["yutu"]["architectures"] == list(RA.ANCHORS[1].architectures)

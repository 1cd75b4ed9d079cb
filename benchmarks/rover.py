"""Benchmark of the rover sensors: the default run's rover trade and the anchor cases.

Run ``python benchmarks/rover.py`` (option ``--hours``). Prints

* ``trade case=<c> track=<t> architecture=<a> seconds=<s> h3sigma_1h_m=.. h3sigma_end_m=..
  percent_of_distance=..`` for the rover-sensor cases of ``config/config.yaml``
  (``rover-paper``, ``rover-south-pole``: covariance analysis, 6 h at 1 Hz, the Sun from
  the ephemeris), and the smoother's extra cost on one of them
  (``smoother architecture=<a> seconds_filter=.. seconds_filter_and_smoother=..``);
* ``anchor`` lines, theirs beside ours (:mod:`lunarnav.study.rover_anchor_runs`).

Compilation is excluded by a warm-up run. Timings are printed, never asserted; on a loaded
machine they are not final.
"""

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import yaml

from lunarnav.aiding.filter import covariance
from lunarnav.aiding.trades import trades
from lunarnav.core import tracks
from lunarnav.study import aiding_config as acfg
from lunarnav.study import rover_anchor_runs

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=6.0)
    args = ap.parse_args(argv)
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    cases = acfg.resolve_cases(config)
    # warm-up (compilation / cache loading)
    p = cases["rover-paper"]
    sc = acfg.case_scenario(p)
    warm = tracks.make_track(sc.track("circle"), sc.time_grid()[:601])
    covariance.covariance(warm, sc.imu, (), rover=acfg.case_rover(p, warm), smooth=True)
    for name in ("rover-paper", "rover-south-pole"):
        p = cases[name]
        sc = acfg.case_scenario(p)
        n = int(round(args.hours * 3600 * sc.rate_hz)) + 1
        for tname in p["tracks"]:
            track = tracks.make_track(sc.track(tname), sc.time_grid()[:n])
            links, clock = acfg.case_objects(p)
            srcs = acfg.case_sources(p, track)
            rv = acfg.case_rover(p, track)
            d = trades.distance_driven(track)
            for arch in p["architectures"]:
                t0 = time.perf_counter()
                res = trades.run(track, sc.imu, srcs, links, clock, [arch], vertical=sc.vertical, rover=rv)[
                    arch
                ]
                secs = time.perf_counter() - t0
                h3 = 3 * np.hypot(res.position_sigma[:, 0], res.position_sigma[:, 1])
                k1 = int(np.argmin(np.abs(res.t - 3600.0)))
                print(
                    f"trade case={name} track={tname} architecture={arch} seconds={secs:.2f} "
                    f"h3sigma_1h_m={h3[k1]:.4g} h3sigma_end_m={h3[-1]:.4g} "
                    f"percent_of_distance={100 * h3[-1] / d[-1]:.3g}"
                )
    p = cases["rover-paper"]
    sc = acfg.case_scenario(p)
    track = tracks.make_track(sc.track("circle"), sc.time_grid())
    rv = acfg.case_rover(p, track)
    arch = "imu+odometry+nhc"
    rs = trades.parse_architecture(arch).sensors
    rv = dataclasses.replace(rv, sensors=rs)
    t0 = time.perf_counter()
    covariance.covariance(track, sc.imu, (), rover=rv)
    t1 = time.perf_counter()
    covariance.covariance(track, sc.imu, (), rover=rv, smooth=True)
    t2 = time.perf_counter()
    print(
        f"smoother architecture={arch} seconds_filter={t1 - t0:.2f} seconds_filter_and_smoother={t2 - t1:.2f}"
    )
    for row in rover_anchor_runs.anchor_rows():
        print(
            f'anchor {row["anchor"]} architecture={row["architecture"]} theirs="{row["theirs"]}" '
            f"ours_3sigma_end_m={row['ours_3sigma_end_m']:.4g} "
            f"ours_percent={row['ours_percent_of_distance']:.3g} "
            f"distance_km={row['distance_km']:.3g} seconds={row['seconds']:.2f}"
        )


if __name__ == "__main__":
    main()

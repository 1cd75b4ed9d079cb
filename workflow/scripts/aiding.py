"""Rule ``aiding``: navigation architectures along one track -> results/aiding/{case}/{track}.nc.

Covariance analysis of the aided filter for the IMU architectures, radio-only epoch
fixes for the others (:func:`lunarnav.aiding.trades.trades.run`), and the closed-loop Monte Carlo on
histories replayed from the scenario's cube where the case asks for it.

Outside Snakemake, with the rule's own input, output and params (:func:`_helpers.mock_snakemake`)::

    python workflow/scripts/aiding.py case=paper track=circle
"""

import _helpers

snakemake = _helpers.prepare(globals(), "aiding")

import time

import numpy as np

from lunarnav.aiding import montecarlo
from lunarnav.aiding.filter import gate
from lunarnav.aiding.montecarlo import fault_tolerance
from lunarnav.aiding.trades import trades
from lunarnav.io import netcdf, products
from lunarnav.study import aiding_config as acfg
from lunarnav.study import progress, replay
from lunarnav.study import scenario as lscen


def main(job):
    log = _helpers.configure_logging(job)
    p = job.params.case
    name = job.wildcards.track
    sc = acfg.case_scenario(p)
    track = lscen.scenario_track(sc, name)
    links, clock = acfg.case_objects(p)
    srcs = acfg.case_sources(p, track)
    mc_archs = p["montecarlo"]["architectures"] if name in p["montecarlo"]["tracks"] else []
    log.info(
        "aiding %s/%s: %d steps, architectures %s, Monte Carlo %s",
        p["name"],
        name,
        track.t.size - 1,
        ", ".join(p["architectures"]),
        ", ".join(mc_archs) or "none",
    )
    rover = acfg.case_rover(p, track)
    t0 = time.perf_counter()
    res, starts = acfg.run_architectures(
        p,
        track,
        sc.imu,
        srcs,
        links,
        clock,
        p["architectures"],
        rover,
        vertical=sc.vertical,
        output_interval_s=p["output_interval_s"],
        store_gains=mc_archs,
        smooth=p["smoother"],
    )
    if acfg.is_honest(p):
        for a, line in starts.items():
            log.info("start of %s: %s", a, line)
        p = {**p, "start": starts}  # in the product's params (honest cases only)
    log.info("covariance analyses and radio fixes: %.2f s", time.perf_counter() - t0)
    mc = {}
    tables = {}
    p_false = acfg.case_gate(p)
    if mc_archs:
        increments = replay.increments(netcdf.open_product(job.input.cube[0]))
        n = p["montecarlo"]["histories"]
        gains = acfg.FILTERS[p["montecarlo"]["filter"]]
        # the per-history smoother shares the covariance analysis' smoother gains (linearised filter only)
        smooth = bool(p["smoother"]) and gains == "covariance"
        if p["smoother"] and not smooth:
            log.info(
                "smoother: per-history smoothed errors need montecarlo.filter: linearised (not archived)"
            )
        for a in mc_archs:
            t1 = time.perf_counter()
            faults = acfg.case_faults(p, res[a].sources)
            common = dict(
                clock=clock,
                vertical=sc.vertical,
                increments=increments,
                n_threads=job.threads,
                rover=acfg.architecture_rover(p, a, track),
                gains=gains,
                iterations=p["montecarlo"]["iterations"],
                range_update=p["montecarlo"]["range_update"],
                recover_after=acfg.case_recovery(p),
            )
            mc[a] = montecarlo.montecarlo(
                res[a].covariance,
                track,
                sc.imu,
                res[a].sources,
                p["seed"],
                np.arange(n),
                initial_position_sigma=p["initial_position_sigma_m"],
                progress=progress.Progress(log, n, f"{a} filter runs"),
                smooth=smooth,
                faults=faults,
                gate=p_false,
                **common,
            )
            dt = time.perf_counter() - t1
            log.info(
                "Monte Carlo %s (%s filter): %d histories in %.1f s", a, p["montecarlo"]["filter"], n, dt
            )
            if faults:  # each fault alone, with and without the gate (the fault-tolerance table)
                t1 = time.perf_counter()
                tables[a] = fault_tolerance.fault_tolerance(
                    res[a].covariance, track, sc.imu, res[a].sources, p["seed"], np.arange(n), faults,
                    p_false, **common,
                )  # fmt: skip
                log.info("fault tolerance %s: %d faults in %.1f s", a, len(faults), time.perf_counter() - t1)
    fix3d = trades.relay_fix_3d(track, srcs, links, p["output_interval_s"])
    fault_keys = any(k in p for k in acfg.FAULT_KEYS)  # a case with faults or a gate
    expected = {a: gate.expected_rejections(res[a].covariance.schedule, p_false) for a in mc}
    ds = products.aiding_dataset(
        res, track, p, mc or None, elapsed_s=time.perf_counter() - t0, snakemake_job=True, fix3d=fix3d,
        faults=(p_false, tables or None, expected) if fault_keys else None,
    )  # fmt: skip
    netcdf.write_netcdf(ds, job.output[0])
    log.info("wrote %s", job.output[0])


if __name__ == "__main__":
    main(snakemake)

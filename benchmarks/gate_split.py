"""The beacon outlier rejection rate of ``chelmins-2009-faults`` split row by row: outliers,
the gate's false alarms and lock-out rows (``lunarnav.aiding.filter.gate``, module docstring).

Run ``PYTHONPATH=src python benchmarks/gate_split.py [histories [range_update]]`` (default 100,
about 5 min; ``range_update`` default the case's, ``linear`` or ``second-order``).
The case of ``config/extras.yaml`` (its ``imu+all`` Monte Carlo on ``circle-chelmins``, extended
filter with the second-order range rows, ``p_false`` 0.01, ``recover_after`` 10) runs twice, with
the beacon's outliers alone and fault-free; each history's row statuses are read as the filter
leaves them (a wrapper around ``lunarnav.aiding.montecarlo.runner._run_history``: the runner
keeps only the counts), an outlier row is one whose measurement differs between the two runs
(same streams), and
:func:`lunarnav.aiding.filter.gate.lockout_rows` marks the lock-out rows. Printed: the rates
with and without the lock-out rows, from several start times, against the chi-square
prediction ``rate + (1 - rate) p_false`` and its 99.73 % binomial band. Not part of the test
suite.
"""

import sys

import numpy as np
from scipy.stats import binom

from lunarnav.aiding import montecarlo
from lunarnav.aiding.filter import gate as G
from lunarnav.aiding.montecarlo import runner
from lunarnav.study import aiding_config as acfg
from lunarnav.study import check, yaml_loader
from lunarnav.study import scenario as lscen

CASE, TRACK, ARCH = "chelmins-2009-faults", "circle-chelmins", "imu+all"


def _merge(a, b):
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _band(n, p):
    lo, hi = binom.ppf([0.00135, 0.99865], n, p)
    return f"{lo / n:.3%}-{hi / n:.3%}"


def main():
    n_hist = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    cfg = _merge(yaml_loader.load_yaml("config/config.yaml"), yaml_loader.load_yaml("config/extras.yaml"))
    p = check.check_study(cfg).aiding[CASE]
    sc = acfg.case_scenario(p)
    track = lscen.scenario_track(sc, TRACK)
    links, clock = acfg.case_objects(p)
    srcs = acfg.case_sources(p, track)
    res, _ = acfg.run_architectures(
        p, track, sc.imu, srcs, links, clock, [ARCH], acfg.case_rover(p, track), vertical=sc.vertical,
        output_interval_s=p["output_interval_s"], store_gains=[ARCH], smooth=False,
    )  # fmt: skip
    outliers = [f for f in acfg.case_faults(p, res[ARCH].sources) if f.kind == "outlier"]
    p_false, n = acfg.case_gate(p), acfg.case_recovery(p)
    update = sys.argv[2] if len(sys.argv) > 2 else p["montecarlo"]["range_update"]
    common = dict(
        clock=clock, vertical=sc.vertical, n_threads=1, rover=acfg.architecture_rover(p, ARCH, track),
        gains=acfg.FILTERS[p["montecarlo"]["filter"]], iterations=p["montecarlo"]["iterations"],
        gate=p_false, recover_after=n, range_update=update,
    )  # fmt: skip
    seen, plain = [], runner._run_history

    def spy(run, dth, dvm, z, *args):
        out = plain(run, dth, dvm, z, *args)
        seen.append((run, np.array(z), np.array(args[-1])))
        return out

    runner._run_history = spy
    got = {}
    for label, faults in (("outliers", outliers), ("fault-free", [])):
        seen.clear()
        montecarlo.montecarlo(
            res[ARCH].covariance, track, sc.imu, res[ARCH].sources, p["seed"], np.arange(n_hist),
            faults=faults, **common,
        )  # fmt: skip
        got[label] = list(seen)
    runner._run_history = plain
    run = got["outliers"][0][0]
    groups, group_of = runner.gate_groups(run.sched, run.source_names)
    rows = np.flatnonzero(group_of == groups.index("beacon"))
    t = run.sched.step[rows] * float(track.dt)
    st = {k: np.array([s[rows] for _, _, s in v]) for k, v in got.items()}
    z = {k: np.array([zz[rows] for _, zz, _ in v]) for k, v in got.items()}
    hit = z["outliers"] != z["fault-free"]  # the same streams: only an outlier differs
    rate = outliers[0].rate
    for label, q in (("outliers", rate + (1.0 - rate) * p_false), ("fault-free", p_false)):
        s = st[label]
        done, rej, lock = s != 0, s == G.REJECTED, G.lockout_rows(s, n)
        print(f"{label}: predicted {q:.3%}")
        if label == "outliers":
            print(f"  outlier rows {hit.sum()}, rejected {np.sum(rej & hit)}")
        print(f"  lock-out rows {lock.sum()} in {lock.any(axis=1).sum()} histories; second row rejected in "
              f"{np.sum(rej[:, 1])} of {s.shape[0]}")  # fmt: skip
        for t0 in (0.0, 60.0, 600.0):
            m = done & (t[None, :] >= t0)
            k, nn = np.sum(rej & m), m.sum()
            kl, nl = np.sum(rej & m & ~lock), np.sum(m & ~lock)
            print(f"  from {t0:4.0f} s: all {k}/{nn} = {k / nn:.3%} (band {_band(nn, q)}); without lock-out "
                  f"rows {kl}/{nl} = {kl / nl:.3%} (band {_band(nl, q)})")  # fmt: skip


if __name__ == "__main__":
    main()

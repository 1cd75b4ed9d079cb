"""The measurement-fault variables of an aiding product: the gate's counts and the fault-tolerance table.

Added to ``results/aiding/{case}/{track}.nc`` (:func:`lunarnav.io.products.aiding.aiding_dataset`)
only for a case with measurement faults or an innovation gate (the aiding keys ``faults``,
``gate``; ``lunarnav.aiding.models.faults``, ``lunarnav.aiding.filter.gate``), so every other
product is unchanged:

* ``mc_gate_accepted``, ``mc_gate_rejected`` (architecture, history, mc_source): rows each
  history's filter updated with and rows the gate rejected, per radio source or rover sensor;
* the fault-tolerance table (architecture, fault) of
  ``lunarnav.aiding.montecarlo.fault_tolerance`` where the case has faults: the aided error
  with and without the gate, the rejection rate and its share in lock-outs of the recovery, the
  time back inside the NEES band.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FAULT_VARIABLES", "fault_variables"]

#: Variables -> (units, long_name).
FAULT_VARIABLES = {
    "mc_gate_accepted": ("1", "measurement rows each Monte Carlo history's filter updated with, per source"),
    "mc_gate_rejected": (
        "1",
        "measurement rows the innovation gate rejected (chi-square test of nu^2 / (h P h^T + R)) in "
        "each Monte Carlo history, per source",
    ),
    "gate_p_false": ("1", "false-alarm probability per row of the innovation gate (0: no gate)"),
    "gate_rows": ("1", "measurement rows of one history's schedule, per row type (covariance analysis)"),
    "gate_expected_rejections": (
        "1",
        "rows of one history the innovation gate is expected to reject on fault-free data, per row "
        "type: p_false times the rows (covariance analysis; its covariance is the one with every row)",
    ),
    "fault_kind": ("1", "kind of the measurement fault of the Monte Carlo's truth"),
    "fault_target": ("1", "radio source, rover sensor or IMU axis (bias_jump) the fault acts on"),
    "fault_start": ("s", "start of the measurement fault on the run's clock"),
    "fault_size": ("1", "size of the measurement fault in its kind's unit"),
    "fault_error_gated": (
        "m",
        "root-mean-square horizontal position error from the fault's start on, the fault alone, "
        "filter with the innovation gate",
    ),
    "fault_error_ungated": (
        "m",
        "root-mean-square horizontal position error from the fault's start on, the fault alone, "
        "filter without the innovation gate",
    ),
    "fault_rejection_rate": ("1", "share of the fault target's rows the innovation gate rejected"),
    "fault_lockout_share": (
        "1",
        "share of the fault target's rejected rows rejected in a lock-out of the gate's recovery",
    ),
    "fault_time_back_gated": (
        "s",
        "time from the fault's start until the mean horizontal NEES is back inside its 99.9 % "
        "chi-square band for good, filter with the gate (inf: still outside at the end)",
    ),
    "fault_time_back_ungated": (
        "s",
        "time from the fault's start until the mean horizontal NEES is back inside its 99.9 % "
        "chi-square band for good, filter without the gate (inf: still outside at the end)",
    ),
}

_SIZE_COMMENT = (
    "outlier: sigmas of the row's noise; step: m (ranges), m/s (rates) or rad (angles); ramp: the "
    "same per second; scale: a fraction of the speed; bias_jump: rad/s (gyro) or m/s^2 "
    "(accelerometer); dropout: unused"
)


def _var(key, dims, values, **extra):
    u, ln = FAULT_VARIABLES[key]
    return dims, values, {"units": u, "long_name": ln, **extra}


def fault_variables(names, mc, p_false, tables=None, expected=None):
    """``(data, coords)`` of the fault variables (module docstring).

    Parameters
    ----------
    names : list of str
        The product's architectures.
    mc : dict name -> lunarnav.aiding.montecarlo.MonteCarlo
    p_false : float
    tables : dict name -> lunarnav.aiding.montecarlo.fault_tolerance.FaultTolerance or None
    expected : dict name -> {row type: (rows, expected rejected)} or None
        The covariance analysis' expectation (:func:`lunarnav.aiding.filter.gate.expected_rejections`).
    """
    ran = [n for n in names if n in mc]
    groups = []
    for n in ran:
        groups += [g for g in mc[n].gate_groups if g not in groups]
    hist = np.asarray(mc[ran[0]].history, np.int64)
    acc = np.zeros((len(names), hist.size, len(groups)), np.int64)
    rej = np.zeros_like(acc)
    for i, n in enumerate(names):
        if n in mc:
            cols = [groups.index(g) for g in mc[n].gate_groups]
            acc[i][:, cols] = mc[n].gate_accepted
            rej[i][:, cols] = mc[n].gate_rejected
    dims = ("architecture", "history", "mc_source")
    aux = {"coverage_content_type": "auxiliaryInformation"}
    data = {
        "mc_gate_accepted": _var("mc_gate_accepted", dims, acc, coverage_content_type="qualityInformation"),
        "mc_gate_rejected": _var("mc_gate_rejected", dims, rej, coverage_content_type="qualityInformation"),
        "gate_p_false": _var(
            "gate_p_false", (), float(p_false), coverage_content_type="auxiliaryInformation"
        ),
    }
    coords = {
        "mc_source": (
            "mc_source",
            np.asarray(groups, str),
            {"long_name": "radio source or rover sensor of the gate's counts", "units": "1"},
        ),
        "history": (
            "history",
            hist,
            {
                "long_name": "Monte Carlo history index (the IMU and measurement streams' key)",
                "units": "1",
                "coverage_content_type": "coordinate",
            },
        ),
    }
    if expected:
        types = []
        for e in expected.values():
            types += [t for t in e if t not in types]
        rows = np.zeros((len(names), len(types)), np.int64)
        exp = np.full((len(names), len(types)), np.nan)
        for i, n in enumerate(names):
            for j, t in enumerate(types):
                if n in expected and t in expected[n]:
                    rows[i, j], exp[i, j] = expected[n][t]
        data["gate_rows"] = _var("gate_rows", ("architecture", "row_type"), rows, **aux)
        data["gate_expected_rejections"] = _var(
            "gate_expected_rejections", ("architecture", "row_type"), exp, coverage_content_type="modelResult"
        )
        coords["row_type"] = (
            "row_type",
            np.asarray(types, str),
            {"long_name": "measurement type", "units": "1"},
        )
    if tables:
        first = next(iter(tables.values()))
        nf = len(first.faults)
        data["fault_kind"] = _var(
            "fault_kind", ("fault",), np.asarray([f.kind for f in first.faults], str), **aux
        )
        data["fault_target"] = _var(
            "fault_target", ("fault",), np.asarray([f.target for f in first.faults], str), **aux
        )
        data["fault_start"] = _var(
            "fault_start", ("fault",), np.asarray([f.start for f in first.faults]), **aux
        )
        data["fault_size"] = _var(
            "fault_size", ("fault",), np.asarray([f.size for f in first.faults]), comment=_SIZE_COMMENT, **aux
        )
        for key, field in (
            ("fault_error_gated", "error_gated"),
            ("fault_error_ungated", "error_ungated"),
            ("fault_rejection_rate", "rejection_rate"),
            ("fault_lockout_share", "lockout_share"),
            ("fault_time_back_gated", "time_back_gated"),
            ("fault_time_back_ungated", "time_back_ungated"),
        ):
            v = np.full((len(names), nf), np.nan)
            for i, n in enumerate(names):
                if n in tables:
                    v[i] = getattr(tables[n], field)
            data[key] = _var(
                key,
                ("architecture", "fault"),
                v,
                coverage_content_type="modelResult",
                comment="each fault alone in the truth, the same histories with and without the gate "
                "(lunarnav.aiding.montecarlo.fault_tolerance); NaN for architectures without a Monte Carlo",
            )
        coords["fault"] = ("fault", np.arange(nf, dtype=np.int64), {"long_name": "fault index", "units": "1"})
    return data, coords

"""The whole study configuration checked and resolved at once, before any job: the front door.

:func:`check_study` is what the workflow (``workflow/rules/common.smk``) runs on its
``config``: the raw check of :func:`lunarnav.study.config.check_config` (structure, schema,
names), the schema defaults filled in, the scenarios resolved
(:func:`lunarnav.study.scenario.resolve_all`) and their draped tracks draped
(:func:`lunarnav.study.terrain_config.check_drapes`: the DEM covers the path, the slope is
within ``max_slope_deg``), the resource estimate of every scenario and sweep
(:mod:`lunarnav.study.resources`) checked against ``limits`` -- a sweep's job count from its
raw grid first, so that a 30^4 grid is refused without expanding it -- the sweeps resolved
(:func:`lunarnav.study.sweeps.resolve_sweeps`, an aiding sweep's every point as a case), then
the ``sky`` block (:mod:`lunarnav.study.sky_config`), the ``aiding`` cases and their
sensitivity variants (:mod:`lunarnav.study.aiding_config`; their scenarios' draped tracks,
moved as the case moves them, draped too) and the ``published`` block
(:mod:`lunarnav.study.published_config`). The rule files read the resolved objects of
:class:`Study`; a rule a job's engine would apply to a configured value is checked here
(``tests/test_config_front_door.py`` lists them), so no job fails on a configuration value.
Every problem is one ``ValueError`` line naming the key.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

from lunarnav.core.errors import ConfigError
from lunarnav.core.lincov import COVARIANCE_SPACING_S
from lunarnav.study import aiding_config as _aiding
from lunarnav.study import config as _config
from lunarnav.study import published_config as _published
from lunarnav.study import resources as _resources
from lunarnav.study import scenario as _scenario
from lunarnav.study import sky_config as _sky
from lunarnav.study import sweeps as _sweeps
from lunarnav.study import terrain_config as _terrain

__all__ = ["Study", "check_study", "with_defaults"]


@dataclass(frozen=True)
class Study:
    """A checked study.

    Attributes
    ----------
    config : dict
        The configuration with the schema's top-level and ``limits`` defaults filled in
        and numeric-looking sweep values as numbers.
    scenarios : dict
        ``{name: lunarnav.study.scenario.Scenario}``.
    sweeps : dict
        ``{name: lunarnav.study.sweeps.Sweep}``.
    estimates : tuple of lunarnav.study.resources.Estimate
        One per scenario, then one per sweep.
    sky : dict
        The ``sky`` block with its defaults (:func:`lunarnav.study.sky_config.sky_config`).
    sky_scenarios : tuple of str
        The scenarios with ``sky: true``.
    scenario_sky : dict
        ``{scenario: sky block}``: :attr:`sky` with the scenario's own ``terrain:``
        (:func:`lunarnav.study.sky_config.scenario_sky`; the same dict as :attr:`sky` for a
        scenario without the key).
    aiding : dict
        ``{case: params}`` (:func:`lunarnav.study.aiding_config.resolve_cases`).
    sensitivity : dict
        ``{case: {label: params}}`` of the cases with a ``sensitivity`` key
        (:func:`lunarnav.study.aiding_config.sensitivity_cases`).
    published : dict
        The ``published`` block with its defaults (:func:`lunarnav.study.published_config.published_config`).
    notices : tuple of str
        One line per deprecated spelling accepted (:func:`lunarnav.study.aiding_config.deprecations`).
    """

    config: dict
    scenarios: dict
    sweeps: dict
    estimates: tuple
    sky: dict = None
    sky_scenarios: tuple = ()
    scenario_sky: dict = None
    aiding: dict = None
    sensitivity: dict = None
    published: dict = None
    notices: tuple = ()

    def estimate_lines(self):
        """One line per scenario and sweep (:func:`lunarnav.study.resources.format_estimate`)."""
        return [_resources.format_estimate(e) for e in self.estimates]


def with_defaults(config, schema_path=None):
    """A copy of ``config`` with the schema's top-level defaults and ``limits`` defaults filled in."""
    out = copy.deepcopy(dict(config))
    for key, value in _config.defaults(schema_path).items():
        if key == "limits":
            out["limits"] = {**value, **(out.get("limits") or {})}
        else:
            out.setdefault(key, value)
    return out


def _check_drapes(scenario, where):
    """:func:`lunarnav.study.terrain_config.check_drapes` of a derived scenario, led by ``where``."""
    try:
        _terrain.check_drapes(scenario)
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def check_study(config, schema_path=None, decimate_s=COVARIANCE_SPACING_S):
    """Check, resolve and size a study configuration.

    Parameters
    ----------
    config : Mapping
        The raw configuration (as Snakemake loaded it).
    schema_path : str or Path or None
        Default :data:`lunarnav.study.config.SCHEMA_PATH`.
    decimate_s : float [s]
        Spacing of the LinCov's stored covariance (for the size model; default
        :data:`lunarnav.core.lincov.COVARIANCE_SPACING_S`).

    Returns
    -------
    Study

    Raises
    ------
    ValueError
        One line naming the key, for the first problem found.
    """
    _config.check_config(config, schema_path)
    cfg = with_defaults(_config.numeric_sweep_values(config), schema_path)
    scenarios = _scenario.resolve_all(cfg)
    for sc in scenarios.values():
        _terrain.check_drapes(sc)
    limits = cfg["limits"]
    estimates = [
        _resources.estimate_scenario(
            sc, cfg["maxima_histories"], decimate_s, one_job=cfg["track_jobs"] == "scenario"
        )
        for sc in scenarios.values()
    ]
    _resources.check_limits(estimates, limits)
    if limits["enforce"]:
        for name, entry in cfg["sweeps"].items():
            jobs = _resources.sweep_job_count(entry["grid"])
            if jobs > limits["jobs"]:
                raise ValueError(
                    f"config.sweeps.{name}.grid: the sweep {name!r} has {jobs - 1} points "
                    f"({jobs} jobs), over config.limits.jobs = {limits['jobs']} (fewer values, "
                    "or raise config.limits.jobs or set config.limits.enforce: false)"
                )
    sweeps = _sweeps.resolve_sweeps(cfg)
    for name, sw in sweeps.items():
        points = [_sweeps.point_scenario(cfg, sw, p) for p in sw.points]
        for p, sc in zip(sw.points, points):
            _check_drapes(sc, f"config.sweeps.{name}.grid (point {p})")
        estimates.append(
            _resources.estimate_sweep(
                name, sw.method, points, decimate_s, one_job=cfg["sweep_jobs"] == "sweep"
            )
        )
    _resources.check_limits(estimates, limits)
    for sw in sweeps.values():
        if sw.method == "aiding":
            for p in sw.points:
                _sweeps.point_params(cfg, sw, p)
    sky = _sky.sky_config(cfg)
    _sky.sky_sources(sky)
    sky_scenarios = tuple(_sky.sky_scenarios(cfg))
    for name in sky_scenarios:
        _sky.check_epoch(scenarios[name], f"config.scenarios.{name}.epoch")
    _sky.check_terrain(sky.get("terrain", "none"), "config.sky.terrain")
    for name in scenarios:
        _sky.check_terrain(*_sky.scenario_terrain(cfg, name))
    scenario_sky = {name: _sky.scenario_sky(sky, cfg, name) for name in scenarios}
    aiding = _aiding.resolve_cases(cfg)
    for case, params in aiding.items():
        if params["moved"]:
            _check_drapes(_aiding.case_scenario(params), f"config.aiding.cases.{case} (tracks moved)")
    sensitivity = {c: _aiding.sensitivity_cases(cfg, c) for c, p in aiding.items() if p["sensitivity"]}
    return Study(
        config=cfg,
        scenarios=scenarios,
        sweeps=sweeps,
        estimates=tuple(estimates),
        sky=sky,
        sky_scenarios=sky_scenarios,
        scenario_sky=scenario_sky,
        aiding=aiding,
        sensitivity=sensitivity,
        published=_published.published_config(cfg),
        notices=tuple(_aiding.deprecations(cfg)),
    )

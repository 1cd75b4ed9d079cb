"""The one registry of engineering units: configuration-key suffix -> SI factor and unit texts.

A configuration key names its unit in its suffix (``gyro_bias_deg_per_h``, ``radius_deg``,
``duration_h``, ``ramp_time_s``, ``height_m``). :func:`unit_of` returns the key's
:class:`Unit`: the factor that turns the engineering value into SI (from
:mod:`lunarnav.core.constants`), the unit as written in tables and messages, as typeset on
figures, and as a CF/UDUNITS ``units`` string for NetCDF. Every module that converts,
labels or annotates a keyed value uses this table (:mod:`lunarnav.core.imu`,
:mod:`lunarnav.study.scenario`, :mod:`lunarnav.io.products`, :mod:`lunarnav.report.plots.sweeps`).

:func:`engineering_value` is the one SI -> engineering conversion: the shortest
engineering number that converts back to exactly the same SI float, so resolved
configurations read ``0.496`` (not ``0.49600000000000005``) and round-trip bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from lunarnav.core.constants import (
    ARCSEC,
    DEG,
    DEG_PER_H,
    DEG_PER_SQRT_H,
    HOUR,
    KM,
    M_PER_S_PER_SQRT_H,
    MILLI_G,
    PPM,
    SECOND,
)

__all__ = ["Unit", "SUFFIX_UNITS", "KEY_UNITS", "unit_of", "split_key", "engineering_value"]


@dataclass(frozen=True)
class Unit:
    """An engineering unit.

    Attributes
    ----------
    factor : float
        SI value of one engineering unit (multiply to get SI).
    text : str
        ASCII text for tables, messages and NetCDF ``engineering_units`` (``"deg/h"``).
    symbol : str
        Typeset text for figure labels (``"deg/√h"``).
    cf : str or None
        CF/UDUNITS ``units`` string of the engineering value, None if UDUNITS has none.
    """

    factor: float
    text: str
    symbol: str
    cf: str | None


#: Key suffix -> unit, longest suffixes first (``_deg_per_h`` before ``_h``).
SUFFIX_UNITS = {
    "_deg_per_sqrt_h": Unit(DEG_PER_SQRT_H, "deg/sqrt(h)", "deg/√h", None),
    "_m_per_s_per_sqrt_h": Unit(M_PER_S_PER_SQRT_H, "m/s/sqrt(h)", "m/s/√h", None),
    "_deg_per_h": Unit(DEG_PER_H, "deg/h", "deg/h", "degree h-1"),
    "_m_per_s": Unit(1.0, "m/s", "m/s", "m s-1"),
    "_arcsec": Unit(ARCSEC, "arcsec", "arcsec", "arcsecond"),
    "_ppm": Unit(PPM, "ppm", "ppm", "1e-6"),
    "_deg": Unit(DEG, "deg", "deg", "degree"),
    "_mg": Unit(MILLI_G, "milli-g", "milli-g", "0.00980665 m s-2"),
    "_hz": Unit(1.0, "Hz", "Hz", "Hz"),
    "_s": Unit(SECOND, "s", "s", "s"),
    "_h": Unit(HOUR, "h", "h", "h"),
    "_km": Unit(KM, "km", "km", "km"),
    "_m": Unit(1.0, "m", "m", "m"),
}

#: Keys whose unit is not their suffix's: a non-orthogonality in ppm is an angle, micro-rad.
KEY_UNITS = {
    "gyro_nonorthogonality_ppm": Unit(PPM, "ppm (micro-rad)", "ppm (µrad)", "1e-6 rad"),
    "accel_nonorthogonality_ppm": Unit(PPM, "ppm (micro-rad)", "ppm (µrad)", "1e-6 rad"),
}


def split_key(key):
    """``(stem, unit)`` of a key: ``"gyro_bias_deg_per_h"`` -> ``("gyro_bias", Unit(deg/h))``.

    Parameters
    ----------
    key : str
        A configuration key, optionally prefixed ``imu.``.

    Returns
    -------
    stem : str
        The key without ``imu.`` and without its unit suffix.
    unit : Unit or None
        None for keys without a unit (names, counts, signs).
    """
    key = key[4:] if key.startswith("imu.") else key
    for suffix, unit in SUFFIX_UNITS.items():
        if key.endswith(suffix):
            return key[: -len(suffix)], KEY_UNITS.get(key, unit)
    return key, None


def unit_of(key):
    """The :class:`Unit` of a configuration key (None if it has none); see :func:`split_key`."""
    return split_key(key)[1]


def engineering_value(si, factor):
    """Engineering value ``e`` with ``e * factor == si`` exactly, preferring the shortest repr.

    Parameters
    ----------
    si : float
        Value in SI.
    factor : float
        SI value of one engineering unit (:attr:`Unit.factor`).

    Returns
    -------
    float
        Among ``si / factor``, its 15- and 12-digit roundings and the four nearest floats
        on either side, the shortest that multiplies back to ``si`` exactly; ``si /
        factor`` if none does. ``0.0`` stays ``0.0``; a factor of 1 returns ``si``.
    """
    si = float(si)
    if si == 0.0 or factor == 1.0:
        return si
    e = si / factor
    cands = [e, float(f"{e:.15g}"), float(f"{e:.12g}")]
    lo = hi = e
    for _ in range(4):
        lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
        cands += [lo, hi]
    exact = [c for c in cands if c * factor == si]
    return min(exact, key=lambda c: (len(repr(c)), abs(c - e))) if exact else e

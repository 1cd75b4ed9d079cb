"""Sweep points and their paths: the methods, a point's path and its canonical values.

The points are the cross product of the grid lists, the first list outermost, in config
order. A point is an ordered ``{PARAM: value}`` dict; its path (the Snakemake wildcard
``{point}`` of ``results/sweeps/{sweep}/points/{point}.nc``) is one ``label~value`` segment
per parameter, joined by ``/``, in grid order, like :class:`snakemake.utils.Paramspace`
patterns::

    gyro_bias_deg_per_h~0.001/accel_bias_mg~0.06        (label: PARAM without "imu.")
    speed_profile~half-sine

Values are formatted canonically (:func:`format_value`): the shortest decimal that reads
back to the same float, positional not exponent, integers without ``.0`` -- so ``1``,
``1.0`` and ``1e0`` all give ``~1`` and ``0.001`` / ``1e-3`` both give ``~0.001``. A path
depends only on its own point (not on the other values of the grid), and a point's job
depends only on :func:`lunarnav.study.sweeps.point_params` (the resolved scenario of that point), so adding a
value to a grid adds only the new points' jobs. Reordering the grid's keys renames every
point.

Apart from :mod:`lunarnav.study.sweeps` (no configuration, scenario or aiding case: only the
column names of :mod:`lunarnav.io.sweep_columns`) so that a sweep summary job reads its point
paths without the sky and the aiding layer (``docs/architecture.md``);
:mod:`lunarnav.study.sweeps` re-exports every name.
"""

import decimal
import math
import numbers
import re

from lunarnav.io.sweep_columns import param_label, param_of_label

__all__ = [
    "METHODS",
    "PARAM_SEP",
    "POINT_REGEX",
    "format_value",
    "parse_value",
    "point_path",
    "parse_point_path",
]

#: Analysis methods of a sweep.
METHODS = ("lincov", "montecarlo", "aiding")
#: Separator of a parameter label and its value in a point path (as Paramspace).
PARAM_SEP = "~"
_LABEL = r"[A-Za-z0-9_]+"
_VALUE = r"[A-Za-z0-9_.+-]+"
_VALUE_RE = re.compile(rf"^{_VALUE}$")
#: Regular expression of a point path (the Snakemake wildcard constraint of ``{point}``).
POINT_REGEX = rf"{_LABEL}{PARAM_SEP}{_VALUE}(?:/{_LABEL}{PARAM_SEP}{_VALUE})*"


# ------------------------------------------------------------------- value formatting
def format_value(value):
    """Canonical text of a grid value, used in point paths.

    Parameters
    ----------
    value : int, float or str
        Numbers (not bool, finite) or names of letters, digits and ``_ . + -``.

    Returns
    -------
    str
        Integers (and integral floats below 1e16) without a decimal point (``1.0`` ->
        ``"1"``); other floats as the shortest decimal that reads back to the same float,
        positional for 1e-12 <= |x| < 1e16 (``1e-05`` -> ``"0.00001"``), else Python's
        ``repr``; names unchanged.

    Raises
    ------
    ValueError
        For bools, non-finite numbers, and names with other characters.
    """
    if isinstance(value, bool):
        raise ValueError(f"must be a number or a name, got {value!r}")
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        x = float(value)
        if not math.isfinite(x):
            raise ValueError(f"must be a finite number, got {value!r}")
        if x.is_integer() and abs(x) < 1e16:
            return str(int(x))
        text = repr(x)
        if "e" in text and 1e-12 <= abs(x) < 1e16:
            text = format(decimal.Decimal(text), "f")
        return text
    if isinstance(value, str):
        if not _VALUE_RE.match(value):
            raise ValueError(f"must be a name of letters, digits, '_', '.', '+' or '-', got {value!r}")
        return value
    raise ValueError(f"must be a number or a name, got {value!r}")


def parse_value(text):
    """Best-effort inverse of :func:`format_value`: int, then float, else the string."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        x = float(text)
    except ValueError:
        return text
    return x if math.isfinite(x) else text


def point_path(point):
    """Path of a point: ``label~value`` segments joined by ``/`` in the point's order.

    Parameters
    ----------
    point : Mapping[str, int | float | str]
        ``{PARAM: value}`` (PARAM as in the grid, e.g. ``imu.accel_bias_mg``).

    Returns
    -------
    str
        e.g. ``"gyro_bias_deg_per_h~0.01/accel_bias_mg~0.06"``.
    """
    if not point:
        raise ValueError("point: must have at least one parameter")
    return "/".join(f"{param_label(p)}{PARAM_SEP}{format_value(v)}" for p, v in point.items())


def parse_point_path(path):
    """Split a point path into ``{PARAM: text}`` (PARAM with ``imu.`` restored).

    Raises
    ------
    ValueError
        If the path does not match :data:`POINT_REGEX` or repeats a parameter.
    """
    if not isinstance(path, str) or not re.fullmatch(POINT_REGEX, path):
        raise ValueError(f"point: must be 'label~value' segments joined by '/', got {path!r}")
    out = {}
    for seg in path.split("/"):
        label, text = seg.split(PARAM_SEP, 1)
        param = param_of_label(label)
        if param in out:
            raise ValueError(f"point: parameter {label!r} repeated in {path!r}")
        out[param] = text
    return out

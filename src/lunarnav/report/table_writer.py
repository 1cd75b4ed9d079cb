"""The one writer of the project's tables: CSV (full precision) and GitHub-flavoured Markdown.

Every table of the workflow (the scenario summary, the maxima, the error budget, the sites
table, the aiding summary and its sensitivity table, the Earth's elevation over a month) is
written by :func:`write_table`: the CSV with ``pandas.DataFrame.to_csv`` at the table's
own precision, the Markdown (a rendering for people: numbers rounded by
:func:`format_number`) from :func:`to_markdown` or from the table's own text, each file
atomically (:func:`lunarnav.io.atomic.atomic_path`: a reader never sees half a file).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from lunarnav.io.atomic import atomic_path

__all__ = ["CSV_FLOAT_FORMAT", "format_number", "to_markdown", "write_table"]

#: Default CSV number format: 9 significant digits (a table's values are rounded there,
#: never in the arrays they come from; tables that must round-trip a float64 pass "%.17g").
CSV_FLOAT_FORMAT = "%.9g"


def format_number(x, digits=3):
    """A table cell: ``digits`` decimals, scientific notation for very small or large numbers.

    Parameters
    ----------
    x : str, int, float or None
        Strings are returned as they are; None and non-finite floats become ``"-"``.
    digits : int

    Returns
    -------
    str
    """
    if isinstance(x, str):
        return x
    if x is None or (isinstance(x, (float, np.floating)) and not np.isfinite(x)):
        return "-"
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    ax = abs(x)
    if ax != 0 and (ax < 10 ** -(digits - 1) or ax >= 1e5):
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}f}"


def to_markdown(df, columns=None, headers=None, formats=None):
    """A GitHub-flavoured Markdown table of (some columns of) a DataFrame.

    Parameters
    ----------
    df : pandas.DataFrame
    columns : sequence of str or None
        Columns in order (default all).
    headers : sequence of str or None
        Header cells (default the column names).
    formats : Mapping[str, callable] or None
        Column -> function of a cell value returning its text; other columns use
        :func:`format_number` (3 decimals). Numeric columns are right-aligned.

    Returns
    -------
    str
    """
    columns = list(df.columns) if columns is None else list(columns)
    headers = columns if headers is None else list(headers)
    formats = dict(formats or {})
    lines = [
        "| " + " | ".join(headers) + " |",
        "|" + "|".join("---:" if pd.api.types.is_numeric_dtype(df[c]) else "---" for c in columns) + "|",
    ]
    for _, row in df.iterrows():
        lines.append("| " + " | ".join(formats.get(c, format_number)(row[c]) for c in columns) + " |")
    return "\n".join(lines)


def write_table(df, csv_path, md_path=None, markdown=None, float_format=CSV_FLOAT_FORMAT):
    """Write a table as CSV and, optionally, as Markdown; each file atomically.

    Parameters
    ----------
    df : pandas.DataFrame
    csv_path : str or Path
        The CSV (no index column; numbers with ``float_format``).
    md_path : str, Path or None
        The Markdown file, if wanted.
    markdown : str, callable or None
        Its text, or a function of ``df`` returning it; default :func:`to_markdown` of all
        columns. A final newline is added if missing.
    float_format : str or None
        ``printf`` format of the CSV's floats (None: pandas' full ``repr``).
    """
    text = None
    if md_path is not None:  # the text first: a failing rendering leaves no file behind
        text = markdown(df) if callable(markdown) else (to_markdown(df) if markdown is None else markdown)
    with atomic_path(csv_path) as tmp:
        df.to_csv(tmp, index=False, float_format=float_format)
    if text is not None:
        with atomic_path(md_path) as tmp:
            tmp.write_text(text if text.endswith("\n") else text + "\n")

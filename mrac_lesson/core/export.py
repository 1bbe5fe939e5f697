"""CSV export in the lesson's common schema (``05_second_order_example``), written atomically.

For ``n = 2`` the header is exactly
``t,x1,x2,xm1,xm2,e1,e2,theta_x1,theta_x2,theta_r,u``; for order ``n`` it is
``t, x1..xn, xm1..xmn, e1..en, theta_x1..theta_xn, theta_r, u``. Numbers are
written with 17 significant digits, enough to reproduce every float64.

The file is written whole or not at all, through
:func:`mrac_lesson.files.atomic_output`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..files import atomic_output
from .validation import as_order

__all__ = ["atomic_output", "csv_columns", "result_table", "write_csv"]


def csv_columns(n: int) -> list[str]:
    """Column names of the common schema for a plant of order ``n``."""
    n = as_order(n)
    idx = range(1, n + 1)
    return (["t"] + [f"x{i}" for i in idx] + [f"xm{i}" for i in idx] + [f"e{i}" for i in idx]
            + [f"theta_x{i}" for i in idx] + ["theta_r", "u"])


def result_table(result) -> np.ndarray:
    """The samples of ``result`` as one array whose columns follow :func:`csv_columns`."""
    return np.column_stack([result.t, result.x, result.xm, result.e, result.theta, result.u])


def write_csv(result, path) -> Path:
    """Write ``result`` to ``path`` and return the path.

    Raises ``OSError`` (with the path in its message) when the file cannot be written;
    the file is replaced only once it is complete (see :func:`atomic_output`),
    so on any failure a previous file at ``path`` is left untouched.
    """
    path = Path(path)
    table = result_table(result)
    header = ",".join(csv_columns(result.n))
    with atomic_output(path, "w") as fh:
        np.savetxt(fh, table, fmt="%.17g", delimiter=",", header=header, comments="")
    return path

"""CSV tables of results (sweeps, branches, stability charts) for spreadsheets and pandas.

One row per point of the result's grid; the grid's coordinates come first, then every variable
defined on the grid, a variable with one more dimension spread over columns ``NAME_0``,
``NAME_1``, ... (or ``NAME_<label>`` when that dimension has string labels). The file starts
with lines beginning with ``#``: the result's provenance attributes, one ``# key: value`` each
(read with ``pandas.read_csv(path, comment="#")``). Floats are written unrounded (repr), NaN as
``nan``, booleans as 0/1. The file is written atomically.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["write_dataset_csv"]


def _cell(value: Any) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else str(v))
    text = str(value)
    return f'"{text}"' if ("," in text or '"' in text) else text


def write_dataset_csv(ds: Any, path: str | os.PathLike, dims: tuple[str, ...]) -> Path:
    """Write the variables of ``ds`` over the grid ``dims`` as one CSV row per grid point.

    Parameters
    ----------
    ds : xarray.Dataset
        The result.
    path : str or path-like
        The ``.csv`` file.
    dims : tuple of str
        The grid's dimensions (rows in C order over them); variables with other dimensions
        than these and at most one more are written, the others skipped.

    Returns
    -------
    Path
    """
    from ..files import atomic_path

    shape = tuple(ds.sizes[d] for d in dims)
    names: list[str] = [d for d in dims if d in ds.coords]
    columns: list[np.ndarray] = []
    if len(dims) == 1:
        grids = [np.asarray(ds[dims[0]].values)] if dims[0] in ds.coords else []
    else:
        grids = [
            g.ravel()
            for g in np.meshgrid(*[np.asarray(ds[d].values) for d in names], indexing="ij")
        ]
    columns.extend(grids)
    for name, var in ds.data_vars.items():
        extra = [d for d in var.dims if d not in dims]
        if not set(dims) <= set(var.dims) or len(extra) > 1:
            continue
        values = var.transpose(*dims, *extra).values
        if not extra:
            names.append(str(name))
            columns.append(np.asarray(values).reshape(-1))
            continue
        labels = ds[extra[0]].values if extra[0] in ds.coords else range(values.shape[-1])
        flat = np.asarray(values).reshape(int(np.prod(shape)), -1)
        for j, label in enumerate(labels):
            names.append(f"{name}_{label}")
            columns.append(flat[:, j])
    lines = [f"# {key}: {' '.join(str(value).split())}" for key, value in ds.attrs.items()]
    lines.append(",".join(names))
    for i in range(int(np.prod(shape))):
        lines.append(",".join(_cell(col[i]) for col in columns))
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
    return path

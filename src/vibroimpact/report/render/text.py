"""Number formatting and the block type shared by the document's sections."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..base import Reproduction

__all__ = ["Block", "fmt", "pairs", "system_table"]

#: A block of the document: ("h1"|"h2"|"h3"|"p"|"list"|"table"|"figure"|"code", ...).
Block = tuple


def fmt(v: Any, digits: int = 4, unit: str = "") -> str:
    """Return a number for the text: ``digits`` significant digits; None -> 'n/a'.

    Examples
    --------
    >>> fmt(0.6355771985, 4), fmt(None), fmt(3, unit="s"), fmt(1 - 2j, 2)
    ('0.6356', 'n/a', '3 s', '1 - 2i')
    """
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (int, np.integer)):
        out = str(int(v))
    elif isinstance(v, (complex, np.complexfloating)):
        re_, im = float(v.real), float(v.imag)
        sign = "+" if im >= 0 else "-"
        out = f"{re_:.{digits}g} {sign} {abs(im):.{digits}g}i"
    elif isinstance(v, (float, np.floating)):
        x = float(v)
        if not math.isfinite(x):
            return "n/a"
        out = f"{x:.{digits}g}"
    else:
        out = str(v)
    return f"{out} {unit}" if unit else out


def pairs(values: Sequence[complex], digits: int = 4) -> str:
    """Return complex multipliers as text, conjugate pairs written once as a ± b i.

    Examples
    --------
    >>> pairs([0.5 + 0.25j, 0.5 - 0.25j, 0.1])
    '0.5 ± 0.25i, 0.1 + 0i'
    """
    vals = [complex(v) for v in values]
    out, used = [], [False] * len(vals)
    for i, a in enumerate(vals):
        if used[i]:
            continue
        used[i] = True
        j = next(
            (
                k
                for k in range(i + 1, len(vals))
                if not used[k] and abs(vals[k] - a.conjugate()) <= 1e-9 * max(1, abs(a))
            ),
            None,
        )
        if j is not None and a.imag != 0:
            used[j] = True
            out.append(f"{a.real:.{digits}g} ± {abs(a.imag):.{digits}g}i")
        else:
            out.append(fmt(a, digits))
    return ", ".join(out)


_UNITS_1DOF = {
    "m": "kg",
    "c1": "Ns/m",
    "k1": "N/m",
    "k2": "N/m",
    "y0": "m",
    "omega": "rad/s",
    "omega_ratio": "",
    "R": "",
    "s": "m",
    "p": "N/m",
    "q": "Ns/m",
    "k": "",
    "mu": "m",
    "c": "1/s",
    "alpha": "rad/s",
    "P0": "m/s^2",
    "S": "1/s^2",
    "Q": "1/s",
    "T": "s",
}
_UNITS_2DOF = {
    "m1": "kg",
    "m2": "kg",
    "c1": "Ns/m",
    "c2": "Ns/m",
    "f": "N",
    "k1": "N/m",
    "k2": "N/m",
    "P0": "N",
    "omega": "rad/s",
    "R": "",
    "s": "m",
    "p": "N/m",
    "q": "Ns/m",
    "p1": "N/m",
    "q1": "Ns/m",
    "k": "",
    "mu": "m",
    "b1": "1/s",
    "b2": "1/s",
    "F1": "m/s^2",
    "F2": "m/s^2",
    "alpha11_sq": "1/s^2",
    "alpha12_sq": "1/s^2",
    "alpha22_sq": "1/s^2",
    "P": "m/s^2",
    "S": "1/s^2",
    "Q": "1/s",
    "S1": "1/s^2",
    "Q1": "1/s",
    "T": "s",
}


def system_table(rep: Reproduction, sysname: str) -> Block:
    """Return the table of a system: its parameters beside the derived coefficients."""
    units = _UNITS_1DOF if sysname == "1dof" else _UNITS_2DOF
    cols: dict[str, list[list[str]]] = {"parameter": [], "coefficient": []}
    params = {
        e.key.split(".")[-1] for e in rep.entries if e.key.startswith(f"{sysname}.parameter.")
    }
    eq = ""
    for e in rep.entries:
        for kind in ("parameter", "coefficient"):
            prefix = f"{sysname}.{kind}."
            if e.key.startswith(prefix):
                name = e.key[len(prefix) :]
                if kind == "coefficient":
                    eq = e.method.split("(")[-1].rstrip(")")
                    if name in params:
                        continue  # R, s, omega: the parameter itself
                cols[kind].append([f"`{name}`", fmt(e.ours, 7), units.get(name, "")])
    n = max(len(c) for c in cols.values())
    rows = []
    for i in range(n):
        left = cols["parameter"][i] if i < len(cols["parameter"]) else ["", "", ""]
        right = cols["coefficient"][i] if i < len(cols["coefficient"]) else ["", "", ""]
        rows.append(left + right)
    header = ["parameter (preset)", "value", "unit", f"coefficient ({eq})", "value", "unit"]
    return ("table", header, rows)

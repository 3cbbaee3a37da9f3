"""Writing the report: the output directory, ``results.json`` and :func:`write_report`.

:func:`write_report` writes, into a fresh sibling directory of ``out`` that is renamed to
``out`` only once complete: ``report.md`` and ``report.html`` (the same blocks; the HTML embeds
the PNGs as data URIs), one PNG per figure, and ``results.json`` (every number of the report
as an entry, the verdicts derived from them, the settings and the timings, under the package's
provenance attributes). An existing ``out`` is replaced only if it is empty or holds an earlier
report.
"""

from __future__ import annotations

import dataclasses
import json
import os
import secrets
import shutil
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ...errors import ParameterError
from ...serialize import dumps, provenance, to_json
from ..base import Reproduction
from ..verdicts import judge
from .document import build_document
from .markup import to_html, to_markdown
from .plots import build_figures

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "results_json", "check_output_dir", "write_report"]

#: The ``format`` attribute of ``results.json``.
FORMAT_NAME = "vibroimpact.reproduction"
#: The version of ``results.json``'s layout.
FORMAT_VERSION = 2
# reports of format version 1 named their format with a hyphen; they may be replaced too
_REPORT_FORMATS = (FORMAT_NAME, "vibroimpact-reproduction")
_DPI = 100


def results_json(rep: Reproduction, files: Sequence[str] = ()) -> dict[str, Any]:
    """Return the machine-readable results: provenance, settings, timings, entries, verdicts.

    Parameters
    ----------
    rep : Reproduction
        The computations.
    files : sequence of str
        The names of the files written beside it.

    Returns
    -------
    dict
        Plain JSON values (NaN and inf as None).
    """
    return to_json(
        {
            **provenance(FORMAT_NAME, FORMAT_VERSION),
            "mode": "quick" if rep.settings.quick else "full",
            "settings": rep.settings.to_json(),
            "timings_s": {k: float(t) for k, t in rep.timings.items()},
            "files": list(files),
            "entries": [e.to_json() for e in rep.entries],
            "verdicts": list(judge(rep.entries)),
        }
    )


def check_output_dir(out: str | os.PathLike) -> Path:
    """Return ``out`` as a Path if a report may be written there.

    A report may be written into a new or empty directory, or one that holds an earlier
    report (its ``results.json`` names the report's format).

    Raises
    ------
    ParameterError
        ``out`` exists and is a file, or a directory that holds something else.
    """
    out = Path(out)
    if out.exists() or out.is_symlink():
        if not out.is_dir() or out.is_symlink():
            raise ParameterError("out", str(out), "exists and is not a directory")
        if list(out.iterdir()):
            marker = out / "results.json"
            ok = False
            if marker.is_file():
                try:
                    fmt = json.loads(marker.read_text(encoding="utf-8")).get("format")
                    ok = fmt in _REPORT_FORMATS
                except (OSError, ValueError, AttributeError):
                    ok = False
            if not ok:
                raise ParameterError(
                    "out",
                    str(out),
                    "exists and is not a vibroimpact report (it would be replaced); "
                    "choose a new or empty directory",
                )
    return out


def _new_sibling_dir(out: Path, tag: str) -> Path:
    parent = out.absolute().parent
    for _ in range(100):
        p = parent / f".{out.name}.{secrets.token_hex(4)}.{tag}"
        try:
            os.mkdir(p, 0o777)  # the umask applies, as for a directory made by mkdir
        except FileExistsError:
            continue
        return p
    raise FileExistsError(f"could not create a temporary directory next to {out}")


def _write_files(
    rep: Reproduction, tmp: Path, t0: float, progress: Callable[[str], Any] | None
) -> list[str]:
    from ...files import atomic_path
    from ...plot import save_figure

    figs = build_figures(rep)
    images: dict[str, bytes] = {}
    for i, (name, fig) in enumerate(figs.items()):
        if progress is not None:
            progress(f"figure {i + 1}/{len(figs)}: {name}")
        save_figure(fig, tmp / name, dpi=_DPI)
        images[name] = (tmp / name).read_bytes()
    if progress is not None:
        progress("report.md, report.html, results.json")
    timings = dict(rep.timings)
    timings["writing the report"] = time.perf_counter() - t0
    rep_t = dataclasses.replace(rep, timings=timings)
    blocks = build_document(rep_t)
    with atomic_path(tmp / "report.md") as p:
        p.write_text(to_markdown(blocks), encoding="utf-8")
    with atomic_path(tmp / "report.html") as p:
        p.write_text(to_html(blocks, images), encoding="utf-8")
    files = ["report.html", "report.md", "results.json", *figs]
    with atomic_path(tmp / "results.json") as p:
        p.write_text(dumps(results_json(rep_t, files), indent=1), encoding="utf-8")
    return files


def write_report(
    rep: Reproduction,
    out: str | os.PathLike,
    progress: Callable[[str], Any] | None = None,
) -> dict[str, Path]:
    """Write the report into ``out`` (replacing an earlier report there).

    The files are written into a fresh sibling directory which is renamed to ``out`` at the
    end, so ``out`` is either absent, the old report or the complete new one.

    Parameters
    ----------
    rep : Reproduction
        The computations (:func:`~vibroimpact.report.reproduce`).
    out : path
        The output directory.
    progress : callable(str), optional
        Called with a line per step.

    Returns
    -------
    dict of str to Path
        The files written, by name.
    """
    t0 = time.perf_counter()
    out = check_output_dir(out)
    out.absolute().parent.mkdir(parents=True, exist_ok=True)
    tmp = _new_sibling_dir(out, "tmp")
    try:
        files = _write_files(rep, tmp, t0, progress)
        old = None
        if out.exists():
            old = _new_sibling_dir(out, "old")
            os.rmdir(old)
            os.rename(out, old)
        os.rename(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {name: out / name for name in files}

"""``vibroimpact reproduce``: the paper's results recomputed and written as a report.

``vibroimpact reproduce [--out DIR] [--quick] [--workers N]`` writes report.html, report.md,
the figures as PNG and results.json into ``DIR``; progress goes to stderr.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from .common import Command

__all__ = ["COMMAND"]


def configure(p: argparse.ArgumentParser) -> None:
    """Add the options of ``vibroimpact reproduce`` to ``p``."""
    p.add_argument(
        "--out",
        metavar="DIR",
        default="vibroimpact-report",
        help="output directory (default ./vibroimpact-report); an existing one is replaced "
        "only if it is empty or holds an earlier report",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="a coarser stability chart and bifurcation sweep (for tests; ~20 s)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="worker processes for the bifurcation sweep (default: all cores)",
    )


class _Progress:
    """Writes the report's progress events to stderr: one line per section, details below."""

    def __init__(self) -> None:
        self.tty = sys.stderr.isatty()
        self.t0 = time.perf_counter()
        self.section = 0
        self.partial = False
        self.detail = ""

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def end_partial(self) -> None:
        if self.partial:
            sys.stderr.write("\n")
            self.partial = False

    def __call__(self, ev: Any) -> None:
        if ev.section != self.section:
            self.end_partial()
            self.section = ev.section
            note = " (the first run compiles the engine once)" if ev.section == 1 else ""
            sys.stderr.write(
                f"[{ev.section}/{ev.n_sections}] {ev.title} ...{note}  [{self.elapsed():.1f} s]\n"
            )
        if not ev.detail:
            return
        count = f" {ev.done}/{ev.total}" if ev.done is not None and ev.total else ""
        if self.tty:
            sys.stderr.write(f"\r      {ev.detail}{count}\033[K")
            self.partial = True
        elif ev.detail != self.detail:
            sys.stderr.write(f"      {ev.detail}\n")
        self.detail = ev.detail
        sys.stderr.flush()


def run(args: argparse.Namespace) -> int:
    """Run ``vibroimpact reproduce``; return 0."""
    from ..errors import check_int
    from ..report import ReportSettings, check_output_dir, reproduce, write_report

    out = check_output_dir(args.out)
    workers = None if args.workers is None else check_int("workers", args.workers, ge=1)
    settings = (
        ReportSettings.quick_settings(workers) if args.quick else ReportSettings.full(workers)
    )
    progress = _Progress()
    rep = reproduce(settings, progress=progress)
    progress.end_partial()
    sys.stderr.write(f"[write] report into {out}/ ...  [{progress.elapsed():.1f} s]\n")
    paths = write_report(rep, out, progress=lambda msg: sys.stderr.write(f"      {msg}\n"))
    sys.stderr.write(f"done in {progress.elapsed():.1f} s\n")
    print(f"wrote {out}/: " + ", ".join(sorted(p.name for p in paths.values())))
    return 0


COMMAND = Command(
    "reproduce",
    "recompute the paper's results and write a report (html, md, png, json)",
    configure,
    run,
)

"""The report's writer under the name the command line imports it by.

The report lives in :mod:`vibroimpact.report`; this module re-exports its writing functions.
"""

from .report import (
    FILES,
    FORMAT_NAME,
    FORMAT_VERSION,
    build_document,
    build_figures,
    check_output_dir,
    results_json,
    to_html,
    to_markdown,
    write_report,
)

__all__ = [
    "FILES",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "build_document",
    "build_figures",
    "check_output_dir",
    "results_json",
    "to_html",
    "to_markdown",
    "write_report",
]

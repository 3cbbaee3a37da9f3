"""Rendering the reproduction: figures (PNG), Markdown, HTML and ``results.json``.

One module per section of the document (``summary``, ``systems``, ``figures``,
``stability``, ``corrections``, ``design``, ``bifurcation``), composed by
:func:`build_document`; :mod:`.plots` draws the figures, :mod:`.markup` renders the blocks and
:mod:`.output` writes the files.
"""

from .document import build_document
from .markup import to_html, to_markdown
from .output import FORMAT_NAME, FORMAT_VERSION, check_output_dir, results_json, write_report
from .plots import FILES, build_figures
from .text import Block, fmt

__all__ = [
    "Block",
    "FILES",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "build_document",
    "build_figures",
    "check_output_dir",
    "fmt",
    "results_json",
    "to_html",
    "to_markdown",
    "write_report",
]

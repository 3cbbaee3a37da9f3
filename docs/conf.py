"""Sphinx configuration: the user guide (Markdown, via myst-parser) and the API reference.

The API reference is generated from the docstrings: at every build one page per public module of
the package is written into ``docs/api/`` (not kept in git), so a module added, moved or renamed
appears without editing anything here. A module is public when no part of its dotted name starts
with an underscore. Build with warnings as errors, as ``tests/unit/test_docs.py`` does::

    python -m sphinx -W --keep-going -b html docs build/docs

Nothing is fetched from the network (no intersphinx).
"""

from __future__ import annotations

import importlib
import pkgutil
import re
import sys
import types
import typing
from pathlib import Path

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "src"
if SRC.is_dir():
    sys.path.insert(0, str(SRC))

import vibroimpact  # noqa: E402

project = "vibroimpact"
author = "vibroimpact developers"
copyright = "vibroimpact developers"
release = vibroimpact.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "scripts", "Thumbs.db", ".DS_Store"]
templates_path: list[str] = []

# The pages' cross-links are relative Markdown links; headings get anchors for them.
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

autosummary_generate = False
autodoc_default_options = {"members": True, "show-inheritance": True, "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"
autodoc_mock_imports: list[str] = []
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
numpydoc_xref_param_type = False

html_theme = "alabaster"
html_static_path: list[str] = []
html_theme_options = {"nosidebar": False}


def public_modules(package: str = "vibroimpact") -> list[str]:
    """List the package and its public submodules, sorted.

    Parameters
    ----------
    package : str
        The top-level package name.

    Returns
    -------
    list of str
        Dotted module names; a name with a part starting with an underscore is private and left
        out.
    """
    root = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(root.__path__, prefix=package + "."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        names.append(info.name)
    return sorted(names)


def _module_page(name: str) -> str:
    module = importlib.import_module(name)
    title = f"``{name}``"
    lines = [title, "=" * len(title), "", f".. automodule:: {name}", ""]
    exported = [n for n in getattr(module, "__all__", []) if not n.startswith("_")]
    foreign = [
        n
        for n in exported
        if getattr(getattr(module, n, None), "__module__", name) not in (name, None)
    ]
    if hasattr(module, "__path__") and foreign:
        # A package re-exports names defined in its modules: list them here, document them there.
        lines += [
            ".. rubric:: Public names",
            "",
            ".. autosummary::",
            "   :nosignatures:",
            "",
        ]
        lines += [f"   {n}" for n in foreign]
        lines.append("")
    return "\n".join(lines)


def write_api_pages(app: object | None = None) -> None:
    """Write ``docs/api/*.rst``, one page per public module, and their index.

    Parameters
    ----------
    app : sphinx.application.Sphinx, optional
        Passed by the ``builder-inited`` event; unused.
    """
    out = HERE / "api"
    out.mkdir(exist_ok=True)
    names = public_modules()
    pages = {f"{n}.rst": _module_page(n) for n in names}
    heading = "API reference"
    pages["index.rst"] = "\n".join(
        [
            heading,
            "=" * len(heading),
            "",
            "Generated from the docstrings, one page per public module.",
            "",
            ".. toctree::",
            "   :maxdepth: 1",
            "",
            *[f"   {n}" for n in names],
            "",
        ]
    )
    for stale in out.glob("*.rst"):
        if stale.name not in pages:
            stale.unlink()
    for fname, text in pages.items():
        path = out / fname
        if not path.exists() or path.read_text() != text:
            path.write_text(text)


_LITERAL = re.compile(r"(``.*?``|`[^`]*`_?)")


def escape_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """Read ``|x|`` in docstrings as an absolute value, not a reST substitution.

    The docstrings are written as plain text, where ``|x(t) - x(t - T)|`` is a modulus; reST
    would take it for an undefined substitution. Bars outside inline literals, doctest blocks,
    literal blocks and grid tables are escaped before numpydoc parses the docstring.

    Parameters
    ----------
    app, what, name, obj, options
        As passed by autodoc's ``autodoc-process-docstring`` event; unused.
    lines : list of str
        The docstring's lines, changed in place.
    """
    literal_indent: int | None = None
    in_doctest = False
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if literal_indent is not None:
            if stripped and indent <= literal_indent:
                literal_indent = None
            else:
                continue
        if stripped.startswith(">>>"):
            in_doctest = True
        elif not stripped:
            in_doctest = False
        if in_doctest or stripped.startswith(("+-", "+=")):
            continue
        parts = _LITERAL.split(line)
        parts[::2] = [part.replace("|", "\\|") for part in parts[::2]]
        lines[i] = "".join(parts)
        if line.rstrip().endswith("::"):
            literal_indent = indent


def skip_type_aliases(app, what, name, obj, skip, options) -> bool | None:
    """Leave out module-level type aliases such as ``tuple[np.ndarray, ...]``.

    autodoc takes a parametrised generic for a class and fails on its signature.

    Parameters
    ----------
    app, what, name, options
        As passed by autodoc's ``autodoc-skip-member`` event; unused.
    obj : object
        The member.
    skip : bool
        autodoc's own decision.

    Returns
    -------
    bool or None
        True to skip a type alias, else None (autodoc decides).
    """
    if isinstance(obj, types.GenericAlias | typing._GenericAlias):  # type: ignore[attr-defined]
        return True
    return None


def setup(app):  # noqa: D103 - Sphinx's extension hook
    app.connect("builder-inited", write_api_pages)
    app.connect("autodoc-process-docstring", escape_bars, priority=400)
    app.connect("autodoc-skip-member", skip_type_aliases)
    return {"parallel_read_safe": True}

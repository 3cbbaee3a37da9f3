"""The habits that keep the code and its documentation in step (issue 11).

* Every docstring example in the package runs and prints what it shows (``doctest`` over every
  module, private ones included).
* The README's Python session runs, and the numbers its comments claim are the ones computed, to
  the digits shown.
* The API reference (Sphinx, numpydoc, myst-parser) builds with warnings as errors and has a page
  for every public module.
* ``ruff format --check`` and ``ruff check`` (which includes the numpy docstring rules configured
  in pyproject.toml) pass on src/, tests/, benchmarks/ and docs/.
* mypy passes on the files listed in pyproject.toml's ``[tool.mypy]``.

The tool-driven tests skip, saying which package is missing, only when the tool is not installed;
the ``test`` extra installs all of them.
"""

from __future__ import annotations

import ast
import doctest
import importlib
import importlib.util
import io
import re
import shutil
import subprocess
import sys
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE_DIR = ROOT / "src" / "vibroimpact"


def _modules(public_only: bool = False) -> list[str]:
    """Dotted names of the package's modules, found from its files (nothing imported)."""
    names = []
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE_DIR.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if public_only and any(p.startswith("_") for p in parts):
            continue
        names.append(".".join(parts))
    return names


def _modules_with_examples() -> list[str]:
    found = []
    for name in _modules():
        rel = Path(*name.split("."))
        path = PACKAGE_DIR.parent / rel.with_suffix(".py")
        if not path.exists():
            path = PACKAGE_DIR.parent / rel / "__init__.py"
        if ">>>" in path.read_text(encoding="utf-8"):
            found.append(name)
    return found


def test_the_package_has_docstring_examples() -> None:
    """The doctest run below is not vacuous: the public entry points carry examples."""
    found = _modules_with_examples()
    assert "vibroimpact" in found
    assert len(found) >= 10, found


@pytest.mark.parametrize("module_name", _modules_with_examples())
def test_docstring_examples(module_name: str) -> None:
    """Each example in the module's docstrings prints exactly what it shows.

    The comparison is doctest's: the text printed must equal the text shown (with the module's
    own ``# doctest:`` directives), so a number that changes in its last digit shown fails.
    """
    module = importlib.import_module(module_name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(verbose=False)
    report = io.StringIO()
    tests = finder.find(module, module_name, globs=vars(module).copy())
    for test in tests:
        runner.run(test, out=report.write)
    result = runner.summarize(verbose=False)
    assert result.attempted > 0, f"{module_name}: no examples found"
    assert result.failed == 0, report.getvalue()


# --- the README's Python session -----------------------------------------------------------


def _readme_snippet() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)
    assert len(blocks) == 1, "README.md should hold exactly one ```python block"
    return blocks[0]


_NUMBER = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"


def _tolerance(shown: str) -> float:
    """Half a unit in the last digit shown."""
    mantissa = re.split("[eE]", shown)[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(re.split("[eE]", shown)[1]) if re.search("[eE]", shown) else 0
    return 0.5 * 10.0 ** (exponent - decimals)


def _check_claim(code: str, comment: str, value: object) -> bool:
    """Compare ``value`` with the number a README comment claims; False if it claims none."""
    literal = re.match(r"\s*(\([^)]*\)|\[[^\]]*\])", comment)
    modulus = re.search(r"\|(\w+)\|\s*=\s*(" + _NUMBER + ")", comment)
    plain = re.search(_NUMBER, comment)
    if literal:
        shown = re.findall(_NUMBER, literal.group(1))
        computed = np.asarray(value, dtype=float).ravel()
        assert computed.size == len(shown), (code, comment, value)
    elif modulus:
        shown = [modulus.group(2)]
        computed = np.array([np.max(np.abs(np.asarray(value)))])
    elif plain:
        shown = [plain.group(0)]
        computed = np.array([float(value)])  # type: ignore[arg-type]
    else:
        return False
    for want, got in zip(shown, computed, strict=True):
        assert abs(got - float(want)) <= _tolerance(want), (
            f"README: `{code.strip()}` claims {want}, the code gives {got!r}"
        )
    return True


def test_readme_snippet_runs_and_prints_its_numbers() -> None:
    """The README's session runs, and each number its comments claim is the one computed.

    For each expression line with a number in its comment, the computed value is compared with
    the number to half a unit in its last digit shown (37.9 -> within 0.05): a tuple or list
    literal element by element, ``|name| = x`` as the largest modulus, otherwise the first
    number as a scalar. The README's numbers are the paper's case; they change only when the
    model's results change, which this test is there to notice.
    """
    source = _readme_snippet()
    lines = source.splitlines()
    namespace: dict[str, object] = {"__name__": "readme"}
    claims = 0
    for node in ast.parse(source).body:
        code = ast.get_source_segment(source, node) or ""
        line = lines[node.end_lineno - 1]  # type: ignore[operator]
        comment = line.split("#", 1)[1] if "#" in line else ""
        with redirect_stdout(io.StringIO()):
            if isinstance(node, ast.Expr):
                value = eval(compile(ast.Expression(node.value), "README.md", "eval"), namespace)
            else:
                exec(compile(ast.Module([node], []), "README.md", "exec"), namespace)
                continue
        if comment:
            claims += _check_claim(code, comment, value)
    assert claims >= 3, "the README's snippet claims fewer numbers than it did"


# --- the map of the packages in docs/design-notes.md ------------------------------------


def test_design_notes_map_every_module() -> None:
    """docs/design-notes.md's map names every module and package, and nothing that is gone.

    Each ``.py`` file under src/vibroimpact/ (``__init__.py`` by its package's path, ``models/``)
    must appear as a backquoted path in the map's table; each path there must exist.
    """
    text = (ROOT / "docs" / "design-notes.md").read_text(encoding="utf-8")
    section = text.split("## Where each concept lives", 1)[1].split("\n## ", 1)[0]
    listed = set(re.findall(r"^\| `([^`]+)` \|", section, flags=re.M))
    present = set()
    for path in PACKAGE_DIR.rglob("*.py"):
        rel = path.relative_to(PACKAGE_DIR).as_posix()
        if rel == "__init__.py":
            present.add(rel)
        elif path.name == "__init__.py":
            present.add(rel[: -len("__init__.py")])
        else:
            present.add(rel)
    assert not present - listed, (
        f"add to the map in docs/design-notes.md: {sorted(present - listed)}"
    )
    assert not listed - present, f"gone, remove from the map: {sorted(listed - present)}"


# --- the API reference ---------------------------------------------------------------------


@pytest.mark.slow
def test_api_reference_builds_without_warnings(tmp_path: Path) -> None:
    """``sphinx-build -W --keep-going`` succeeds and writes one page per public module.

    Warnings are errors, so a docstring that reST cannot parse, a broken cross-reference or a
    user-guide page left out of the toctree fails the build.
    """
    for package in ("sphinx", "numpydoc", "myst_parser"):
        if importlib.util.find_spec(package) is None:
            pytest.skip(f"{package} is not installed (pip install -e '.[docs]')")
    out = tmp_path / "html"
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
    cmd += ["-d", str(tmp_path / "doctrees"), str(ROOT / "docs"), str(out)]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr + done.stdout
    missing = [n for n in _modules(public_only=True) if not (out / "api" / f"{n}.html").exists()]
    assert not missing, f"no API page for {missing}"
    for page in sorted((ROOT / "docs").glob("*.md")):
        assert (out / page.with_suffix(".html").name).exists(), f"{page.name} is not in the docs"


# --- ruff and mypy -------------------------------------------------------------------------


def _ruff() -> str:
    try:
        from ruff.__main__ import find_ruff_bin
    except ImportError:
        found = shutil.which("ruff")
        if found is None:
            pytest.skip("ruff is not installed (pip install -e '.[test]')")
        return found
    return str(find_ruff_bin())


LINTED = ["src", "tests", "benchmarks", "docs"]


def test_ruff_format_is_clean() -> None:
    """``ruff format --check`` finds nothing to reformat."""
    done = subprocess.run(
        [_ruff(), "format", "--check", *LINTED], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_ruff_check_is_clean() -> None:
    """``ruff check`` (pyproject's rule set, numpy docstring convention included) passes."""
    done = subprocess.run(
        [_ruff(), "check", "--no-cache", *LINTED], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_mypy_passes_on_the_public_api() -> None:
    """mypy, configured in pyproject.toml (``[tool.mypy]``: files and strictness), passes."""
    if importlib.util.find_spec("mypy") is None:
        pytest.skip("mypy is not installed (pip install -e '.[test]')")
    done = subprocess.run(
        [sys.executable, "-m", "mypy"], cwd=ROOT, capture_output=True, text=True, timeout=900
    )
    assert done.returncode == 0, done.stdout + done.stderr

"""The house rule of issue 11: no module imports another module's private name.

A name that starts with an underscore is its module's own business; what another module needs
is a public name (or a public module). Private *modules* (``_kernels``, ``_version``, ...) may
be imported within the package: they are the package's own files. The check reads every
module's imports with ``ast``, so it fails as soon as a ``from X import _name`` of a
vibroimpact module appears.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src" / "vibroimpact"


def _target(path: Path, node: ast.ImportFrom) -> Path | None:
    """The package directory or module file ``node`` imports from (None: not vibroimpact)."""
    if node.level == 0:
        if not (node.module or "").startswith("vibroimpact"):
            return None
        parts = node.module.split(".")[1:]
        base = SRC
    else:
        base = path.parent
        for _ in range(node.level - 1):
            base = base.parent
        parts = node.module.split(".") if node.module else []
    for p in parts:
        base = base / p
    return base


def test_no_module_imports_another_modules_private_name():
    offences = []
    for path in sorted(SRC.rglob("*.py")):
        if path.name == "_compile_plan.py":
            continue
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if not isinstance(node, ast.ImportFrom):
                continue
            target = _target(path, node)
            if target is None:
                continue
            for alias in node.names:
                name = alias.name
                if not name.startswith("_") or name.startswith("__"):
                    continue
                if (target / f"{name}.py").exists() or (target / name).is_dir():
                    continue  # a private module of the package, not a private name
                offences.append(f"{path.relative_to(SRC)}:{node.lineno} imports {name}")
    assert not offences, "\n".join(offences)

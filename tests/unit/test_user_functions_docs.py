"""The section "Python functions" of docs/user-models.md against the code and its example file.

The page quotes examples/python_functions.py in full and shows error lines; each is checked
here against what the package does, so the section cannot drift from it.
"""

from __future__ import annotations

import re
import runpy
from pathlib import Path

import numpy as np
import pytest

from vibroimpact.models.functions import FunctionModelError, cos, log
from vibroimpact.models.general import GeneralModel, load_general_model

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "user-models.md"
EXAMPLE = ROOT / "examples" / "python_functions.py"
PARAMETERS = {"c": 0.1, "k": 1.0, "b": 0.5, "F": 0.4, "w": 1.2,
              "u": -0.1, "q": -0.05, "td": 0.4, "s": 0.5, "R": 0.8}  # fmt: skip


def _section() -> str:
    text = PAGE.read_text(encoding="utf-8")
    return text.split("## Python functions", 1)[1].split("\n## ", 1)[0]


def test_the_section_quotes_the_example_file_exactly():
    found = re.findall(r"<!-- file: (\S+) -->\n```py\n(.*?)^```", _section(), flags=re.S | re.M)
    assert [path for path, _ in found] == ["examples/python_functions.py"]
    assert found[0][1] == EXAMPLE.read_text(encoding="utf-8")


def test_the_example_runs_and_its_traced_model_is_the_toml_model(capsys):
    """The example's traced model gives the TOML example's impacts, and its compiled variant
    runs compiled.

    The traced expressions are the TOML model's sympy trees up to the names of the delayed
    slots; those names set sympy's order of the terms of a sum, so the generated code may add
    the same terms in another order: the impacts agree to rounding (measured 3.6e-15 s over
    the 12 impacts of 60 s). 1e-12 s leaves a factor 300; a wrong term moves them by 1e-4 s.
    """
    import vibroimpact as vi

    ns = runpy.run_path(str(EXAMPLE), run_name="__main__")
    out = capsys.readouterr().out
    assert out.startswith("v' = ") and "engine: compiled" in out
    toml = load_general_model(ROOT / "examples" / "duffing_impact_delay.toml")
    want = vi.simulate(toml, 60.0)
    assert len(want.impacts) > 5
    assert len(ns["traj"].impacts) == len(want.impacts)
    np.testing.assert_allclose(ns["traj"].impacts.t, want.impacts.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ns["traj"].impacts.v_minus, want.impacts.v_minus, atol=1e-12)
    assert ns["dead_band"].status.ok and ns["dead_band"].info["engine"] == "compiled"
    with pytest.raises(FunctionModelError, match="no file can store"):
        ns["compiled"].definition()


def wrong_key(t, y, yd, p):
    return {"x": y.v, "w": -p.k * y.x}


def unknown_parameter(t, y, yd, p):
    return (y.v, -p.m * y.x)


def duffing_two(t, y):
    return (y[1], -y[0])


def not_finite(t, y, yd, p):
    return (y.v, log(y.x))


def branches(t, y, yd, p):
    if y.x > 0:
        return (y.v, -p.k * y.x)
    return (y.v, cos(t))


_CASES = [wrong_key, unknown_parameter, duffing_two, not_finite, branches]


@pytest.mark.parametrize("fn", _CASES, ids=lambda f: f.__name__)
def test_the_error_lines_the_section_shows_are_the_ones_raised(fn):
    """Each line shown (the function named 'duffing') is the message raised."""
    fn.__qualname__ = "duffing"
    with pytest.raises(FunctionModelError) as info:
        GeneralModel.from_functions(fn, states=["x", "v"], parameters=PARAMETERS)
    message = str(info.value)
    shown = [ln.strip() for ln in _section().splitlines() if ln.strip().startswith("rhs function")]
    assert any(
        message == s or (s.endswith("...") and _matches_with_ellipses(message, s)) for s in shown
    ), f"the section does not show {message!r}"


def _matches_with_ellipses(message: str, shown: str) -> bool:
    pattern = ".*".join(re.escape(part) for part in shown.split("..."))
    return re.fullmatch(pattern, message) is not None

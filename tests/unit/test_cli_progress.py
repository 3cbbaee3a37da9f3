"""What the command line shows on a terminal: the compile notice and progress bars, never on
a pipe (captured output is exactly the result)."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys

import pytest

import vibroimpact as vi
from vibroimpact.cli import main, progress


class Terminal(io.StringIO):
    """A stderr that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def test_kernels_cached_asks_numbas_cache(tmp_path):
    """After a compiled run the kernels are in numba's cache; with an empty NUMBA_CACHE_DIR
    (a fresh user) they are not, and the check says so without compiling anything."""
    tr = vi.simulate(vi.preset("paper-1dof"), 1.0, engine="compiled")
    assert tr.info["engine"] == "compiled"
    assert progress.kernels_cached() is True
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    code = "from vibroimpact.cli.progress import kernels_cached; print(kernels_cached())"
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.stdout.strip() == "False", done.stderr
    assert not any(tmp_path.rglob("*.nbc"))  # nothing was compiled to find out


def test_compile_notice_on_a_terminal_only(monkeypatch, capsys):
    """One line before the first compile and one after, on a terminal; none on a pipe, none
    when the cache holds the kernels, none for the Python engine."""
    monkeypatch.setattr(progress, "kernels_cached", lambda general=False: False)
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    with progress.compile_notice("auto"):
        term.write("body\n")
    lines = term.getvalue().splitlines()
    assert len(lines) == 3 and "compiling the engine" in lines[0] and lines[1] == "body"
    assert "compiled and cached" in lines[2]
    for engine, cached in (("python", False), ("auto", True)):
        monkeypatch.setattr(progress, "kernels_cached", lambda general=False, c=cached: c)
        term = Terminal()
        monkeypatch.setattr(sys, "stderr", term)
        with progress.compile_notice(engine):
            pass
        assert term.getvalue() == ""
    monkeypatch.undo()
    monkeypatch.setattr(progress, "kernels_cached", lambda general=False: False)
    with progress.compile_notice("auto"):
        pass
    assert capsys.readouterr().err == ""  # captured stderr is no terminal


@pytest.mark.slow  # the optimum search: ~2000 rate evaluations
def test_design_draws_a_bar_on_a_terminal_and_keeps_stdout_clean(monkeypatch, capsys):
    """On a terminal the design's chart shows a tqdm bar on stderr that reaches the number of
    grid points; stdout is still exactly one JSON object."""
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    rc = main(
        ["design", "--preset", "paper-1dof", "--p-range=0:0.5:2", "--q-range=-0.02:0:3",
         "--no-extend", "--no-settling", "--json"]
    )  # fmt: skip
    assert rc == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and json.loads(out)["grid"]["p"] == [0.0, 0.5, 2]
    text = term.getvalue()
    assert "stability chart" in text and "6/6" in text


def test_working_counter_appears_only_after_the_delay(monkeypatch):
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    with progress.working("quick", after=5.0):
        pass
    assert term.getvalue() == ""
    import time

    with progress.working("slow", after=0.05):
        time.sleep(0.8)
    assert "slow" in term.getvalue()


def test_sweep_bar_on_a_terminal(monkeypatch, capsys):
    """The sweep's bar is the command line's (the library only calls back): it counts to the
    number of points on a terminal stderr, and stdout stays one JSON object."""
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    rc = main(
        ["sweep", "--preset", "paper-1dof", "--param", "omega_ratio=0.9:1.0:3",
         "--transient-periods", "5", "--keep", "2", "--workers", "1", "--json"]
    )  # fmt: skip
    assert rc == 0
    assert json.loads(capsys.readouterr().out)["points"] == 3
    assert "sweep" in term.getvalue() and "3/3" in term.getvalue()

"""The command line as a package: every subcommand is listed, however the CLI is started."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from vibroimpact.cli import COMMANDS

#: Every subcommand the package documents (README, docs/cli.md); the list is written out here
#: so that a command dropped from COMMANDS fails this test.
EXPECTED = ("simulate", "orbit", "design", "continue", "sweep", "reproduce")


def _env() -> dict[str, str]:
    src = str(Path(__file__).resolve().parents[2] / "src")
    return dict(os.environ, PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""))


def test_commands_are_the_documented_ones():
    assert tuple(c.name for c in COMMANDS) == EXPECTED


@pytest.mark.parametrize("module", ["vibroimpact", "vibroimpact.cli"])
def test_help_lists_every_command(module, tmp_path):
    """``python -m vibroimpact --help`` and ``python -m vibroimpact.cli --help``: all six."""
    res = subprocess.run(
        [sys.executable, "-m", module, "--help"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env=_env(),
    )
    assert res.returncode == 0, res.stderr
    listed = [
        line.split()[0]
        for line in res.stdout.split("positional arguments:")[1].split("options:")[0].splitlines()
        if line.startswith("    ") and line.split() and not line.startswith("      ")
    ]
    assert tuple(listed) == EXPECTED, res.stdout

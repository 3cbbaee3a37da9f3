"""The report's output directory: never replaces anything but an earlier report.

Runs in the gate (no reproduction is computed: the command refuses the directory first).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import vibroimpact as vi
from vibroimpact.report import FORMAT_NAME, check_output_dir


def test_output_directory_is_protected(tmp_path):
    other = tmp_path / "other"
    other.mkdir()
    (other / "thesis.tex").write_text("precious")
    with pytest.raises(vi.ParameterError, match="not a vibroimpact report"):
        check_output_dir(other)
    proc = subprocess.run(
        [sys.executable, "-m", "vibroimpact", "reproduce", "--out", str(other), "--quick"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and proc.stderr.startswith("vibroimpact: error:")
    assert (other / "thesis.tex").read_text() == "precious"
    (tmp_path / "empty").mkdir()
    assert check_output_dir(tmp_path / "empty") == tmp_path / "empty"
    old = tmp_path / "old"
    old.mkdir()
    (old / "results.json").write_text(json.dumps({"format": FORMAT_NAME}))
    assert check_output_dir(old) == old  # an earlier report may be replaced


def test_a_report_of_the_first_format_may_be_replaced(tmp_path):
    # results.json of format version 1 named its format "vibroimpact-reproduction"
    old = tmp_path / "old"
    old.mkdir()
    (old / "results.json").write_text(json.dumps({"format": "vibroimpact-reproduction"}))
    assert check_output_dir(old) == old
    other = tmp_path / "other"
    other.mkdir()
    (other / "results.json").write_text(json.dumps({"format": "vibroimpact.trajectory"}))
    with pytest.raises(vi.ParameterError, match="not a vibroimpact report"):
        check_output_dir(other)

"""Shared test setup: a non-interactive matplotlib backend, so no test opens a window."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

"""The resumable store of a sweep: finished points kept beside the output file.

While a sweep with ``out=FILE.nc`` runs, finished points go to the sidecar directory
``FILE.nc.partial/``:

* ``manifest.json``: the format (``format``, ``format_version``) and the settings record that
  defines the sweep (model class and parameters, swept names and values, the
  :class:`~vibroimpact.sweep.SweepSettings`, the :class:`~vibroimpact.SolverOptions`, the
  classification's constants, the package version);
* one ``p<index>.json`` per point: its index, parameter values and results, and ``checksum``,
  the SHA-256 of the canonical JSON of the point together with the settings record. Floats are
  exact JSON reprs (a resumed point is bit-identical to a computed one), NaN is ``null``
  (:mod:`vibroimpact.serialize`'s policy).

Every file is written atomically (:func:`vibroimpact.io.atomic_path`). A re-run with the same
settings loads the points that pass their checksum and computes the others; a point that fails
it (edited, truncated, from another sweep) is computed again, with a :class:`SweepStoreWarning`.
A missing or unreadable manifest is rebuilt from the current settings (the points still have to
pass their checksums against it). A manifest with other settings raises
:class:`~vibroimpact.ParameterError` instead of mixing results; one of another format version
is refused the same way, naming both versions. Stale temporary files of interrupted atomic
writes, in the store and beside the output file, are removed when the store is opened
(:func:`vibroimpact.io.remove_stale_temporaries`: only those whose writer is gone). The sidecar
is removed once the final file is written.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import shutil
import warnings
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..serialize import dumps, to_json
from .point import FLOAT_FIELDS
from .settings import FORMAT_VERSION

__all__ = ["PartialStore", "SweepStoreWarning", "PARTIAL_FORMAT"]

#: The ``format`` of a partial store's manifest.
PARTIAL_FORMAT = "vibroimpact-sweep-partial"

_POINT_FILE = re.compile(r"p(\d+)\.json\Z")
_MANIFEST = "manifest.json"


class SweepStoreWarning(UserWarning):
    """A stored point or manifest could not be trusted and is computed or written again."""


def _checksum(record: dict[str, Any], item: dict[str, Any]) -> str:
    """SHA-256 of the canonical JSON of a stored point and the settings record."""
    text = dumps({"settings": record, "point": item}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _decode(result: dict[str, Any]) -> dict[str, Any]:
    """A stored result with JSON nulls back to NaN in its float fields."""
    out = dict(result)
    for key in FLOAT_FIELDS:
        value = out.get(key)
        if value is None:
            out[key] = math.nan
        elif isinstance(value, list):
            out[key] = [math.nan if v is None else v for v in value]
    return out


class PartialStore:
    """The sidecar ``OUT.partial/`` of a sweep writing ``OUT`` (see the module docstring).

    Parameters
    ----------
    out : pathlib.Path
        The sweep's output file.
    record : dict
        The settings record (:func:`vibroimpact.sweep.settings.settings_record`).
    point_values : list of list
        The parameter values of every point, by index.
    """

    def __init__(self, out: Path, record: dict[str, Any], point_values: list[list]) -> None:
        self.out = Path(out)
        self.directory = self.out.with_name(self.out.name + ".partial")
        self.record = json.loads(dumps(record))  # the JSON form: exact float reprs
        self.point_values = to_json(point_values)

    # --- opening --------------------------------------------------------------------------
    def open(self) -> dict[int, dict[str, Any]]:
        """Create or reopen the store; return the trusted results already in it, by index."""
        done = self.load()
        self.create()
        return done

    def load(self) -> dict[int, dict[str, Any]]:
        """The trusted results already in the store, by index, without writing anything.

        Raises :class:`~vibroimpact.ParameterError` for a manifest of other settings, kind or
        format version (the points are read only after its check).
        """
        store = self.directory
        if not store.exists():
            return {}
        if not store.is_dir():
            raise ParameterError("out", str(self.out), f"{store} exists and is not a directory")
        stored = self._read_manifest(store / _MANIFEST)
        if stored is not None:
            self._check_manifest(stored)
        return self._load_points()

    def create(self) -> None:
        """Create the store (or reuse it), with its manifest; remove stale temporary files.

        A missing or unreadable manifest is written from the current settings, with a
        :class:`SweepStoreWarning` if points are stored beside it.
        """
        store = self.directory
        if store.exists() and not store.is_dir():
            raise ParameterError("out", str(self.out), f"{store} exists and is not a directory")
        store.mkdir(exist_ok=True)
        self._remove_stale_temps()
        manifest = store / _MANIFEST
        stored = self._read_manifest(manifest)
        if stored is None:
            if any(_POINT_FILE.match(p.name) for p in store.iterdir()):
                warnings.warn(
                    f"the manifest of {store} is missing or unreadable: rebuilt from the current "
                    "settings; stored points are kept where their checksums match them",
                    SweepStoreWarning,
                    stacklevel=4,
                )
            self._write(manifest, self._manifest())
        else:
            self._check_manifest(stored)

    def _manifest(self) -> dict[str, Any]:
        return {
            "format": PARTIAL_FORMAT,
            "format_version": FORMAT_VERSION,
            "settings": self.record,
        }

    def _remove_stale_temps(self) -> None:
        """Remove temporary files that interrupted writes left in the store and beside out."""
        from ..files import remove_stale_temporaries

        remove_stale_temporaries(self.directory)
        remove_stale_temporaries(self.out.absolute().parent)

    def _read_manifest(self, manifest: Path) -> dict[str, Any] | None:
        """The manifest's content, or None if it is missing or not readable JSON."""
        try:
            stored = json.loads(manifest.read_text(encoding="utf-8"))
        except FileNotFoundError:
            return None
        except (OSError, ValueError):
            return None
        return stored if isinstance(stored, dict) else None

    def _check_manifest(self, stored: dict[str, Any]) -> None:
        """Refuse a manifest of another kind, format version or settings."""
        out, store = str(self.out), self.directory
        old = stored.get("settings")
        if not isinstance(old, dict) or stored.get("format") != PARTIAL_FORMAT:
            raise ParameterError("out", out, f"{store} is not a vibroimpact sweep checkpoint")
        version = stored.get("format_version", 1)  # version 1 did not write it
        if version != FORMAT_VERSION:
            raise ParameterError(
                "out",
                out,
                f"the partial sweep in {store} has format version {version}, this vibroimpact "
                f"(version {self.record['vibroimpact_version']}) writes and resumes format "
                f"version {FORMAT_VERSION} only (its points lack or differ in per-point results "
                f"or checksums); remove {store} to start over",
            )
        new = self.record
        if old != new:
            differ = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            raise ParameterError(
                "out",
                out,
                f"a partial sweep with different settings ({', '.join(differ)}) is stored in "
                f"{store}; remove it or choose another output file",
            )

    def _load_points(self) -> dict[int, dict[str, Any]]:
        """The stored points that pass their checksum; warn about the others."""
        done: dict[int, dict[str, Any]] = {}
        bad: list[str] = []
        for path in sorted(self.directory.iterdir()):
            match = _POINT_FILE.match(path.name)
            if not match:
                continue
            index = int(match.group(1))
            result = self._read_point(path, index)
            if result is None:
                bad.append(path.name)
            else:
                done[index] = result
        if bad:
            shown = ", ".join(bad[:5]) + (f" and {len(bad) - 5} more" if len(bad) > 5 else "")
            warnings.warn(
                f"{len(bad)} stored point(s) of {self.directory} fail their checksum or cannot "
                f"be read ({shown}): they are computed again",
                SweepStoreWarning,
                stacklevel=4,
            )
        return done

    def _read_point(self, path: Path, index: int) -> dict[str, Any] | None:
        """The result stored in ``path`` if it is intact and belongs to this sweep, else None."""
        try:
            item = json.loads(path.read_text(encoding="utf-8"))
            checksum = item.pop("checksum")
            result = item["result"]
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            return None
        if not isinstance(result, dict) or checksum != _checksum(self.record, item):
            return None
        if not 0 <= index < len(self.point_values):
            return None
        if item.get("index") != index or result.get("index") != index:
            return None
        if item.get("values") != self.point_values[index]:
            return None
        return _decode(result)

    # --- writing --------------------------------------------------------------------------
    def put(self, index: int, result: dict[str, Any]) -> None:
        """Store the result of point ``index`` (atomically, with its checksum)."""
        item = to_json({"index": index, "values": self.point_values[index], "result": result})
        item["checksum"] = _checksum(self.record, item)
        self._write(self.directory / f"p{index:07d}.json", item)

    def remove(self) -> None:
        """Remove the sidecar (once the final file is written)."""
        shutil.rmtree(self.directory, ignore_errors=True)

    @staticmethod
    def _write(path: Path, obj: Any) -> None:
        from ..files import atomic_path

        with atomic_path(path) as tmp:
            tmp.write_text(dumps(obj), encoding="utf-8")

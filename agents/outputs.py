"""Result files: outputs checked before the work, JSON-safe atomic writes, episodes streamed as they end.

* :func:`check_output_file` / :func:`check_output_dir`: called by the verbs that write, before any
  work, so that an unwritable ``--out`` (a directory where a file is expected, a path under a
  regular file, a read-only folder) fails in a second with a ``ValueError`` naming the argument
  instead of after the whole run.
* :func:`write_json`: ``json.dumps(..., allow_nan=False)`` written atomically (a temp file in the
  same folder, then ``os.replace``); a non-finite number is a ``ValueError`` naming its place in
  the document (e.g. ``episodes[3].return``), never an invalid JSON file.
* :class:`EpisodeStream`: the JSON-lines file of finished episodes (``<out>.partial.jsonl``): a
  header line ``{"settings": {...}}``, then one ``{"i": index, "episode": {...}}`` per episode as it
  ends (flushed at once). Reopened with the same settings it returns the episodes already done
  (a torn last line from a crash is dropped); with other settings it refuses (``ValueError``).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

__all__ = [
    "EpisodeStream",
    "check_output_dir",
    "check_output_file",
    "non_finite_paths",
    "partial_path",
    "write_json",
]


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _check_parent(parent: Path, what: str, target: Path) -> None:
    """``parent`` must be (or become) a writable folder: no regular file on the way, creatable, writable."""
    existing = _nearest_existing(parent)
    if not existing.is_dir():
        raise ValueError(f"{what} {str(target)!r}: {str(existing)!r} is a file, not a folder; choose another path")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{what} {str(target)!r}: cannot create the folder {str(parent)!r}: {exc.strerror}") from exc
    try:  # os.access is not enough (root, ACLs, read-only mounts): try it
        with tempfile.NamedTemporaryFile(dir=parent, prefix=".write-test-", delete=True):
            pass
    except OSError as exc:
        raise ValueError(f"{what} {str(target)!r}: the folder {str(parent)!r} is not writable: {exc.strerror}") from exc


def check_output_file(path: str | Path, what: str = "--out") -> Path:
    """Check before the work that ``path`` can be written as a file; returns it as a ``Path``.

    ``ValueError`` naming ``what`` (the argument) when ``path`` is an existing folder, lies under a
    regular file, or its folder cannot be created or written (the folder is created if missing).
    """
    path = Path(path)
    if str(path) in ("", "."):
        raise ValueError(f"{what} must be a file path, got {str(path)!r}")
    if path.is_dir():
        raise ValueError(f"{what} {str(path)!r} is a folder; give a file path (e.g. {str(path / 'results.json')!r})")
    _check_parent(path.parent if str(path.parent) else Path("."), what, path)
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"{what} {str(path)!r} exists and is not writable")
    return path


def check_output_dir(path: str | Path, what: str = "--out-dir") -> Path:
    """Check before the work that ``path`` is (or can be created as) a writable folder; returns it."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what} {str(path)!r} is a file; give a folder")
    _check_parent(path, what, path)
    return path


def non_finite_paths(doc: Any, where: str = "") -> list[str]:
    """Places (``a.b[3].c``) of the non-finite floats in a JSON-like document."""
    out: list[str] = []
    if isinstance(doc, float):
        if not math.isfinite(doc):
            out.append(where or "<document>")
    elif isinstance(doc, Mapping):
        for k, v in doc.items():
            out += non_finite_paths(v, f"{where}.{k}" if where else str(k))
    elif isinstance(doc, (list, tuple)):
        for i, v in enumerate(doc):
            out += non_finite_paths(v, f"{where}[{i}]")
    return out


def _dumps(doc: Any, indent: int | None) -> str:
    try:
        return json.dumps(doc, indent=indent, allow_nan=False)
    except ValueError as exc:
        bad = non_finite_paths(doc)
        shown = ", ".join(bad[:5]) + (f" and {len(bad) - 5} more" if len(bad) > 5 else "")
        raise ValueError(f"result holds non-finite numbers (not JSON): {shown or exc}") from exc


def write_json(path: str | Path, doc: Any, indent: int | None = 1) -> Path:
    """Write ``doc`` as JSON (no NaN/Infinity) atomically; ``ValueError`` names any non-finite value."""
    path = Path(path)
    text = _dumps(doc, indent) + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def partial_path(out: str | Path) -> Path:
    """The JSON-lines stream of finished episodes next to ``out``: ``<out>.partial.jsonl``."""
    out = Path(out)
    return out.with_name(out.name + ".partial.jsonl")


class EpisodeStream:
    """Append-only JSON-lines record of finished episodes; resumable when the settings match.

    Args:
        path: the stream file.
        settings: everything the episodes depend on (JSON-safe); stored in the header line and
            compared on reopening.
        n: the number of episodes of the run (indices are ``0..n-1``).
    """

    def __init__(self, path: str | Path, settings: Mapping[str, Any], n: int) -> None:
        self.path = Path(path)
        self.settings = json.loads(_dumps(dict(settings), None))  # normalized as JSON would read it back
        self.n = int(n)
        self.done: dict[int, dict[str, Any]] = {}
        self._file: IO[str] | None = None
        good = 0  # byte offset of the end of the last complete line
        if self.path.exists():
            good = self._load()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "a+", encoding="utf-8")  # noqa: SIM115 - kept open while the run goes
        self._file.truncate(good)  # drop a torn last line
        self._file.seek(good)
        if good == 0:
            self._write({"settings": self.settings})

    def _load(self) -> int:
        raw = self.path.read_bytes()
        lines = raw.split(b"\n")
        complete = lines[:-1]  # the part after the last newline is torn (or empty)
        if not complete:
            return 0
        try:
            header = json.loads(complete[0])
        except ValueError as exc:
            raise ValueError(
                f"{self.path}: not a results stream (bad header: {exc}); delete it to start afresh"
            ) from exc
        if not isinstance(header, dict) or header.get("settings") != self.settings:
            theirs = header.get("settings") if isinstance(header, dict) else None
            diff = sorted(
                k
                for k in set(self.settings) | set(theirs or {})
                if not isinstance(theirs, dict) or theirs.get(k) != self.settings.get(k)
            )
            raise ValueError(
                f"{self.path} holds episodes of a run with other settings (differs in: {', '.join(diff)}); "
                "rerun with the same settings to resume, or delete it (or choose another --out) to start afresh"
            )
        offset = len(complete[0]) + 1
        for line in complete[1:]:
            try:
                rec = json.loads(line)
                i, entry = int(rec["i"]), rec["episode"]
            except (ValueError, KeyError, TypeError):
                break  # a damaged line: keep what came before it
            if not (0 <= i < self.n) or not isinstance(entry, dict):
                break
            self.done[i] = entry
            offset += len(line) + 1
        return offset

    def _write(self, rec: Mapping[str, Any]) -> None:
        assert self._file is not None
        self._file.write(_dumps(rec, None) + "\n")
        self._file.flush()

    def append(self, i: int, entry: Mapping[str, Any]) -> None:
        """Record episode ``i`` (its results JSON entry)."""
        self._write({"i": int(i), "episode": dict(entry)})
        self.done[int(i)] = dict(entry)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def remove(self) -> None:
        """Close and delete the stream (the complete results are written elsewhere)."""
        self.close()
        self.path.unlink(missing_ok=True)

    def __enter__(self) -> EpisodeStream:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

"""Atomic outputs: files written to a temporary file in the same folder, then renamed over the
target; directories assembled under a temporary sibling name, then renamed into place."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write `text` to `path` so that readers see the old file or the whole new one, never a part."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def write_json_atomic(path: str | os.PathLike[str], data: Any) -> Path:
    """Write `data` as indented JSON to `path` atomically."""
    return write_text_atomic(path, json.dumps(data, indent=2) + "\n")


class StagedDirectory:
    """A directory built under a temporary sibling name (`path`) and renamed to `target` by
    `commit()`; `discard()` removes it. An existing target is replaced only if `replaceable(target)`
    says so (checked on creation and again on commit); readers see the old directory, or for a
    moment none, then the whole new one, never a part."""

    def __init__(self, target: str | os.PathLike[str], replaceable: Callable[[Path], bool], what: str):
        self.target = Path(target)
        self._replaceable = replaceable
        self._what = what
        self._check_target()
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self.path = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.", suffix=".tmp", dir=self.target.parent))

    def _check_target(self) -> None:
        if self.target.exists() and not (self.target.is_dir() and self._replaceable(self.target)):
            raise FileExistsError(f"{self.target} exists and is not {self._what} that may be replaced")

    def commit(self) -> Path:
        """Rename the assembled directory to `target`, replacing the old one; returns `target`.
        On failure the assembled directory is discarded and the target left as it was."""
        try:
            self._check_target()
            if not self.target.exists():
                os.rename(self.path, self.target)
                return self.target
            old = self.target.with_name(f".{self.target.name}.old-{uuid.uuid4().hex}")
            os.rename(self.target, old)
            try:
                os.rename(self.path, self.target)
            except OSError:
                os.rename(old, self.target)
                raise
        except BaseException:
            self.discard()
            raise
        shutil.rmtree(old)
        return self.target

    def discard(self) -> None:
        """Remove the assembled directory; the target is left as it was."""
        shutil.rmtree(self.path, ignore_errors=True)

    def __enter__(self) -> StagedDirectory:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.discard()

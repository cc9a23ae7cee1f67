"""Atomic outputs: files written to a temporary file in the same folder, then renamed over the
target; directories assembled under a temporary sibling name, then renamed into place. The
temporary file or directory is removed on an error, SIGINT or SIGTERM (`interrupts`). Which
targets may be replaced is the output rule's business (`outputs`)."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .interrupts import Unwinding, deferred_signals


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write `text` to `path` so that readers see the old file or the whole new one, never a part."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with Unwinding():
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


def _remove(path: Path) -> None:
    """Remove a file, a symbolic link (not what it points to) or a directory tree."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink()


class StagedDirectory:
    """A directory built under a temporary sibling name (`path`) and renamed to `target` by
    `commit()`, replacing whatever is there (a symbolic link itself, never what it points to);
    `discard()` removes it. `check(target)` raises when the target may not be replaced; it is called
    on creation and again on commit. Readers see the old target, or for a moment none, then the
    whole new directory, never a part. SIGINT and SIGTERM discard it while it is being built and
    wait while it is moved into place."""

    def __init__(self, target: str | os.PathLike[str], check: Callable[[Path], None]):
        self.target = Path(target)
        self._check = check
        check(self.target)
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self._unwinding = Unwinding()
        try:
            self.path = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.", suffix=".tmp", dir=self.target.parent))
        except BaseException:
            self._unwinding.release()
            raise

    def commit(self) -> Path:
        """Rename the assembled directory to `target`, replacing the old one; returns `target`.
        On failure the assembled directory is discarded and the target left as it was."""
        try:
            self._check(self.target)
            with deferred_signals():
                old = None
                if os.path.lexists(self.target):
                    old = self.target.with_name(f".{self.target.name}.old-{uuid.uuid4().hex}")
                    os.rename(self.target, old)
                try:
                    os.rename(self.path, self.target)
                except OSError:
                    if old is not None:
                        os.rename(old, self.target)
                    raise
                if old is not None:
                    _remove(old)
        except BaseException:
            self.discard()
            raise
        self._unwinding.release()
        return self.target

    def discard(self) -> None:
        """Remove the assembled directory; the target is left as it was."""
        with deferred_signals():
            shutil.rmtree(self.path, ignore_errors=True)
        self._unwinding.release()

    def __enter__(self) -> StagedDirectory:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.discard()

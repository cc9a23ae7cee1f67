"""tools/mutation_check.py against the tree: its mutants still find the code they mutate. Not in the
check's own pytest selection: a mutant rewrites its snippet, and this test would fail on every one."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_every_mutant_finds_its_snippet_once():
    """The check stops before building when a snippet of its MUTANTS no longer occurs exactly once (the
    code it mutates was reworded); this says so at `make test`, with the mutant and its file."""
    spec = importlib.util.spec_from_file_location("mutation_check", ROOT / "tools" / "mutation_check.py")
    check = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = check  # its dataclasses look their module up there
    spec.loader.exec_module(check)
    lines = [check.locate(mutant, ROOT)[1] for mutant in check.MUTANTS]  # SetupError names the mutant
    assert len(lines) == len(check.MUTANTS) >= 28

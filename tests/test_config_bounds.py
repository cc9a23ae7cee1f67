"""The bounds of the configuration values: every number has a lower and an upper one, and
docs/configuration.md (the table the C++ core mirrors) lists them as the models define them."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from pydantic import BaseModel

from baxter_guard.config import GuardConfig

DOCS = Path(__file__).resolve().parent.parent / "docs" / "configuration.md"
# pydantic's metadata attribute -> the side of the bound and its symbol in the docs
BOUNDS = {"gt": ("lower", ">"), "ge": ("lower", "≥"), "lt": ("upper", "<"), "le": ("upper", "≤")}


def numeric_fields() -> dict[str, object]:
    """'section.key' -> pydantic FieldInfo of every int and float value."""
    fields = {}
    for section, section_field in GuardConfig.model_fields.items():
        assert isinstance(section_field.default, BaseModel)
        for key, field in type(section_field.default).model_fields.items():
            if field.annotation in (int, float):
                fields[f"{section}.{key}"] = field
    return fields


def model_bounds(field) -> tuple[str, str]:
    """('> 0', '≤ 2') style lower and upper bound of a field."""
    found = {}
    for m in field.metadata:
        for attribute, (side, symbol) in BOUNDS.items():
            if getattr(m, attribute, None) is not None:
                found[side] = f"{symbol} {getattr(m, attribute):g}"
    return found.get("lower", ""), found.get("upper", "")


def documented_bounds() -> dict[str, tuple[str, str]]:
    """'section.key' -> (lower, upper) of every row of the docs table, numbers without their
    thousands separators and the constant's name."""
    rows = {}
    for line in DOCS.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 6 or not cells[0].startswith("`"):
            continue
        lower, upper = (re.sub(r"\s*\(`\w+`\)", "", c).replace(",", "") for c in cells[3:5])
        for key in re.findall(r"`([\w.]+)`", cells[0]):
            rows[key] = (lower, upper)
    return rows


@pytest.mark.parametrize("key", sorted(numeric_fields()))
def test_every_number_has_a_lower_and_an_upper_bound(key):
    lower, upper = model_bounds(numeric_fields()[key])
    assert lower and upper, f"{key}: {numeric_fields()[key].metadata}"


def test_the_documented_bounds_are_those_of_the_models():
    fields, documented = numeric_fields(), documented_bounds()
    assert len(documented) > 30
    for key, (lower, upper) in documented.items():
        assert key in fields, f"docs/configuration.md lists {key}, which is not a numeric configuration value"
        assert model_bounds(fields[key]) == (lower, upper), key

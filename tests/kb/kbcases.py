"""Helpers of the kb tests: the fixture folder and data-driven cases from its YAML files."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

KB_FIX = Path(__file__).resolve().parent.parent / "fixtures" / "kb"


def cases(file: str, section: str | None = None) -> list[Any]:
    """``pytest.param`` per case of a YAML fixture file (ids from each case's ``id``)."""
    data = yaml.safe_load((KB_FIX / file).read_text(encoding="utf-8"))
    items = data[section] if section else data
    return [pytest.param(c, id=c["id"]) for c in items]

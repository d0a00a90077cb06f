"""Poses, sizes and vectors as nodes with typed components read exactly as their text form; bad nodes are
refused at their file and line."""

from __future__ import annotations

from pathlib import Path

import pytest

from kb import load_kb
from kb.errors import OntologyError

FIX = Path(__file__).resolve().parents[1] / "fixtures" / "kb" / "typed_values"


def test_a_typed_class_reads_as_its_text_twin() -> None:
    """``text_drawer`` was written in the text form and converted by ``pragmata migrate``; ``node_drawer``
    was written typed by hand: the two read the same."""
    k = load_kb([FIX / "good"], use_env=False)
    for prop in ("geometry", "footprint", "supportArea", "taskFrame"):
        text, node = k.get_prop("text_drawer", prop), k.get_prop("node_drawer", prop)
        assert repr(node) == repr(text), prop
    assert k.get_prop("node_drawer", "joint", key="slide") == k.get_prop("text_drawer", "joint", key="slide")


@pytest.mark.parametrize("case,message", [
    ("text_component", "pc:size: pc:y 'wide' is not a number"),
    ("wrong_kind", "pc:offset takes a pc:Pose, not a pc:Extent"),
    ("stray_component", "pc:size: a pc:Extent here has pc:x, pc:y, pc:z only, not pc:yaw"),
])
def test_a_bad_typed_node_is_refused_at_its_line(case: str, message: str) -> None:
    with pytest.raises(OntologyError) as e:
        load_kb([FIX / case], use_env=False)
    assert e.value.path is not None and e.value.path.endswith(f"{case}/bad.ttl") and e.value.line == 8
    assert e.value.message == f"p:bad_brick pc:shape: {message}"

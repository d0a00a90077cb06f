"""The functional object class hierarchy: ancestors, subclasses, abstract classes."""

from __future__ import annotations

import pytest

from kb import KnowledgeBase, OntologyError

PAPER_CLASSES = ["_object", "_manipulator", "_surface", "_tray", "_container", "_squeeze_bottle", "_dispenser",
                 "_content", "_tool", "_shear", "_ribbon", "small_bottle", "big_bottle", "tray", "table", "bowl",
                 "ketchup_bottle", "ketchup_dispenser", "ketchup", "hedge_shear", "ribbon"]


@pytest.mark.parametrize("name", PAPER_CLASSES)
def test_paper_classes_exist_and_underscore_means_abstract(kb: KnowledgeBase, name: str) -> None:
    assert kb.classes[name].abstract == name.startswith("_")


@pytest.mark.parametrize("cls, chain", [
    ("ketchup_bottle", ("ketchup_bottle", "_squeeze_bottle", "_bottle", "_container", "_object")),
    ("ketchup_dispenser", ("ketchup_dispenser", "_dispenser", "_container", "_object")),
    ("tray", ("tray", "_tray", "_surface", "_object")),
    ("hedge_shear", ("hedge_shear", "_shear", "_tool", "_object")),
    ("_object", ("_object",)),
])
def test_ancestors_most_specific_first(kb: KnowledgeBase, cls: str, chain: tuple[str, ...]) -> None:
    assert kb.ancestors(cls) == chain


def test_subclasses_include_the_class_and_all_descendants(kb: KnowledgeBase) -> None:
    subs = kb.subclasses("_container")
    assert {"_container", "_squeeze_bottle", "_dispenser", "ketchup_bottle", "bowl"} <= set(subs)
    assert "tray" not in subs and subs == sorted(subs)


def test_is_subclass_children_roots(kb: KnowledgeBase) -> None:
    assert kb.is_subclass("small_bottle", "_object")
    assert not kb.is_subclass("_object", "small_bottle")
    assert "_squeeze_bottle" in kb.children("_bottle")
    assert "ketchup_bottle" not in kb.children("_bottle")
    assert {"_object", "_manipulator", "_content", "_robot"} <= set(kb.roots())


def test_class_knows_its_file_and_line(kb: KnowledgeBase) -> None:
    info = kb.classes["_squeeze_bottle"]
    assert info.file is not None and info.file.name == "families.ttl"
    assert info.line is not None and "p:_squeeze_bottle" in info.file.read_text().splitlines()[info.line - 1]


def test_unknown_class_suggests_the_closest(kb: KnowledgeBase) -> None:
    with pytest.raises(OntologyError, match=r"unknown class 'smal_bottle' \(did you mean 'small_bottle'\?\)"):
        kb.ancestors("smal_bottle")
    with pytest.raises(OntologyError, match="unknown class '_thing'"):
        kb.is_subclass("small_bottle", "_thing")

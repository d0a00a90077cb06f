"""The owlready2 bridge: OWL classes as Python classes; HermiT consistency checks (needs Java)."""

from __future__ import annotations

import shutil
from typing import Callable

import owlready2
import pytest
from kbcases import KB_FIX

from kb import KnowledgeBase, ReasonerError, check_owl, load_kb, load_scene, owl_world
from kb.namespaces import WORLD

needs_java = pytest.mark.skipif(shutil.which(owlready2.JAVA_EXE) is None, reason="HermiT needs Java")


def test_classes_are_python_classes(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    ns = owl_world(fresh_kb("serve_ketchup_bottle"))
    try:
        assert isinstance(ns._squeeze_bottle, owlready2.ThingClass)
        assert issubclass(ns.ketchup_bottle, ns._squeeze_bottle) and issubclass(ns.ketchup_bottle, ns._container)
        assert not issubclass(ns.bowl, ns._bottle)
        assert ns["_squeeze_bottle.serve"] is not None  # templates are individuals
        inst = ns.world.get_namespace(WORLD).ketchup_bottle
        assert isinstance(inst, ns.ketchup_bottle) and isinstance(inst, ns._object)
    finally:
        ns.world.close()


def test_ontology_only(kb: KnowledgeBase) -> None:
    ns = owl_world(kb, include_world=False)
    try:
        assert {c.name for c in ns.world.classes()} >= {"_object", "small_bottle"}
        # the packaged ontology arrives as Protégé opens it: the root with its imports, one ontology per file
        (root,) = ns.ontology.imported_ontologies
        assert root.base_iri.rstrip("/#") == "https://w3id.org/pragmata"
        assert {o.base_iri.rstrip("#/") for o in root.imported_ontologies} >= {
            "https://w3id.org/pragmata/core", "https://w3id.org/pragmata/object", "https://w3id.org/pragmata/robots"}
        assert ns._object.namespace.ontology.base_iri.rstrip("#") == "https://w3id.org/pragmata/object"
    finally:
        ns.world.close()


@needs_java
def test_packaged_ontology_is_consistent(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    report = check_owl(fresh_kb("pick_and_place"))
    assert report.consistent and report.ok and not report.unsatisfiable
    members = dict(report.memberships)
    assert {"_bottle", "_container", "_object"} <= set(members["small_bottle"])
    assert report.classes == len(fresh_kb().classes)  # every object class (users' namespaces: test_kb_namespaces)


@needs_java
def test_inferred_subclasses_and_memberships() -> None:
    k = load_kb([KB_FIX / "owl" / "defined"], use_env=False)
    load_scene(k, "scenes/pick_and_place.yaml")
    report = check_owl(k)
    assert report.consistent
    assert ("jug", "_heavy_bottle") in report.inferred_subclasses
    assert ("big_bottle", "_on_tray") in report.inferred_types  # it stands on a _tray
    assert ("left_arm", "_on_tray") not in report.inferred_types


@needs_java
def test_unsatisfiable_class_and_inconsistent_world() -> None:
    k = load_kb([KB_FIX / "owl" / "inconsistent"], use_env=False)
    report = check_owl(k)
    assert report.consistent and report.unsatisfiable == ("glass_bottle",) and not report.ok
    load_scene(k, KB_FIX / "scenes" / "glass.yaml")
    report = check_owl(k)
    assert not report.consistent
    assert report.explanation == "instances of unsatisfiable classes: glass (a glass_bottle)"


def test_missing_java_says_how_to_install_it(kb: KnowledgeBase, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(owlready2, "JAVA_EXE", "/nonexistent/java")
    with pytest.raises(ReasonerError, match=r"Java \('/nonexistent/java'\) is needed to run HermiT but was not "
                                            r"found; install it with: apt-get install -y default-jre-headless"):
        check_owl(kb)

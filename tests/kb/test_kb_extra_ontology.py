"""Extra ontology folders: --ontology folders and PRAGMATA_ONTOLOGY_PATH add classes and instances."""

from __future__ import annotations

import os

import pytest
from kbcases import KB_FIX

from kb import KnowledgeBase, load_kb

WATER = KB_FIX / "ontology" / "water_bottle"
INSTANCES = KB_FIX / "ontology" / "instances"


def _check_water_bottle(k: KnowledgeBase) -> None:
    assert k.ancestors("water_bottle") == ("water_bottle", "_bottle", "_container", "_object")
    grasps = k.get_prop("water_bottle", "graspSet", "two_finger")  # from _bottle's pattern, sized to r=0.04
    assert len(grasps) == 8 and grasps[0].grasp == pytest.approx(2 * 0.04 - 0.01)
    assert grasps[0].grasp > k.get_prop("small_bottle", "graspSet", "two_finger")[0].grasp
    assert {u.template.name for u in k.templates_for("water_bottle")} == {"_object.pick", "_object.place"}
    assert k.get_prop("water_bottle", "taskFrame", "fill").name == "fill"  # inherited from _container
    assert "water_bottle" in k.subclasses("_container")
    assert "p:water_bottle" in k.query("SELECT ?c WHERE { ?c rdfs:subClassOf* p:_bottle }").column("c")


def test_extra_folder_argument() -> None:
    _check_water_bottle(load_kb([WATER], use_env=False))


def test_environment_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PRAGMATA_ONTOLOGY_PATH", f"{WATER}{os.pathsep}{INSTANCES}")
    k = load_kb()
    _check_water_bottle(k)
    assert k.world.has("spare_bottle")


def test_without_the_folder_there_is_no_water_bottle(kb: KnowledgeBase) -> None:
    assert "water_bottle" not in kb.classes


def test_extra_files_load_after_the_packaged_ones() -> None:
    k = load_kb([WATER], use_env=False)
    assert k.files[-1].name == "water.ttl"
    assert k.files[0].parent.name in ("ontology", "objects")


def test_instances_from_an_ontology_folder_join_the_world() -> None:
    k = load_kb([INSTANCES], use_env=False)
    w = k.world
    assert w.instances() == ["counter", "spare_bottle"]
    assert w.class_of("spare_bottle") == "small_bottle" and w.probability("spare_bottle") == pytest.approx(0.5)
    assert w.holds("on", "spare_bottle", "counter")
    assert w.pose("counter").p == pytest.approx((2.0, 0.0, 0.0))
    snap = w.snapshot()
    w.remove_instance("spare_bottle")
    w.restore(snap)
    assert w.has("spare_bottle")


def test_a_later_file_refines_a_packaged_class(kb: KnowledgeBase) -> None:
    k = load_kb([KB_FIX / "ontology" / "refine"], use_env=False)
    mass, src = k.get_prop_with_source("small_bottle", "mass")
    assert mass == pytest.approx(0.3) and src is not None and src.file is not None and src.file.name == "heavier.ttl"
    assert kb.get_prop("small_bottle", "mass") != pytest.approx(0.3)  # the packaged value, without the folder
    assert {f.name for f in k.get_prop("small_bottle", "taskFrame")} == {"cap", "fill"}

"""The load cache (:mod:`kb.loadcache`) and where loading stores each file (:data:`kb.store.LAYOUTS`).

A warm load reads what the cold one found; any edit of any loaded file, a
vanished mesh file and a damaged entry each mean that everything is checked
again. Small knowledge bases (the core vocabulary and a few classes) keep
these tests cheap.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pyoxigraph as ox
import pytest

from kb import KnowledgeBase, OntologyError, loadcache
from kb.namespaces import OBJ, WORLD
from kb.ontology import PACKAGED_ONTOLOGY
from kb.store import graph_of, guess_layout
from kb.validate import instance_line

ROOT = Path(__file__).resolve().parent.parent.parent
HEAD = """@prefix pc: <https://w3id.org/pragmata/core#> .
@prefix p: <https://w3id.org/pragmata/object#> .
@prefix w: <https://w3id.org/pragmata/world#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
"""
CUP = HEAD + """p:_object a owl:Class .
p:cup a owl:Class ; rdfs:subClassOf p:_object ;
    pc:mass 0.3 ;
    pc:shape [ a pc:Box ; pc:size [ a pc:Extent ; pc:x 0.08 ; pc:y 0.08 ; pc:z 0.1 ] ;
               pc:offset [ a pc:Pose ; pc:z 0.05 ] ] .
"""
HEAVIER = HEAD + "p:cup pc:mass 0.4 .\n"


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty cache folder of this test's own; the folder entries go to."""
    monkeypatch.setenv("PRAGMATA_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv(loadcache.ENV_VAR, raising=False)
    return tmp_path / "cache" / "kb"


def kb_files(folder: Path, **texts: str) -> list[Path]:
    """The core vocabulary and ``texts`` (name -> Turtle) written into ``folder``, in load order."""
    folder.mkdir(exist_ok=True)
    out = [PACKAGED_ONTOLOGY / "core.ttl", PACKAGED_ONTOLOGY / "values.ttl"]
    for name, text in texts.items():
        (folder / f"{name}.ttl").write_text(text)
        out.append(folder / f"{name}.ttl")
    return out


def props(k: KnowledgeBase) -> dict[str, dict[str, tuple[str, object]]]:
    return {c: {p: (repr(v), s) for p, (v, s) in k.effective_props(c).items()} for c in sorted(k.classes)}


def test_a_warm_load_reads_what_the_cold_one_found(tmp_path: Path, cache: Path) -> None:
    files = kb_files(tmp_path / "kb", a=CUP, b=HEAVIER)
    cold = KnowledgeBase(files)
    warm = KnowledgeBase(files)
    assert not cold.cached and warm.cached and len(list(cache.glob("*.json"))) == 1
    assert [w.kind for w in cold.warnings] == ["override"] and warm.warnings == cold.warnings
    assert warm.classes == cold.classes and warm.names == cold.names
    assert sorted(map(str, warm.store.ox)) == sorted(map(str, cold.store.ox))  # blank node ids too
    assert props(warm) == props(cold)
    value, src = warm.get_prop_with_source("cup", "mass")
    assert value == 0.4 and src is not None and (src.file, src.line) == (files[-1], 6)
    assert KnowledgeBase(files, cache=False).cached is False


@pytest.mark.parametrize(("edited", "old", "new"), [("a", "pc:x 0.08", "pc:x -0.8"), ("b", "0.4", "-.4")])
def test_any_edit_of_a_loaded_file_checks_again(tmp_path: Path, cache: Path, edited: str, old: str, new: str) -> None:
    files = kb_files(tmp_path / "kb", a=CUP, b=HEAVIER)
    KnowledgeBase(files)
    path = tmp_path / "kb" / f"{edited}.ttl"
    good = path.read_text()
    path.write_text(good.replace(old, new))
    with pytest.raises(OntologyError) as e:  # same size, same second: the bytes differ, so the checks run
        KnowledgeBase(files)
    assert Path(str(e.value.path)).resolve() == path.resolve()
    path.write_text(good + "# edited\n")
    again = KnowledgeBase(files)
    assert not again.cached and again.get_prop("cup", "mass") == 0.4
    assert KnowledgeBase(files).cached


@pytest.mark.parametrize("damage", ["truncated", "not json", "payload changed", "wrong shape"])
def test_a_damaged_entry_is_ignored(tmp_path: Path, cache: Path, damage: str) -> None:
    files = kb_files(tmp_path / "kb", a=CUP, b=HEAVIER)
    first = KnowledgeBase(files)
    (entry,) = cache.glob("*.json")
    text = entry.read_text()
    doc = json.loads(text)
    if damage == "truncated":
        entry.write_text(text[: len(text) // 2])
    elif damage == "not json":
        entry.write_bytes(b"\xff\x00 not an entry")
    elif damage == "payload changed":  # still JSON, but not what was written: the checksum says so
        doc["payload"]["warnings"] = []
        entry.write_text(json.dumps(doc))
    else:  # a consistent checksum over a payload of the wrong shape
        doc["payload"]["classes"] = {"cup": 1}
        doc["check"] = loadcache._checksum(doc["payload"])
        entry.write_text(json.dumps(doc))
    again = KnowledgeBase(files)
    assert not again.cached and again.warnings == first.warnings and again.classes == first.classes
    assert KnowledgeBase(files).cached  # the damaged entry was replaced


def test_a_vanished_mesh_file_checks_again(tmp_path: Path, cache: Path) -> None:
    src = ROOT / "tests" / "fixtures" / "objects" / "ontology"
    folder = tmp_path / "kb"
    shutil.copytree(src / "meshes", folder / "meshes")
    text = HEAD + "p:_object a owl:Class .\np:_solid a owl:Class ; rdfs:subClassOf p:_object .\n" + \
        (src / "bracket.ttl").read_text().split("rdfs: <http://www.w3.org/2000/01/rdf-schema#> .", 1)[1]
    files = kb_files(folder, bracket=text)
    KnowledgeBase(files)
    assert KnowledgeBase(files).cached
    (folder / "meshes" / "bracket.obj").unlink()
    with pytest.raises(OntologyError, match="no such file"):
        KnowledgeBase(files)


def test_each_file_goes_where_its_statements_belong(tmp_path: Path, cache: Path) -> None:
    world = HEAD + 'w:cup_1 a p:cup ; pc:position w:cup_1.pose .\nw:cup_1.pose a pc:Pose ; pc:x 0.5 ; pc:y 0 ; pc:z 0.75 .\nw:cup_2 a p:cup ;\n    pc:probability 2.0 .\n'
    mixed = HEAD + 'p:mug a owl:Class ; rdfs:subClassOf p:_object .\nw:mug_1 a p:mug ; pc:position w:mug_1.pose .\nw:mug_1.pose a pc:Pose ; pc:x 1 .\n'
    mine = HEAD + "@prefix my: <http://example.org/mylab#> .\nmy:pouch a owl:Class ; rdfs:subClassOf p:_object .\n"
    files = kb_files(tmp_path / "kb", a=CUP, mine=mine, mixed=mixed, world=world.replace("2.0", "0.5"))
    cold = KnowledgeBase(files)
    assert cold.store.layouts[2:] == ["split", "graph", "split", "world"]  # mixed: guessed world, then split
    assert guess_layout(mixed.encode()) == "world"
    default = ox.DefaultGraph()
    for name in ("cup_1", "mug_1"):
        assert list(cold.store.ox.quads_for_pattern(ox.NamedNode(WORLD + name), None, None, default))
    mug = list(cold.store.ox.quads_for_pattern(ox.NamedNode(OBJ + "mug"), None, None, None))
    assert mug and {q.graph_name for q in mug} == {graph_of(files[4])}
    assert "my.pouch" in cold.classes and cold.is_subclass("my.pouch", "_object")  # its @prefix read on demand
    assert cold.world.has("cup_1") and cold.world.has("mug_1")
    assert instance_line(cold, "cup_1") == (str(files[5]), 6) and instance_line(cold, "mug_1") == (str(files[4]), 7)
    warm = KnowledgeBase(files)
    assert warm.cached and warm.store.layouts == cold.store.layouts
    assert sorted(map(str, warm.store.ox)) == sorted(map(str, cold.store.ox))
    (tmp_path / "kb" / "world.ttl").write_text(world)  # a bad value in a world file: found at its line
    with pytest.raises(OntologyError, match="cup_2") as e:
        KnowledgeBase(files)
    assert (Path(str(e.value.path)).resolve(), e.value.line) == (files[5].resolve(), 8)

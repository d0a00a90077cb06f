"""A user's ontology in a namespace of its own, and a class IRI that two files declare.

The folders are written here, as a user would write them: a lab namespace ``my:`` with a
family below a packaged one and a class that shares its local name with a packaged class;
a file that redeclares the packaged ``p:mustard_bottle`` by accident (refused) or on purpose
(``pc:refinement``: one warning naming both files).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from kb import KnowledgeBase, load_kb
from kb.errors import ClassDeclarationError, OntologyError, WorldError
from kb.ontology import PACKAGED_ONTOLOGY

HEAD = """@prefix pc:   <https://w3id.org/pragmata/core#> .
@prefix p:    <https://w3id.org/pragmata/object#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
"""
MY = "http://example.org/mylab#"
MYLAB = HEAD + f"""@prefix my:   <{MY}> .

my:_pouch a owl:Class ; rdfs:subClassOf p:_squeeze_bottle ;
    rdfs:comment "A soft pouch, served by squeezing." .
my:mustard_bottle a owl:Class ; rdfs:subClassOf my:_pouch ;
    pc:mass 0.3 ;
    pc:shape [ a pc:Cylinder ; pc:radius 0.03 ; pc:height 0.19 ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.095 ] ] ;
    pc:taskFrame [ pc:name "outlet" ; pc:pose [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.19 ] ] .
my:mustard a owl:Class ; rdfs:subClassOf p:_content .

my:_pouch.serve a owl:NamedIndividual, pc:ActionTemplate ;
    pc:templateOf my:_pouch ;
    pc:action "serve" ;
    pc:body <https://w3id.org/pragmata/body#squeeze_bottle.serve> ;
    pc:header \"\"\"
        :parameters (?s - my._pouch ?g - _container ?l - _content ?m - _manipulator)
        :precondition (and (bound ?s ?m) (filled ?s ?l))
        :effect (and (filled ?g ?l) (not (filled ?s ?l)))
    \"\"\" .
"""
#: line 6 declares the packaged class again
SQUEEZE = HEAD + """
p:mustard_bottle a owl:Class ; rdfs:subClassOf p:_squeeze_bottle ;
    pc:taskFrame [ pc:name "outlet" ; pc:pose [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.19 ] ] .
"""
REFINE = HEAD + """
p:mustard_bottle a owl:Class ; rdfs:subClassOf p:_squeeze_bottle ;
    pc:refinement "our mustard comes in a squeeze bottle" ;
    pc:taskFrame [ pc:name "outlet" ; pc:pose [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.19 ] ] .
"""
YCB = PACKAGED_ONTOLOGY / "objects" / "ycb.ttl"


def folder(root: Path, name: str, text: str) -> Path:
    """A folder ``root/name`` with one Turtle file ``name.ttl``."""
    d = root / name
    d.mkdir(parents=True, exist_ok=True)
    (d / f"{name}.ttl").write_text(text)
    return d


def line_of(path: Path, text: str) -> int:
    return next(i for i, ln in enumerate(path.read_text().splitlines(), 1) if ln.startswith(text))


@pytest.fixture(scope="module")
def mylab(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return folder(tmp_path_factory.mktemp("user"), "mylab", MYLAB)


@pytest.fixture(scope="module")
def lab(mylab: Path) -> KnowledgeBase:
    return load_kb([mylab], use_env=False)


def test_classes_of_a_user_namespace_are_named_prefix_dot_local(lab: KnowledgeBase, mylab: Path) -> None:
    assert lab.ancestors("my.mustard_bottle") == ("my.mustard_bottle", "my._pouch", "_squeeze_bottle", "_bottle",
                                                  "_container", "_object")
    assert lab.ancestors("mustard_bottle") == ("mustard_bottle", "_solid", "_object")  # the packaged one, untouched
    assert lab.names.iri("my.mustard_bottle") == MY + "mustard_bottle"
    assert lab.names.name(MY + "mustard_bottle") == "my.mustard_bottle"
    assert lab.names.iri("mustard_bottle") == "https://w3id.org/pragmata/object#mustard_bottle"
    info = lab.classes["my.mustard_bottle"]
    assert info.file is not None and info.file.name == "mylab.ttl"
    assert info.line == line_of(mylab / "mylab.ttl", "my:mustard_bottle a owl:Class")
    assert lab.classes["my._pouch"].abstract and lab.classes["my._pouch"].comment.startswith("A soft pouch")
    assert lab.warnings == ()  # nothing merged, nothing overridden


def test_properties_templates_and_queries_name_user_classes(lab: KnowledgeBase, mylab: Path) -> None:
    mass, src = lab.get_prop_with_source("my.mustard_bottle", "mass")
    assert mass == pytest.approx(0.3)
    assert src is not None and src.line == line_of(mylab / "mylab.ttl", "    pc:mass 0.3")
    assert {f.name for f in lab.get_prop("my.mustard_bottle", "taskFrame")} >= {"outlet", "fill"}
    uses = {u.template.name: u.status for u in lab.templates_for("my.mustard_bottle")}
    assert uses["my._pouch.serve"] == "inherited" and uses["_squeeze_bottle.serve"] == "overridden"
    assert lab.query("SELECT ?c WHERE { ?c rdfs:subClassOf my:_pouch }").column("c") == ["my:mustard_bottle"]


def test_a_saved_world_keeps_user_classes(mylab: Path, tmp_path: Path) -> None:
    k = load_kb([mylab], use_env=False)
    k.world.add_instance("pouch", "my.mustard_bottle")
    k.world.add_instance("ycb", "mustard_bottle")
    saved = k.world.files.save(tmp_path / "w.trig")
    again = load_kb([mylab], use_env=False)
    again.world.files.load(saved)
    assert again.world.classes() == {"pouch": "my.mustard_bottle", "ycb": "mustard_bottle"}
    without = load_kb(use_env=False)
    with pytest.raises(WorldError, match=r"'pouch' is of class <http://example.org/mylab#mustard_bottle>, in a "
                                         r"namespace no loaded ontology file declares"):
        without.world.files.load(saved)


def test_a_second_declaration_of_a_packaged_class_is_refused_at_both_places(tmp_path: Path) -> None:
    d = folder(tmp_path, "squeeze", SQUEEZE)
    ycb_line = line_of(YCB, "p:mustard_bottle a owl:Class")
    with pytest.raises(ClassDeclarationError, match=rf"squeeze.ttl:6: p:mustard_bottle is already declared at "
                                                    rf"\S*ycb.ttl:{ycb_line};") as e:
        load_kb([d], use_env=False)
    assert e.value.kind == "collision" and e.value.line == 6
    assert e.value.other is not None and Path(e.value.other[0]).name == "ycb.ttl" and e.value.other[1] == ycb_line
    assert 'p:mustard_bottle pc:refinement "why"' in e.value.message  # says how to mean it


def test_adding_a_parent_without_redeclaring_is_a_declaration_too(tmp_path: Path) -> None:
    d = folder(tmp_path, "parent", HEAD + "\np:mustard_bottle rdfs:subClassOf p:_squeeze_bottle .\n")
    with pytest.raises(ClassDeclarationError, match=r"parent.ttl:6: p:mustard_bottle is already declared"):
        load_kb([d], use_env=False)


def test_a_deliberate_refinement_gives_one_warning_naming_both_files(tmp_path: Path) -> None:
    k = load_kb([folder(tmp_path, "refine", REFINE)], use_env=False)
    assert k.classes["mustard_bottle"].parents == ("_solid", "_squeeze_bottle")
    found = [w for w in k.warnings if w.kind == "refinement"]
    assert len(found) == 1
    w = found[0]
    assert w.path is not None and Path(w.path).name == "refine.ttl" and w.line == 6
    assert Path(w.others[0][0]).name == "ycb.ttl" and w.others[0][1] == line_of(YCB, "p:mustard_bottle a owl:Class")
    assert "our mustard comes in a squeeze bottle" in w.message and "ycb.ttl" in str(w)


def test_values_for_a_packaged_class_need_no_refinement_statement() -> None:
    from kbcases import KB_FIX

    k = load_kb([KB_FIX / "ontology" / "refine"], use_env=False)
    assert not [w for w in k.warnings if w.kind == "refinement"]


@pytest.mark.parametrize("text, kind, match", [
    (HEAD + '\np:no_such_class pc:refinement "x" .\n', "refinement", r"p:no_such_class pc:refinement: no file"),
    (HEAD + '@prefix my: <http://example.org/a#> .\nmy:cup a owl:Class ; pc:refinement "x" .\n', "refinement",
     r"my:cup pc:refinement: this file is the one that declares it"),
    (HEAD + "\n<http://example.org/b#cup> a owl:Class ; rdfs:subClassOf p:_object .\n", "prefix",
     r"binds no @prefix"),
    (HEAD + "@prefix My: <http://example.org/c#> .\nMy:cup a owl:Class .\n", "prefix", r"'My:' is not a lowercase"),
    (HEAD + "@prefix my: <http://example.org/d#> .\nmy:Cup a owl:Class .\n", "name", r"local name 'Cup'"),
    (HEAD + "@prefix tray: <http://example.org/e#> .\ntray:cup a owl:Class .\n", "prefix", r"'tray' is also a class"),
])
def test_bad_declarations_say_what_and_where(tmp_path: Path, text: str, kind: str, match: str) -> None:
    with pytest.raises(ClassDeclarationError, match=match) as e:
        load_kb([folder(tmp_path, "bad", text)], use_env=False)
    assert e.value.kind == kind and e.value.path is not None and Path(e.value.path).name == "bad.ttl"


def test_one_prefix_for_two_namespaces_is_refused(tmp_path: Path) -> None:
    a = folder(tmp_path, "a", HEAD + "@prefix my: <http://example.org/one#> .\nmy:cup a owl:Class .\n")
    b = folder(tmp_path, "b", HEAD + "@prefix my: <http://example.org/two#> .\nmy:mug a owl:Class .\n")
    with pytest.raises(ClassDeclarationError, match=r"b.ttl:5: @prefix my: <http://example.org/two#> names a "
                                                    r"namespace of classes, but my: already names "
                                                    r"<http://example.org/one#> at \S*a.ttl:5") as e:
        load_kb([a, b], use_env=False)
    assert e.value.kind == "prefix"


def test_the_owl_reasoner_sees_user_classes(mylab: Path) -> None:
    from kb.owl import check_owl, java_available

    if not java_available():
        pytest.fail("HermiT needs Java, which the project's environment provides")
    k = load_kb([mylab], use_env=False)
    k.world.add_instance("pouch", "my.mustard_bottle")
    report = check_owl(k)
    assert report.ok
    assert set(dict(report.memberships)["pouch"]) >= {"_squeeze_bottle", "my._pouch", "my.mustard_bottle"}


def test_a_predicate_outside_p_is_refused_at_its_line(tmp_path: Path) -> None:
    text = HEAD + f'@prefix my: <{MY}> .\nmy:hanging a owl:ObjectProperty ; pc:predicate "(hanging ?h - _object)" .\n'
    with pytest.raises(OntologyError, match=r"bad.ttl:6: predicate <http://example.org/mylab#hanging>: predicates "
                                            r"are declared in the object namespace p:"):
        load_kb([folder(tmp_path, "bad", text)], use_env=False)

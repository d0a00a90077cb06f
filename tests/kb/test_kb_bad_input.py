"""Every kind of bad input gets a message that names it (file and line, position, closest name)."""

from __future__ import annotations

from typing import Any, Callable

import pytest
from kbcases import KB_FIX, cases

from kb import KnowledgeBase, OntologyError, QueryError, SceneError, load_kb, load_scene


@pytest.mark.parametrize("case", cases("bad_input.yaml", "ontology"))
def test_bad_ontology_folder(case: dict[str, Any]) -> None:
    with pytest.raises(OntologyError, match=case["match"]):
        k = load_kb([KB_FIX / case["folder"]], use_env=False)
        if "prop" in case:
            k.get_prop(*case["prop"])


@pytest.mark.parametrize("case", cases("bad_input.yaml", "scenes"))
def test_bad_scene(case: dict[str, Any], fresh_kb: Callable[..., KnowledgeBase]) -> None:
    with pytest.raises(SceneError, match=case["match"]):
        load_scene(fresh_kb(), KB_FIX / case["scene"])


@pytest.mark.parametrize("case", cases("bad_input.yaml", "sparql"))
def test_bad_sparql(case: dict[str, Any], fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("pick_and_place")
    before = sorted(map(str, k.store.ox))
    with pytest.raises(QueryError, match=case["match"]):
        if "query" in case:
            k.query(case["query"])
        else:
            k.update(case["update"])
    assert sorted(map(str, k.store.ox)) == before  # the world is unchanged


def test_syntax_error_points_at_the_position(kb: KnowledgeBase) -> None:
    with pytest.raises(QueryError) as err:
        kb.query("SELECT ?x WHERE { ?x foo:bar ?y }")
    lines = str(err.value).splitlines()
    assert lines[1].strip() == "SELECT ?x WHERE { ?x foo:bar ?y }"
    assert lines[2].index("^") == lines[1].index("foo:bar") + len("foo:bar")


def test_missing_env_folder_says_where_it_came_from(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PRAGMATA_ONTOLOGY_PATH", "/no/such/folder")
    with pytest.raises(OntologyError, match=r"/no/such/folder: ontology folder does not exist "
                                            r"\(from PRAGMATA_ONTOLOGY_PATH\)"):
        load_kb()

"""A world saved by ``pragmata run --save-world`` loads back as a scene."""

from __future__ import annotations

from pathlib import Path

import pytest

from kb import SceneError, load_kb, load_scene

ROOT = Path(__file__).resolve().parents[2]


def test_saved_world_loads_as_scene_with_its_failures(tmp_path: Path) -> None:
    kb = load_kb()
    load_scene(kb, ROOT / "scenes" / "pick_and_place.yaml")
    kb.world.add_failure("unreachable", "small_bottle", "right_arm", reason="no IK", tried="8 grasps")
    saved = kb.world.save(tmp_path / "world.ttl")

    kb2 = load_kb()
    scene = load_scene(kb2, saved)
    assert scene.goal is None and scene.robot == "justin"
    assert kb2.world.facts() == kb.world.facts()
    assert kb2.world.pose("big_bottle") == kb.world.pose("big_bottle")
    assert [f.fact for f in kb2.world.failures()] == [("unreachable", "small_bottle", "right_arm")]


def test_saved_world_cannot_change_robot(tmp_path: Path) -> None:
    kb = load_kb()
    load_scene(kb, ROOT / "scenes" / "pick_and_place.yaml")
    saved = kb.world.save(tmp_path / "world.ttl")
    with pytest.raises(SceneError, match="keeps its robot"):
        load_scene(load_kb(), saved, robot="single_arm")


def test_malformed_saved_world_names_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "broken.ttl"
    bad.write_text("@prefix w: <https://w3id.org/pragmata/world#> .\nw:a w:b .\n")
    kb = load_kb()
    with pytest.raises(SceneError, match=r"broken\.ttl:2: world file does not parse"):
        load_scene(kb, bad)
    assert kb.world.instances() == []  # nothing half-loaded

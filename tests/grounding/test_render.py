"""Pictures of a world: PNGs of the right size that show the objects and the robot."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from grounding.render import (ARM_COLORS, VIEWS, Camera, object_colors, render_frames, render_image, render_scene,
                              scene_parts)
from kb import GroundingError, KnowledgeBase, Pose, load_kb, load_scene

ROOT = Path(__file__).resolve().parents[2]
SIZE = (480, 360)


@pytest.fixture(scope="module")
def world() -> KnowledgeBase:
    k = load_kb(use_env=False)
    load_scene(k, ROOT / "scenes" / "pick_and_place.yaml")
    return k


@pytest.fixture(scope="module")
def dispenser_world() -> KnowledgeBase:
    k = load_kb(use_env=False)
    load_scene(k, ROOT / "scenes" / "serve_ketchup_dispenser.yaml")
    return k


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG signature"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def read_rgb(path: Path) -> np.ndarray:
    from matplotlib.image import imread

    img = imread(path)
    return np.asarray(img[..., :3], dtype=float)


def colour_pixels(img: np.ndarray, rgb: tuple[float, float, float]) -> int:
    """Pixels whose colour is ``rgb`` up to brightness (flat shading and shadows only scale it)."""
    flat = img.reshape(-1, 3)
    bright = flat.sum(axis=1) > 0.25
    c = np.asarray(rgb) / np.linalg.norm(rgb)
    cos = (flat @ c) / np.maximum(np.linalg.norm(flat, axis=1), 1e-9)
    return int(np.count_nonzero(bright & (cos > 0.9993)))


def test_scene_png_has_size_objects_and_arms(world: KnowledgeBase, tmp_path: Path) -> None:
    out = render_scene(world, path=tmp_path / "scene.png", title="pick and place", size=SIZE)
    assert out == tmp_path / "scene.png"
    assert png_size(out) == SIZE
    img = read_rgb(out)
    assert img.shape == (SIZE[1], SIZE[0], 3)
    assert img.std() > 0.05, "picture is blank"
    names = ["table", "tray", "big_bottle", "small_bottle"]
    colours = object_colors(names, world.world.classes())
    assert len(set(colours.values())) == len(names), "objects must have distinct colours"
    for name in names:
        assert colour_pixels(img, colours[name]) > 30, f"{name}'s colour {colours[name]} does not appear"
    for arm_colour in ARM_COLORS:
        assert colour_pixels(img, arm_colour) > 30, "an arm is missing"


def test_scene_parts_cover_world_and_robot(world: KnowledgeBase) -> None:
    parts = {p.name: p for p in scene_parts(world)}
    assert {"table", "tray", "big_bottle", "small_bottle", "body", "right_arm", "left_arm",
            "right_arm hand", "left_arm hand"} <= set(parts)
    assert "right_arm" not in {p.name for p in scene_parts(world) if p.label == ""}
    table = parts["table"].triangles.reshape(-1, 3)
    assert table[:, 2].max() == pytest.approx(0.75)  # the table top
    bottle = parts["small_bottle"].triangles.reshape(-1, 3)
    assert bottle[:, :2].mean(axis=0) == pytest.approx((0.58, -0.42), abs=1e-6)


def test_output_is_deterministic(world: KnowledgeBase, tmp_path: Path) -> None:
    a = render_scene(world, path=tmp_path / "a.png", size=SIZE)
    b = render_scene(world, path=tmp_path / "b.png", size=SIZE)
    assert a.read_bytes() == b.read_bytes()


def test_overrides_move_objects_and_robot(world: KnowledgeBase) -> None:
    base = render_image(scene_parts(world), size=SIZE)
    moved = render_image(scene_parts(world, object_poses={"small_bottle": Pose((0.7, 0.3, 0.75))}), size=SIZE)
    assert np.abs(base - moved).max() > 0.3
    arm = render_image(scene_parts(world, robot_values={"right_arm": [0.0] * 7}), size=SIZE)
    assert np.abs(base - arm).max() > 0.3
    # the world graph itself is not changed by overrides
    assert world.world.pose("small_bottle").p == pytest.approx((0.58, -0.42, 0.75))


def test_articulated_links_follow_joint_values(dispenser_world: KnowledgeBase) -> None:
    def pump_top(jv: dict[str, dict[str, float]] | None) -> float:
        parts = {p.name: p for p in scene_parts(dispenser_world, joint_values=jv)}
        return float(parts["ketchup_dispenser"].triangles.reshape(-1, 3)[:, 2].max())

    assert pump_top({"ketchup_dispenser": {"pump_joint": 0.03}}) == pytest.approx(pump_top(None) - 0.03)


def test_views_and_a_custom_camera(world: KnowledgeBase) -> None:
    images = [render_image(scene_parts(world), view=v, size=(160, 120)) for v in VIEWS]
    images.append(render_image(scene_parts(world), view=Camera((0.5, -2.0, 1.5), (0.5, 0.0, 0.8)), size=(160, 120)))
    for img in images:
        assert img.shape == (120, 160, 3) and img.std() > 0.03


def test_frames_contact_sheet(world: KnowledgeBase, tmp_path: Path) -> None:
    frames = [({"right_arm": [0.3 * i] * 7}, {"small_bottle": Pose((0.58, -0.42 + 0.05 * i, 0.75))})
              for i in range(6)]
    out = render_frames(world, frames, path=tmp_path / "frames.png", cell_size=(160, 120))
    assert png_size(out) == (3 * 160, 2 * 120)
    img = read_rgb(out)
    cells = [img[r * 120:(r + 1) * 120, c * 160:(c + 1) * 160] for r in range(2) for c in range(3)]
    assert all(cell.std() > 0.03 for cell in cells)
    assert np.abs(cells[0] - cells[5]).max() > 0.3, "frames should differ"
    titled = render_frames(world, frames[:4], path=tmp_path / "t.png", cell_size=(160, 120), title="motion",
                           titles=list("abcd"), columns=2)
    w, h = png_size(titled)
    assert w == 2 * 160 and h > 2 * 120


@pytest.mark.parametrize("kwargs, message", [
    ({"object_poses": {"nope": Pose()}}, r"object_poses names 'nope', not a drawable object"),
    ({"joint_values": {"tray": {"hinge": 0.1}}}, r"joint values for 'tray' name 'hinge'"),
    ({"robot_values": {"elbow": 1.0}}, r"robot_values names 'elbow'"),
    ({"robot_values": {"right_arm": [0.0] * 3}}, r"robot_values\['right_arm'\] has 3 values"),
    ({"view": "sideways"}, r"unknown view 'sideways'; views: front_left"),
    ({"robot": "r2d2"}, r"unknown robot 'r2d2'"),
])
def test_bad_input_is_named(world: KnowledgeBase, tmp_path: Path, kwargs: dict, message: str) -> None:
    with pytest.raises(GroundingError, match=message):
        render_scene(world, path=tmp_path / "x.png", size=(64, 48), **kwargs)


def test_bad_frames(world: KnowledgeBase, tmp_path: Path) -> None:
    with pytest.raises(GroundingError, match="at least one frame"):
        render_frames(world, [], path=tmp_path / "f.png")
    with pytest.raises(GroundingError, match=r"frame 1: expected \(robot_values, object_poses"):
        render_frames(world, [(None, None), "home"], path=tmp_path / "f.png")  # type: ignore[list-item]
    with pytest.raises(GroundingError, match="2 titles for 1 frames"):
        render_frames(world, [(None, None)], path=tmp_path / "f.png", titles=["a", "b"])

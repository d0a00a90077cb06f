"""The executed motion as keyframes (``RunResult.motion``) and its contact sheet (``render_frames``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from grounding.render import render_frames
from kb import load_kb, load_scene
from reasoner.run import run_task

SCENES = Path(__file__).resolve().parent.parent / "scenes"


def test_serve_ketchup_bottle_motion_frames(tmp_path: Path) -> None:
    kb = load_kb(use_env=False)
    sc = load_scene(kb, SCENES / "serve_ketchup_bottle.yaml")
    result = run_task(kb, sc.goal or "", seed=0, scene=sc.name)
    assert result.success, result.message
    motion = result.motion
    assert len(motion) >= 6 and len(result.motion_labels) == len(motion)
    names = sorted(motion[0][0])
    configs = [np.array([robot[j] for j in names]) for robot, _, _ in motion]
    assert all(np.abs(a - b).max() > 1e-6 for a, b in zip(configs, configs[1:])), "consecutive keyframes are the same"
    assert dict(motion[-1][0]) == dict(result.final_robot)
    assert motion[-1][1]["ketchup_bottle"].distance(kb.world.pose("ketchup_bottle"))[0] <= 0.001
    assert motion[0][1]["ketchup_bottle"].distance(kb.world.pose("ketchup_bottle"))[0] > 0.05  # it did move
    picks = np.linspace(0, len(motion) - 1, 6).round().astype(int)
    out = render_frames(kb, [motion[k] for k in picks], path=tmp_path / "motion.png", cell_size=(160, 120),
                        titles=[result.motion_labels[k] for k in picks], title="serve ketchup bottle")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

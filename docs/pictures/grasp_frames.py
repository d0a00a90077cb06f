"""Draw docs/pictures/grasp_frames.png: the grasp frame convention, and generated grasps on two objects.

Run from the repository root: ``python docs/pictures/grasp_frames.py``. Left: the
two-finger hand in its tool frame (dimensions from ``ontology/hands.ttl``).
Middle: the cereal box's box grasps (tests/fixtures/objects). Right: the YCB
mustard bottle's best antipodal grasps. Axes: x red, y green (closing), z blue
(approach).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from kb import load_kb  # noqa: E402
from kb.grasps import object_mesh  # noqa: E402
from kb.pose import Pose  # noqa: E402

COLORS = ("tab:red", "tab:green", "tab:blue")


def box_faces(lo: np.ndarray, hi: np.ndarray, pose: Pose) -> list[np.ndarray]:
    c = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    c = c @ pose.rotation().T + np.asarray(pose.p)
    idx = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    return [c[list(i)] for i in idx]


def hand(ax, pose: Pose, opening: float, spec, alpha: float = 0.35) -> None:  # noqa: ANN001
    """The palm and both fingers of a parallel hand whose tool frame is at ``pose``."""
    back = -(spec.finger_depth - spec.tcp_inset)  # palm surface along z
    w = spec.finger_width / 2
    t = 0.012
    parts = [
        (np.array([-w * 1.6, -opening / 2 - t, back - 0.03]), np.array([w * 1.6, opening / 2 + t, back])),  # palm
        (np.array([-w, opening / 2, back]), np.array([w, opening / 2 + t, spec.tcp_inset])),  # finger +y
        (np.array([-w, -opening / 2 - t, back]), np.array([w, -opening / 2, spec.tcp_inset])),  # finger -y
    ]
    for lo, hi in parts:
        ax.add_collection3d(Poly3DCollection(box_faces(lo, hi, pose), facecolor="0.6", edgecolor="0.3",
                                             linewidths=0.3, alpha=alpha))


def frame(ax, pose: Pose, length: float, width: float = 2.0) -> None:  # noqa: ANN001
    o = np.asarray(pose.p)
    r = pose.rotation()
    for i in range(3):
        e = o + r[:, i] * length
        ax.plot(*zip(o, e), color=COLORS[i], linewidth=width)


def equal(ax, centre: np.ndarray, half: float) -> None:  # noqa: ANN001
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))


def main() -> None:
    kb = load_kb([ROOT / "tests" / "fixtures" / "objects" / "ontology"], use_env=False)
    spec = kb.hand_spec("two_finger")
    fig = plt.figure(figsize=(15, 5.2))

    ax = fig.add_subplot(1, 3, 1, projection="3d")
    hand(ax, Pose(), 0.08, spec, alpha=0.5)
    frame(ax, Pose(), 0.06, 3.0)
    ax.plot([0, 0], [-0.04, 0.04], [0, 0], "k:", linewidth=1)
    ax.text(0, 0, 0.068, "z: approach", color=COLORS[2])
    ax.text(0, 0.062, 0.0, "y: closing", color=COLORS[1])
    ax.text(0.062, 0, 0.0, "x = y × z", color=COLORS[0])
    ax.text(0, -0.05, -0.075, f"palm at z = -{spec.finger_depth - spec.tcp_inset:.3f}\n"
            f"tips at z = +{spec.tcp_inset:.3f}\nmax opening {spec.max_opening:.2f} m", fontsize=8)
    ax.set_title("tool frame of a two-finger hand\n(grasp frame = this frame in the object frame)")
    equal(ax, np.array([0, 0, -0.01]), 0.07)
    ax.view_init(elev=20, azim=35)

    for k, (cls, title, n) in enumerate((("cereal_box", "cereal_box: pc:BoxGrasps", 8),
                                         ("mustard_bottle", "mustard_bottle (YCB): pc:AntipodalGrasps, best 4", 4))):
        ax = fig.add_subplot(1, 3, 2 + k, projection="3d")
        geo = kb.get_prop(cls, "geometry")
        mesh = object_mesh(geo)
        ax.add_collection3d(Poly3DCollection(np.asarray(mesh.triangles), facecolor="wheat", edgecolor="none",
                                             alpha=0.35))
        grasps = kb.get_prop(cls, "graspSet", key="two_finger")[:n]
        for g in grasps:
            frame(ax, g.grasp_frame, 0.04)
            ax.plot(*zip(g.approach_frame.p, g.grasp_frame.p), "k--", linewidth=0.6)
            ax.text(*g.approach_frame.p, g.name, fontsize=6)
        hand(ax, grasps[0].grasp_frame, grasps[0].pre_grasp, spec)
        lo, hi = mesh.bounds
        equal(ax, (lo + hi) / 2, float(max(hi - lo)) * 0.8)
        ax.set_title(f"{title}\n(dashed: approach frame → grasp frame; hand at rank 0)")
        ax.view_init(elev=22, azim=-60)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    out = ROOT / "docs" / "pictures" / "grasp_frames.png"
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()

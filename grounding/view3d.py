"""An interactive 3D view of a run: one self-contained HTML page that plays the trace's trajectories (three.js).

:func:`view_html` replays the trace (:func:`grounding.replay.replay`), samples
it at ``fps`` and writes, per *mesh* (every robot link with collision shapes,
every link of every object), its triangles once in the mesh's own frame and its
pose in every frame (object link poses from the recorded object poses and joint
values; robot link poses by forward kinematics). The page draws them with
three.js (orbit with the mouse, a slider, play/pause, the attempt being
executed as a caption) and loads nothing from the network: three.js r160 is
vendored in ``grounding/vendor/three`` and inlined as ``data:`` ES modules
through an import map.

Why three.js: it is the standard WebGL library, ships as one ES module file
with an orbit control, and needs no server — unlike viser or meshcat, which
serve the scene from a running Python process over a websocket, so a page of
theirs is not a file one can keep beside a trace. The page exposes
``window.pragmataViewer`` (``meshes``, ``frames``, ``show(k)``, ``pose(name)``)
for tests and scripts.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from kb.errors import GroundingError
from kb.resources import package_path
from kb.values import Geometry

from .replay import frames_at, replay

if TYPE_CHECKING:
    from kb.knowledge import KnowledgeBase

__all__ = ["scene_data", "view_html", "write_view"]

VENDOR = package_path("grounding", "vendor", "three")  # package data


def _q(values: Any, nd: int = 5) -> list[float]:
    return [round(float(v), nd) for v in values]


def scene_data(kb: "KnowledgeBase", trace: Mapping[str, Any], *, fps: float = 10.0,
               max_frames: int = 200) -> dict[str, Any]:
    """Meshes (name, colour, triangles in the mesh frame) and, per frame, time, caption and every mesh's pose.

    A pose is ``[x, y, z, qw, qx, qy, qz]``, or ``null`` while the mesh's object is out of the world.
    """
    from .render import ARM_COLORS, HAND_DARKEN, ROBOT_BODY, _robot_kit, object_colors, shape_triangles
    from .world_scene import robot_description

    frames = frames_at(replay(trace, step=0.05), fps, max_frames=max_frames)
    robot = str(trace["robot"])
    model, links = _robot_kit(robot_description(kb, robot))  # the robot's collision shapes per link, as the pictures draw them
    meshes: list[dict[str, Any]] = []
    for link, group, tris in links:
        if group == "body":
            color = ROBOT_BODY
        else:
            base = ARM_COLORS[model.arms.index(group.split()[0]) % len(ARM_COLORS)]
            color = tuple(c * HAND_DARKEN for c in base) if group.endswith("hand") else base  # type: ignore[assignment]
        meshes.append({"name": link, "object": robot, "color": _q(color, 3), "positions": _q(tris.reshape(-1), 4)})
    geometries: dict[str, Geometry] = {}
    for name in kb.world.classes():
        geom = kb.get_prop(name, "geometry", default=None)
        if isinstance(geom, Geometry) and geom.shapes and any(name in f.poses for f in frames):
            geometries[name] = geom
    colors = object_colors(list(geometries), kb.world.classes())
    object_links: list[tuple[str, str]] = []
    for name, geom in sorted(geometries.items()):
        for link in sorted({s.link for s in geom.shapes}):
            chunks = [shape_triangles(s) for s in geom.shapes if s.link == link]
            meshes.append({"name": f"{name}/{link}" if link != "base" else name, "object": name,
                           "color": _q(colors[name], 3), "positions": _q(np.concatenate(chunks).reshape(-1), 4)})
            object_links.append((name, link))
    out_frames = []
    for f in frames:
        poses: list[list[float] | None] = []
        for link, _, _ in links:
            p = model.link_pose(link, {**model.home_values(), **dict(f.robot)})
            poses.append(_q((*p.p, *p.q)))
        for name, link in object_links:
            if name not in f.poses:
                poses.append(None)
                continue
            p = f.poses[name] * geometries[name].link_pose(link, dict(f.joints.get(name, {})))
            poses.append(_q((*p.p, *p.q)))
        out_frames.append({"t": round(f.time, 3), "caption": f.caption, "poses": poses})
    return {"title": f"{trace.get('scene') or 'run'}: {trace.get('goal', '')}", "robot": robot, "meshes": meshes,
            "frames": out_frames}


def _module(path: Path) -> str:
    return "data:text/javascript;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


_JS = r"""
import * as THREE from 'three';
import { OrbitControls } from 'three/orbit';
const data = JSON.parse(document.getElementById('scene-data').textContent);
const view = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
renderer.setPixelRatio(1);
renderer.setSize(view.clientWidth, view.clientHeight);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xeeeeee);
THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
const camera = new THREE.PerspectiveCamera(35, view.clientWidth / view.clientHeight, 0.05, 50);
camera.up.set(0, 0, 1);
camera.position.set(2.3, 1.0, 2.3);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0.45, -0.08, 0.88);
controls.update();
scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.4);
sun.position.set(1.5, 1.0, 4.0);
scene.add(sun);
const grid = new THREE.GridHelper(6, 12, 0x999999, 0xcccccc);
grid.rotation.x = Math.PI / 2;
scene.add(grid);
const meshes = data.meshes.map(m => {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(m.positions, 3));
  g.computeVertexNormals();
  const mat = new THREE.MeshLambertMaterial({color: new THREE.Color(m.color[0], m.color[1], m.color[2]),
                                             side: THREE.DoubleSide});
  const mesh = new THREE.Mesh(g, mat);
  mesh.name = m.name;
  scene.add(mesh);
  return mesh;
});
const slider = document.getElementById('frame');
const caption = document.getElementById('caption');
slider.max = data.frames.length - 1;
function show(k) {
  const f = data.frames[k];
  f.poses.forEach((p, i) => {
    const mesh = meshes[i];
    mesh.visible = p !== null;
    if (p !== null) { mesh.position.set(p[0], p[1], p[2]); mesh.quaternion.set(p[4], p[5], p[6], p[3]); }
  });
  slider.value = k;
  caption.textContent = `t = ${f.t.toFixed(2)} s  ${f.caption}  (frame ${k + 1}/${data.frames.length})`;
  renderer.render(scene, camera);
}
let playing = false, current = 0, last = 0;
const button = document.getElementById('play');
button.addEventListener('click', () => { playing = !playing; button.textContent = playing ? 'pause' : 'play'; });
slider.addEventListener('input', () => { current = Number(slider.value); show(current); });
controls.addEventListener('change', () => renderer.render(scene, camera));
function tick(now) {
  if (playing && now - last > 100) {
    last = now;
    current = (current + 1) % data.frames.length;
    show(current);
  }
  requestAnimationFrame(tick);
}
show(0);
requestAnimationFrame(tick);
window.pragmataViewer = {
  meshes: meshes.length, frames: data.frames.length, show: k => { current = k; show(k); },
  pose: name => { const m = scene.getObjectByName(name);
                  return m ? [m.position.x, m.position.y, m.position.z, m.visible] : null; },
  canvas: renderer.domElement,
};
"""


def view_html(kb: "KnowledgeBase", trace: Mapping[str, Any], *, fps: float = 10.0, max_frames: int = 200) -> str:
    """The page (see the module docstring).

    :raises GroundingError: for a trace without motion, or a missing vendored three.js.
    """
    three, orbit = VENDOR / "three.module.min.js", VENDOR / "OrbitControls.js"
    if not three.exists() or not orbit.exists():
        raise GroundingError(f"three.js is missing from {VENDOR} (see its README.md)")
    data = scene_data(kb, trace, fps=fps, max_frames=max_frames)
    imports = json.dumps({"imports": {"three": _module(three), "three/orbit": _module(orbit)}})
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    title = html.escape(data["title"])
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{title} (3D)</title><style>body{{margin:0;overflow:hidden;font-family:system-ui,sans-serif}}"
            "#bar{padding:.4em .8em;background:#f4f4f4;border-bottom:1px solid #ccc}"
            "#view{width:100vw;height:calc(100vh - 3em)}#frame{width:40%;vertical-align:middle}</style>"
            f"<script type=\"importmap\">{imports}</script></head><body>"
            f"<div id=\"bar\"><b>{title}</b> <button id=\"play\">play</button> "
            "<input id=\"frame\" type=\"range\" min=\"0\" value=\"0\"> <span id=\"caption\"></span></div>"
            "<div id=\"view\"></div>"
            f"<script id=\"scene-data\" type=\"application/json\">{payload}</script>"
            f"<script type=\"module\">{_JS}</script></body></html>\n")


def write_view(kb: "KnowledgeBase", trace: Mapping[str, Any], path: str | Path, **options: Any) -> Path:
    """Write :func:`view_html` to ``path``."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(view_html(kb, trace, **options), encoding="utf-8")
    return out

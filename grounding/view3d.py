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

The failed attempts: a list (``select#attempt``) holds the executed motion and
every failed attempt of every plan; choosing one shows its reason
(``#reason``: the operation it failed at and the sentence of its structured
reason) and plays the motion it planned before it failed (the attempt's
``motion`` in the trace, :func:`grounding.keyframes.attempt_motion`), or says
that it planned none (its goal check failed before any motion was planned).
A run that grounded no plan is shown by its failed attempts alone.

Why three.js: it is the standard WebGL library, ships as one ES module file
with an orbit control, and needs no server — unlike viser or meshcat, which
serve the scene from a running Python process over a websocket, so a page of
theirs is not a file one can keep beside a trace. The page exposes
``window.pragmataViewer`` (``meshes``, ``frames``, ``show(k)``, ``pose(name)``,
``attempts``, ``select(id)``, ``chosen``, ``target``)
for tests and scripts.

A mobile robot's base drives metres away: the camera follows it as the
films do (:func:`grounding.animate.following`). Each frame carries where the
base stands (:func:`base_path`, its x and y joints), and the page moves the
camera and its orbit target by the base's displacement since the frame shown
before, so the view the user orbited to rides along with the robot.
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
from .trace import stood

if TYPE_CHECKING:
    from kb.knowledge import KnowledgeBase

__all__ = ["base_path", "scene_data", "view_html", "write_view"]

VENDOR = package_path("grounding", "vendor", "three")  # package data


def _q(values: Any, nd: int = 5) -> list[float]:
    return [round(float(v), nd) for v in values]


#: frames of one failed attempt's planned motion in the view (at most)
ATTEMPT_FRAMES = 60


def _failed_attempts(trace: Mapping[str, Any]) -> list[tuple[str, Mapping[str, Any]]]:
    """Every failed attempt of every plan with its plan's label, in order."""
    from .trace import plan_label

    return [(plan_label(int(p["replan"])), a) for p in trace.get("plans", ()) for a in p["attempts"]
            if a["outcome"] == "failed"]


def base_path(frames: Any) -> list[list[float]] | None:
    """Per frame, where a mobile base stands (its x and y joint values, metres): what the camera follows;
    ``None`` for a robot without base joints, whose camera stays where the user puts it."""
    from .robots.prepare import BASE_JOINTS

    frames = list(frames)
    if not frames or not any(BASE_JOINTS[0] in f.robot for f in frames):
        return None
    return [_q((f.robot.get(BASE_JOINTS[0], 0.0), f.robot.get(BASE_JOINTS[1], 0.0)), 4) for f in frames]


def scene_data(kb: "KnowledgeBase", trace: Mapping[str, Any], *, fps: float = 10.0,
               max_frames: int = 200) -> dict[str, Any]:
    """Meshes (name, colour, triangles in the mesh frame); per frame of the executed motion, time, caption and
    every mesh's pose; and the failed attempts (``attempts``: id, plan, step, alternative, operation, reason,
    and the frames of the motion it planned before it failed, if any). A mobile robot's frames carry where its
    base stands (``base``: x, y; :func:`base_path`), what the camera follows.

    A pose is ``[x, y, z, qw, qx, qy, qz]``, or ``null`` while the mesh's object is out of the world.

    :raises GroundingError: for a trace with neither an executed motion nor a failed attempt's motion.
    """
    from .render import ARM_COLORS, HAND_DARKEN, ROBOT_BODY, _robot_kit, object_colors, shape_triangles
    from .world_scene import robot_description

    failed = _failed_attempts(trace)
    planned = {a["id"]: frames_at(replay({"motion": a["motion"]}, step=0.05), fps, max_frames=ATTEMPT_FRAMES)
               for _, a in failed if a.get("motion")}
    if trace.get("motion") or not planned:  # replay names a trace without any motion
        frames = frames_at(replay(trace, step=0.05), fps, max_frames=max_frames)
    else:
        frames = []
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
    every = [*frames, *(f for fs in planned.values() for f in fs)]
    geometries: dict[str, Geometry] = {}
    for name in kb.world.classes():
        geom = kb.get_prop(name, "geometry", default=None)
        if isinstance(geom, Geometry) and geom.shapes and any(name in f.poses for f in every):
            geometries[name] = geom
    colors = object_colors(list(geometries), kb.world.classes())
    object_links: list[tuple[str, str]] = []
    for name, geom in sorted(geometries.items()):
        for link in sorted({s.link for s in geom.shapes}):
            chunks = [shape_triangles(s) for s in geom.shapes if s.link == link]
            meshes.append({"name": f"{name}/{link}" if link != "base" else name, "object": name,
                           "color": _q(colors[name], 3), "positions": _q(np.concatenate(chunks).reshape(-1), 4)})
            object_links.append((name, link))

    def posed(fs: Any) -> list[dict[str, Any]]:
        out = []
        for f in fs:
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
            out.append({"t": round(f.time, 3), "caption": f.caption, "poses": poses})
        for frame, at in zip(out, base_path(fs) or ()):
            frame["base"] = at
        return out

    attempts = []
    for plan, a in failed:
        reason = a.get("reason") or {}
        attempts.append({"id": a["id"], "plan": plan, "step": a["step"],
                         "alternative": a["alternative"] + stood(a.get("params") or {}),
                         "op": a.get("op", ""), "kind": reason.get("kind", ""), "reason": reason.get("text", ""),
                         "frames": posed(planned.get(a["id"], ()))})
    return {"title": f"{trace.get('scene') or 'run'}: {trace.get('goal', '')}", "robot": robot, "meshes": meshes,
            "frames": posed(frames), "attempts": attempts}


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
const choice = document.getElementById('attempt');
const why = document.getElementById('reason');
let frames = data.frames, chosen = 'run';
data.attempts.forEach(a => {
  const o = document.createElement('option');
  o.value = a.id;
  o.textContent = `${a.plan}, step ${a.step + 1}: ${a.id} [${a.alternative}] failed: ${a.kind}` +
                  (a.frames.length ? '' : ' (no motion planned)');
  choice.appendChild(o);
});
if (!data.frames.length) choice.querySelector('option[value=run]').disabled = true;
let followed = [0, 0];  // where the base stood in the frame shown before: the camera moves with it
function follow(f) {
  if (!f.base) return;
  const dx = f.base[0] - followed[0], dy = f.base[1] - followed[1];
  camera.position.x += dx; camera.position.y += dy;
  controls.target.x += dx; controls.target.y += dy;
  controls.update();
  followed = f.base;
}
function show(k) {
  const f = frames[k];
  follow(f);
  f.poses.forEach((p, i) => {
    const mesh = meshes[i];
    mesh.visible = p !== null;
    if (p !== null) { mesh.position.set(p[0], p[1], p[2]); mesh.quaternion.set(p[4], p[5], p[6], p[3]); }
  });
  slider.value = k;
  caption.textContent = `t = ${f.t.toFixed(2)} s  ${f.caption}  (frame ${k + 1}/${frames.length})`;
  renderer.render(scene, camera);
}
let playing = false, current = 0, last = 0;
function select(id) {
  const a = data.attempts.find(x => x.id === id);
  chosen = a ? a.id : 'run';
  choice.value = chosen;
  if (!a) {
    why.textContent = '';
  } else {
    why.textContent = `${a.id} failed at ${a.op || 'its goal check'}: ${a.reason}` + (a.frames.length ?
      ' Shown: what it planned before it failed.' : ' It planned no motion before it failed.');
  }
  if (a && a.frames.length) frames = a.frames; else if (data.frames.length) frames = data.frames;
  slider.max = frames.length - 1;
  current = 0;
  show(0);
}
const button = document.getElementById('play');
button.addEventListener('click', () => { playing = !playing; button.textContent = playing ? 'pause' : 'play'; });
slider.addEventListener('input', () => { current = Number(slider.value); show(current); });
choice.addEventListener('change', () => select(choice.value));
controls.addEventListener('change', () => renderer.render(scene, camera));
function tick(now) {
  if (playing && now - last > 100) {
    last = now;
    current = (current + 1) % frames.length;
    show(current);
  }
  requestAnimationFrame(tick);
}
select(data.frames.length ? 'run' : (data.attempts.find(a => a.frames.length) || {id: 'run'}).id);
requestAnimationFrame(tick);
window.pragmataViewer = {
  meshes: meshes.length, get frames() { return frames.length; }, show: k => { current = k; show(k); },
  pose: name => { const m = scene.getObjectByName(name);
                  return m ? [m.position.x, m.position.y, m.position.z, m.visible] : null; },
  canvas: renderer.domElement, select: select, get chosen() { return chosen; },
  attempts: data.attempts.map(a => a.id), get target() { return controls.target.toArray(); },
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
            "#view{width:100vw;height:calc(100vh - 4.5em)}#reason{color:#b3261e}#frame{width:40%;vertical-align:middle}</style>"
            f"<script type=\"importmap\">{imports}</script></head><body>"
            f"<div id=\"bar\"><b>{title}</b> <button id=\"play\">play</button> "
            "<input id=\"frame\" type=\"range\" min=\"0\" value=\"0\"> <span id=\"caption\"></span><br>"
            "<label>show <select id=\"attempt\"><option value=\"run\">the executed motion</option></select></label> "
            "<span id=\"reason\"></span></div>"
            "<div id=\"view\"></div>"
            f"<script id=\"scene-data\" type=\"application/json\">{payload}</script>"
            f"<script type=\"module\">{_JS}</script></body></html>\n")


def write_view(kb: "KnowledgeBase", trace: Mapping[str, Any], path: str | Path, **options: Any) -> Path:
    """Write :func:`view_html` to ``path``."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(view_html(kb, trace, **options), encoding="utf-8")
    return out

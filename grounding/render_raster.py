"""A small CPU z-buffer rasterizer for :mod:`grounding.render`: triangles in, an RGB image out.

Why not SAPIEN's renderer: see :mod:`grounding.render`. Why not matplotlib's
3-D axes: they sort whole polygons back to front (painter's algorithm), which
draws a big table face over the bottles standing on it. Here every pixel keeps
the nearest surface (a depth buffer), so occlusion is exact.

Pipeline: cull faces turned away from the camera, project the rest with a
pinhole camera, rasterize each triangle into a depth / face-index buffer at
``supersample`` times the output resolution, shade each face flat (a key light
from above plus a head light), draw a checkered floor at ``z = 0`` where no
surface was hit, darken outline pixels (where the part, the face orientation
or the depth jumps) and average down to the output size (anti-aliasing).
Shadows: a second depth pass seen straight from above gives a height map;
a visible upward-facing point lower than the height map at its ``(x, y)`` lies
in the shadow of a light overhead, which shows how high a held object is above the table.

Everything is deterministic: the same triangles give the same bytes.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

BACKGROUND = np.array([0.965, 0.970, 0.980])
FLOOR_LIGHT = np.array([0.87, 0.87, 0.86])
FLOOR_DARK = np.array([0.80, 0.80, 0.79])
FLOOR_TILE = 0.5  # metres
FLOOR_EXTENT = 3.0  # the floor ends this far from the origin
KEY_LIGHT = np.array([0.35, 0.55, 1.0]) / np.linalg.norm([0.35, 0.55, 1.0])
SHADOW_CELL = 0.005  # metres per height-map cell
SHADOW_DARKEN = 0.72


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: where it is, what it looks at, which way is up, vertical field of view.

    :param eye: camera position (world, metres).
    :param target: the point at the image centre.
    :param up: world direction that appears upwards.
    :param fov_deg: vertical field of view in degrees.
    """

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov_deg: float = 40.0

    def __post_init__(self) -> None:
        f = np.subtract(self.target, self.eye)
        if np.linalg.norm(f) < 1e-9:
            raise ValueError(f"camera eye {self.eye} and target {self.target} coincide")
        if np.linalg.norm(np.cross(f, self.up)) < 1e-9:
            raise ValueError(f"camera up {self.up} is parallel to the viewing direction")
        if not 1.0 <= self.fov_deg <= 150.0:
            raise ValueError(f"camera field of view {self.fov_deg} must be within 1..150 degrees")

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, forward) unit vectors in world coordinates."""
        fwd = np.subtract(self.target, self.eye).astype(float)
        fwd /= np.linalg.norm(fwd)
        right = np.cross(fwd, self.up)
        right /= np.linalg.norm(right)
        return right, np.cross(right, fwd), fwd

    def focal(self, height: int) -> float:
        """Focal length in pixels for an image ``height`` pixels high."""
        return (height / 2.0) / math.tan(math.radians(self.fov_deg) / 2.0)


@dataclass(frozen=True)
class Triangles:
    """Triangles to draw: world vertices ``(n, 3, 3)``, a part index per triangle, a colour per part."""

    vertices: np.ndarray
    part: np.ndarray
    colors: np.ndarray  # (parts, 3) RGB in 0..1


def _rasterize(xy: np.ndarray, inv_depth: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Depth-test triangles ``xy`` ``(n, 3, 2)`` (pixel coordinates) into buffers.

    ``inv_depth`` ``(n, 3)`` is 1 / depth per vertex: linear in screen space,
    larger is nearer. Returns (inverse-depth buffer, face-index buffer; -1 = none).
    """
    wbuf = np.zeros((height, width))
    fbuf = np.full((height, width), -1, dtype=np.int64)
    lo = np.floor(xy.min(axis=1) - 0.5).astype(int)
    hi = np.ceil(xy.max(axis=1) + 0.5).astype(int)
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, (width, height))
    for i in range(len(xy)):
        x0, y0 = lo[i]
        x1, y1 = hi[i]
        if x1 <= x0 or y1 <= y0:
            continue
        (ax, ay), (bx, by), (cx, cy) = xy[i]
        area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
        if abs(area) < 1e-12:
            continue
        px = np.arange(x0, x1) + 0.5
        py = (np.arange(y0, y1) + 0.5)[:, None]
        l0 = ((bx - px) * (cy - py) - (by - py) * (cx - px)) / area
        l1 = ((cx - px) * (ay - py) - (cy - py) * (ax - px)) / area
        l2 = 1.0 - l0 - l1
        inside = (l0 >= -1e-9) & (l1 >= -1e-9) & (l2 >= -1e-9)
        w = l0 * inv_depth[i, 0] + l1 * inv_depth[i, 1] + l2 * inv_depth[i, 2]
        sub_w = wbuf[y0:y1, x0:x1]
        upd = inside & (w > sub_w)
        sub_w[upd] = w[upd]
        fbuf[y0:y1, x0:x1][upd] = i
    return wbuf, fbuf


def _height_map(tris: np.ndarray, bounds: tuple[float, float, float, float]) -> np.ndarray:
    """Highest surface ``z`` per ``SHADOW_CELL`` over ``bounds`` (x0, y0, x1, y1), seen from above; -inf if none."""
    x0, y0, x1, y1 = bounds
    nx = max(1, int(math.ceil((x1 - x0) / SHADOW_CELL)))
    ny = max(1, int(math.ceil((y1 - y0) / SHADOW_CELL)))
    xy = np.stack([(tris[..., 0] - x0) / SHADOW_CELL, (tris[..., 1] - y0) / SHADOW_CELL], axis=-1)
    # z + 10 keeps the "depth" positive; the rasterizer keeps the largest value (the highest surface)
    wbuf, fbuf = _rasterize(xy, tris[..., 2] + 10.0, nx, ny)
    return np.where(fbuf >= 0, wbuf - 10.0, -np.inf)


def _rays(camera: Camera, w_px: int, h_px: int, pix: np.ndarray) -> np.ndarray:
    """World directions (unit depth along the view axis) through flat pixel indices ``pix``."""
    right, up, fwd = camera.basis()
    f = camera.focal(h_px)
    px = ((pix % w_px) + 0.5 - w_px / 2.0) / f
    py = (h_px / 2.0 - ((pix // w_px) + 0.5)) / f
    return fwd + px[:, None] * right + py[:, None] * up


@functools.lru_cache(maxsize=3)
def _backdrop(camera: Camera, w_px: int, h_px: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What a camera sees with nothing in front of it (it depends on nothing else, so it is cached).

    :returns: flat RGB ``(n, 3)``, whether each pixel sees the floor, and where (``(n, 2)`` x y).
    """
    eye = np.asarray(camera.eye, dtype=float)
    ray = _rays(camera, w_px, h_px, np.arange(w_px * h_px))
    down = ray[:, 2] < -1e-9
    t = np.where(down, -eye[2] / np.where(down, ray[:, 2], -1.0), 0.0)
    xy = (eye[:2] + t[:, None] * ray[:, :2]).astype(np.float32)
    floor = down & (np.abs(xy[:, 0]) < FLOOR_EXTENT) & (np.abs(xy[:, 1]) < FLOOR_EXTENT)
    checker = (np.floor(xy[:, 0] / FLOOR_TILE) + np.floor(xy[:, 1] / FLOOR_TILE)) % 2 == 0
    rgb = np.empty((w_px * h_px, 3), dtype=np.float32)
    rgb[:] = BACKGROUND
    rgb[floor & checker] = FLOOR_LIGHT
    rgb[floor & ~checker] = FLOOR_DARK
    for a in (rgb, floor, xy):
        a.setflags(write=False)
    return rgb, floor, xy


def render(tris: Triangles, camera: Camera, width: int, height: int, *, supersample: int = 2,
           shadows: bool = True) -> np.ndarray:
    """Draw ``tris`` seen by ``camera`` into an ``(height, width, 3)`` float RGB image.

    :param supersample: render at this many times the resolution and average down.
    :param shadows: darken upward-facing surfaces below others (light straight overhead).
    """
    s = max(1, int(supersample))
    w_px, h_px = width * s, height * s
    right, up, fwd = camera.basis()
    eye = np.asarray(camera.eye, dtype=float)
    f = camera.focal(h_px)

    v = tris.vertices
    normals = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    norm = np.linalg.norm(normals, axis=1)
    keep = norm > 1e-14
    normals[keep] /= norm[keep, None]
    facing = np.einsum("ij,ij->i", normals, eye - v.mean(axis=1)) > 0
    rel = v - eye
    depth = rel @ fwd
    keep &= facing & (depth.min(axis=1) > 0.05)
    idx = np.nonzero(keep)[0]
    vk, dk = rel[idx], depth[idx]
    xy = np.stack([w_px / 2.0 + f * (vk @ right) / dk, h_px / 2.0 - f * (vk @ up) / dk], axis=-1)
    wbuf, fbuf = _rasterize(xy, 1.0 / dk, w_px, h_px)

    # flat shading: one colour per drawn face
    nk = normals[idx]
    shade = 0.38 + 0.47 * np.clip(nk @ KEY_LIGHT, 0.0, None) + 0.22 * np.clip(nk @ -fwd, 0.0, None)
    face_rgb = (tris.colors[tris.part[idx]] * np.clip(shade, 0.0, 1.05)[:, None]).astype(np.float32)
    part_k = tris.part[idx]

    flat_f = fbuf.ravel()
    hit = flat_f >= 0
    on = np.flatnonzero(hit)
    off = np.flatnonzero(~hit)
    image = np.empty((h_px * w_px, 3), dtype=np.float32)
    image[on] = face_rgb[flat_f[on]]

    backdrop, floor_mask, floor_xy = _backdrop(camera, w_px, h_px)
    image[off] = backdrop[off]
    floor_off = off[floor_mask[off]]

    if shadows and len(v):
        mins, maxs = v.reshape(-1, 3).min(axis=0), v.reshape(-1, 3).max(axis=0)
        bounds = (mins[0] - SHADOW_CELL, mins[1] - SHADOW_CELL, maxs[0] + SHADOW_CELL, maxs[1] + SHADOW_CELL)
        hmap = _height_map(v[normals[:, 2] > 1e-6], bounds)  # the highest surface at (x, y) faces up
        # only surfaces facing up receive shadows: a side wall is never "below" its own top
        up_on = on[nk[flat_f[on], 2] > 0.3]
        z_on = 1.0 / wbuf.ravel()[up_on]
        pts_on = eye + _rays(camera, w_px, h_px, up_on) * z_on[:, None]
        pts = np.zeros((len(up_on) + len(floor_off), 3))
        pts[:len(up_on)] = pts_on
        pts[len(up_on):, :2] = floor_xy[floor_off]
        pix = np.concatenate([up_on, floor_off])
        cx = np.floor((pts[:, 0] - bounds[0]) / SHADOW_CELL).astype(int)
        cy = np.floor((pts[:, 1] - bounds[1]) / SHADOW_CELL).astype(int)
        inside = (cx >= 0) & (cy >= 0) & (cx < hmap.shape[1]) & (cy < hmap.shape[0])
        top = np.full(len(pix), -np.inf)
        top[inside] = hmap[cy[inside], cx[inside]]
        dark = pix[top > pts[:, 2] + 0.01]
        image[dark] *= SHADOW_DARKEN

    # outlines: neighbouring pixels of different parts, or of faces that bend or jump in depth
    part_pix = np.full(h_px * w_px, -1, dtype=np.int64)
    part_pix[on] = part_k[flat_f[on]]
    part_pix = part_pix.reshape(h_px, w_px)
    edge = np.zeros((h_px, w_px), dtype=bool)
    for a, b in (((slice(None), slice(0, -1)), (slice(None), slice(1, None))),
                 ((slice(0, -1), slice(None)), (slice(1, None), slice(None)))):
        diff = part_pix[a] != part_pix[b]
        fa, fb = fbuf[a], fbuf[b]
        cand = np.nonzero(~diff & (fa != fb) & (fa >= 0))
        if len(cand[0]):
            ia, ib = fa[cand], fb[cand]
            bend = np.einsum("ij,ij->i", nk[ia], nk[ib]) < math.cos(math.radians(35))
            za, zb = 1.0 / wbuf[a][cand], 1.0 / wbuf[b][cand]
            jump = np.abs(za - zb) > 0.03 * np.minimum(za, zb)
            diff[cand] = bend | jump
        edge[a] |= diff
        edge[b] |= diff
    image = image.reshape(h_px, w_px, 3)
    image[edge] *= 0.3

    if s > 1:
        image = image.reshape(height, s, width, s, 3).mean(axis=(1, 3))
    return np.clip(image, 0.0, 1.0)

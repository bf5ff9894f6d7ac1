"""A small numpy ray caster that draws the NAO's collision geometry, the ground and the support polygon.

Every pixel's camera ray is intersected analytically with the robot's primitive shapes (boxes, spheres,
capsules; cylinders are drawn as capsules) at their world poses (``Model.geometry_placements(q)``) and
with the ground plane; only the rays inside each shape's projected bounding circle are tested, so a frame
costs a few tens of milliseconds. Surfaces are Lambert-shaded under one directional light, with shadows
cast on the ground. On the ground: a checkerboard of 25 cm tiles, the support polygon (the convex hull
of the loaded contact points) in green, outlined over everything so that it shows through the feet, and
the centre of mass's ground projection as a red dot. A push being applied is drawn as a red rod ending at
the pushed body. The camera looks at the centre of mass from a fixed direction and follows it, smoothed.

``NaoRenderer(width, height).render(state, pushes, text)`` returns an ``(height, width, 3)`` uint8 array;
``state`` is the dict of ``NaoEnvCore.render_state()``: ``q``, ``v``, ``com``, ``contacts`` (loaded contact
points), ``support`` (their convex hull, the support polygon the reward measures, from the core) and
``time``.
"""

from __future__ import annotations

import math

import numpy as np

from .._floatbase import Model, convex_hull

_SKY_TOP = np.array([0.55, 0.70, 0.90])
_SKY_BOTTOM = np.array([0.88, 0.92, 0.97])
_TILE = (np.array([0.80, 0.80, 0.78]), np.array([0.66, 0.67, 0.68]))
_SUPPORT = np.array([0.25, 0.75, 0.30])
_COM = np.array([0.85, 0.10, 0.10])
_PUSH = np.array([0.90, 0.15, 0.10])
_TARGET_HEIGHT = 0.28  # m: the camera looks at this height above the COM's ground projection
_LIGHT = np.array([0.45, -0.35, 0.82]) / np.linalg.norm([0.45, -0.35, 0.82])


def _support(state: dict) -> np.ndarray:
    """The support polygon of a render state, (k, 2): the core's (``support``), or the core's convex hull
    of ``contacts`` for a state without it."""
    if "support" in state:
        return np.asarray(state["support"], float).reshape(-1, 2)
    contacts = np.asarray(state.get("contacts", np.zeros((0, 3))), float).reshape(-1, 3)
    return convex_hull(contacts[:, :2])


def _color(name: str) -> np.ndarray:
    n = name.lower()
    if "sole" in n:
        return np.array([0.25, 0.35, 0.60])
    if n in ("torso", "head"):
        return np.array([0.92, 0.92, 0.94])
    if "thigh" in n or "bicep" in n:
        return np.array([0.95, 0.60, 0.25])
    return np.array([0.78, 0.80, 0.84])


# ---------------------------------------------------------------------------------------------------------
# Ray–primitive intersections, vectorized over rays. `o`: origins (3,) or (M, 3); `d`: unit directions
# (M, 3). Each returns (t (M,) with inf for a miss, a function giving the world normals at the hits).
# ---------------------------------------------------------------------------------------------------------

def _sphere(o, d, c, r):
    oc = o - c
    b = np.einsum("...i,...i->...", d, oc) if oc.ndim > 1 else d @ oc
    cc = (np.einsum("...i,...i->...", oc, oc) if oc.ndim > 1 else oc @ oc) - r * r
    disc = b * b - cc
    with np.errstate(invalid="ignore"):
        t = -b - np.sqrt(disc)
    t = np.where((disc >= 0) & (t > 1e-6), t, np.inf)

    def normals(mask, tt):
        oo = o[mask] if np.ndim(o) > 1 else o
        p = oo + tt[:, None] * d[mask]
        return (p - c) / r

    return t, normals


def _box(o, d, pose, h):
    rot, p = pose[:3, :3], pose[:3, 3]
    ol = (o - p) @ rot  # local origins
    dl = d @ rot
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dl
        t1 = (-h - ol) * inv
        t2 = (h - ol) * inv
    tlo = np.minimum(t1, t2)
    thi = np.maximum(t1, t2)
    tmin = np.nanmax(tlo, axis=1)
    tmax = np.nanmin(thi, axis=1)
    t = np.where((tmax >= tmin) & (tmin > 1e-6), tmin, np.inf)

    def normals(mask, tt):
        lo = tlo[mask]
        axis = np.nanargmax(lo, axis=1)
        sign = -np.sign(dl[mask, axis])
        return rot[:, axis].T * sign[:, None]

    return t, normals


def _capsule(o, d, a, b, r):
    ba = b - a
    oa = o - a
    baba = ba @ ba
    bard = d @ ba
    baoa = oa @ ba
    rdoa = np.einsum("ij,ij->i", d, oa) if oa.ndim > 1 else d @ oa
    oaoa = np.einsum("ij,ij->i", oa, oa) if oa.ndim > 1 else oa @ oa
    A = baba - bard * bard
    B = baba * rdoa - baoa * bard
    C = baba * oaoa - baoa * baoa - r * r * baba
    h = B * B - A * C
    with np.errstate(invalid="ignore", divide="ignore"):
        tb = (-B - np.sqrt(h)) / A
        y = baoa + tb * bard
        body = (h >= 0) & (y > 0) & (y < baba) & (tb > 1e-6)
        # Caps: the sphere at a (y <= 0) or at b.
        ob = o - b
        use_a = y <= 0
        if oa.ndim > 1:
            oc = np.where(use_a[:, None], oa, ob)
            bb = np.einsum("ij,ij->i", d, oc)
            cc = np.einsum("ij,ij->i", oc, oc) - r * r
        else:
            bb = np.where(use_a, d @ oa, d @ ob)
            cc = np.where(use_a, oa @ oa, ob @ ob) - r * r
        hh = bb * bb - cc
        tc = -bb - np.sqrt(hh)
    cap = (h >= 0) & (hh > 0) & (tc > 1e-6)
    t = np.where(body, tb, np.where(cap, tc, np.inf))

    def normals(mask, tt):
        oo = o[mask] if np.ndim(o) > 1 else o
        p = oo + tt[:, None] * d[mask]
        s = np.clip(((p - a) @ ba) / baba, 0.0, 1.0)
        n = p - (a + s[:, None] * ba)
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)

    return t, normals


class _Shape:
    """One primitive at a world pose: kind, size, color, bounding sphere."""

    __slots__ = ("kind", "size", "color", "pose", "center", "radius", "a", "b")

    def __init__(self, kind, size, color):
        self.kind = kind
        self.size = np.asarray(size, float)
        self.color = color
        if kind == "box":
            self.radius = float(np.linalg.norm(self.size))
        elif kind == "sphere":
            self.radius = float(self.size[0])
        else:  # capsule, cylinder
            self.radius = float(self.size[0] + self.size[1])

    def place(self, pose):
        self.pose = pose
        self.center = pose[:3, 3]
        if self.kind in ("capsule", "cylinder"):
            axis = pose[:3, 2] * self.size[1]
            self.a, self.b = self.center - axis, self.center + axis

    def intersect(self, o, d):
        if self.kind == "box":
            return _box(o, d, self.pose, self.size)
        if self.kind == "sphere":
            return _sphere(o, d, self.center, self.size[0])
        return _capsule(o, d, self.a, self.b, self.size[0])


def _rod(p0, p1, radius, color):
    s = _Shape("capsule", [radius, 0.5 * float(np.linalg.norm(p1 - p0))], color)
    z = (p1 - p0) / max(float(np.linalg.norm(p1 - p0)), 1e-9)
    x = np.cross(z, [0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.cross(z, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    pose[:3, 3] = 0.5 * (p0 + p1)
    s.place(pose)
    return s


class NaoRenderer:
    """Draws NAO states into ``(height, width, 3)`` uint8 frames (see the module's docstring)."""

    def __init__(self, width: int = 480, height: int = 360, *, fov: float = 40.0, distance: float = 1.4,
                 azimuth: float = -35.0, elevation: float = 20.0, follow_time: float = 0.3):
        self.width, self.height = int(width), int(height)
        self.model = Model.nao()
        geoms = self.model.geometries
        self.shapes = [_Shape(g["shape"], g["size"], _color(g["name"])) for g in geoms]
        self.fov = math.radians(fov)
        self.distance, self.follow_time = distance, follow_time
        az, el = math.radians(azimuth), math.radians(elevation)
        self.offset = distance * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        fwd = -self.offset / np.linalg.norm(self.offset)
        right = np.cross(fwd, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, fwd)
        self.cam = np.column_stack([right, up, fwd])  # camera axes in the world
        self.focal = 0.5 * self.height / math.tan(0.5 * self.fov)
        u = (np.arange(self.width) + 0.5 - 0.5 * self.width) / self.focal
        v = (0.5 * self.height - np.arange(self.height) - 0.5) / self.focal
        uu, vv = np.meshgrid(u, v)
        dirs = uu[..., None] * right + vv[..., None] * up + fwd
        self.dirs = dirs / np.linalg.norm(dirs, axis=2, keepdims=True)  # (H, W, 3), fixed: the camera only translates
        sky = np.clip((self.dirs[..., 2] + 0.1) / 0.6, 0.0, 1.0)[..., None]
        self.sky = (_SKY_BOTTOM * (1 - sky) + _SKY_TOP * sky).astype(np.float32)
        # The camera's height is fixed, so each pixel's distance to the ground plane is too.
        dz = self.dirs[..., 2]
        with np.errstate(divide="ignore"):
            self.tg = np.where(dz < -1e-6, -(self.offset[2] + _TARGET_HEIGHT) / np.where(dz < -1e-6, dz, -1.0), np.inf)
        self.ground_any = np.isfinite(self.tg)
        self.ground_offsets = np.zeros((self.height, self.width, 3))
        self.ground_offsets[self.ground_any] = self.tg[self.ground_any][:, None] * self.dirs[self.ground_any]
        fade = np.clip((self.tg - 4.0) / 8.0, 0.0, 1.0)[..., None]
        self.fade_keep = (1.0 - fade).astype(np.float32)
        self.sky_fade = (self.sky * fade).astype(np.float32)
        self.ground_offsets = self.ground_offsets.astype(np.float32)
        self.tile_light = _TILE[0].astype(np.float32)
        self.tile_dark = _TILE[1].astype(np.float32)
        self.target = None
        self.last_time = None

    # -----------------------------------------------------------------------------------------------------
    def _follow(self, com: np.ndarray, time: float) -> np.ndarray:
        goal = np.array([com[0], com[1], _TARGET_HEIGHT])
        if self.target is None or self.last_time is None or time < self.last_time or np.linalg.norm(goal - self.target) > 1.0:
            self.target = goal
        else:
            a = 1.0 - math.exp(-(time - self.last_time) / self.follow_time)
            self.target = self.target + a * (goal - self.target)
        self.last_time = time
        return self.target

    def _project(self, eye, p):
        """Pixel coordinates (u, v) and depth of world points p (..., 3)."""
        c = (p - eye) @ self.cam
        z = np.maximum(c[..., 2], 1e-6)
        return 0.5 * self.width + self.focal * c[..., 0] / z, 0.5 * self.height - self.focal * c[..., 1] / z, c[..., 2]

    def _window(self, eye, shape):
        """The pixel rectangle (v0, v1, u0, u1) covering a shape's bounding sphere, or None if off-screen."""
        c = (shape.center - eye) @ self.cam
        z, r = c[2], shape.radius
        if z <= r + 1e-3:
            return 0, self.height, 0, self.width
        u = 0.5 * self.width + self.focal * c[0] / z
        v = 0.5 * self.height - self.focal * c[1] / z
        rp = self.focal * r / math.sqrt(z * z - r * r) * 1.05 + 2
        u0, u1 = int(max(0, math.floor(u - rp))), int(min(self.width, math.ceil(u + rp)))
        v0, v1 = int(max(0, math.floor(v - rp))), int(min(self.height, math.ceil(v + rp)))
        if u0 >= u1 or v0 >= v1:
            return None
        return v0, v1, u0, u1

    def render(self, state: dict, pushes=(), text: str | None = None) -> np.ndarray:
        q = np.asarray(state["q"], float)
        com = np.asarray(state["com"], float)
        time = float(state.get("time", 0.0))
        target = self._follow(com, time)
        eye = target + self.offset
        H, W = self.height, self.width
        poses = self.model.geometry_placements(q)
        shapes = list(self.shapes)
        for s, pose in zip(shapes, poses):
            s.place(pose)
        for body_pos, impulse in pushes:  # a rod ending at the pushed body, along the impulse
            j = np.asarray(impulse, float)
            n = float(np.linalg.norm(j))
            if n > 1e-9:
                length = min(0.08 + 0.08 * n, 0.4)
                shapes.append(_rod(body_pos - j / n * length, body_pos - j / n * 0.02, 0.012, _PUSH))

        tbuf = np.full((H, W), np.inf)
        ids = np.full((H, W), -1, dtype=np.int32)
        windows = []
        for k, s in enumerate(shapes):
            win = self._window(eye, s)
            windows.append(win)
            if win is None:
                continue
            v0, v1, u0, u1 = win
            d = self.dirs[v0:v1, u0:u1].reshape(-1, 3)
            t, _ = s.intersect(eye, d)
            t = t.reshape(v1 - v0, u1 - u0)
            sub = tbuf[v0:v1, u0:u1]
            closer = t < sub
            sub[closer] = t[closer]
            ids[v0:v1, u0:u1][closer] = k

        # Ground (z = 0): the camera only translates, so each pixel's ground point is the eye plus a fixed
        # offset (self.ground_offsets); computed densely over the frame, then the nearer shapes drawn over.
        gx = self.ground_offsets[..., 0] + np.float32(eye[0])
        gy = self.ground_offsets[..., 1] + np.float32(eye[1])
        tile = ((np.floor(gx * 4.0) + np.floor(gy * 4.0)).astype(np.int32) & 1).astype(bool)
        img = np.where(tile[..., None], self.tile_dark, self.tile_light)
        hull = _support(state)
        # Only the ground near the robot can be in the support polygon or in a shadow: a pixel window.
        feet = [s.center[:2] - s.center[2] / _LIGHT[2] * _LIGHT[:2] for s in shapes]
        lo = np.min([f - s.radius / _LIGHT[2] for f, s in zip(feet, shapes)], axis=0) - 0.02
        hi = np.max([f + s.radius / _LIGHT[2] for f, s in zip(feet, shapes)], axis=0) + 0.02
        if len(hull) >= 3:
            lo, hi = np.minimum(lo, hull.min(axis=0)), np.maximum(hi, hull.max(axis=0))
        corners = np.array([[lo[0], lo[1], 0], [lo[0], hi[1], 0], [hi[0], lo[1], 0], [hi[0], hi[1], 0]])
        cu, cv, cz = self._project(eye, corners)
        if np.all(cz > 0):
            u0, u1 = int(max(0, np.floor(cu.min()))), int(min(W, np.ceil(cu.max()) + 1))
            v0, v1 = int(max(0, np.floor(cv.min()))), int(min(H, np.ceil(cv.max()) + 1))
        else:
            u0, u1, v0, v1 = 0, W, 0, H
        if u0 < u1 and v0 < v1:
            wx, wy = gx[v0:v1, u0:u1], gy[v0:v1, u0:u1]
            win = img[v0:v1, u0:u1]
            if len(hull) >= 3:
                inside = np.ones(wx.shape, bool)
                for i in range(len(hull)):
                    a, b = hull[i], hull[(i + 1) % len(hull)]
                    inside &= (b[0] - a[0]) * (wy - a[1]) - (b[1] - a[1]) * (wx - a[0]) >= 0
                win[inside] = 0.45 * win[inside] + 0.55 * _SUPPORT.astype(np.float32)
            # Shadows: a ray from each ground point towards the light, tested near each shape's shadow.
            ok = self.ground_any[v0:v1, u0:u1]
            gn = np.column_stack([wx[ok], wy[ok], np.zeros(int(ok.sum()))])
            lit = np.ones(len(gn), np.float32)
            for f, s in zip(feet, shapes):
                near = np.flatnonzero(np.sum((gn[:, :2] - f) ** 2, axis=1) < (s.radius / _LIGHT[2] + 0.01) ** 2)
                if len(near):
                    t, _ = s.intersect(gn[near], np.broadcast_to(_LIGHT, (len(near), 3)))
                    lit[near[np.isfinite(t)]] = 0.55
            win[ok] *= lit[:, None]
        img = img * self.fade_keep + self.sky_fade

        # Shapes, Lambert-shaded.
        for k, (s, win) in enumerate(zip(shapes, windows)):
            if win is None:
                continue
            v0, v1, u0, u1 = win
            m = ids[v0:v1, u0:u1] == k
            if not m.any():
                continue
            d = self.dirs[v0:v1, u0:u1][m]
            t = tbuf[v0:v1, u0:u1][m]
            _, normals = s.intersect(eye, d)
            n = normals(np.ones(len(d), bool), t)
            shade = 0.38 + 0.62 * np.clip(n @ _LIGHT, 0.0, 1.0)
            rim = 0.85 + 0.15 * np.clip(-np.einsum("ij,ij->i", n, d), 0.0, 1.0)
            img[v0:v1, u0:u1][m] = s.color * (shade * rim)[:, None]

        frame = (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
        # Overlays drawn over everything: the support polygon's outline and the COM's ground projection.
        hull = _support(state)  # a polygon, an edge or a point
        if len(hull):
            pts = np.column_stack([hull, np.zeros(len(hull))])
            u, v, z = self._project(eye, pts)
            for i in range(len(hull) if len(hull) > 2 else len(hull) - 1):
                j = (i + 1) % len(hull)
                if z[i] > 0 and z[j] > 0:
                    _line(frame, u[i], v[i], u[j], v[j], (40, 150, 50), 2)
            if len(hull) == 1 and z[0] > 0:
                _disc(frame, float(u[0]), float(v[0]), 2.5, (40, 150, 50))
        u, v, z = self._project(eye, np.array([com[0], com[1], 0.0]))
        if z > 0:
            _disc(frame, float(u), float(v), max(2.5, 0.012 * self.focal / float(z)), (_COM * 255).astype(np.uint8))
        if text:
            _text(frame, text)
        return frame


def _line(img, x0, y0, x1, y1, color, width=1):
    n = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
    xs = np.linspace(x0, x1, n)
    ys = np.linspace(y0, y1, n)
    h, w = img.shape[:2]
    r = width // 2
    for dx in range(-r, width - r):
        for dy in range(-r, width - r):
            xi = np.round(xs).astype(int) + dx
            yi = np.round(ys).astype(int) + dy
            ok = (xi >= 0) & (xi < w) & (yi >= 0) & (yi < h)
            img[yi[ok], xi[ok]] = color


def _disc(img, x, y, radius, color):
    h, w = img.shape[:2]
    x0, x1 = max(0, int(x - radius - 1)), min(w, int(x + radius + 2))
    y0, y1 = max(0, int(y - radius - 1)), min(h, int(y + radius + 2))
    if x0 >= x1 or y0 >= y1:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    m = (xx + 0.5 - x) ** 2 + (yy + 0.5 - y) ** 2 <= radius * radius
    img[y0:y1, x0:x1][m] = color


def _text(img, text):
    """A line of text at the top left (with Pillow when installed; nothing otherwise)."""
    try:
        from PIL import Image, ImageDraw
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib and moviepy
        return
    pil = Image.fromarray(img)
    draw = ImageDraw.Draw(pil)
    draw.text((8, 6), text, fill=(20, 20, 20))
    img[...] = np.asarray(pil)

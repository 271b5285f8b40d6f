"""The digital twin: the AL5D drawn with numpy and OpenCV from its configuration.

Boxes and prisms from the profile's link lengths, shaded faces painted far to near,
a textured table, and ArUco markers (DICT_5X5_100, ids 0-9) on both sides of the links,
warped onto their faces so that ``cv2.aruco`` finds them when they face the camera.
Units are inches; z is up, heading 0 looks along +x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from al5d import kinematics
from al5d.profile import Profile

ARUCO_DICT = cv2.aruco.DICT_5X5_100
DARK = (38, 38, 44)  # RGB of the black servo brackets
GREY = (70, 72, 80)
TABLE_RGB = (196, 170, 128)
FLOOR_RGB = (48, 42, 38)


class Viewpoint(BaseModel):
    """A camera looking at ``target`` from ``distance`` inches, ``elevation`` degrees down."""

    model_config = ConfigDict(extra="forbid")
    azimuth: float = Field(description="degrees around z from +x (the robot's front)")
    elevation: float = Field(description="degrees above the table plane (view tilted this much down)")
    distance: float = 24.0
    target: tuple[float, float, float] = (5.0, 0.0, 2.0)
    fov: float = Field(62.0, description="horizontal field of view, degrees")


VIEWPOINTS: dict[str, Viewpoint] = {
    # Right of and above the robot, about 60° down (the paper's main camera, dev2).
    "side": Viewpoint(azimuth=-75.0, elevation=60.0, distance=19.0, target=(5.0, 0.0, 2.5)),
    # In front of the robot, about 45° down (dev3).
    "front": Viewpoint(azimuth=0.0, elevation=45.0, distance=19.0, target=(4.5, 0.0, 2.0)),
}


class Realism(BaseModel):
    """Seeded imperfections of a cheap webcam."""

    model_config = ConfigDict(extra="forbid")
    noise: float = Field(3.0, ge=0, description="sensor noise, std in 8-bit levels")
    motion_blur: bool = True
    exposure_jitter: float = Field(0.04, ge=0, description="frame-to-frame gain std")
    lighting_jitter: float = Field(0.15, ge=0, description="per-episode light direction jitter (rad)")
    jpeg_quality: int | None = Field(80, ge=10, le=100, description="None: no JPEG artefacts")


@dataclass
class _Face:
    pts: np.ndarray  # 4 (or n) world points, counter-clockwise seen from outside
    rgb: tuple[int, int, int]
    marker: int | None = None


@dataclass
class _Scene:
    faces: list[_Face] = field(default_factory=list)

    def box(
        self,
        origin: np.ndarray,
        axes: np.ndarray,
        size: tuple[float, float, float],
        rgb: tuple[int, int, int],
        markers: tuple[int | None, int | None] = (None, None),
    ) -> None:
        """A box from ``origin`` along axes[0] (length), centred on axes[1] and axes[2].

        ``markers`` go on the two faces normal to ±axes[1] (the link's sides).
        """
        length, width, height = size
        u, v, w = axes
        c = origin + u * length / 2
        hu, hv, hw = u * length / 2, v * width / 2, w * height / 2
        corners = {(a, b, d): c + a * hu + b * hv + d * hw for a in (-1, 1) for b in (-1, 1) for d in (-1, 1)}

        def quad(keys: list[tuple[int, int, int]], marker: int | None = None) -> None:
            self.faces.append(_Face(np.array([corners[k] for k in keys]), rgb, marker))

        quad([(-1, 1, -1), (1, 1, -1), (1, 1, 1), (-1, 1, 1)], markers[0])  # +v side
        quad([(-1, -1, -1), (-1, -1, 1), (1, -1, 1), (1, -1, -1)], markers[1])  # -v side
        quad([(-1, -1, 1), (-1, 1, 1), (1, 1, 1), (1, -1, 1)])  # +w
        quad([(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1)])  # -w
        quad([(1, -1, -1), (1, -1, 1), (1, 1, 1), (1, 1, -1)])  # far end
        quad([(-1, -1, -1), (-1, 1, -1), (-1, 1, 1), (-1, -1, 1)])  # near end

    def prism(
        self, z0: float, z1: float, radius: float, sides: int, rgb: tuple[int, int, int], yaw: float = 0.0
    ) -> None:
        ang = yaw + np.arange(sides) * 2 * np.pi / sides
        ring = np.stack([radius * np.cos(ang), radius * np.sin(ang)], axis=1)
        lo = np.column_stack([ring, np.full(sides, z0)])
        hi = np.column_stack([ring, np.full(sides, z1)])
        for i in range(sides):
            j = (i + 1) % sides
            self.faces.append(_Face(np.array([lo[i], lo[j], hi[j], hi[i]]), rgb))
        self.faces.append(_Face(hi.copy(), rgb))
        self.faces.append(_Face(lo[::-1].copy(), rgb))


def _signed_area(uv: np.ndarray) -> float:
    x, y = uv[:, 0], uv[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def arm_scene(profile: Profile, physical: np.ndarray) -> _Scene:
    """The arm's faces in world coordinates for one configuration."""
    height, distance, heading, wrist_angle, wrist_rotation, gripper = (float(x) for x in physical)
    links = profile.links
    sc = _Scene()
    sc.prism(0.0, 1.4, 2.3, 10, GREY)  # base
    yaw = math.radians(heading)
    sc.prism(1.4, 1.9, 2.0, 10, DARK, yaw)  # turntable
    rz = _rot_z(yaw)
    fwd, left, up = rz @ np.array([1.0, 0, 0]), rz @ np.array([0, 1.0, 0]), np.array([0, 0, 1.0])
    pivot = np.array([0, 0, links.base_height])
    sc.box(
        np.array([0, 0, 1.9]),
        np.array([up, left, fwd]),
        (links.base_height - 1.9 + 0.4, 2.2, 1.6),
        DARK,
        (8, 9),
    )  # shoulder bracket
    ik = kinematics.inverse(height, distance, wrist_angle, links.humerus, links.ulna)
    s = math.radians(ik.shoulder)
    u_dir = math.radians(ik.shoulder + ik.elbow - 180.0)

    def planar(angle: float) -> np.ndarray:
        return fwd * math.cos(angle) + up * math.sin(angle)

    def normal(angle: float) -> np.ndarray:
        return fwd * -math.sin(angle) + up * math.cos(angle)

    elbow = pivot + planar(s) * links.humerus
    wrist = elbow + planar(u_dir) * links.ulna
    sc.box(pivot, np.array([planar(s), left, normal(s)]), (links.humerus, 1.9, 1.5), DARK, (0, 1))
    sc.box(elbow, np.array([planar(u_dir), left, normal(u_dir)]), (links.ulna, 1.5, 1.3), DARK, (2, 3))
    g = math.radians(wrist_angle)
    gdir, gnorm = planar(g), normal(g)
    sc.box(wrist - gdir * 0.4, np.array([gdir, left, gnorm]), (1.6, 1.7, 1.5), DARK, (4, 5))
    # Wrist rotate turns the palm and fingers about the gripper's axis.
    r = math.radians(wrist_rotation - 90.0)
    side = left * math.cos(r) + gnorm * math.sin(r)
    across = -left * math.sin(r) + gnorm * math.cos(r)
    palm0 = wrist + gdir * 1.2
    sc.box(palm0, np.array([gdir, side, across]), (1.1, 1.9, 1.4), GREY, (6, 7))
    gap = 0.15 + 1.1 * min(1.0, max(0.0, gripper / 100.0))
    finger_len = max(0.5, links.gripper - 2.3)
    for sign in (-1, 1):
        base = palm0 + gdir * 1.1 + side * sign * (gap / 2 + 0.15)
        sc.box(base, np.array([gdir, side, across]), (finger_len, 0.3, 0.7), DARK)
    return sc


class TwinRenderer:
    """Renders RGB frames of the twin for one viewpoint and resolution."""

    def __init__(
        self,
        profile: Profile,
        view: Viewpoint,
        width: int = 640,
        height: int = 480,
        realism: Realism | None = None,
        seed: int | tuple[int, ...] = 0,
    ) -> None:
        self.profile, self.view, self.width, self.height = profile, view, width, height
        self.realism = realism if realism is not None else Realism()
        self.rng = np.random.default_rng(np.random.SeedSequence(seed))
        f = (width / 2) / math.tan(math.radians(view.fov) / 2)
        self.K = np.array([[f, 0, width / 2], [0, f, height / 2], [0, 0, 1.0]])
        self.R, self.t, self.eye = self._look_at()
        jitter = self.rng.normal(0, self.realism.lighting_jitter, 2)
        self.light = self._unit(np.array([0.4 + jitter[0], -0.3 + jitter[1], 1.0]))
        self._markers = self._marker_tiles()
        self._background = self._draw_background()
        self._noise = np.empty((height, width, 3), np.int16)

    # -- camera ------------------------------------------------------------------------
    @staticmethod
    def _unit(v: np.ndarray) -> np.ndarray:
        return v / np.linalg.norm(v)

    def _look_at(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        v = self.view
        az, el = math.radians(v.azimuth), math.radians(v.elevation)
        target = np.array(v.target)
        eye = target + v.distance * np.array(
            [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
        )
        z = self._unit(target - eye)  # camera looks along +z
        x = self._unit(np.cross(z, np.array([0, 0, 1.0])))
        if not np.all(np.isfinite(x)):
            x = np.array([0, -1.0, 0])
        y = np.cross(z, x)  # image y points down
        R = np.stack([x, y, z])
        return R, -R @ eye, eye

    def project(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World points → pixel coordinates and camera depths."""
        cam = pts @ self.R.T + self.t
        depth = cam[:, 2]
        uv = cam @ self.K.T
        return uv[:, :2] / np.maximum(uv[:, 2:3], 1e-6), depth

    # -- static parts ------------------------------------------------------------------
    def _marker_tiles(self) -> dict[int, np.ndarray]:
        dictionary = cv2.aruco.getPredefinedDictionary(ARUCO_DICT)
        tiles = {}
        for k in range(10):
            img = cv2.aruco.generateImageMarker(dictionary, k, 70)
            tile = cv2.copyMakeBorder(img, 10, 10, 10, 10, cv2.BORDER_CONSTANT, value=245)
            tiles[k] = cv2.cvtColor(tile, cv2.COLOR_GRAY2RGB)
        return tiles

    def _draw_background(self) -> np.ndarray:
        img = np.empty((self.height, self.width, 3), np.uint8)
        img[:] = FLOOR_RGB
        # Vertical gradient: the far floor darker, as under a desk lamp.
        ramp = np.linspace(0.75, 1.1, self.height)[:, None, None]
        img = np.clip(img * ramp, 0, 255).astype(np.uint8)
        tex = self._wood_texture()
        corners = np.array([[-7, -13, 0], [16, -13, 0], [16, 13, 0], [-7, 13, 0]], float)
        uv, depth = self.project(corners)
        if np.all(depth > 0.5):
            h, w = tex.shape[:2]
            src = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
            H = cv2.getPerspectiveTransform(src, uv.astype(np.float32))
            cv2.warpPerspective(tex, H, (self.width, self.height), dst=img, borderMode=cv2.BORDER_TRANSPARENT)
        return img

    def _wood_texture(self) -> np.ndarray:
        rng = np.random.default_rng(12345)
        h, w = 256, 256
        base = np.array(TABLE_RGB, np.float32)
        grain = cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), sigmaX=12, sigmaY=1.5)
        speck = rng.normal(0, 1, (h, w)).astype(np.float32)
        shade = 1.0 + 0.12 * grain / (np.abs(grain).max() + 1e-6) + 0.02 * speck
        return np.clip(base[None, None, :] * shade[:, :, None], 0, 255).astype(np.uint8)

    # -- per frame ---------------------------------------------------------------------
    def render(self, physical: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
        """One RGB frame (H×W×3 uint8) of the arm at ``physical``.

        ``previous``: the configuration one exposure earlier, for motion blur.
        """
        img = self._background.copy()
        faces = arm_scene(self.profile, physical).faces
        bbox = self._paint(img, faces)
        r = self.realism
        if r.motion_blur and previous is not None and bbox is not None:
            self._blur(img, physical, previous, bbox)
        gain = 1.0 + self.rng.normal(0, r.exposure_jitter) if r.exposure_jitter else 1.0
        if r.noise or gain != 1.0:
            cv2.setRNGSeed(int(self.rng.integers(2**31)))  # OpenCV's RNG is global: seed it
            cv2.randn(self._noise, 0, r.noise)
            img = cv2.convertScaleAbs(img, alpha=gain)
            img = cv2.add(img, self._noise, dtype=cv2.CV_8U) if r.noise else img
        if r.jpeg_quality:
            ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, r.jpeg_quality])
            img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED) if ok else img
        return img

    def _paint(self, img: np.ndarray, faces: list[_Face]) -> tuple[int, int, int, int] | None:
        drawn = []
        for face in faces:
            center = face.pts.mean(axis=0)
            n = np.cross(face.pts[1] - face.pts[0], face.pts[2] - face.pts[0])
            if np.dot(n, self.eye - center) <= 0:
                continue  # back face
            uv, depth = self.project(face.pts)
            if np.any(depth <= 0.1):
                continue
            drawn.append((float(depth.mean()), face, uv, n / (np.linalg.norm(n) + 1e-12)))
        if not drawn:
            return None
        drawn.sort(key=lambda d: -d[0])
        lo = np.array([self.width, self.height], float)
        hi = np.zeros(2)
        for _, face, uv, n in drawn:
            lam = 0.45 + 0.55 * max(0.0, float(np.dot(n, self.light)))
            rgb = tuple(int(c * lam) for c in face.rgb)
            pts = np.round(uv * 16).astype(np.int32)
            cv2.fillConvexPoly(img, pts, rgb, lineType=cv2.LINE_AA, shift=4)
            lo, hi = np.minimum(lo, uv.min(0)), np.maximum(hi, uv.max(0))
            if face.marker is not None:
                self._draw_marker(img, face, lam)
        x0, y0 = max(0, int(lo[0]) - 8), max(0, int(lo[1]) - 8)
        x1, y1 = min(self.width, int(hi[0]) + 8), min(self.height, int(hi[1]) + 8)
        return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None

    def _draw_marker(self, img: np.ndarray, face: _Face, lam: float) -> None:
        p = face.pts
        # A square tile centred on the face, as large as the face's shorter side allows.
        e1, e2 = p[1] - p[0], p[3] - p[0]
        l1, l2 = np.linalg.norm(e1), np.linalg.norm(e2)
        side = 0.95 * min(l1, l2, 1.6)
        c = p.mean(axis=0)
        a, b = e1 / l1 * side / 2, e2 / l2 * side / 2
        quad = np.array([c - a - b, c + a - b, c + a + b, c - a + b])
        uv, _ = self.project(quad)
        if _signed_area(uv) < 0:  # seen from this side the tile would be mirrored
            uv = uv[[1, 0, 3, 2]]
        x0, y0 = np.floor(uv.min(0)).astype(int)
        x1, y1 = np.ceil(uv.max(0)).astype(int) + 1
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, self.width), min(y1, self.height)
        if x1 - x0 < 6 or y1 - y0 < 6:
            return
        tile = self._markers[face.marker]
        if lam < 0.98:
            tile = cv2.convertScaleAbs(tile, alpha=0.35 + 0.65 * lam)
        s = tile.shape[0]
        src = np.float32([[0, 0], [s, 0], [s, s], [0, s]])
        H = cv2.getPerspectiveTransform(src, (uv - [x0, y0]).astype(np.float32))
        roi = img[y0:y1, x0:x1]
        cv2.warpPerspective(
            tile, H, (x1 - x0, y1 - y0), dst=roi, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_TRANSPARENT
        )

    def _blur(
        self, img: np.ndarray, now: np.ndarray, before: np.ndarray, bbox: tuple[int, int, int, int]
    ) -> None:
        # Blur along the image motion of the gripper's tip over the exposure.
        tip = []
        for q in (now, before):
            sc = arm_scene(self.profile, q)
            tip.append(sc.faces[-1].pts.mean(axis=0))
        uv, _ = self.project(np.array(tip))
        d = uv[0] - uv[1]
        length = float(np.hypot(*d))
        if length < 1.5:
            return
        k = min(15, round(length))
        kernel = np.zeros((k, k), np.float32)
        c = (k - 1) / 2
        ang = math.atan2(d[1], d[0])
        cv2.line(
            kernel,
            (round(c - c * math.cos(ang)), round(c - c * math.sin(ang))),
            (round(c + c * math.cos(ang)), round(c + c * math.sin(ang))),
            1.0,
            1,
        )
        kernel /= kernel.sum()
        x0, y0, x1, y1 = bbox
        img[y0:y1, x0:x1] = cv2.filter2D(img[y0:y1, x0:x1], -1, kernel)

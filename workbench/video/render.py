"""The simulation as footage: a stroke swum once, replayed through workbench.scene's
SceneRenderer at any times from a given camera, its body points projected into that
camera's pixels, and side-by-side (simulation | reference) frames.

`footage_look` roughens clean renders (lighting, blur, noise, shake, compression)
so that the shipped reference clips and the tests do not compare a render with itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import mujoco
import numpy as np

from sim.body import SEGMENT_NAMES
from sim.errors import SwimbenchError
from sim.stroke import Stroke
from workbench.document import Document
from workbench.scene import Camera, SceneRenderer
from workbench.session import Session

RECORD_EVERY = 4  # 125 Hz on the 2 ms step: a replayed pose is never more than 4 ms off
SIDE_VIEW = dict(azimuth=90.0, elevation=-15.0, distance=3.2)  # from the swimmer's right, just above the water


@dataclass
class View:
    """A camera that pans with the swimmer, smoothed over a stroke like a camera operator's."""

    azimuth: float = SIDE_VIEW["azimuth"]
    elevation: float = SIDE_VIEW["elevation"]
    distance: float = SIDE_VIEW["distance"]
    width: int = 320
    height: int = 240
    fovy_deg: float = 45.0

    def camera(self, lookat: np.ndarray) -> Camera:
        return Camera(self.azimuth, self.elevation, self.distance, np.asarray(lookat, float), follow=False)

    def basis(self, lookat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Eye, forward, right and up, as MuJoCo's free camera places them."""
        a, e = np.radians(self.azimuth), np.radians(self.elevation)
        forward = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        return lookat - self.distance * forward, forward, right, np.cross(right, forward)

    def project(self, points: np.ndarray, lookat: np.ndarray) -> np.ndarray:
        """World points (N, 3) seen from a camera looking at `lookat` (N, 3): pixels (N, 2), y down."""
        points, lookat = np.atleast_2d(points), np.atleast_2d(lookat)
        out = np.empty((len(points), 2))
        half_h = np.tan(np.radians(self.fovy_deg) / 2)
        half_w = half_h * self.width / self.height
        for i, (p, look) in enumerate(zip(points, np.broadcast_to(lookat, points.shape))):
            eye, forward, right, up = self.basis(look)
            d = p - eye
            depth = d @ forward
            out[i] = ((d @ right / depth / half_w + 1) * self.width / 2, (1 - d @ up / depth / half_h) * self.height / 2)
        return out


class Replay:
    """A stroke swum from rest for `seconds`, to be shown at any time of the run."""

    def __init__(self, stroke: Stroke, seconds: float, progress=None) -> None:
        self.session = Session(Document(stroke.copy()))
        self.session.set_target(None)
        self.sim = self.session.sim
        self.sim.record_every = RECORD_EVERY
        self.sim.run(seconds, progress=progress)
        if self.sim.divergence is not None:
            raise SwimbenchError(f"the simulation of '{stroke.name}' {self.sim.divergence.message()}")
        self.record = self.sim.record()
        self.period_s = stroke.period_s
        self._renderer: SceneRenderer | None = None

    @property
    def duration_s(self) -> float:
        return float(self.record.time[-1])

    def _index(self, t: float) -> int:
        t0, dt = self.record.time[0], self.record.time[1] - self.record.time[0]
        return int(np.clip(round((t - t0) / dt), 0, len(self.record.time) - 1))

    def point(self, segment: str, times: np.ndarray) -> np.ndarray:
        """A segment's box centre (world, m) at the given times."""
        if segment not in SEGMENT_NAMES:
            raise SwimbenchError(f"unknown body point '{segment}'; expected one of {', '.join(SEGMENT_NAMES)}")
        pos = self.record.segment_pos[:, SEGMENT_NAMES.index(segment)]
        return np.stack([np.interp(times, self.record.time, pos[:, k]) for k in range(3)], axis=1)

    def lookat(self, times: np.ndarray) -> np.ndarray:
        """Where the panning camera looks: the pelvis averaged over a stroke, at mid-depth."""
        pelvis = self.record.segment_pos[:, 0]
        window = max(1, int(round(self.period_s / (self.record.time[1] - self.record.time[0]))))
        kernel = np.ones(window) / window
        smooth = [np.convolve(np.pad(pelvis[:, k], window, mode="edge"), kernel, mode="same")[window:-window] for k in range(3)]
        return np.stack([np.interp(times, self.record.time, s) for s in smooth], axis=1)

    def projected(self, segment: str, times: np.ndarray, view: View) -> np.ndarray:
        """A segment's path in the pixels of `view` (N, 2)."""
        times = np.asarray(times, float)
        return view.project(self.point(segment, times), self.lookat(times))

    def frames(self, times, view: View, headlight: tuple[float, float] | None = None):
        """Rendered RGB frames at the given times (a generator)."""
        if self._renderer is None:
            self._renderer = SceneRenderer(self.session, view.width, view.height)
            self._renderer.show_ghost = False
        scene = self._renderer
        scene.resize(view.width, view.height)
        light = self.sim.model.vis.headlight
        saved = light.ambient.copy(), light.diffuse.copy()
        if headlight is not None:
            light.ambient[:], light.diffuse[:] = headlight[0], headlight[1]
        self.sim.model.vis.global_.fovy = view.fovy_deg
        times = np.asarray(times, float)
        try:
            for t, look in zip(times, self.lookat(times)):
                self.sim.data.qpos[:] = self.record.qpos[self._index(t)]
                mujoco.mj_forward(self.sim.model, self.sim.data)
                scene.camera = view.camera(look)
                yield scene.render()
        finally:
            light.ambient[:], light.diffuse[:] = saved

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()


def footage_look(frame_rgb: np.ndarray, rng: np.random.Generator, noise: float = 6.0, blur: float = 1.0, shake_px: float = 1.5,
                 tint=(1.0, 1.0, 1.0), jpeg_quality: int = 70) -> np.ndarray:  # fmt: skip
    """A clean render made to look filmed: colour cast, camera shake, lens blur, sensor noise, compression. BGR out."""
    bgr = cv2.cvtColor(frame_rgb, cv2.COLOR_RGB2BGR).astype(np.float32) * np.array(tint[::-1], np.float32)
    h, w = bgr.shape[:2]
    if shake_px:
        dx, dy = rng.normal(0.0, shake_px, 2)
        turn = cv2.getRotationMatrix2D((w / 2, h / 2), rng.normal(0.0, 0.3), 1.0)
        turn[:, 2] += (dx, dy)
        bgr = cv2.warpAffine(bgr, turn, (w, h), borderMode=cv2.BORDER_REFLECT)
    if blur:
        bgr = cv2.GaussianBlur(bgr, (0, 0), blur)
    bgr = np.clip(bgr + rng.normal(0.0, noise, bgr.shape), 0, 255).astype(np.uint8)
    ok, encoded = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality])
    return cv2.imdecode(encoded, cv2.IMREAD_COLOR)


def side_by_side(sim_bgr: np.ndarray, reference_bgr: np.ndarray, label: str = "", path: np.ndarray | None = None, sim_path: np.ndarray | None = None) -> np.ndarray:
    """One comparison frame: the simulation left, the reference right (at the same height),
    each with the point's path drawn over it."""
    h = reference_bgr.shape[0]
    scale = h / sim_bgr.shape[0]
    left = cv2.resize(sim_bgr, (round(sim_bgr.shape[1] * scale), h)) if scale != 1 else sim_bgr.copy()
    right = reference_bgr.copy()
    for image, points, factor, colour in ((left, sim_path, scale, (60, 220, 255)), (right, path, 1.0, (60, 220, 255))):
        if points is not None:
            valid = points[np.isfinite(points).all(axis=1)] * factor
            if len(valid) > 1:
                cv2.polylines(image, [np.round(valid).astype(np.int32)], False, colour, 1, cv2.LINE_AA)
                cv2.circle(image, tuple(int(v) for v in np.round(valid[-1])), 4, (0, 0, 255), -1, cv2.LINE_AA)
    out = np.concatenate([left, np.full((h, 4, 3), 255, np.uint8), right], axis=1)
    for x, text in ((6, "simulation"), (left.shape[1] + 10, "reference")):
        cv2.putText(out, text, (x, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    if label:
        cv2.putText(out, label, (6, h - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return out

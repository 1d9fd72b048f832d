"""A reference clip in memory: frames from a video file or an image-sequence folder, found by time.

Clips are loaded whole (downscaled to a working width) because every analysis
here walks all frames, often more than once.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")  # FFmpeg's own complaints about a bad file; ours say it better

import cv2  # noqa: E402
import numpy as np

from sim.errors import SwimbenchError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".m4v", ".webm")
SEQUENCE_FPS = 30.0  # an image sequence says nothing of its rate: assume this unless told
MAX_WIDTH_PX = 640


@dataclass
class Clip:
    """Frames (BGR, uint8) at `fps` frames a second; frame k is at time k / fps."""

    frames: np.ndarray  # (N, H, W, 3)
    fps: float
    source: str
    scale: float = 1.0  # working pixels per pixel of the file (frames wider than MAX_WIDTH_PX are shrunk)

    @property
    def count(self) -> int:
        return len(self.frames)

    @property
    def duration_s(self) -> float:
        return self.count / self.fps

    @property
    def size(self) -> tuple[int, int]:
        return self.frames.shape[2], self.frames.shape[1]

    def times(self) -> np.ndarray:
        return np.arange(self.count) / self.fps

    def index_at(self, time_s: float) -> int:
        """The frame showing time `time_s` (clamped to the clip)."""
        return int(np.clip(round(time_s * self.fps), 0, self.count - 1))

    def frame_at(self, time_s: float) -> np.ndarray:
        return self.frames[self.index_at(time_s)]


def gray_frames(frames, width: int | None = None) -> np.ndarray:
    """BGR frames (an array, or any iterable of them) as grey float32 (N, h, w), shrunk to `width` across when given."""
    out = []
    for f in frames:
        g = cv2.cvtColor(f, cv2.COLOR_BGR2GRAY)
        if width is not None and width < g.shape[1]:
            g = cv2.resize(g, (width, max(1, round(g.shape[0] * width / g.shape[1]))), interpolation=cv2.INTER_AREA)
        out.append(g)
    return np.asarray(out, dtype=np.float32)


def _fit(frame: np.ndarray) -> tuple[np.ndarray, float]:
    if frame.ndim == 2:
        frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
    elif frame.shape[2] == 4:
        frame = cv2.cvtColor(frame, cv2.COLOR_BGRA2BGR)
    if frame.shape[1] <= MAX_WIDTH_PX:
        return frame, 1.0
    scale = MAX_WIDTH_PX / frame.shape[1]
    return cv2.resize(frame, (MAX_WIDTH_PX, round(frame.shape[0] * scale)), interpolation=cv2.INTER_AREA), scale


def _read_sequence(folder: Path) -> list[np.ndarray]:
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise SwimbenchError(f"{folder}: the folder holds no images ({', '.join(IMAGE_SUFFIXES)}); an image sequence is a folder of numbered frames")
    frames = []
    for p in files:
        image = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise SwimbenchError(f"{p}: not an image OpenCV can read; remove it from the sequence or convert it to PNG")
        frames.append(image)
    if len({f.shape[:2] for f in frames}) > 1:
        raise SwimbenchError(f"{folder}: the images differ in size; every frame of a sequence must be the same size")
    return frames


def _read_video(path: Path) -> tuple[list[np.ndarray], float]:
    capture = cv2.VideoCapture(str(path))
    try:
        if not capture.isOpened():
            raise SwimbenchError(f"{path}: not a video OpenCV can open; use an mp4, avi or mov file, or a folder of frames")
        fps = capture.get(cv2.CAP_PROP_FPS)
        frames = []
        while True:
            ok, frame = capture.read()
            if not ok:
                break
            frames.append(frame)
    finally:
        capture.release()
    if not frames:
        raise SwimbenchError(f"{path}: no frames could be decoded; the file is not a video or is damaged")
    return frames, fps


def open_clip(path: str | Path, fps: float | None = None) -> Clip:
    """Open a video file or a folder of frames; `fps` overrides the rate the file states (high-speed footage)."""
    path = Path(path)
    if fps is not None and not fps > 0:
        raise SwimbenchError(f"frame rate must be positive, got {fps}")
    if not path.exists():
        raise SwimbenchError(f"{path}: no such file or folder")
    if path.is_dir():
        raw, stated = _read_sequence(path), SEQUENCE_FPS
    else:
        if path.stat().st_size == 0:
            raise SwimbenchError(f"{path}: the file is empty")
        raw, stated = _read_video(path)
    rate = fps or stated
    if not rate or not np.isfinite(rate) or rate <= 0:
        raise SwimbenchError(f"{path}: the file states no frame rate; give one with --fps")
    fitted = [_fit(f) for f in raw]
    return Clip(np.stack([f for f, _ in fitted]), float(rate), str(path), fitted[0][1])


def write_video(path: str | Path, frames, fps: float) -> Path:
    """Frames (BGR) to a video file; mp4 and avi by their suffix."""
    path = Path(path)
    frames = list(frames)
    if not frames:
        raise SwimbenchError(f"{path}: no frames to write")
    codec = "MJPG" if path.suffix.lower() == ".avi" else "mp4v"
    h, w = frames[0].shape[:2]
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*codec), fps, (w, h))
    if not writer.isOpened():
        raise SwimbenchError(f"{path}: cannot write a video here; use a .mp4 or .avi name in a writable folder")
    for f in frames:
        writer.write(np.ascontiguousarray(f))
    writer.release()
    return path

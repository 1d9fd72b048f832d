"""Reference clips with a known truth, rendered from the simulator through a camera, light and
lens unlike the comparison's: what `videos/` ships and what the tests measure against.

    python3 -m workbench.video.reference videos/                  # writes the shipped clips and their .json
    python3 -m workbench.video.reference --check CLIP [X,Y@T]     # the comparison's errors against CLIP's .json
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np

from sim.stroke import load_stroke, resolve_stroke

from .clip import Clip, open_clip, write_video
from .render import Replay, View


@dataclass
class Look:
    """How the footage differs from a clean render."""

    headlight: tuple[tuple[float, float, float], tuple[float, float, float]] = ((0.3, 0.3, 0.35), (0.8, 0.75, 0.6))
    tint: tuple[float, float, float] = (1.05, 1.0, 0.85)
    noise: float = 6.0
    blur: float = 1.0
    shake_px: float = 1.5
    jpeg_quality: int = 70


@dataclass
class ReferenceSpec:
    stroke: str = "breaststroke"
    start_s: float = 3.7  # the simulation time of the clip's first frame
    seconds: float = 6.0
    fps: float = 25.0
    view: View = field(default_factory=lambda: View(azimuth=100.0, elevation=-22.0, distance=3.8, width=200, height=150))
    look: Look = field(default_factory=Look)
    seed: int = 0
    points: tuple[str, ...] = ("hand_r", "head")


def footage_look(frame_rgb: np.ndarray, rng: np.random.Generator, noise: float = 6.0, blur: float = 1.0, shake_px: float = 1.5,
                 tint=(1.0, 1.0, 1.0), jpeg_quality: int = 70) -> np.ndarray:  # fmt: skip
    """A clean render made to look filmed (colour cast, camera shake, lens blur, sensor noise, compression),
    so that the shipped clips and the tests never compare a render with itself. BGR out."""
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


def render_reference(spec: ReferenceSpec) -> tuple[Clip, dict]:
    """The clip and its truth: period, phase offset and the points' pixel paths per frame."""
    stroke = load_stroke(resolve_stroke(spec.stroke))
    replay = Replay(stroke, spec.start_s + spec.seconds + 0.5)
    times = spec.start_s + np.arange(int(round(spec.seconds * spec.fps))) / spec.fps
    rng = np.random.default_rng(spec.seed)
    look = spec.look
    frames = [footage_look(f, rng, look.noise, look.blur, look.shake_px, look.tint, look.jpeg_quality) for f in replay.frames(times, spec.view, look.headlight)]
    truth = {
        "stroke": spec.stroke, "period_s": stroke.period_s, "fps": spec.fps, "frames": len(frames),
        "sim_time_of_first_frame_s": spec.start_s, "phase_offset_s": round(spec.start_s % stroke.period_s, 6),
        "camera": asdict(spec.view), "look": asdict(look), "seed": spec.seed,
        "paths_px": {p: np.round(replay.projected(p, times, spec.view), 2).tolist() for p in spec.points},
    }  # fmt: skip
    replay.close()
    return Clip(np.stack(frames), spec.fps, f"rendered {spec.stroke}"), truth


SHIPPED = {
    "breaststroke_poolside": ReferenceSpec(),
    "front_crawl_poolside": ReferenceSpec(
        stroke="front_crawl", start_s=4.1, fps=30.0, seed=1,
        view=View(azimuth=82.0, elevation=-18.0, distance=4.2, width=200, height=150),
        look=Look(headlight=((0.4, 0.42, 0.45), (0.55, 0.6, 0.7)), tint=(0.9, 1.0, 1.1), noise=8.0, blur=1.3, shake_px=2.0),
    ),
}  # fmt: skip


def write_shipped(folder: str | Path) -> list[Path]:
    folder = Path(folder)
    written = []
    for name, spec in SHIPPED.items():
        clip, truth = render_reference(spec)
        written.append(write_video(folder / f"{name}.mp4", clip.frames, clip.fps))
        (folder / f"{name}.json").write_text(json.dumps(truth, indent=1) + "\n")
    return written


def check(clip_path: str | Path, track: str | None = None, point: str = "hand_r") -> dict:
    """How far `compare` lands from a clip's truth (its .json beside it): period, offset, tracking."""
    from .compare import compare
    from .tracking import parse_track, track_point

    clip_path = Path(clip_path)
    truth = json.loads(clip_path.with_suffix(".json").read_text())
    clip = open_clip(clip_path)
    tracked = None
    if track:
        mark, at = parse_track(track)
        tracked = track_point(clip, mark, at)
    comparison, replay = compare(clip, load_stroke(resolve_stroke(truth["stroke"])), track=tracked, sim_point=point)
    replay.close()
    period, r = truth["period_s"], comparison.result
    offset_error = (r["phase_offset_s"] - truth["phase_offset_s"] + period / 2) % period - period / 2
    out = {
        "clip": str(clip_path), "period_error_percent": round(100 * (r["video_stroke_period_s"] / period - 1), 2),
        "offset_error_frames": round(offset_error * clip.fps, 2), "alignment_signal": r["alignment_signal"],
    }  # fmt: skip
    if tracked is not None:
        error = np.linalg.norm(tracked.points - np.array(truth["paths_px"][point]), axis=1)
        out.update(track_error_mean_px=round(float(np.nanmean(error)), 2), track_error_median_px=round(float(np.nanmedian(error)), 2), path_error=r["path_error"])
    return out


if __name__ == "__main__":
    if sys.argv[1:2] == ["--check"]:
        print(json.dumps(check(*sys.argv[2:4])))
    else:
        for path in write_shipped(sys.argv[1] if len(sys.argv) > 1 else "videos"):
            print(path)

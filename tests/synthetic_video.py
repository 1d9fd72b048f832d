"""Synthetic footage with a known truth: an arm swinging about a shoulder on a textured
background, with sensor noise, blur and camera shake."""

from __future__ import annotations

import cv2
import numpy as np


def swinging_arm(period_s=1.3, seconds=6.0, fps=30.0, size=(160, 120), noise=8.0, blur=1.5, shake_px=2.0, seed=0):
    """Frames (N, H, W, 3) and the hand's true pixel path (N, 2)."""
    rng = np.random.default_rng(seed)
    w, h = size
    background = cv2.GaussianBlur(rng.integers(60, 160, (h + 20, w + 20, 3)).astype(np.uint8), (0, 0), 3)
    shoulder = np.array([w * 0.5, h * 0.45])
    frames, hands = [], []
    for k in range(int(round(seconds * fps))):
        t = k / fps
        angle = 1.1 * np.sin(2 * np.pi * t / period_s) + 0.35 * np.sin(4 * np.pi * t / period_s + 0.7)
        hand = shoulder + 0.32 * h * np.array([np.sin(angle), np.cos(angle)])
        dx, dy = rng.normal(0.0, shake_px, 2)
        frame = background[10 + int(round(dy)) : 10 + int(round(dy)) + h, 10 + int(round(dx)) : 10 + int(round(dx)) + w].copy()
        offset = np.array([-round(dx), -round(dy)])
        cv2.line(frame, tuple(int(v) for v in shoulder + offset), tuple(int(v) for v in hand + offset), (40, 200, 230), 5)
        cv2.circle(frame, tuple(int(v) for v in hand + offset), 6, (20, 20, 240), -1)
        cv2.circle(frame, tuple(int(v) for v in hand + offset), 2, (250, 250, 250), -1)
        if blur:
            frame = cv2.GaussianBlur(frame, (0, 0), blur)
        frame = np.clip(frame + rng.normal(0.0, noise, frame.shape), 0, 255).astype(np.uint8)
        frames.append(frame)
        hands.append(hand + offset)
    return np.stack(frames), np.array(hands)

"""The stroke period of footage: a periodic signal from the motion, detrended, its period
from the autocorrelation (several peaks, sub-frame) and cross-checked against the spectrum.

A whole-frame motion signal is only as good as the footage: a swimmer crossing a
busy background wants a region of interest around the swimmer, or a tracked point.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from sim.errors import SwimbenchError

from .clip import Clip, gray_frames

WORK_WIDTH_PX = 96  # motion signals are computed on frames this small: fast, and blind to pixel noise
MIN_PERIOD_S = 0.3
MAX_PERIOD_S = 8.0
PCA_COMPONENTS = 3
SPECTRUM_TOLERANCE = 0.06  # relative: the spectrum "agrees" when its peak is this close to a harmonic of 1/T


@dataclass
class Period:
    """A period estimate: seconds, how sure (0..1), and what it rests on."""

    period_s: float
    confidence: float
    source: str = ""

    @property
    def rate_per_min(self) -> float:
        return 60.0 / self.period_s


def detrend(signal: np.ndarray) -> np.ndarray:
    """Remove a quadratic drift (a swimmer crossing the frame, lighting creeping), scale to unit variance."""
    x = np.asarray(signal, dtype=float)
    t = np.linspace(-1.0, 1.0, len(x))
    x = x - np.polyval(np.polyfit(t, x, 2), t)
    std = x.std()
    return x / std if std > 1e-12 else x


def autocorrelation(x: np.ndarray) -> np.ndarray:
    """Unbiased, normalised: r[0] = 1, and a periodic signal reaches near 1 at each period."""
    n = len(x)
    spectrum = np.fft.rfft(x, 2 * n)
    r = np.fft.irfft(spectrum * np.conj(spectrum))[:n]
    return r / (n - np.arange(n)) / max(r[0] / n, 1e-12)


def _peak(r: np.ndarray, lag: float, window: int) -> tuple[float, float] | None:
    """The local maximum of r nearest `lag` within `window` samples, sub-sample by a parabola."""
    lo, hi = max(1, int(lag) - window), min(len(r) - 2, int(lag) + window + 1)
    if hi <= lo:
        return None
    k = lo + int(np.argmax(r[lo : hi + 1]))
    if k <= lo and lo > 1 or k >= hi:
        return None  # the window's edge: no peak inside it
    shift, height = parabola_peak(r[k - 1], r[k], r[k + 1])
    return k + shift, height


def parabola_peak(a: float, b: float, c: float) -> tuple[float, float]:
    """The vertex of the parabola through (-1, a), (0, b), (1, c), for a peak between samples:
    its offset (clamped to half a sample; none where the three do not curve down) and its height."""
    denom = a - 2 * b + c
    shift = 0.5 * (a - c) / denom if denom < 0 else 0.0
    return float(np.clip(shift, -0.5, 0.5)), float(b - 0.25 * (a - c) * shift)


def _spectrum_period(x: np.ndarray, fps: float, min_lag: int, max_lag: int) -> float:
    n = len(x)
    power = np.abs(np.fft.rfft(x * np.hanning(n), 16 * n)) ** 2
    freqs = np.fft.rfftfreq(16 * n, 1.0 / fps)
    band = (freqs >= fps / max_lag) & (freqs <= fps / min_lag)
    if not band.any():
        return float("nan")
    return float(1.0 / freqs[band][np.argmax(power[band])])


def estimate_period(signal: np.ndarray, fps: float, expected_s: float | None = None, source: str = "") -> Period:
    """The period of one signal sampled at `fps`; `expected_s` (the simulated stroke's) settles
    whether a signal that repeats every half stroke (both arms alike) means half or whole strokes."""
    x = detrend(signal)
    n = len(x)
    min_lag = max(2, int(MIN_PERIOD_S * fps))
    max_lag = min(int(MAX_PERIOD_S * fps), n // 2)
    if max_lag <= min_lag + 2:
        raise SwimbenchError(f"{n / fps:.2f} s of footage is too short: at least two stroke cycles ({2 * MIN_PERIOD_S:.1f} s or more) are needed")
    r = autocorrelation(x)
    peaks = [k for k in range(min_lag, max_lag) if r[k] > 0 and r[k] >= r[k - 1] and r[k] > r[k + 1]]
    if not peaks:
        raise SwimbenchError("no periodic motion found in the footage; mark a region around the swimmer or track a point")
    best = max(r[k] for k in peaks)
    lag = float(next(k for k in peaks if r[k] >= 0.8 * best))  # the fundamental, not a multiple of it
    if expected_s is not None:
        for multiple in (2, 3):
            found = _peak(r, multiple * lag, max(1, int(0.1 * lag)))
            if found and found[1] > 0.5 * best and abs(np.log(found[0] / fps / expected_s)) < abs(np.log(lag / fps / expected_s)):
                lag = found[0]
    lags, height = [], 0.0  # height: the autocorrelation one period on, how alike successive strokes are
    for k in range(1, int((n * 0.75) // lag) + 1):  # every repeat the clip holds refines the period
        found = _peak(r, k * lag, max(1, int(0.15 * lag)))
        if found is None or found[1] < 0.3 * best:
            break
        if k == 1:
            height = found[1]
        lags.append(found[0] / k)
        lag = float(np.mean(lags))
    multiples = np.arange(1, len(lags) + 1)
    period = float(np.sum(multiples**2 * np.array(lags)) / np.sum(multiples**2)) / fps if lags else lag / fps
    spectral = _spectrum_period(x, fps, min_lag, max_lag)
    ratio = period / spectral if np.isfinite(spectral) else 0.0
    agrees = ratio > 0.5 and abs(ratio - round(ratio)) < SPECTRUM_TOLERANCE * round(ratio)
    confidence = float(np.clip(height, 0.0, 1.0)) * (1.0 if agrees else 0.6)
    return Period(period, confidence, source)


def motion_signals(clip: Clip, roi: tuple[int, int, int, int] | None = None) -> dict[str, np.ndarray]:
    """Candidate periodic signals of a clip (within `roi` = x, y, w, h in clip pixels):
    the motion energy between frames and the leading principal components of the frames."""
    frames = clip.frames
    if roi is not None:
        x, y, w, h = roi
        frames = frames[:, max(0, y) : y + h, max(0, x) : x + w]
        if frames.size == 0:
            raise SwimbenchError(f"region {roi} lies outside the {clip.size[0]}x{clip.size[1]} frame")
    gray = work_frames(frames)
    if len(gray) < 4:
        raise SwimbenchError(f"{clip.source}: {len(gray)} frames are too few to measure a stroke")
    signals = {"motion energy": motion_energy(gray)}
    flat = gray.reshape(len(gray), -1)
    flat = flat - flat.mean(axis=0)
    u, s, _ = np.linalg.svd(flat, full_matrices=False)
    for i in range(min(PCA_COMPONENTS, len(s))):
        signals[f"appearance {i + 1}"] = u[:, i] * s[i]
    return signals


def work_frames(frames) -> np.ndarray:
    """BGR frames as the motion signals see them: grey, WORK_WIDTH_PX across, softened (float32 (N, h, w))."""
    return np.asarray([cv2.GaussianBlur(g, (5, 5), 1.2) for g in gray_frames(frames, WORK_WIDTH_PX)])


def motion_energy(gray: np.ndarray) -> np.ndarray:
    """How much the picture changes from each frame to the next (N,); the first frame repeats the second's."""
    energy = np.abs(np.diff(gray, axis=0)).mean(axis=(1, 2))
    return np.concatenate([[energy[0]], energy])


def stroke_period(clip: Clip, roi=None, expected_s: float | None = None, signals: dict[str, np.ndarray] | None = None) -> Period:
    """The clip's stroke period from whichever motion signal is the most periodic."""
    if expected_s is not None and clip.duration_s < 2 * expected_s:
        raise SwimbenchError(f"{clip.source}: the clip lasts {clip.duration_s:.2f} s, less than two strokes of {expected_s:.2f} s; a period needs at least {2 * expected_s:.1f} s")
    signals = signals if signals is not None else motion_signals(clip, roi)
    estimates = []
    for name, signal in signals.items():
        try:
            estimates.append(estimate_period(signal, clip.fps, expected_s, name))
        except SwimbenchError as e:
            error = e
    if not estimates:
        raise SwimbenchError(f"{clip.source}: {error}")
    return max(estimates, key=lambda p: p.confidence)

"""Footage and simulation on one clock: the time offset from cross-correlating their periodic
signals (after scaling the simulation's cycle to the footage's), and how far the paths of a
body point differ once aligned in time and fitted in position and scale.

Time convention: video time t shows what the simulation does at
    sim_time = sim_origin_s + t * time_scale,   time_scale = sim period / video period,
and `phase_offset_s` is sim_origin_s within its stroke cycle, in [0, sim period).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .period import detrend

COARSE_STEP_S = 0.01
FINE_STEP_S = 0.002
SCALE_SEARCH = 0.03  # the time scale is refined this far (relative) around the ratio of the periods


@dataclass
class Alignment:
    sim_origin_s: float
    time_scale: float
    correlation: float  # normalised, -1..1: how alike the two signals are once aligned
    sim_period_s: float

    @property
    def phase_offset_s(self) -> float:
        return float(self.sim_origin_s % self.sim_period_s)

    def sim_time(self, video_time):
        return self.sim_origin_s + np.asarray(video_time, float) * self.time_scale


def align(video_t: np.ndarray, video_signal: np.ndarray, sim_t: np.ndarray, sim_signal: np.ndarray,
          sim_period_s: float, video_period_s: float, earliest_s: float) -> Alignment:  # fmt: skip
    """The sim origin in [earliest_s, earliest_s + sim period), and the time scale near the ratio of
    the periods, that best match the two signals.  NaNs in the video signal (a point lost for a
    few frames) are left out.  Signals may have several channels (N, C): a point's x and y."""
    video_signal, sim_signal = _channels(video_signal), _channels(sim_signal)
    keep = np.isfinite(video_signal).all(axis=1)
    t, v = video_t[keep], np.stack([detrend(c) for c in video_signal[keep].T], axis=1)

    def best(origins, scales):
        scores = np.array([[_correlation(v, resample(o + t * s, sim_t, sim_signal)) for o in origins] for s in scales])
        i, j = np.unravel_index(int(np.argmax(scores)), scores.shape)
        return origins[j], scales[i], scores[i, j]

    ratio = sim_period_s / video_period_s
    origin, scale, _ = best(earliest_s + np.arange(0.0, sim_period_s, COARSE_STEP_S), [ratio])
    scales = ratio * (1.0 + np.linspace(-SCALE_SEARCH, SCALE_SEARCH, 25))
    origin, scale, _ = best(np.arange(origin - 3 * COARSE_STEP_S, origin + 3 * COARSE_STEP_S, FINE_STEP_S), scales)
    origin, scale, score = best(np.arange(origin - 2 * FINE_STEP_S, origin + 2 * FINE_STEP_S, FINE_STEP_S / 4), [scale])
    return Alignment(float(origin), float(scale), float(score), sim_period_s)


def _channels(signal: np.ndarray) -> np.ndarray:
    signal = np.asarray(signal, float)
    return signal[:, None] if signal.ndim == 1 else signal


def resample(at: np.ndarray, t: np.ndarray, signal: np.ndarray) -> np.ndarray:
    """np.interp for each channel of a signal sampled at times `t`: (len(at), C), also for a 1-D signal."""
    return np.stack([np.interp(at, t, c) for c in _channels(signal).T], axis=1)


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Mean over channels of the normalised correlation (a is already detrended)."""
    return float(np.mean([np.mean(a[:, k] * detrend(b[:, k])) for k in range(a.shape[1])]))


def path_error(video_path: np.ndarray, sim_path: np.ndarray) -> tuple[float, np.ndarray]:
    """RMS distance between two paths of one point (N, 2) after removing each one's drift across
    the frame and fitting the simulated one to the footage by rotation, scale and shift; as a
    fraction of the footage path's size (the diagonal of its bounding box). Also the fitted sim path."""
    keep = np.isfinite(video_path).all(axis=1) & np.isfinite(sim_path).all(axis=1)
    a, b = _without_drift(video_path[keep]), _without_drift(sim_path[keep])
    ma, mb = a.mean(axis=0), b.mean(axis=0)
    a0, b0 = a - ma, b - mb
    u, s, vt = np.linalg.svd(b0.T @ a0)  # Umeyama: the similarity taking b onto a, without reflection
    d = np.sign(np.linalg.det(u @ vt))
    rotation = u @ np.diag([1.0, d]) @ vt
    scale = (s * [1.0, d]).sum() / max((b0**2).sum(), 1e-12)
    fitted = scale * b0 @ rotation + ma
    size = float(np.linalg.norm(a.max(axis=0) - a.min(axis=0)))
    error = float(np.sqrt(((fitted - a) ** 2).sum(axis=1).mean()) / max(size, 1e-9))
    full = np.full_like(sim_path, np.nan, dtype=float)
    full[keep] = fitted + (video_path[keep] - a)  # the fitted path, with the footage's drift put back for drawing
    return error, full


def _without_drift(path: np.ndarray) -> np.ndarray:
    """The path less its steady drift (a swimmer crossing a fixed camera's frame)."""
    t = np.arange(len(path), dtype=float)
    return path - np.outer(t, np.polyfit(t, path, 1)[0])

"""Targets for the swimmer to follow: fixed, line, figure eight, trajectory file, interactive.

Every target answers ``position(t)`` (world metres at simulated time t).  The
swimmer starts at the origin heading +x with the surface at z = 0.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import SwimbenchError

TARGET_DEPTH_M = 0.3


@dataclass
class FixedTarget:
    point: tuple[float, float, float]

    def position(self, t: float) -> np.ndarray:
        return np.array(self.point, dtype=float)


@dataclass
class LineTarget:
    """Starts 3 m ahead of the swimmer and moves along +x at `speed` m/s."""

    speed: float
    start: tuple[float, float, float] = (3.0, 0.0, -TARGET_DEPTH_M)

    def position(self, t: float) -> np.ndarray:
        return np.array(self.start, dtype=float) + np.array([self.speed * t, 0.0, 0.0])


@dataclass
class FigureEightTarget:
    """A lemniscate W m along x and H m along y, centred W/2 + 2 m ahead at
    0.3 m depth, once around every `period` s (x = c + W/2 sin u, y = H/2 sin 2u)."""

    width: float
    height: float
    period: float

    def position(self, t: float) -> np.ndarray:
        u = 2.0 * math.pi * t / self.period
        return np.array([self.width / 2 + 2.0 + self.width / 2 * math.sin(u), self.height / 2 * math.sin(2 * u), -TARGET_DEPTH_M])


@dataclass
class TrajectoryTarget:
    """Linear interpolation of a CSV trajectory (columns t,x,y,z); held at its ends."""

    times: np.ndarray
    points: np.ndarray

    @classmethod
    def load(cls, path: str | Path) -> "TrajectoryTarget":
        path = Path(path)
        try:
            with path.open(newline="") as f:
                rows = list(csv.DictReader(line for line in f if line.strip() and not line.startswith("#")))
        except OSError as e:
            raise SwimbenchError(f"{path}: cannot read the trajectory: {e.strerror}") from None
        if not rows or set(rows[0]) != {"t", "x", "y", "z"}:
            raise SwimbenchError(f"{path}: a trajectory needs a header line 't,x,y,z' and at least one row")
        data = []
        for line_no, row in enumerate(rows, start=2):
            try:
                data.append([float(row[c]) for c in ("t", "x", "y", "z")])
            except (TypeError, ValueError):
                raise SwimbenchError(f"{path}: line {line_no}: expected four numbers t,x,y,z, got {list(row.values())}") from None
        data = np.array(data)
        if np.any(np.diff(data[:, 0]) <= 0):
            raise SwimbenchError(f"{path}: times in column t must increase strictly")
        return cls(data[:, 0], data[:, 1:])

    def position(self, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.times, self.points[:, k]) for k in range(3)])


@dataclass
class InteractiveTarget:
    """A target that a GUI or script moves at any moment with `move_to`."""

    point: np.ndarray = field(default_factory=lambda: np.array([3.0, 0.0, -TARGET_DEPTH_M]))

    def move_to(self, point) -> None:
        self.point = np.array(point, dtype=float)

    def position(self, t: float) -> np.ndarray:
        return self.point.copy()


Target = FixedTarget | LineTarget | FigureEightTarget | TrajectoryTarget | InteractiveTarget


def _numbers(text: str, count: int, what: str) -> list[float]:
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise SwimbenchError(f"target '{text}': expected {what}")
    return values


def parse_target(spec: str) -> Target | None:
    """`none`, `point:X,Y,Z`, `line:SPEED`, `figure8:W,H,PERIOD` or a CSV path."""
    if spec == "none":
        return None
    kind, _, args = spec.partition(":")
    if kind == "point":
        return FixedTarget(tuple(_numbers(args, 3, "point:X,Y,Z")))
    if kind == "line":
        return LineTarget(_numbers(args, 1, "line:SPEED (m/s)")[0])
    if kind == "figure8":
        w, h, period = _numbers(args, 3, "figure8:W,H,PERIOD (metres, metres, seconds)")
        if w <= 0 or h <= 0 or period <= 0:
            raise SwimbenchError(f"target '{spec}': W, H and PERIOD must be positive")
        return FigureEightTarget(w, h, period)
    if spec.endswith(".csv"):
        return TrajectoryTarget.load(spec)
    raise SwimbenchError(f"target '{spec}': expected none, point:X,Y,Z, line:SPEED, figure8:W,H,PERIOD or a .csv trajectory")

"""Small widgets the workbench's views share."""

from __future__ import annotations

from PyQt5.QtWidgets import QDoubleSpinBox


def spin_box(low: float, high: float, step: float, decimals: int = 2, suffix: str = "", value: float | None = None, tip: str = "") -> QDoubleSpinBox:
    """A spin box that reports a typed value once, on Enter or focus out, not per keystroke."""
    box = QDoubleSpinBox()
    box.setRange(low, high)
    box.setSingleStep(step)
    box.setDecimals(decimals)
    box.setSuffix(suffix)
    box.setToolTip(tip)
    box.setKeyboardTracking(False)
    if value is not None:
        box.setValue(value)
    return box

"""Mouse input for Qt tests on the offscreen platform."""

from PyQt5.QtCore import QEvent, QPointF, Qt
from PyQt5.QtGui import QMouseEvent
from PyQt5.QtWidgets import QApplication


def mouse_move(widget, pos, modifier=Qt.NoModifier, button=Qt.LeftButton):
    """A move with a button held: Qt 5's QTest.mouseMove only moves the cursor, which offscreen sends nothing."""
    event = QMouseEvent(QEvent.MouseMove, QPointF(pos), Qt.NoButton, button, modifier)
    QApplication.sendEvent(widget, event)


def drag(qtbot, widget, start, end, modifier=Qt.NoModifier):
    qtbot.mousePress(widget, Qt.LeftButton, modifier, start)
    mouse_move(widget, (start + end) / 2, modifier)
    mouse_move(widget, end, modifier)
    qtbot.mouseRelease(widget, Qt.LeftButton, modifier, end)

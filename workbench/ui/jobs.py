"""Long work off the GUI thread, with a progress dialog and a cancel button."""

from __future__ import annotations

from typing import Any, Callable

from PyQt5.QtCore import Qt, QThread, pyqtSignal
from PyQt5.QtWidgets import QProgressDialog, QWidget

from sim.errors import Cancelled, SwimbenchError

# work(progress(done, total), cancelled() -> bool) -> result
Work = Callable[[Callable[[int, int], None], Callable[[], bool]], Any]


class Job(QThread):
    """Runs `work` on its own thread; the window hears of progress and the end through signals."""

    progressed = pyqtSignal(int, int)
    succeeded = pyqtSignal(object)
    failed = pyqtSignal(str)  # a message for the user; not emitted when cancelled

    def __init__(self, work: Work, parent=None) -> None:
        super().__init__(parent)
        self._work = work

    def run(self) -> None:
        try:
            result = self._work(self.progressed.emit, self.isInterruptionRequested)
        except Cancelled:
            return
        except (SwimbenchError, RuntimeError) as e:
            self.failed.emit(str(e))
            return
        self.succeeded.emit(result)


def start_job(parent: QWidget, label: str, work: Work) -> Job:
    """Start `work` with a progress dialog whose Cancel stops it; the dialog closes at the end."""
    dialog = QProgressDialog(label, "Cancel", 0, 0, parent)
    dialog.setWindowModality(Qt.WindowModal)
    dialog.setMinimumDuration(0)
    job = Job(work, parent)

    def progressed(done: int, total: int) -> None:
        dialog.setMaximum(total)
        dialog.setValue(done)

    job.progressed.connect(progressed)
    dialog.canceled.connect(job.requestInterruption)
    job.finished.connect(dialog.reset)
    job.finished.connect(dialog.deleteLater)
    job.start()
    return job

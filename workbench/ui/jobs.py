"""Long work off the GUI thread: its progress and its end come back as signals, and it can be cancelled."""

from __future__ import annotations

import threading
from typing import Any, Callable

from PyQt5.QtCore import Qt, QThread, pyqtSignal
from PyQt5.QtWidgets import QProgressDialog, QWidget

from sim.errors import Cancelled, SwimbenchError

# work(progress(*values), cancel) -> result; cancel is set when the user asks to stop
Work = Callable[[Callable[..., None], threading.Event], Any]


class Job(QThread):
    """Runs `work` on its own thread.

    Each `progress(*values)` call reaches the window as `progressed(values)`, a
    tuple whose meaning the caller chose.  Work that sees `cancel` set raises
    Cancelled (`stopped`), or returns what it has (the tuner does).
    """

    progressed = pyqtSignal(tuple)
    succeeded = pyqtSignal(object)
    failed = pyqtSignal(str)  # a message for the user
    stopped = pyqtSignal()  # cancelled before the work was done

    def __init__(self, work: Work, parent=None) -> None:
        super().__init__(parent)
        self._work = work
        self.cancel_event = threading.Event()

    def cancel(self) -> None:
        self.cancel_event.set()

    def stop(self) -> None:
        """Cancel and wait for the thread to end: what closing a window over a running job needs."""
        self.cancel()
        self.wait()

    def run(self) -> None:
        try:
            result = self._work(lambda *values: self.progressed.emit(values), self.cancel_event)
        except Cancelled:
            self.stopped.emit()
            return
        except (SwimbenchError, RuntimeError, ValueError) as e:
            self.failed.emit(str(e))
            return
        self.succeeded.emit(result)


def start_job(parent: QWidget, label: str, work: Work) -> Job:
    """Start `work`, which reports progress(done, total), with a progress dialog whose Cancel
    stops it; the dialog closes at the end."""
    dialog = QProgressDialog(label, "Cancel", 0, 0, parent)
    dialog.setWindowModality(Qt.WindowModal)
    dialog.setMinimumDuration(0)
    job = Job(work, parent)

    def progressed(values: tuple) -> None:
        done, total = values
        dialog.setMaximum(total)
        dialog.setValue(done)

    job.progressed.connect(progressed)
    dialog.canceled.connect(job.cancel)
    job.finished.connect(dialog.reset)
    job.finished.connect(dialog.deleteLater)
    job.start()
    return job

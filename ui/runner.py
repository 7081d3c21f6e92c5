"""Runs Processing algorithms in the background, one after another, as QGIS tasks.

The GUI thread only creates tasks and receives their signals; each algorithm runs inside a
QgsProcessingAlgRunnerTask on a worker thread. A task holds references to its context and
feedback, so the runner keeps them (and the algorithm) alive until the next run starts.
"""
from dataclasses import dataclass, field

from qgis.core import (QgsApplication, QgsProcessingAlgRunnerTask, QgsProcessingContext,
                       QgsProcessingFeedback)
from qgis.PyQt.QtCore import QObject, QTimer, pyqtSignal


@dataclass
class Step:
    """One algorithm call: its id, its parameters, and the layers it writes (LayerSpec)."""
    alg_id: str
    params: dict
    label: str
    layers: list = field(default_factory=list)


class RecordingFeedback(QgsProcessingFeedback):
    """A feedback that keeps the errors the algorithm reports (called from the worker)."""

    def __init__(self):
        super().__init__()
        self.errors = []

    def reportError(self, error, fatalError=False):  # noqa: N802, N803 (QGIS API names)
        self.errors.append(error)
        super().reportError(error, fatalError)


@dataclass
class _Running:
    step: Step
    task: object
    alg: object
    context: object
    feedback: RecordingFeedback
    done: bool = False


class StepRunner(QObject):
    """Runs a list of Steps in order; stops at the first failure or on cancel."""

    progress = pyqtSignal(float)          # 0..100 over the whole list
    step_started = pyqtSignal(object)     # Step
    step_done = pyqtSignal(object, dict)  # Step, its results
    finished = pyqtSignal(bool, str)      # success, message ('' on success)

    def __init__(self, parent=None):
        super().__init__(parent)
        self._steps, self._index = [], 0
        self._current = None
        self._keep = []
        self.cancelled = False

    def is_running(self):
        return self._current is not None

    def start(self, steps):
        if self.is_running():
            raise RuntimeError("a run is already in progress; cancel it first")
        self._steps, self._index, self._keep, self.cancelled = list(steps), 0, [], False
        self._start_next()

    def cancel(self):
        """Ask the running algorithm to stop; `finished(False, 'cancelled')` follows."""
        self.cancelled = True
        if self._current is not None:
            self._current.feedback.cancel()
            self._current.task.cancel()

    def _start_next(self):
        if self._index >= len(self._steps):
            self._end(True, "")
            return
        step = self._steps[self._index]
        alg = QgsApplication.processingRegistry().createAlgorithmById(step.alg_id)
        if alg is None:
            self._end(False, f"the algorithm {step.alg_id} is not available; is the "
                             "Semantic Registration provider enabled in Processing?")
            return
        # no project on purpose: the algorithm then opens its inputs from their files in its
        # own thread, instead of borrowing a project layer that lives in the GUI thread
        context = QgsProcessingContext()
        ok, message = alg.checkParameterValues(step.params, context)
        if not ok:
            self._end(False, f"{step.label}: {message}")
            return
        feedback = RecordingFeedback()
        task = QgsProcessingAlgRunnerTask(alg, step.params, context, feedback)
        running = _Running(step, task, alg, context, feedback)
        self._current = running
        self._keep.append(running)
        feedback.progressChanged.connect(lambda percent: self._on_progress(running, percent))
        task.executed.connect(lambda ok, results: self._step_finished(running, ok, results))
        # a task cancelled before it started never emits `executed`
        task.taskTerminated.connect(
            lambda: QTimer.singleShot(0, lambda: self._step_finished(running, False, {})))
        self.step_started.emit(step)
        QgsApplication.taskManager().addTask(task)

    def _on_progress(self, running, percent):
        # reports arrive queued from the worker: drop late ones of a finished step
        if running is self._current and not running.done:
            self.progress.emit(100.0 * (self._index + percent / 100.0) / len(self._steps))

    def _step_finished(self, running, ok, results):
        if running.done or running is not self._current:
            return
        running.done = True
        if self.cancelled or running.feedback.isCanceled():
            self._end(False, "cancelled")
            return
        if not ok:
            errors = [e for e in running.feedback.errors if e.strip()]
            self._end(False, f"{running.step.label} failed: "
                             f"{errors[-1] if errors else 'see the Processing log'}")
            return
        self.step_done.emit(running.step, dict(results))
        self._index += 1
        self._start_next()

    def _end(self, ok, message):
        self._current = None
        if ok:
            self.progress.emit(100.0)
        self.finished.emit(ok, message)

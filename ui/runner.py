"""Runs Processing algorithms in the background, one after another, as QGIS tasks.

The GUI thread only creates tasks and receives their signals; each algorithm runs inside a
QgsProcessingAlgRunnerTask on a worker thread. The task uses the context and feedback it is
given without owning them, so the runner keeps them alive until the task has reported.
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
    serial: int
    step: Step
    task: object
    context: object
    feedback: RecordingFeedback
    done: bool = False


class StepRunner(QObject):
    """Runs a list of Steps in order; stops at the first failure or on cancel.

    A step's context and feedback are released as soon as its task has reported: a context
    that outlives QGIS (e.g. collected at interpreter exit) crashes when it closes the layers
    it opened. Signal handlers get the step's serial number, not the step, for the same reason.
    """

    progress = pyqtSignal(float)          # 0..100 over the whole list
    step_started = pyqtSignal(object)     # Step
    step_done = pyqtSignal(object, dict)  # Step, its results
    finished = pyqtSignal(bool, str)      # success, message ('' on success)

    def __init__(self, parent=None):
        super().__init__(parent)
        self._steps, self._index, self._serial = [], 0, 0
        self._current = None
        self.cancelled = False

    def is_running(self):
        return self._current is not None

    def start(self, steps):
        if self.is_running():
            raise RuntimeError("a run is already in progress; cancel it first")
        self._steps, self._index, self.cancelled = list(steps), 0, False
        self._start_next()

    def cancel(self):
        """Ask the running algorithm to stop; `finished(False, 'cancelled')` follows."""
        self.cancelled = True
        if self._current is not None:
            self._current.feedback.cancel()
            self._current.task.cancel()

    def shutdown(self, timeout_ms=30000):
        """Cancel and wait for the running task (plugin unload): nothing may outlive us."""
        running = self._current
        if running is None:
            return
        self.cancel()
        try:
            running.task.waitForFinished(timeout_ms)
        except RuntimeError:  # the task manager already deleted the finished task
            pass
        self._current = None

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
        self._serial += 1
        serial = self._serial
        self._current = _Running(serial, step, task, context, feedback)
        feedback.progressChanged.connect(lambda percent: self._on_progress(serial, percent))
        task.executed.connect(lambda ok, results: self._step_finished(serial, ok, results))
        # a task cancelled before it started never emits `executed`
        task.taskTerminated.connect(
            lambda: QTimer.singleShot(0, lambda: self._step_finished(serial, False, {})))
        self.step_started.emit(step)
        QgsApplication.taskManager().addTask(task)

    def _running(self, serial):
        """The current step if `serial` is its number and it has not reported yet."""
        running = self._current
        return running if running is not None and running.serial == serial \
            and not running.done else None

    def _on_progress(self, serial, percent):
        # reports arrive queued from the worker: drop late ones of a finished step
        if self._running(serial) is not None:
            self.progress.emit(100.0 * (self._index + percent / 100.0) / len(self._steps))

    def _step_finished(self, serial, ok, results):
        running = self._running(serial)
        if running is None:
            return
        running.done = True
        errors = [e for e in running.feedback.errors if e.strip()]
        cancelled = self.cancelled or running.feedback.isCanceled()
        self._current = None  # releases the context and feedback (see the class docstring)
        if cancelled:
            self._end(False, "cancelled")
        elif not ok:
            self._end(False, f"{running.step.label} failed: "
                             f"{errors[-1] if errors else 'see the Processing log'}")
        else:
            self.step_done.emit(running.step, dict(results))
            self._index += 1
            self._start_next()

    def _end(self, ok, message):
        self._current = None
        if ok:
            self.progress.emit(100.0)
        self.finished.emit(ok, message)
